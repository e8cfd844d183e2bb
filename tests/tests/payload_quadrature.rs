//! The exact load integrals F, M of the plate against a tensor
//! Gauss–Legendre quadrature of the generated integrands.

mod common;

use common::{disturbance, rng, state};
use vitrum::Model;
use vitrum_models::YoubotGlass;

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton's method on Pₙ
/// (a few lines rather than a dependency, and independent of the code under test).
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            loop {
                // Pₙ(x) and Pₙ'(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
                }
                let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-16 {
                    return (x, 2.0 / ((1.0 - x * x) * dp * dp));
                }
            }
        })
        .collect()
}

#[test]
fn exact_integrals_match_quadrature() {
    let m = YoubotGlass::default();
    let p = &m.params;
    let extent = [
        (-p.c3 / 2.0, p.c3 / 2.0),
        (0.0, p.c1),
        (-p.c2 / 2.0, p.c2 / 2.0),
    ];
    // 6 points per axis integrate degree ≤ 11 exactly; the integrand is quadratic.
    let rule = gauss_legendre(6);
    let total: f64 = rule.iter().map(|(_, w)| w).sum();
    assert!((total - 2.0).abs() < 1e-14, "weights sum to {total}");
    let mut r = rng(30);
    for _ in 0..100 {
        let (s, w) = (state(&mut r), disturbance(&mut r));
        let mut exact = [0.0; 6];
        m.loads(&s, &w, &mut exact);
        let mut quad = [0.0; 6];
        for &(x, wx) in &rule {
            for &(y, wy) in &rule {
                for &(z, wz) in &rule {
                    let point: Vec<f64> = [x, y, z]
                        .iter()
                        .zip(extent)
                        .map(|(u, (a, b))| a + (b - a) * (u + 1.0) / 2.0)
                        .collect();
                    let jacobian: f64 = extent.iter().map(|(a, b)| (b - a) / 2.0).product();
                    let mut integrand = [0.0; 6];
                    m.load_integrands(&s, &w, &point, &mut integrand);
                    for k in 0..6 {
                        quad[k] += wx * wy * wz * jacobian * integrand[k];
                    }
                }
            }
        }
        let scale = exact.iter().map(|v| v.abs()).fold(0.0, f64::max);
        for k in 0..6 {
            assert!(
                (exact[k] - quad[k]).abs() <= 1e-12 * scale,
                "load {k}: exact {} vs quadrature {} at s = {s:?}",
                exact[k],
                quad[k]
            );
        }
    }
}
