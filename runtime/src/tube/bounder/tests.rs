//! The bounders on hand-written maps whose remainders are known.

use super::domain::Domain;
use super::rigorous::{quadratic_form_bound, symmetric_eigen};
use super::*;
use nalgebra::DMatrix;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use vitrum_scalar::Scalar;

/// A uniform number in `[lo, hi)`.
fn uniform(r: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}

/// A random SPD n × n matrix (row-major) with √Pⱼⱼ in `[0.1, 1)` and a
/// random orientation.
fn random_spd(r: &mut ChaCha8Rng, n: usize) -> Vec<f64> {
    let g = DMatrix::from_fn(n, n, |_, _| uniform(r, -1.0, 1.0));
    let c = &g * g.transpose() + DMatrix::identity(n, n) * 0.1;
    let d: Vec<f64> = (0..n)
        .map(|j| uniform(r, 0.1, 1.0) / c[(j, j)].sqrt())
        .collect();
    let p = DMatrix::from_fn(n, n, |i, j| d[i] * c[(i, j)] * d[j]);
    p.transpose().as_slice().to_vec()
}

/// `q(z) = ½ zᵀHz + aᵀz`: remainder exactly `½ δᵀHδ`.
struct Quadratic {
    h: DMatrix<f64>,
    a: Vec<f64>,
}

impl SmoothMap for Quadratic {
    fn dim(&self) -> usize {
        self.a.len()
    }
    fn rows(&self) -> usize {
        1
    }
    fn value<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let n = self.dim();
        let mut v = S::from_f64(0.0);
        for i in 0..n {
            v = v + S::from_f64(self.a[i]) * z[i];
            for j in 0..n {
                v = v + S::from_f64(0.5 * self.h[(i, j)]) * z[i] * z[j];
            }
        }
        out[0] = v;
    }
    fn jacobian<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        for i in 0..self.dim() {
            out[i] = (0..self.dim()).fold(S::from_f64(self.a[i]), |s, j| {
                s + S::from_f64(self.h[(i, j)]) * z[j]
            });
        }
    }
    fn hessians<S: Scalar>(&self, _: &[S], out: &mut [S]) {
        let n = self.dim();
        for i in 0..n {
            for j in 0..n {
                out[i * n + j] = S::from_f64(self.h[(i, j)]);
            }
        }
    }
}

/// `(sin z₀, cos(z₀ + z₁))`.
struct Trig;

impl SmoothMap for Trig {
    fn dim(&self) -> usize {
        2
    }
    fn rows(&self) -> usize {
        2
    }
    fn value<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        out[0] = z[0].sin();
        out[1] = (z[0] + z[1]).cos();
    }
    fn jacobian<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let s = -(z[0] + z[1]).sin();
        out.copy_from_slice(&[z[0].cos(), S::from_f64(0.0), s, s]);
    }
    fn hessians<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let (zero, c) = (S::from_f64(0.0), -(z[0] + z[1]).cos());
        out.copy_from_slice(&[-z[0].sin(), zero, zero, zero, c, c, c, c]);
    }
}

/// `z₀ z₁ cos z₂`.
struct ProductCos;

impl SmoothMap for ProductCos {
    fn dim(&self) -> usize {
        3
    }
    fn rows(&self) -> usize {
        1
    }
    fn value<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        out[0] = z[0] * z[1] * z[2].cos();
    }
    fn jacobian<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let (c, s) = (z[2].cos(), z[2].sin());
        out.copy_from_slice(&[z[1] * c, z[0] * c, -(z[0] * z[1] * s)]);
    }
    fn hessians<S: Scalar>(&self, z: &[S], out: &mut [S]) {
        let (c, s, zero) = (z[2].cos(), z[2].sin(), S::from_f64(0.0));
        let (a, b) = (-(z[1] * s), -(z[0] * s));
        out.copy_from_slice(&[zero, c, a, c, zero, b, a, b, -(z[0] * z[1] * c)]);
    }
}

/// The optimised bounder without margin: the largest remainder it finds.
fn maximiser() -> Bounder {
    Bounder::optimised(1.0)
}

/// `max |rᵢ|` over `samples` random points of the domain (a third of them
/// with every block on its boundary), per component.
fn sampled_sup<G: SmoothMap>(
    g: &G,
    domain: &Domain,
    samples: usize,
    r: &mut ChaCha8Rng,
) -> Vec<f64> {
    let (n, m) = (g.dim(), g.rows());
    let (mut v0, mut j0, mut v) = (vec![0.0; m], vec![0.0; m * n], vec![0.0; m]);
    g.value(&domain.centre, &mut v0);
    g.jacobian(&domain.centre, &mut j0);
    let mut z = vec![0.0; n];
    let mut worst = vec![0.0_f64; m];
    for k in 0..samples {
        let dir: Vec<f64> = (0..n).map(|_| uniform(r, -1.0, 1.0)).collect();
        let mut nu = domain.to_boundary(&dir);
        if k % 3 != 0 {
            let scale = uniform(r, 0.0, 1.0).sqrt();
            nu.iter_mut().for_each(|x| *x *= scale);
        }
        domain.point(&nu, &mut z);
        g.value(&z, &mut v);
        for i in 0..m {
            let lin: f64 = (0..n)
                .map(|j| j0[i * n + j] * (z[j] - domain.centre[j]))
                .sum();
            worst[i] = worst[i].max((v[i] - v0[i] - lin).abs());
        }
    }
    worst
}

#[test]
fn quadratic_bounds_equal_the_closed_form() {
    let mut r = ChaCha8Rng::seed_from_u64(1);
    for n in [1, 2, 5, 12] {
        for _ in 0..5 {
            let g = DMatrix::from_fn(n, n, |_, _| uniform(&mut r, -3.0, 3.0));
            let h = &g + g.transpose();
            let a: Vec<f64> = (0..n).map(|_| uniform(&mut r, -1.0, 1.0)).collect();
            let centre: Vec<f64> = (0..n).map(|_| uniform(&mut r, -1.0, 1.0)).collect();
            let p = random_spd(&mut r, n);
            let l = nalgebra::Cholesky::new(DMatrix::from_row_slice(n, n, &p))
                .unwrap()
                .unpack();
            let eig = symmetric_eigen(&(l.transpose() * &h * &l)).unwrap();
            let exact = 0.5 * eig.eigenvalues.amax();
            let map = Quadratic { h, a };
            let certified = Bounder::interval(0)
                .bound_map(&map, &centre, &[&p])
                .unwrap()[0];
            assert!(
                certified >= exact && certified <= exact * (1.0 + 1e-12),
                "n = {n}: interval {certified} against {exact}"
            );
            let found = maximiser().bound_map(&map, &centre, &[&p]).unwrap()[0];
            assert!(
                (found - exact).abs() <= 1e-9 * exact,
                "n = {n}: optimised {found} against {exact}"
            );
        }
    }
}

#[test]
fn bilinear_over_a_product_reaches_the_corners() {
    // z₀z₁ over [−a, a] × [−b, b] (two 1-D ellipsoids): sup |r| = ab at the
    // corners, twice its supremum over the ellipse E(0, diag(a², b²)).
    let map = Quadratic {
        h: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 1.0, 0.0]),
        a: vec![0.0, 0.0],
    };
    let (a, b) = (0.3_f64, 2.0_f64);
    let shapes: [&[f64]; 2] = [&[a * a], &[b * b]];
    for bounder in [Bounder::interval(0), Bounder::interval(3), maximiser()] {
        let bound = bounder.bound_map(&map, &[0.5, -1.0], &shapes).unwrap()[0];
        assert!(
            bound >= a * b * (1.0 - 1e-9) && bound <= a * b * (1.0 + 1e-9),
            "{bounder:?}: {bound} against {}",
            a * b
        );
    }
}

#[test]
fn sine_and_cosine_bounds_are_the_interval_hessian_over_the_box() {
    let mut r = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..20 {
        let centre = [uniform(&mut r, -3.0, 3.0), uniform(&mut r, -3.0, 3.0)];
        let p = random_spd(&mut r, 2);
        let domain = Domain::new(("centre", centre.to_vec()), &[("shape", &p)]).unwrap();
        let certified = Bounder::interval(0)
            .bound_map(&Trig, &centre, &[&p])
            .unwrap();
        let found = maximiser().bound_map(&Trig, &centre, &[&p]).unwrap();
        let sampled = sampled_sup(&Trig, &domain, 20_000, &mut r);
        // sin: ∇² = diag(−sin z₀, 0), so the bound is ½ P₀₀ max |sin| over
        // the box's first interval.
        let radius = p[0].sqrt();
        let max_sin = (0..=10_000)
            .map(|k| {
                (centre[0] - radius + 2.0 * radius * k as f64 / 1e4)
                    .sin()
                    .abs()
            })
            .fold(0.0, f64::max);
        let expected = 0.5 * p[0] * max_sin;
        assert!(
            certified[0] >= expected * (1.0 - 1e-7) && certified[0] <= expected * (1.0 + 1e-6),
            "sin: {} against {expected}",
            certified[0]
        );
        for i in 0..2 {
            assert!(
                sampled[i] <= certified[i],
                "row {i}: sample {} > {}",
                sampled[i],
                certified[i]
            );
            assert!(
                found[i] <= certified[i] * (1.0 + 1e-12),
                "row {i}: optimised above interval"
            );
            assert!(
                found[i] >= sampled[i] * (1.0 - 1e-9),
                "row {i}: {} < sample {}",
                found[i],
                sampled[i]
            );
        }
    }
}

#[test]
fn product_with_cosine_is_enclosed_and_found() {
    let mut r = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..20 {
        let centre: Vec<f64> = (0..3).map(|_| uniform(&mut r, -2.0, 2.0)).collect();
        let p = random_spd(&mut r, 3);
        let domain = Domain::new(("centre", centre.clone()), &[("shape", &p)]).unwrap();
        let sampled = sampled_sup(&ProductCos, &domain, 30_000, &mut r)[0];
        let found = maximiser().bound_map(&ProductCos, &centre, &[&p]).unwrap()[0];
        for splits in [0, 4] {
            let certified = Bounder::interval(splits)
                .bound_map(&ProductCos, &centre, &[&p])
                .unwrap()[0];
            assert!(
                sampled <= certified && found <= certified,
                "splits {splits}"
            );
        }
        assert!(
            found >= sampled * (1.0 - 1e-9),
            "optimised {found} < sample {sampled}"
        );
    }
}

#[test]
fn omega_contains_the_box_with_least_trace() {
    let mut r = ChaCha8Rng::seed_from_u64(4);
    for m in 1..6 {
        let mut b: Vec<f64> = (0..m).map(|_| uniform(&mut r, 0.0, 3.0)).collect();
        b.push(0.0);
        let n = b.len();
        let omega = Bounder::interval(0).omega(&b);
        let corner: f64 = (0..m).map(|i| b[i] * b[i] / omega[i * n + i]).sum();
        assert!((1.0 - 1e-12..=1.0).contains(&corner), "corner {corner}");
        assert_eq!(omega[n * n - 1], 0.0);
        let off_diagonal = (0..n * n)
            .filter(|k| k % (n + 1) != 0)
            .all(|k| omega[k] == 0.0);
        assert!(off_diagonal);
        let trace: f64 = (0..n).map(|i| omega[i * n + i]).sum();
        let sum: f64 = b.iter().sum();
        assert!(trace <= sum * sum * (1.0 + 1e-12));
        // The printed diag(bᵢ²) misses the corner once two rows are nonzero.
        let paper = Bounder::Paper.omega(&b);
        let paper_corner: f64 = (0..m).map(|i| b[i] * b[i] / paper[i * n + i]).sum();
        assert!((paper_corner - m as f64).abs() < 1e-12);
    }
}

#[test]
fn quadratic_form_bound_is_the_spectral_radius() {
    let mut r = ChaCha8Rng::seed_from_u64(5);
    for n in [1, 3, 12, 30] {
        let g = DMatrix::from_fn(n, n, |_, _| uniform(&mut r, -1.0, 1.0));
        let c = &g + g.transpose();
        let rho = symmetric_eigen(&c).unwrap().eigenvalues.amax();
        let bound = quadratic_form_bound(&c.map(vitrum_scalar::Interval::point));
        assert!(
            bound >= rho && bound <= rho * (1.0 + 1e-12),
            "n = {n}: {bound} vs {rho}"
        );
        // Radius only: ρ of the nonnegative |C|.
        let abs = c.abs();
        let rho_abs = symmetric_eigen(&abs).unwrap().eigenvalues.max();
        let spread = DMatrix::from_fn(n, n, |i, j| {
            vitrum_scalar::Interval::new(-abs[(i, j)], abs[(i, j)])
        });
        let bound = quadratic_form_bound(&spread);
        assert!(
            bound >= rho_abs && bound <= rho_abs * (1.0 + 1e-6),
            "n = {n}: {bound} vs {rho_abs}"
        );
    }
}

#[test]
fn factor_inflation_is_one_up_to_rounding() {
    let mut r = ChaCha8Rng::seed_from_u64(6);
    for n in [1, 4, 12] {
        let p = random_spd(&mut r, n);
        let d = Domain::new(("centre", vec![0.0; n]), &[("shape", &p)]).unwrap();
        let t = d.inflation();
        assert!((1.0..1.0 + 1e-12).contains(&t), "n = {n}: t = {t}");
    }
}

/// Along a sequence of nearby domains (the centre and the shape drifting,
/// as along a tube), the searches that start from the last maximisers
/// find every sampled remainder, and the memory holds a maximiser in the
/// domain for each sign.
#[test]
fn remembered_searches_find_the_maxima_of_drifting_domains() {
    let mut r = ChaCha8Rng::seed_from_u64(5);
    let settings = OptimisedSettings {
        margin: 1.0,
        ..OptimisedSettings::default()
    };
    let p0 = random_spd(&mut r, 3);
    let mut memory = Vec::new();
    for k in 0..40 {
        let t = k as f64 / 40.0;
        let centre = [1.5 * (3.0 * t).cos(), 1.0 - 2.0 * t, 0.5 + 2.0 * t];
        let p: Vec<f64> = p0.iter().map(|v| v * (1.0 + t)).collect();
        let domain = Domain::new(("centre", centre.to_vec()), &[("shape", &p)]).unwrap();
        let found = optimised::bound_rows(&ProductCos, &domain, &settings, &mut memory)[0];
        let sampled = sampled_sup(&ProductCos, &domain, 20_000, &mut r)[0];
        assert!(
            found >= sampled * (1.0 - 1e-9),
            "domain {k}: remembered search {found} < sample {sampled}"
        );
        assert_eq!(memory.len(), 2);
        for nu in memory
            .iter()
            .map(|m| m.as_ref().expect("a maximiser per sign"))
        {
            let norm = nu.iter().map(|x| x * x).sum::<f64>().sqrt();
            assert!(norm <= 1.0 + 1e-12, "domain {k}: ‖ν‖ = {norm}");
        }
    }
}

#[test]
fn bad_input_is_an_error() {
    let map = ProductCos;
    let c = [0.0; 3];
    let spd = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let indefinite = [1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0];
    let asymmetric = [1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];
    let mut nan = spd;
    nan[4] = f64::NAN;
    for bounder in [Bounder::interval(0), maximiser(), Bounder::Paper] {
        let bound = |centre: &[f64], shape: &[f64]| bounder.bound_map(&map, centre, &[shape]);
        assert!(bound(&c, &spd).is_ok());
        assert_eq!(
            bound(&c, &indefinite),
            Err(BoundError::NotPositiveDefinite { name: "shape" })
        );
        assert_eq!(
            bound(&c, &asymmetric),
            Err(BoundError::NotSymmetric {
                name: "shape",
                row: 1,
                col: 0
            })
        );
        assert_eq!(
            bound(&c, &nan),
            Err(BoundError::NotFinite {
                name: "shape",
                index: 4
            })
        );
        assert_eq!(
            bound(&[0.0, f64::INFINITY, 0.0], &spd),
            Err(BoundError::NotFinite {
                name: "centre",
                index: 1
            })
        );
        assert!(matches!(
            bound(&c, &spd[..8]),
            Err(BoundError::WrongSize { .. })
        ));
        assert!(matches!(
            bound(&c[..2], &spd),
            Err(BoundError::WrongSize { .. })
        ));
    }
    let negative_gain = Bounder::Optimised(OptimisedSettings {
        min_gain: -1.0,
        ..OptimisedSettings::default()
    });
    assert!(matches!(
        negative_gain.bound_map(&map, &c, &[&spd]),
        Err(BoundError::InvalidSettings(_))
    ));
    let low_margin = Bounder::optimised(0.9);
    assert!(matches!(
        low_margin.bound_map(&map, &c, &[&spd]),
        Err(BoundError::InvalidSettings(_))
    ));
    assert!(matches!(
        Bounder::interval(MAX_SPLITS + 1).bound_map(&map, &c, &[&spd]),
        Err(BoundError::InvalidSettings(_))
    ));
}

#[test]
fn scenario_names() {
    #[derive(serde::Deserialize)]
    struct File {
        bounder: Bounder,
    }
    let parse = |text: &str| toml::from_str::<File>(text).map(|f| f.bounder);
    assert_eq!(
        parse("bounder = { method = \"certified\" }").unwrap(),
        Bounder::interval(0)
    );
    assert_eq!(
        parse("bounder = { method = \"interval\", splits = 3 }").unwrap(),
        Bounder::interval(3)
    );
    assert_eq!(
        parse("bounder = { method = \"optimised\", margin = 1.5 }").unwrap(),
        Bounder::optimised(1.5)
    );
    assert_eq!(
        parse("bounder = { method = \"paper\" }").unwrap(),
        Bounder::Paper
    );
    assert!(parse("bounder = { method = \"interval\", split = 3 }").is_err());
    assert!(parse("bounder = { method = \"sampled\" }").is_err());
    let written = toml::Value::try_from(Bounder::interval(2)).unwrap();
    assert_eq!(
        written.to_string(),
        r#"{ method = "interval", splits = 2 }"#
    );
}
