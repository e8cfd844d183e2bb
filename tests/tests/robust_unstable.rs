//! The zero-order robust scheme on an unstable model: an inverted pendulum
//! (φ̈ = a sin φ + u with a = 100 s⁻², so |λ| = 10 s⁻¹ upright; u̇ = v)
//! leaning from upright at rest to φ = 0.5 rad at rest, its rate bounded.
//! The OCP takes one or two coarse RK4 steps per interval and the tube eight
//! per step, so the tube's centre — which the law follows — drifts from the
//! optimum within each interval, and is moved back onto it at the next.
//! A solution must hold on that centre: its tube ends inside
//! E(s_T, Q_T), the centre's offset included (checked here by sampling the
//! tube's last ellipsoid), and no run of its law leaves the tube or crosses
//! a bound.

mod common;

use rand::RngExt;
use vitrum::ocp::{OcpSpec, PathConstraints};
use vitrum::sqp::SqpSettings;
use vitrum::tube::bounder::{Bounder, OptimisedSettings};
use vitrum::tube::lqr::LqrWeights;
use vitrum::tube::propagate::propagate;
use vitrum::tube::zero_order::{ZeroOrderSettings, ZeroOrderStatus, solve_zero_order};

vitrum::model! {
    /// An inverted pendulum: φ̇ = ω + w, ω̇ = a sin φ + u, u̇ = v.
    model Pendulum {
        states x[2];
        inputs torque[1];
        disturbance w[1];
        parameter a = 100.0;
        der(x[0]) = x[1] + w[0];
        der(x[1]) = a * sin(x[0]) + torque[0];
    }
}

/// The torque holding the pendulum at rest at φ = 0.5: −a sin 0.5.
fn hold() -> f64 {
    -100.0 * 0.5_f64.sin()
}

fn spec(steps_per_interval: usize) -> OcpSpec {
    OcpSpec::builder()
        .initial([0.0, 0.0, 0.0])
        .target([0.5, 0.0, hold()])
        .theta([(-1.0, 1.0), (-1.5, 1.5)])
        .u([(-80.0, 80.0)])
        .v([(-2000.0, 2000.0)])
        .time((0.05, 5.0))
        .intervals(10)
        .steps_per_interval(steps_per_interval)
        .path_constraints(PathConstraints::Steps)
        .initial_time(1.0)
        .build(&Pendulum::default())
        .unwrap()
}

fn settings() -> ZeroOrderSettings {
    ZeroOrderSettings {
        bounder: Bounder::Optimised(OptimisedSettings::default()),
        disturbance: vec![1e-5],
        initial_shape: common::diag(&[1e-6; 3]),
        terminal: common::diag(&[0.01, 0.04, 400.0]),
        inflation: 0.1,
        substeps: 8,
        trace_weights: vec![1.0; 3],
        lambda: (1e-3, 30.0),
        kappa: (1e-3, 30.0),
        lqr: LqrWeights {
            state: vec![100.0, 10.0, 1e-3],
            input: vec![1e-4],
            terminal: vec![100.0, 10.0, 1e-3],
        },
        input_fraction: 0.5,
        margin: 0.02,
        time_tolerance: 0.01,
        max_iterations: 12,
        sqp: SqpSettings::default(),
    }
}

/// The largest `(x − s_T)ᵀ Q_T⁻¹ (x − s_T)` over 20 000 points `x` on the
/// boundary of `E(q(T), Q(T))` (Q_T is diagonal here).
fn sampled_terminal_distance(q: &[f64], shape: &[f64], target: &[f64], terminal: &[f64]) -> f64 {
    let n = q.len();
    let l = nalgebra::DMatrix::from_row_slice(n, n, shape)
        .cholesky()
        .expect("Q(T) ≻ 0")
        .l();
    let mut r = common::rng(5);
    (0..20_000)
        .map(|_| {
            let u = nalgebra::DVector::from_fn(n, |_, _| r.random_range(-1.0..1.0));
            let x = &l * u.normalize();
            (0..n)
                .map(|i| (q[i] + x[i] - target[i]).powi(2) / terminal[i * n + i])
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

/// Solves with `steps` RK4 steps per interval; if solved, asserts that the
/// tube ends inside E(s_T, Q_T) and that 70 runs of the law keep the tube
/// and every bound. Returns the status, the message and the centre's drift
/// from the plan at T.
fn robust(steps: usize) -> (ZeroOrderStatus, String, f64) {
    let model = Pendulum::default();
    let (spec, s) = (spec(steps), settings());
    let result = solve_zero_order(&model, &spec, &s, None, |it| eprintln!("{it:?}")).unwrap();
    let Some(tube) = result.tube.as_ref() else {
        return (result.status, result.message, f64::NAN);
    };
    let (end, planned) = (
        tube.q.last().unwrap(),
        result.nominal.fine.s.last().unwrap(),
    );
    let drift = (end.iter().zip(planned))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "{:?} T = {}: centre at T {end:?}, drift {drift:e}",
        result.status, result.nominal.time
    );
    if result.status == ZeroOrderStatus::Solved {
        let target = [0.5, 0.0, hold()];
        let shape = tube.shape.last().unwrap();
        let distance = sampled_terminal_distance(end, shape, &target, &s.terminal);
        assert!(
            distance <= 1.0,
            "the tube ends outside E(s_T, Q_T): {distance}"
        );
        let worst = common::tube_law_campaign(&model, &spec, tube, &result.law, &s, 70, 3);
        eprintln!("{worst:?}");
        assert!(
            worst.tube_escapes == 0 && worst.violating_runs == 0 && worst.failed_runs == 0,
            "{worst:?}"
        );
    }
    (result.status, result.message, drift)
}

/// The tube's centre runs open loop under v_ref on a finer grid than the
/// plan's, so on this unstable model it drifts from the plan: from one
/// coarse RK4 step per interval, by tenths of a rad/s over the horizon.
/// Moved back onto the plan at each interval start (`anchors`), it drifts
/// over one interval only. With two steps the scheme solves; with one, the
/// coarser plan's law leaves a tube too wide for Q_T — which the scheme
/// reports as such, no longer as a drift.
#[test]
fn the_robust_pendulum_holds_on_the_centre_its_law_follows() {
    let (status, message, drift) = robust(2);
    assert_eq!(status, ZeroOrderStatus::Solved, "{message}");
    assert!(drift < 1e-4, "the centre ends {drift} off the plan");
    let (status, message, drift) = robust(1);
    assert_eq!(status, ZeroOrderStatus::Infeasible, "{message}");
    assert!(message.contains("Q_T is out of reach"), "{message}");
    assert!(drift < 1e-3, "the centre ends {drift} off the plan");

    // The same law's tube with and without the anchors: without, the
    // centre runs away over the horizon.
    let (model, spec, s) = (Pendulum::default(), spec(1), settings());
    let result = solve_zero_order(&model, &spec, &s, None, |_| {}).unwrap();
    let drift_at_t = |anchors: Option<Vec<Vec<f64>>>| {
        let propagation = s.propagation(&spec, result.nominal.time, None, anchors);
        let s0 = &result.nominal.node_s[0];
        let tube = propagate(&model, &propagation, s0, &s.initial_shape, &result.law).unwrap();
        let planned = result.nominal.node_s.last().unwrap();
        (tube.q.last().unwrap().iter().zip(planned))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (free, anchored) = (
        drift_at_t(None),
        drift_at_t(Some(result.nominal.node_s.clone())),
    );
    assert!(
        free > 0.01 && free > 30.0 * anchored,
        "the centre ends {free} off the plan unanchored, {anchored} anchored"
    );
}
