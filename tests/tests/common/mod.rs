//! Shared helpers of the integration tests: seeded sampling of youBot states
//! and finite differences.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator (tests are reproducible).
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Joint bounds of Table I.
pub const THETA: [(f64, f64); 3] = [(-2.95, 2.95), (-1.13, 1.57), (-2.88, 2.88)];
/// Torque bounds of Table I.
pub const TORQUE: [(f64, f64); 3] = [(-10.0, 10.0), (-10.0, 10.0), (-1.0, 1.0)];
/// Bounds of the torque rates v = u̇ in the case study.
pub const RATE: [(f64, f64); 3] = [(-20.0, 20.0); 3];

/// A random youBot state s = (θ, θ̇, u): θ and u within Table I's bounds,
/// |θ̇| ≤ 3 rad/s.
pub fn state(r: &mut ChaCha8Rng) -> [f64; 9] {
    let mut s = [0.0; 9];
    for i in 0..3 {
        s[i] = r.random_range(THETA[i].0..THETA[i].1);
        s[3 + i] = r.random_range(-3.0..3.0);
        s[6 + i] = r.random_range(TORQUE[i].0..TORQUE[i].1);
    }
    s
}

/// A random disturbance in the ellipsoid's bounding box, |wᵢ| ≤ 0.5.
pub fn disturbance(r: &mut ChaCha8Rng) -> [f64; 3] {
    [0, 1, 2].map(|_| r.random_range(-0.5..0.5))
}

/// The diagonal matrix of `v`, row-major.
pub fn diag(v: &[f64]) -> Vec<f64> {
    let n = v.len();
    (0..n * n)
        .map(|k| if k % (n + 1) == 0 { v[k / n] } else { 0.0 })
        .collect()
}

/// `|a − b| ≤ tol · max(1, |a|, |b|)`: relative, absolute near zero.
pub fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// Central difference `(f(x + h eⱼ) − f(x − h eⱼ)) / 2h` for every output.
pub fn central_difference(
    mut f: impl FnMut(&[f64]) -> Vec<f64>,
    x: &[f64],
    j: usize,
    h: f64,
) -> Vec<f64> {
    let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
    xp[j] += h;
    xm[j] -= h;
    let fp = f(&xp);
    fp.iter()
        .zip(f(&xm))
        .map(|(p, m)| (p - m) / (2.0 * h))
        .collect()
}

/// Asserts that the first `cols` columns of `analytic` (row-major, `width`
/// columns, one row per output of f) match central differences of f at x
/// with step `step(j)` for column j, each entry to `close(·, ·, tol)`;
/// `what` names the matrix in the message.
#[allow(clippy::too_many_arguments)]
pub fn assert_columns_match(
    what: &str,
    analytic: &[f64],
    width: usize,
    cols: usize,
    mut f: impl FnMut(&[f64]) -> Vec<f64>,
    x: &[f64],
    step: impl Fn(usize) -> f64,
    tol: f64,
) {
    for j in 0..cols {
        let column = central_difference(&mut f, x, j, step(j));
        for (i, fd) in column.iter().enumerate() {
            let a = analytic[i * width + j];
            assert!(
                close(a, *fd, tol),
                "{what}[{i}][{j}]: {a} vs finite difference {fd}"
            );
        }
    }
}

/// A difference step relative to the variable's size: `rel · max(|xⱼ|, 1)`.
pub fn relative_step(x: &[f64], j: usize, rel: f64) -> f64 {
    rel * x[j].abs().max(1.0)
}

/// The Hessian `hess` (row-major, `p.len()` square) at p against central
/// differences of the gradient `grad` (steps `relative_step(p, j, 1e-5)`),
/// to 1e-6 of its largest entry; and symmetric.
pub fn assert_matches_finite_differences(
    hess: &[f64],
    p: &[f64],
    mut grad: impl FnMut(&[f64]) -> Vec<f64>,
) {
    let np = p.len();
    let scale = hess.iter().fold(1.0_f64, |a, b| a.max(b.abs()));
    for j in 0..np {
        let column = central_difference(&mut grad, p, j, relative_step(p, j, 1e-5));
        for (i, &fd) in column.iter().enumerate() {
            let a = hess[i * np + j];
            assert!(
                (a - fd).abs() <= 1e-6 * scale,
                "H[{i}][{j}] = {a}, finite difference {fd} (scale {scale})"
            );
            assert!(
                (a - hess[j * np + i]).abs() <= 1e-12 * scale,
                "H not symmetric"
            );
        }
    }
}

/// The path of a file in the workspace.
pub fn workspace_file(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(rel)
}

/// `runs` closed-loop runs of a tube's law on the plant of `model` under
/// `W = E(0, settings.disturbance)`, cycling through every kind of noise
/// (run k seeded by `seed + k`), checked at the tube's substeps.
pub fn tube_law_campaign<M: vitrum::Model + Sync>(
    model: &M,
    spec: &vitrum::ocp::OcpSpec,
    tube: &vitrum::tube::propagate::Tube,
    law: &[vitrum::tube::propagate::IntervalFeedback],
    settings: &vitrum::tube::zero_order::ZeroOrderSettings,
    runs: usize,
    seed: u64,
) -> vitrum::closed_loop::Summary {
    use vitrum::closed_loop::{Summary, TubeLaw};
    let controller = TubeLaw::new(tube, law, spec.steps_per_interval).expect("a valid tube");
    let period = tube.t[1] - tube.t[0];
    Summary::of(&campaign_of(
        model,
        spec,
        &controller,
        period,
        settings,
        runs,
        seed,
    ))
}

/// `runs` closed-loop runs of `controller` on the plant of `model` under
/// `W = E(0, settings.disturbance)`, as [`tube_law_campaign`]; the noise
/// switches in units of `period` (s).
pub fn campaign_of<M, C>(
    model: &M,
    spec: &vitrum::ocp::OcpSpec,
    controller: &C,
    period: f64,
    settings: &vitrum::tube::zero_order::ZeroOrderSettings,
    runs: usize,
    seed: u64,
) -> Vec<vitrum::closed_loop::Run>
where
    M: vitrum::Model + Sync,
    C: vitrum::closed_loop::Controller + Clone + Sync,
{
    use vitrum::closed_loop::{Noise, campaign};
    let plant = plant_of(model, spec, settings, period);
    campaign(&plant, controller, &Noise::MIXED, 0..runs, seed, |_| {})
}

/// The plant of `model` under `W = E(0, settings.disturbance)`, checked at
/// the tube's substeps, its noise switching in units of `period` (s).
pub fn plant_of<'a, M: vitrum::Model>(
    model: &'a M,
    spec: &'a vitrum::ocp::OcpSpec,
    settings: &vitrum::tube::zero_order::ZeroOrderSettings,
    period: f64,
) -> vitrum::closed_loop::ClosedLoop<'a, M> {
    vitrum::closed_loop::ClosedLoop::new(
        model,
        spec,
        &settings.disturbance,
        settings.substeps,
        period,
    )
    .expect("Q_w positive definite, s₀ given")
}

/// The case study's robust problem and its solved zero-order tube (the
/// robust controllers' first plan).
pub fn case_study_tube() -> (
    vitrum_models::YoubotGlass,
    vitrum::ocp::OcpSpec,
    vitrum::tube::zero_order::ZeroOrderSettings,
    vitrum::tube::zero_order::ZeroOrder,
) {
    use vitrum::tube::zero_order::{ZeroOrderStatus, solve_zero_order};
    let mut model = vitrum_models::YoubotGlass::default();
    let scenario = vitrum::scenario::Scenario::from_toml_str(
        vitrum_models::YOUBOT_GLASS_SCENARIO,
        "youbot_glass.toml",
    )
    .unwrap();
    let (spec, settings) = scenario.resolve_robust(&mut model).unwrap();
    let solved = solve_zero_order(&model, &spec, &settings, None, |_| {}).unwrap();
    assert_eq!(solved.status, ZeroOrderStatus::Solved, "{}", solved.message);
    (model, spec, settings, solved)
}

/// The robust MPC's promise over a campaign: no run leaves the tube it is
/// in (each with an excursion on record, ≤ 1), violates a bound or fails;
/// none arrives after the first tube's law (`arrival`, up to the rounding
/// the re-plans accept), and the median run arrives earlier by 0.5 % or
/// more. Returns the summary for further checks.
pub fn assert_the_robust_mpc_keeps_its_promise(
    runs: &[vitrum::closed_loop::Run],
    arrival: f64,
) -> vitrum::closed_loop::Summary {
    let summary = vitrum::closed_loop::Summary::of(runs);
    eprintln!("{summary:?}");
    assert!(
        summary.tube_escapes == 0 && summary.violating_runs == 0 && summary.failed_runs == 0,
        "{summary:?}"
    );
    assert!(
        runs.iter().all(|r| r.excursion.is_some_and(|e| e <= 1.0)),
        "a run has no excursion on record: {summary:?}"
    );
    assert!(
        summary.arrival[2] <= arrival * (1.0 + 1e-10) && summary.arrival[1] < 0.995 * arrival,
        "the re-plans must gain time and never lose it: {summary:?} against {arrival}"
    );
    summary
}
