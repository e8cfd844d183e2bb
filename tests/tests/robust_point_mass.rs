//! The zero-order robust scheme on a small linear problem: a unit point
//! mass (θ̈ = u, u̇ = v, the disturbance on θ̇) from rest at 0 to rest at 1
//! in minimum time with |v| ≤ 1 and an acceleration bound |u| ≤ 0.5 that is
//! active in the nominal optimum. The dynamics are linear, so Ω = 0 and the
//! tube is the ellipsoidal bound of the linear system's reachable set: the
//! robust T must exceed the nominal one, grow with W, and the Monte Carlo of
//! its law must stay in the tube and within every bound.

mod common;

use vitrum::ocp::{OcpSpec, PathConstraints, solve_nominal};
use vitrum::sqp::{SqpSettings, SqpStatus};
use vitrum::tube::bounder::{Bounder, OptimisedSettings};
use vitrum::tube::lqr::LqrWeights;
use vitrum::tube::monte_carlo::{Noise, Plant, RunWorst};
use vitrum::tube::zero_order::{ZeroOrderSettings, ZeroOrderStatus, solve_zero_order};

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
    OcpSpec {
        initial: vec![Some(0.0); 3],
        target: vec![Some(1.0), Some(0.0), Some(0.0)],
        theta: vec![(-1.0, 1.5)],
        theta_dot: vec![(f64::NEG_INFINITY, f64::INFINITY)],
        u: vec![(-0.5, 0.5)],
        v: vec![(-1.0, 1.0)],
        time: (0.1, 20.0),
        pieces: 10,
        steps_per_piece: 10,
        path_constraints: PathConstraints::Steps,
        initial_time: 4.0,
        backoffs: None,
    }
}

fn settings(qw: f64) -> ZeroOrderSettings {
    let diag = |v: &[f64]| -> Vec<f64> {
        let n = v.len();
        (0..n * n)
            .map(|k| if k % (n + 1) == 0 { v[k / n] } else { 0.0 })
            .collect()
    };
    ZeroOrderSettings {
        bounder: Bounder::Optimised(OptimisedSettings::default()),
        disturbance: vec![qw],
        initial_shape: diag(&[1e-6; 3]),
        terminal: diag(&[0.04, 0.25, 0.25]),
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
    let nominal = solve_nominal(&model, spec(), None, &SqpSettings::default(), 1, |_| {});
    assert_eq!(nominal.status, SqpStatus::Solved, "{}", nominal.message);
    let mut times = Vec::new();
    for qw in [1e-4, 1e-3] {
        let s = settings(qw);
        let result = solve_zero_order(&model, &spec(), &s, |it| eprintln!("{it:?}"));
        assert_eq!(result.status, ZeroOrderStatus::Solved, "{}", result.message);
        let tube = result.tube.as_ref().unwrap();
        assert!(
            tube.omega_n.iter().flatten().all(|&o| o == 0.0),
            "linear: Ω = 0"
        );
        let sp = spec();
        let plant = Plant::new(&model, &sp, tube, &result.law, s.substeps, &s.disturbance).unwrap();
        let mut r = common::rng(5);
        let mut worst = RunWorst::NONE;
        for noise in Noise::CAMPAIGN.iter().cycle().take(70) {
            worst = worst.max(plant.run(*noise, &mut r));
        }
        eprintln!("Q_w = {qw}: T = {}, {worst:?}", result.nominal.time);
        assert!(
            worst.excursion <= 1.0 && worst.violation <= 0.0,
            "{worst:?}"
        );
        assert!(
            worst.excursion > 0.05,
            "the tube is far larger than any run: {worst:?}"
        );
        times.push(result.nominal.time);
    }
    eprintln!("nominal T = {}, robust {times:?}", nominal.time);
    assert!(
        nominal.time < times[0] && times[0] < times[1],
        "T must grow with W: nominal {}, robust {times:?}",
        nominal.time
    );
}
