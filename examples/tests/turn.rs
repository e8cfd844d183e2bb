//! The time-optimal turn against its closed form. About the vertical axis
//! the arm has a constant inertia J and no gravity torque, so J θ̈ = u and
//! u̇ = v: a triple integrator. The force across the arm on the tray is
//! m_p r_c θ̈ (m_p its mass, r_c the radius of its centre), so the clamp's
//! bound |·| ≤ f_max bounds the acceleration by α = f_max / (m_p r_c), and
//! |v| ≤ k bounds its rate by j = k / J. Rest to rest over d the optimum
//! is bang-zero-bang in v; piecewise-constant controls on equal intervals can
//! only do as well when the switches fall on the nodes, and never better.

use vitrum::sqp::SqpStatus;
use vitrum_example_user::{TurntableArm, turn, turn_spec};

/// J about the vertical axis, by hand from the spec's parameters: the rod
/// m₁ l₁²/3, the tray m_p (a² + b²)/12 + m_p r_c², and (m_p, r_c).
fn inertia(arm: &TurntableArm) -> (f64, f64, f64) {
    let p = &arm.params;
    let mass = p.rho * p.a * p.b * p.c;
    let radius = p.l1 + p.a / 2.0;
    let j =
        p.m1 * p.l1 * p.l1 / 3.0 + mass * (p.a * p.a + p.b * p.b) / 12.0 + mass * radius * radius;
    (j, mass, radius)
}

/// The minimum time of θ''' = v/J, |θ̈| ≤ α, |v/J| ≤ j, from rest over d:
/// the acceleration ramps up for t₁ = α/j, holds for t₂, ramps down, and
/// mirrors; d = α (t₁ + t₂)(2t₁ + t₂), T = 2 (2t₁ + t₂). Without a hold
/// (d ≤ 2αt₁²) the bound on θ̈ is not reached and T = (32 d / j)^{1/3}.
fn bang_bang_time(arm: &TurntableArm, d: f64, rate: f64) -> f64 {
    let (j_axis, mass, radius) = inertia(arm);
    let alpha = arm.params.fmax / (mass * radius);
    let jerk = rate / j_axis;
    let t1 = alpha / jerk;
    if d <= 2.0 * alpha * t1 * t1 {
        (32.0 * d / jerk).cbrt()
    } else {
        let t2 = (-3.0 * t1 + (t1 * t1 + 4.0 * d / alpha).sqrt()) / 2.0;
        2.0 * (2.0 * t1 + t2)
    }
}

/// With t₁ = t₂ = T/6 = 0.25 s on 12 intervals every switch is a node: the
/// discrete optimum is the continuous one.
#[test]
fn a_turn_whose_switches_fall_on_the_nodes_takes_the_bang_bang_time() {
    let arm = TurntableArm::default();
    let (d, rate) = (1.875, 18.0);
    let t_star = bang_bang_time(&arm, d, rate);
    assert!((t_star - 1.5).abs() < 1e-12, "T* = {t_star}");
    let solution = turn(&arm, d, rate, 12).unwrap();
    assert_eq!(solution.status, SqpStatus::Solved, "{}", solution.message);
    assert!(
        (solution.time - t_star).abs() < 1e-6,
        "T = {}, T* = {t_star}",
        solution.time
    );
    // The shear bound holds on the fine re-simulation, which ends at rest at d.
    assert!(
        solution.max_violation_between_nodes < 1e-6,
        "{:?}",
        solution.between_nodes
    );
    let end = solution.fine.s.last().unwrap();
    for (x, target) in end.iter().zip([d, 0.0, 0.0]) {
        assert!((x - target).abs() < 1e-6, "s(T) = {end:?}");
    }
    // v is bang-zero-bang: +k, 0, −k on [0, T/2], mirrored after.
    let expected = [
        1.0, 1.0, 0.0, 0.0, -1.0, -1.0, -1.0, -1.0, 0.0, 0.0, 1.0, 1.0,
    ];
    for (k, (v, e)) in solution.node_v.iter().zip(expected).enumerate() {
        assert!((v[0] - e * rate).abs() < 1e-4, "v[{k}] = {}", v[0]);
    }
}

/// Switches between the nodes: the discrete optimum is slower, never faster.
#[test]
fn a_turn_with_switches_between_the_nodes_is_no_faster_than_the_bang_bang_time() {
    let arm = TurntableArm::default();
    let (d, rate) = (1.0, 18.0);
    let t_star = bang_bang_time(&arm, d, rate);
    let solution = turn(&arm, d, rate, 10).unwrap();
    assert_eq!(solution.status, SqpStatus::Solved, "{}", solution.message);
    assert!(
        t_star - 1e-8 <= solution.time && solution.time <= 1.05 * t_star,
        "T = {}, T* = {t_star}",
        solution.time
    );
}

#[test]
fn a_turn_beyond_the_joint_bound_is_refused_naming_the_field() {
    let arm = TurntableArm::default();
    let e = turn_spec(&arm, 4.0, 18.0, 12).unwrap_err();
    assert_eq!(e.field, "target.theta[0]");
    assert_eq!(
        e.to_string(),
        format!(
            "target.theta[0]: 4 is outside theta[0] = [{0}, {1}]",
            -std::f64::consts::PI,
            std::f64::consts::PI
        )
    );
}
