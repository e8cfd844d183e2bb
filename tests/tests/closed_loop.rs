//! The closed loop on the case study: the nominal shrinking-horizon MPC
//! follows its first plan when there is no noise, and under noise in W it
//! breaks the glass (the strain exceeds τ between re-plans) — the paper's
//! phenomenon, measured; the robust MPC keeps its tubes and every bound in
//! 100 runs of every kind of noise and gains time over its first tube. The
//! tube law's campaign is in `tube_invariance.rs`.

mod common;

use vitrum::closed_loop::{ClosedLoop, Noise, NominalMpc, RobustMpc, Summary, TubeLaw, campaign};
use vitrum::ocp::{NominalSolution, OcpSpec, solve_nominal};
use vitrum::scenario::Scenario;
use vitrum::sqp::SqpStatus;
use vitrum::tube::zero_order::ZeroOrderSettings;
use vitrum_models::YoubotGlass;

/// The case study, with `steps` RK4 steps per interval and SQP to `tolerance`,
/// and its first plan.
fn case_study(
    steps: usize,
    tolerance: f64,
) -> (YoubotGlass, OcpSpec, ZeroOrderSettings, NominalSolution) {
    let mut model = YoubotGlass::default();
    let scenario =
        Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml").unwrap();
    let (mut spec, mut settings) = scenario.resolve_robust(&mut model).unwrap();
    spec.steps_per_interval = steps;
    settings.sqp.tolerance = tolerance;
    let first = solve_nominal(&model, spec.clone(), None, &settings.sqp, 1, |_| {}).unwrap();
    assert_eq!(first.status, SqpStatus::Solved, "{}", first.message);
    (model, spec, settings, first)
}

/// The plant under the scenario's W, its noise switching in RK4 steps of
/// the first plan.
fn plant<'a>(
    model: &'a YoubotGlass,
    spec: &'a OcpSpec,
    settings: &ZeroOrderSettings,
    first: &NominalSolution,
) -> ClosedLoop<'a, YoubotGlass> {
    let period = first.time / (spec.intervals * spec.steps_per_interval) as f64;
    common::plant_of(model, spec, settings, period)
}

/// With w ≡ 0 every re-plan (from the state the adaptive integrator
/// reaches) is used and keeps the plan's T: the closed loop arrives within
/// 1e-7 of the first plan applied open loop on the same plant, at the
/// target, within the constraints as well as the open loop. Its path is not
/// the open loop's to 1e-6: the time-optimal controls are not unique (a
/// re-solve started at the exact tail of the plan moves v by about 6e-5 at
/// the same T to 4e-12; with four intervals left, the states by 8e-4), and
/// RK4's error at a node (about 1e-6 against the plant) moves each
/// re-plan's start.
#[test]
fn the_noise_free_nominal_mpc_follows_its_first_plan() {
    let (model, spec, settings, first) = case_study(10, 1e-6);
    let mut plant = plant(&model, &spec, &settings, &first);
    plant.record = true;
    let mpc = NominalMpc::new(&model, &spec, &settings.sqp, &first);
    let closed = plant.run(&mut mpc.clone(), Noise::Zero, &mut common::rng(0));
    let mut open_loop = mpc.clone();
    open_loop.min_intervals = spec.intervals + 1;
    let open = plant.run(&mut open_loop, Noise::Zero, &mut common::rng(0));
    assert_eq!((&closed.error, open.replans), (&None, 0));
    assert_eq!(
        (closed.replans, closed.failed_replans),
        (spec.intervals - mpc.min_intervals, 0),
        "{:?}",
        closed.messages
    );
    assert!(
        (closed.arrival - open.arrival).abs() < 1e-7 && (open.arrival - first.time).abs() < 1e-12,
        "T {} against {} open loop, {} planned",
        closed.arrival,
        open.arrival,
        first.time
    );
    let distance = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    let target: Vec<f64> = spec.target.iter().map(|x| x.unwrap()).collect();
    for run in [&closed, &open] {
        let miss = distance(&run.final_state, &target);
        assert!(miss < 1e-5, "the run ends {miss:e} from the target");
    }
    assert!(
        // Both exceed the strain bound between RK4 steps by 1.7e-3 of τ.
        closed.violations.worst() <= open.violations.worst().max(0.0) + 1e-6,
        "closed loop {:?}, open loop {:?}",
        closed.violations,
        open.violations
    );
}

/// Under noise in W the nominal MPC re-plans from the measured state but
/// applies each plan open loop, and its plans run the strain at τ: the
/// strain exceeds τ in runs of every kind of noise.
#[test]
fn the_nominal_mpc_breaks_the_glass_under_noise() {
    let (model, spec, settings, first) = case_study(10, 1e-6);
    let plant = plant(&model, &spec, &settings, &first);
    let mpc = NominalMpc::new(&model, &spec, &settings.sqp, &first);
    let noises = &Noise::MIXED;
    let runs = campaign(&plant, &mpc, noises, 0..noises.len(), 0, |_| {});
    let breaking: Vec<(usize, Noise, f64)> = (runs.iter().enumerate())
        .filter(|(_, r)| r.violations.pieces > 0.0)
        .map(|(k, r)| (k, r.noise, r.measure_ratio))
        .collect();
    eprintln!("seeds (k) whose strain exceeds τ, with σ/τ: {breaking:?}");
    let summary = Summary::of(&runs);
    eprintln!("{summary:?}");
    for r in &runs {
        eprintln!(
            "{:?}: error {:?}, messages {:?}",
            r.noise, r.error, r.messages
        );
    }
    assert_eq!(summary.failed_runs, 0);
    assert!(summary.replans > 0, "no re-plan was used: {summary:?}");
    assert!(
        breaking.len() * 2 > runs.len(),
        "the strain exceeded τ in only {} of {} runs",
        breaking.len(),
        runs.len()
    );
    assert!(summary.max_measure_ratio > 1.0 && summary.piece_violating_runs == breaking.len());
}

/// The robust MPC on the case study under noise in W: over runs 100–199 of
/// `vitrum simulate --controller robust --runs 200` (seed 0, every kind of
/// noise), no run leaves the tube it is in, violates a bound or fails, none
/// arrives after the first tube's law, and the median run arrives earlier.
/// Among them is run 194 (the greedy adversary), where a re-plan's tube
/// rides θ₃'s lower bound while θ̇₃ turns from −4.2 to +4.7 rad/s within one
/// RK4 step, so that its centre dips between the samples that hold the
/// bound: the rows' rises between the samples
/// ([`vitrum::tube::between`]) keep the run inside (without them it
/// crosses by 3.05e-4 rad, bench/README.md).
#[test]
fn the_robust_mpc_keeps_its_tubes_and_the_glass_in_100_runs() {
    let (model, spec, settings, first) = common::case_study_tube();
    let tube = first.tube.as_ref().unwrap();
    let plant = common::plant_of(&model, &spec, &settings, tube.t[1] - tube.t[0]);
    let mpc = RobustMpc::new(&model, &spec, &settings, &first).unwrap();
    let law = TubeLaw::new(tube, &first.law, spec.steps_per_interval).unwrap();
    let runs = campaign(&plant, &mpc, &Noise::MIXED, 100..200, 0, |_| {});
    common::assert_the_robust_mpc_keeps_its_promise(&runs, law.arrival());
    let turning = &runs[94];
    assert_eq!(
        (turning.noise, turning.replans > 0),
        (Noise::Greedy, true),
        "{:?}",
        turning.messages
    );
}
