//! The youBot model's mechanics beyond the checks of every built-in model
//! (`built_in_models.rs`): the sanity values of docs/model.md, the adaptive
//! integrator's energy, the drawing points against the geometry.

mod common;

use common::{rng, state};
use vitrum::Model;
use vitrum_models::YoubotGlass;

fn eval(f: impl Fn(&YoubotGlass, &[f64], &[f64], &mut [f64]), s: &[f64], n: usize) -> Vec<f64> {
    let mut out = vec![0.0; n];
    f(&YoubotGlass::default(), s, &[0.0; 3], &mut out);
    out
}

#[test]
fn design_sanity_values_at_the_start_pose() {
    // docs/model.md: θ = (0, 0, 0.5), θ̇ = 0, u = gravity-holding torque.
    let mut s = [0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let h = eval(|m, s, w, o| m.bias(s, w, o), &s, 3);
    assert!(
        (-h[1] - 4.699).abs() < 5e-4 && h[0].abs() < 1e-12 && h[2].abs() < 1e-12,
        "h = {h:?}"
    );
    s[6..9].copy_from_slice(&[-h[0], -h[1], -h[2]]);
    let sigma = eval(|m, s, w, o| m.measures(s, w, o), &s, 2);
    assert!((sigma[0] - 31.6e3).abs() < 0.05e3, "σx = {}", sigma[0]);
    assert!((sigma[1] - 2.06e3).abs() < 0.005e3, "σy = {}", sigma[1]);
    // At rest the plate only needs its weight: F = m̄ g ez, m̄ = ρ c1 c2 c3.
    let loads = eval(|m, s, w, o| m.loads(s, w, o), &s, 6);
    let weight = 2500.0 * 0.7 * 0.1 * 0.002 * 9.81;
    assert!((loads[2] - weight).abs() < 1e-12 && loads[0].abs() < 1e-12 && loads[1].abs() < 1e-12);
}

/// The adaptive Dormand–Prince integrator conserves energy too, and agrees
/// with a fine RK4 under a constant torque rate.
#[test]
fn dopri5_conserves_energy_and_matches_rk4() {
    use vitrum::dopri5::Dopri5;
    use vitrum::rk4::{Rk4, Rk4Work};
    let m = YoubotGlass::default();
    let energy = |s: &[f64]| {
        let mut e = [0.0; 2];
        m.energy(s, &[0.0; 3], &mut e);
        e[0] + e[1]
    };
    let s0 = [0.3, -0.4, 1.0, 1.5, -2.0, 2.5, 0.0, 0.0, 0.0];
    let dopri = Dopri5 {
        rtol: 1e-11,
        atol: 1e-13,
        ..Dopri5::default()
    };
    let mut worst: f64 = 0.0;
    let e0 = energy(&s0);
    let end = dopri
        .integrate(
            &m,
            0.0,
            &s0,
            1.0,
            |_| vec![0.0; 3],
            |_| vec![0.0; 3],
            |_, s| {
                worst = worst.max(((energy(s) - e0) / e0).abs());
            },
        )
        .expect("integrates");
    assert!(worst <= 1e-8, "relative energy drift {worst:e}");
    assert!((end[0] - s0[0]).abs() > 0.1, "the arm moved");

    // With a torque rate v: RK4 on τ ∈ [0, 1] with T = 0.5 s and 20 000 steps.
    let v = [3.0, -2.0, 0.5];
    let s1 = [0.1, 0.2, 0.3, 0.0, 0.0, 0.0, 0.0, 4.0, 0.0];
    let adaptive = dopri
        .integrate(
            &m,
            0.0,
            &s1,
            0.5,
            |_| v.to_vec(),
            |_| vec![0.0; 3],
            |_, _| {},
        )
        .unwrap();
    let mut fine = vec![0.0; 9];
    let rk4 = Rk4 {
        steps: 20_000,
        h: 1.0 / 20_000.0,
    };
    rk4.interval(
        &m,
        &s1,
        &v,
        0.5,
        &mut fine,
        None,
        &mut Rk4Work::new(&m),
        |_, _, _| {},
    );
    for i in 0..9 {
        assert!(
            (adaptive[i] - fine[i]).abs() <= 1e-8 * fine[i].abs().max(1.0),
            "s[{i}]: {} vs {}",
            adaptive[i],
            fine[i]
        );
    }
}

/// The drawing points: four centres of gravity (link 1, link 2, gripper,
/// plate), then the plate's 8 corners. At θ = 0 the arm stands in the y–z
/// plane (docs/model.md) and the plate's far edge is at y = l1 + l2 + c1
/// from the shoulder; at any θ the corners span a c3 × c1 × c2 box whose
/// centre is the plate's centre of gravity.
#[test]
fn points_place_the_bodies_and_the_plate_corners() {
    type M = YoubotGlass;
    assert_eq!(M::default().n_points(), 4 + 8);
    let p = M::default().params;
    let (l1, l2, h1) = (p.l1, p.l2, p.h1);
    let (c1, c2, c3) = (p.c1, p.c2, p.c3);
    let at = |s: &[f64]| eval(|m, s, w, o| m.points(s, w, o), s, 3 * 12);
    let point = |v: &[f64], k: usize| nalgebra::Vector3::from_row_slice(&v[3 * k..3 * k + 3]);
    let zero = at(&[0.0; 9]);
    let gripper = point(&zero, 2);
    assert!((gripper - nalgebra::Vector3::new(0.0, l1 + l2 / 2.0, h1)).norm() < 1e-15);
    let far = (4..12)
        .map(|k| point(&zero, k).y)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((far - (l1 + l2 + c1)).abs() < 1e-15, "{far}");
    let mut r = rng(3);
    for _ in 0..100 {
        let v = at(&state(&mut r));
        let corner = |k: usize| point(&v, 4 + k);
        // x slowest, then y, then z: edges along x, y, z from corner 0.
        let edges = [
            corner(4) - corner(0),
            corner(2) - corner(0),
            corner(1) - corner(0),
        ];
        for (e, len) in edges.iter().zip([c3, c1, c2]) {
            assert!((e.norm() - len).abs() < 1e-14, "{} against {len}", e.norm());
        }
        assert!(edges[0].dot(&edges[1]).abs() < 1e-15 && edges[1].dot(&edges[2]).abs() < 1e-15);
        let centre = (0..8).map(corner).sum::<nalgebra::Vector3<f64>>() / 8.0;
        assert!(
            (centre - point(&v, 3)).norm() < 1e-14,
            "the plate's centroid"
        );
    }
}
