//! The zero-order robust scheme on a small linear problem: a unit point
//! mass (θ̈ = u, u̇ = v, the disturbance on θ̇) from rest at 0 to rest at 1
//! in minimum time with |v| ≤ 1 and an acceleration bound |u| ≤ 0.5 that is
//! active in the nominal optimum. The dynamics are linear, so Ω = 0 and the
//! tube is the ellipsoidal bound of the linear system's reachable set: the
//! robust T must exceed the nominal one, grow with W, and the Monte Carlo of
//! its law must stay in the tube and within every bound; the robust OCP
//! (14) started from it must do better and keep its own tube; the robust
//! MPC, re-planning tubes from the measured states, must keep every one of
//! them and arrive no later than the first tube's law.

mod common;

use vitrum::closed_loop::{ClosedLoop, Noise, RobustMpc, TubeLaw};
use vitrum::ocp::{OcpSpec, PathConstraints, solve_nominal};
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::tube::bounder::{Bounder, OptimisedSettings};
use vitrum::tube::lqr::LqrWeights;
use vitrum::tube::propagate::{IntervalFeedback, Propagation, PropagationError, Tube, propagate};
use vitrum::tube::refine::{RefineSettings, refine};
use vitrum::tube::start::RobustGuess;
use vitrum::tube::zero_order::{ZeroOrder, ZeroOrderSettings, ZeroOrderStatus, solve_zero_order};

vitrum::model! {
    /// A unit point mass on a line: θ̈ = u, u̇ = v.
    model PointMass {
        coordinates x[1];
        inputs force[1];
        disturbance w[1] on velocity;
        body point { mass: 1.0, position: x[0] * ex }
    }
}

fn spec() -> OcpSpec {
    OcpSpec::builder()
        .initial([0.0; 3])
        .target([1.0, 0.0, 0.0])
        .theta([(-1.0, 1.5)])
        .u([(-0.5, 0.5)])
        .v([(-1.0, 1.0)])
        .time((0.1, 20.0))
        .path_constraints(PathConstraints::Steps)
        .initial_time(4.0)
        .build(&PointMass::default())
        .unwrap()
}

fn settings(qw: f64) -> ZeroOrderSettings {
    ZeroOrderSettings {
        bounder: Bounder::Optimised(OptimisedSettings::default()),
        disturbance: vec![qw],
        initial_shape: common::diag(&[1e-6; 3]),
        terminal: common::diag(&[0.04, 0.25, 0.25]),
        inflation: 0.1,
        substeps: 1,
        trace_weights: vec![1.0; 3],
        lambda: (1e-3, 30.0),
        kappa: (1e-3, 30.0),
        lqr: LqrWeights {
            state: vec![10.0, 1.0, 1.0],
            input: vec![1.0],
            terminal: vec![10.0, 1.0, 1.0],
        },
        input_fraction: 0.5,
        margin: 0.02,
        time_tolerance: 0.01,
        max_iterations: 12,
        sqp: SqpSettings::default(),
    }
}

#[test]
fn the_robust_point_mass_pays_for_its_tube_and_keeps_it() {
    let model = PointMass::default();
    let nominal = solve_nominal(&model, spec(), None, &SqpSettings::default(), 1, |_| {}).unwrap();
    assert_eq!(nominal.status, SqpStatus::Solved, "{}", nominal.message);
    let mut times = Vec::new();
    for qw in [1e-4, 1e-3] {
        let s = settings(qw);
        let result = solve_zero_order(&model, &spec(), &s, None, |it| eprintln!("{it:?}")).unwrap();
        assert_eq!(result.status, ZeroOrderStatus::Solved, "{}", result.message);
        let tube = result.tube.as_ref().unwrap();
        assert!(
            tube.omega_n.iter().flatten().all(|&o| o == 0.0),
            "linear: Ω = 0"
        );
        eprintln!("Q_w = {qw}: T = {}", result.nominal.time);
        assert_the_law_keeps_its_tube(&model, tube, &result.law, &s, 5);
        times.push(result.nominal.time);
    }
    eprintln!("nominal T = {}, robust {times:?}", nominal.time);
    assert!(
        nominal.time < times[0] && times[0] < times[1],
        "T must grow with W: nominal {}, robust {times:?}",
        nominal.time
    );
}

/// A solution as a start, read as `vitrum robust --guess` reads
/// `robust.json`: the tube's centre at the nodes, the law, T.
fn start_of(result: &ZeroOrder) -> RobustGuess {
    let tube = result.tube.as_ref().expect("a tube");
    let spec = spec();
    let centres = (0..=spec.intervals)
        .map(|k| tube.q[k * spec.steps_per_interval].clone())
        .collect();
    let dims = (3, 1);
    RobustGuess::new(
        &spec,
        dims,
        centres,
        result.law.clone(),
        result.nominal.time,
    )
    .unwrap()
}

/// The scheme from an earlier solution: from its own it ends after one
/// iteration, settled at its T (the start's tube tightens the first solve
/// as the last iteration's did); from the solution of a smaller Q_w it ends
/// solved where a cold start ends, in fewer iterations (the first solve is
/// tightened by the larger Q_w's tube of the old law, not only by narrowed
/// inputs).
#[test]
fn the_zero_order_scheme_starts_from_an_earlier_solution() {
    let model = PointMass::default();
    let (small, large) = (settings(1e-4), settings(1e-3));
    let solved = |s: &ZeroOrderSettings, start: Option<&RobustGuess>| {
        let result = solve_zero_order(&model, &spec(), s, start, |it| eprintln!("{it:?}")).unwrap();
        assert_eq!(result.status, ZeroOrderStatus::Solved, "{}", result.message);
        result
    };
    let cold = solved(&large, None);
    let again = solved(&large, Some(&start_of(&cold)));
    let (t, t_again) = (cold.nominal.time, again.nominal.time);
    assert_eq!(again.iterations.len(), 1, "{:?}", again.iterations);
    assert!(
        (t_again - t).abs() <= large.time_tolerance * t,
        "{t_again} against {t}"
    );

    let continued = solved(&large, Some(&start_of(&solved(&small, None))));
    let t_continued = continued.nominal.time;
    eprintln!(
        "cold: T = {t} in {} iterations; from Q_w = 1e-4: T = {t_continued} in {}",
        cold.iterations.len(),
        continued.iterations.len()
    );
    assert!(continued.iterations.len() < cold.iterations.len());
    assert!((t_continued - t).abs() <= 2.0 * large.time_tolerance * t);
}

/// A start that does not fit the problem is refused, naming the field as
/// `robust.json` does.
#[test]
fn a_start_that_does_not_fit_is_refused() {
    let spec = spec();
    let centres = vec![vec![0.0; 3]; spec.intervals + 1];
    let law = |gain: Vec<f64>| {
        vec![
            IntervalFeedback {
                v_ref: vec![0.0],
                gain,
            };
            spec.intervals
        ]
    };
    let refused = |centres: Vec<Vec<f64>>, law, time| {
        RobustGuess::new(&spec, (3, 1), centres, law, time)
            .unwrap_err()
            .to_string()
    };
    assert!(RobustGuess::new(&spec, (3, 1), centres.clone(), law(vec![0.0; 3]), 4.0).is_ok());
    let mut nan = vec![0.0; 3];
    nan[2] = f64::NAN;
    assert_eq!(
        refused(centres.clone(), law(nan), 4.0),
        "intervals[0].K[2]: must be a finite number, got NaN"
    );
    assert_eq!(
        refused(centres[1..].to_vec(), law(vec![0.0; 3]), 4.0),
        format!(
            "nodes: needs {} nodes, got {}",
            spec.intervals + 1,
            spec.intervals
        )
    );
    assert_eq!(
        refused(centres, law(vec![0.0; 3]), 30.0),
        "T: 30 is outside time = [0.1, 20]"
    );
}

/// Settings that do not fit the model are refused before the scheme runs,
/// naming the field, as is a start made for another problem.
#[test]
fn bad_settings_are_refused_before_the_scheme_runs() {
    let model = PointMass::default();
    let refused = |s: &ZeroOrderSettings, start: Option<&RobustGuess>| {
        let result = solve_zero_order(&model, &spec(), s, start, |_| {});
        result.map(|_| ()).unwrap_err().to_string()
    };
    let mut s = settings(1e-3);
    s.disturbance = vec![-1e-3];
    assert_eq!(
        refused(&s, None),
        "disturbance: is not positive definite: its smallest eigenvalue is -1e-3"
    );
    let mut s = settings(1e-3);
    s.lqr.input = vec![1.0, 1.0];
    assert_eq!(refused(&s, None), "lqr.input: needs 1 weight, got 2");
    let mut s = settings(1e-3);
    s.kappa = (0.0, 30.0);
    assert_eq!(
        refused(&s, None),
        "kappa: needs 0 < lo ≤ hi < inf, got [0, 30]"
    );
    let shorter = OcpSpec {
        intervals: spec().intervals - 1,
        ..spec()
    };
    let centres = vec![vec![0.0; 3]; shorter.intervals + 1];
    let interval = IntervalFeedback {
        v_ref: vec![0.0],
        gain: vec![0.0; 3],
    };
    let law = vec![interval; shorter.intervals];
    let start = RobustGuess::new(&shorter, (3, 1), centres, law, 4.0).unwrap();
    assert_eq!(
        refused(&settings(1e-3), Some(&start)),
        format!(
            "nodes: needs {} nodes, got {}",
            spec().intervals + 1,
            shorter.intervals + 1
        )
    );
}

/// A law that pushes the state away from the centre (K = +1e9) makes a
/// tube that stops being finite and positive definite; `propagate` says so
/// and when, not that the bounder failed.
#[test]
fn a_diverging_tube_is_reported_as_such() {
    let s = settings(1e-3);
    let propagation = Propagation {
        bounder: s.bounder,
        disturbance: s.disturbance.clone(),
        interval_time: 0.4,
        steps_per_interval: 10,
        substeps: 1,
        inflation: s.inflation,
        trace_weights: s.trace_weights.clone(),
        lambda: s.lambda,
        kappa: s.kappa,
        rates: None,
        anchors: None,
    };
    let interval = IntervalFeedback {
        v_ref: vec![0.0],
        gain: vec![1e9; 3],
    };
    let law = vec![interval; 10];
    let model = PointMass::default();
    let err = propagate(&model, &propagation, &[0.0; 3], &s.initial_shape, &law).unwrap_err();
    let PropagationError::Diverged { t } = err else {
        panic!("not a divergence: {err}");
    };
    assert!(t > 0.0 && t < 4.0, "diverges at {t}");
    let message = err.to_string();
    assert!(
        message.starts_with("the tube of the law diverges at t = "),
        "{message}"
    );
}

/// (14) from the zero-order solution: with the gains, λ and κ free, T must
/// drop by more than 1 % below the zero-order T (the LQR law is one
/// feasible choice among many), the law must pass on its own tube, re-integrated apart from the
/// OCP, and the Monte Carlo of that law must stay in that tube and within
/// every bound.
#[test]
fn the_robust_ocp_beats_the_zero_order_law_and_keeps_its_tube() {
    let model = PointMass::default();
    let s = settings(1e-3);
    let start = solve_zero_order(&model, &spec(), &s, None, |_| {}).unwrap();
    assert_eq!(start.status, ZeroOrderStatus::Solved, "{}", start.message);
    let refine_settings = RefineSettings {
        gain_bound: 100.0,
        omega_iterations: 2,
        margin: 0.0,
        sqp: SqpSettings {
            max_iterations: 100,
            ..SqpSettings::default()
        },
    };
    let done = refine(
        &model,
        &spec(),
        &s,
        &start,
        &refine_settings,
        |_| {},
        |o| eprintln!("{o:?}"),
    )
    .expect("a zero-order tube");
    let zero_order = start.nominal.time;
    eprintln!("zero-order T = {zero_order}, (14) T = {}", done.time);
    assert!(
        done.time < 0.99 * zero_order,
        "(14) must improve on the zero-order T {zero_order}: {}",
        done.time
    );
    let verdict = done.verdict.expect("a tube");
    assert!(verdict.passes(), "{verdict:?}");
    assert_the_law_keeps_its_tube(&model, done.tube.as_ref().unwrap(), &done.law, &s, 6);
}

/// The robust MPC from the zero-order tube: without noise every re-plan
/// starts a smaller tube (Q = εI at the measured state) and is used, so it
/// arrives earlier than the first tube's law (by more than 0.3 %), though
/// not before the nominal optimum; under every kind of noise, in
/// 100 runs, no run leaves the tube it is in or violates a bound, no run
/// arrives later than the first tube, and the median run arrives earlier
/// (most re-plans under noise are not used: from a state the noise has
/// pushed off the centre, the new centre's optimum arrives later than the
/// old law, which only has to bring the state into Q_T).
#[test]
fn the_robust_mpc_keeps_its_tubes_and_gains_time() {
    let model = PointMass::default();
    let s = settings(1e-3);
    let first = solve_zero_order(&model, &spec(), &s, None, |_| {}).unwrap();
    assert_eq!(first.status, ZeroOrderStatus::Solved, "{}", first.message);
    let tube = first.tube.as_ref().unwrap();
    let mpc = RobustMpc::new(&model, &spec(), &s, &first).expect("a solved tube");
    let period = tube.t[1] - tube.t[0];
    let spec = spec();
    let plant = ClosedLoop::new(&model, &spec, &s.disturbance, s.substeps, period).unwrap();

    let quiet = plant.run(&mut mpc.clone(), Noise::Zero, &mut common::rng(0));
    let open = TubeLaw::new(tube, &first.law, spec.steps_per_interval).unwrap();
    eprintln!(
        "noise-free: T {} against the tube law's {}, {} re-plans ({} failed): {:?}",
        quiet.arrival,
        open.arrival(),
        quiet.replans,
        quiet.failed_replans,
        quiet.messages
    );
    assert!(
        quiet.error.is_none() && quiet.violations.worst() <= 0.0,
        "{quiet:?}"
    );
    assert!(quiet.excursion.is_some_and(|e| e <= 1.0), "{quiet:?}");
    assert!(quiet.replans >= 2 && quiet.failed_replans == 0, "{quiet:?}");
    let nominal = solve_nominal(
        &model,
        spec.clone(),
        None,
        &SqpSettings::default(),
        1,
        |_| {},
    )
    .unwrap();
    assert!(
        nominal.time < quiet.arrival && quiet.arrival < 0.997 * open.arrival(),
        "the re-planned tubes must gain time, not beat the nominal optimum: {} against {} (nominal {})",
        quiet.arrival,
        open.arrival(),
        nominal.time
    );

    let runs = common::campaign_of(&model, &spec, &mpc, period, &s, 100, 11);
    let summary = common::assert_the_robust_mpc_keeps_its_promise(&runs, open.arrival());
    assert!(
        summary.replans >= summary.runs,
        "the re-plans must be used under noise too: {summary:?}"
    );
    assert!(
        summary.max_excursion > Some(0.05),
        "the tubes are far larger than any run: {summary:?}"
    );
}

/// 70 Monte Carlo runs of `law` (seed `seed`) stay in `tube` and within
/// every bound, and come near the tube's boundary.
fn assert_the_law_keeps_its_tube(
    model: &PointMass,
    tube: &Tube,
    law: &[IntervalFeedback],
    s: &ZeroOrderSettings,
    seed: u64,
) {
    let worst = common::tube_law_campaign(model, &spec(), tube, law, s, 70, seed);
    eprintln!("{worst:?}");
    assert!(
        worst.tube_escapes == 0 && worst.violating_runs == 0 && worst.failed_runs == 0,
        "{worst:?}"
    );
    assert!(
        worst.max_excursion > Some(0.05),
        "the tube is far larger than any run: {worst:?}"
    );
}
