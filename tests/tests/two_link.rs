//! A planar two-link arm with point masses at the elbow and the tip, written
//! inline with `vitrum::model!`, against its closed-form Γ and h.
//!
//! Links of lengths l1, l2 rotate about the world x axis (the arm moves in the
//! y–z plane); masses m1 at the elbow, m2 at the tip, gravity −g ez. With
//! θ = (q1, q2), c2 = cos q2 (standard textbook form, angles from the y axis):
//! Γ = [[(m1+m2) l1² + m2 l2² + 2 m2 l1 l2 c2, m2 l2² + m2 l1 l2 c2],
//!      [m2 l2² + m2 l1 l2 c2, m2 l2²]],
//! h = −C(θ, θ̇) θ̇ − ∂Ep/∂θ with
//! C θ̇ = (−m2 l1 l2 s2 (2 q̇1 q̇2 + q̇2²), m2 l1 l2 s2 q̇1²),
//! Ep = g ((m1+m2) l1 sin q1 + m2 l2 sin(q1+q2)).

use vitrum::Model;

vitrum::model! {
    model TwoLink {
        coordinates q[2];
        inputs tau[2];
        parameter g = 9.81, m1 = 1.3, m2 = 0.7, l1 = 0.5, l2 = 0.4;
        gravity = -g * ez;
        let S1 = rot_x(q[0]);
        let S2 = S1 * rot_x(q[1]);
        body elbow { mass: m1, position: l1 * (S1 * ey) }
        body tip { mass: m2, position: l1 * (S1 * ey) + l2 * (S2 * ey) }
    }
}

#[test]
fn matches_the_closed_form() {
    let arm = TwoLink::default();
    let TwoLinkParams { g, m1, m2, l1, l2 } = arm.params;
    let mut r = 0.3_f64;
    let mut next = || {
        // A tiny LCG: deterministic states without extra dependencies.
        r = (r * 9301.0 + 49297.0) % 233280.0;
        r / 233280.0 * 6.0 - 3.0
    };
    for _ in 0..200 {
        let (q1, q2, d1, d2) = (next(), next(), next(), next());
        let s = [q1, q2, d1, d2, 0.0, 0.0];
        let mut gamma = [0.0; 4];
        let mut h = [0.0; 2];
        arm.mass_matrix(&s, &[], &mut gamma);
        arm.bias(&s, &[], &mut h);
        let (c2, s2) = (q2.cos(), q2.sin());
        let g11 = (m1 + m2) * l1 * l1 + m2 * l2 * l2 + 2.0 * m2 * l1 * l2 * c2;
        let g12 = m2 * l2 * l2 + m2 * l1 * l2 * c2;
        let g22 = m2 * l2 * l2;
        let coriolis = [
            -m2 * l1 * l2 * s2 * (2.0 * d1 * d2 + d2 * d2),
            m2 * l1 * l2 * s2 * d1 * d1,
        ];
        let gravity = [
            g * ((m1 + m2) * l1 * q1.cos() + m2 * l2 * (q1 + q2).cos()),
            g * m2 * l2 * (q1 + q2).cos(),
        ];
        let expected_h = [-coriolis[0] - gravity[0], -coriolis[1] - gravity[1]];
        for (a, b) in gamma.iter().zip([g11, g12, g12, g22]) {
            assert!(
                (a - b).abs() < 1e-12,
                "Γ = {gamma:?}, expected [{g11}, {g12}, {g12}, {g22}]"
            );
        }
        for (a, b) in h.iter().zip(expected_h) {
            assert!((a - b).abs() < 1e-12, "h = {h:?}, expected {expected_h:?}");
        }
    }
}
