//! The nonlinearity bounders on the youBot: at seeded random tubes of the
//! case study's size, every sampled remainder of the dynamics lies in
//! `E(0, Ω_n)` and every constraint remainder within `Ω_c`, for the
//! certified (interval) and the optimised bounder; the optimised
//! maximiser (no margin) never exceeds the certified bound.
#![allow(non_snake_case)]

mod common;

use common::{THETA, TORQUE, rng};
use nalgebra::DMatrix;
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use vitrum::Model;
use vitrum::tube::bounder::{BoundError, Bounder, Bounds, OptimisedSettings};
use vitrum_models::YoubotGlass;

type M = YoubotGlass;
const NS: usize = M::NS;
const NW: usize = M::NW;

/// `W = E(0, Q_w)`, `Q_w = 0.25 I`.
const QW: [f64; NW * NW] = [0.25, 0.0, 0.0, 0.0, 0.25, 0.0, 0.0, 0.0, 0.25];

/// A tube point: q with θ and u within Table I's bounds and |θ̇| ≤ 3 rad/s;
/// `Q = D C D` with semi-axes `√Qⱼⱼ` in 0.13–0.19 rad (θ), 0.4–0.8 rad/s
/// (θ̇), 0.5–1.1 N·m (u) and C a random correlation matrix (orientation).
fn tube(r: &mut ChaCha8Rng) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; NS];
    let mut d = [0.0; NS];
    for i in 0..3 {
        q[i] = r.random_range(THETA[i].0..THETA[i].1);
        q[3 + i] = r.random_range(-3.0..3.0);
        q[6 + i] = r.random_range(TORQUE[i].0..TORQUE[i].1);
        d[i] = r.random_range(0.13..0.19);
        d[3 + i] = r.random_range(0.4..0.8);
        d[6 + i] = r.random_range(0.5..1.1);
    }
    let g = DMatrix::from_fn(NS, NS, |_, _| r.random_range(-1.0..1.0));
    let c: DMatrix<f64> = &g * g.transpose() + DMatrix::identity(NS, NS) * 0.05;
    let Q = DMatrix::from_fn(NS, NS, |i, j| {
        d[i] * d[j] * c[(i, j)] / (c[(i, i)] * c[(j, j)]).sqrt()
    });
    (q, Q.as_slice().to_vec())
}

/// A point of `E(0, LLᵀ)`: a random direction, on the boundary one time
/// in three, else at a radius uniform in volume.
fn in_ellipsoid(r: &mut ChaCha8Rng, l: &DMatrix<f64>) -> Vec<f64> {
    let n = l.nrows();
    let v = nalgebra::DVector::from_fn(n, |_, _| r.random_range(-1.0..1.0));
    let radius = if r.random_range(0..3) == 0 {
        1.0
    } else {
        r.random_range(0.0f64..1.0).powf(1.0 / n as f64)
    };
    (l * v.normalize() * radius).as_slice().to_vec()
}

/// Sampled remainders at one tube: per sample, the dynamics remainder (NS)
/// and the constraint remainders.
struct Remainders {
    dynamics: Vec<Vec<f64>>,
    constraints: Vec<Vec<f64>>,
}

fn remainders(m: &M, q: &[f64], Q: &[f64], samples: usize, r: &mut ChaCha8Rng) -> Remainders {
    let np = m.piece_names().len();
    let l = DMatrix::from_row_slice(NS, NS, Q)
        .cholesky()
        .unwrap()
        .unpack();
    let lw = DMatrix::from_row_slice(NW, NW, &QW)
        .cholesky()
        .unwrap()
        .unpack();
    let zero = [0.0; NW];
    let (mut f0, mut a, mut b) = (vec![0.0; NS], vec![0.0; NS * NS], vec![0.0; NS * NW]);
    m.dynamics(q, &zero, &mut f0);
    m.jac_s(q, &zero, &mut a);
    m.jac_w(q, &zero, &mut b);
    let (mut c0, mut dc) = (vec![0.0; np], vec![0.0; np * NS]);
    m.constraints(q, &zero, &mut c0);
    m.constraint_jac(q, &zero, &mut dc);
    let mut out = Remainders {
        dynamics: Vec::new(),
        constraints: Vec::new(),
    };
    let (mut f, mut c) = (vec![0.0; NS], vec![0.0; np]);
    for _ in 0..samples {
        let ds = in_ellipsoid(r, &l);
        let w = in_ellipsoid(r, &lw);
        let s: Vec<f64> = q.iter().zip(&ds).map(|(a, b)| a + b).collect();
        m.dynamics(&s, &w, &mut f);
        out.dynamics.push(
            (0..NS)
                .map(|i| {
                    let lin: f64 = (0..NS).map(|j| a[i * NS + j] * ds[j]).sum::<f64>()
                        + (0..NW).map(|j| b[i * NW + j] * w[j]).sum::<f64>();
                    f[i] - f0[i] - lin
                })
                .collect(),
        );
        m.constraints(&s, &zero, &mut c);
        out.constraints.push(
            (0..np)
                .map(|k| c[k] - c0[k] - (0..NS).map(|j| dc[k * NS + j] * ds[j]).sum::<f64>())
                .collect(),
        );
    }
    out
}

/// `rᵀΩ⁺r` for the diagonal Ω (row-major), or ∞ if r leaves its range
/// (a nonzero entry where Ωᵢᵢ = 0, beyond rounding of f).
fn omega_norm(omega: &[f64], r: &[f64]) -> f64 {
    (0..NS)
        .map(|i| {
            let c = omega[i * NS + i];
            if c > 0.0 {
                r[i] * r[i] / c
            } else if r[i].abs() > 1e-9 {
                f64::INFINITY
            } else {
                0.0
            }
        })
        .sum()
}

/// The largest `rᵀΩ⁺r` and the largest `|r_c| / Ω_c` over the samples.
fn worst(bounds: &Bounds, rem: &Remainders) -> (f64, f64) {
    let dynamics = rem
        .dynamics
        .iter()
        .map(|r| omega_norm(&bounds.omega_n, r))
        .fold(0.0, f64::max);
    let constraints = rem
        .constraints
        .iter()
        .flat_map(|r| r.iter().zip(&bounds.omega_c).map(|(r, w)| r.abs() / w))
        .fold(0.0, f64::max);
    (dynamics, constraints)
}

/// The optimised bounder without margin: the largest remainder it finds.
fn maximiser() -> Bounder {
    Bounder::optimised(1.0)
}

#[test]
fn certified_and_optimised_bounds_contain_every_sampled_remainder() {
    let m = M::default();
    let mut r = rng(0x7BE5);
    let certified = Bounder::interval(0);
    let optimised = Bounder::Optimised(OptimisedSettings::default());
    let (mut paper_samples, mut paper_found, mut tubes) = (0, 0, 0);
    for t in 0..100 {
        let (q, Q) = tube(&mut r);
        let rem = remainders(&m, &q, &Q, 2000, &mut r);
        let interval = certified.bound(&m, &q, &Q, &QW).unwrap();
        let opt = optimised.bound(&m, &q, &Q, &QW).unwrap();
        let found = maximiser().bound(&m, &q, &Q, &QW).unwrap();
        for (name, b) in [("interval", &interval), ("optimised", &opt)] {
            let (wd, wc) = worst(b, &rem);
            assert!(wd <= 1.0, "tube {t}: {name}: rᵀΩ⁺r = {wd} > 1");
            assert!(
                wc <= 1.0,
                "tube {t}: {name}: constraint remainder {wc} × Ω_c"
            );
        }
        // The maximiser without margin tries to break the certified bound.
        for (i, (f, c)) in found
            .row_bounds
            .iter()
            .zip(&interval.row_bounds)
            .enumerate()
        {
            assert!(
                f <= c,
                "tube {t}: row {i}: optimised maximum {f} > interval {c}"
            );
        }
        for (k, (f, c)) in found.omega_c.iter().zip(&interval.omega_c).enumerate() {
            assert!(
                f <= c,
                "tube {t}: piece {k}: optimised maximum {f} > interval {c}"
            );
        }
        // The maximiser reaches at least what sampling finds.
        for i in M::default().hessian_rows() {
            let sampled = rem.dynamics.iter().map(|x| x[*i].abs()).fold(0.0, f64::max);
            assert!(
                found.row_bounds[*i] >= sampled * (1.0 - 1e-9),
                "tube {t}: row {i}: maximiser {} below a sample {sampled}",
                found.row_bounds[*i]
            );
        }
        // The paper's recipe, for the record: is it violated?
        let paper = Bounder::Paper.bound(&m, &q, &Q, &QW).unwrap();
        let (wd, wc) = worst(&paper, &rem);
        paper_samples += usize::from(wd > 1.0 || wc > 1.0);
        let beaten_rows = found
            .row_bounds
            .iter()
            .zip(&paper.row_bounds)
            .any(|(f, p)| f > p);
        let beaten_pieces = found.omega_c.iter().zip(&paper.omega_c).any(|(f, p)| f > p);
        paper_found += usize::from(beaten_rows || beaten_pieces);
        tubes += 1;
    }
    eprintln!(
        "paper: violated by a sample at {paper_samples} of {tubes} tubes, \
         below the optimised maximum at {paper_found}"
    );
}

#[test]
fn subdivision_keeps_the_bound_valid() {
    let m = M::default();
    let mut r = rng(0x5B11);
    let split = Bounder::interval(3);
    for t in 0..5 {
        let (q, Q) = tube(&mut r);
        let rem = remainders(&m, &q, &Q, 2000, &mut r);
        let b = split.bound(&m, &q, &Q, &QW).unwrap();
        let found = maximiser().bound(&m, &q, &Q, &QW).unwrap();
        let (wd, wc) = worst(&b, &rem);
        assert!(wd <= 1.0 && wc <= 1.0, "tube {t}: {wd}, {wc}");
        assert!(
            found
                .row_bounds
                .iter()
                .zip(&b.row_bounds)
                .all(|(f, c)| f <= c)
        );
        assert!(found.omega_c.iter().zip(&b.omega_c).all(|(f, c)| f <= c));
    }
}

#[test]
fn bad_tube_points_are_errors() {
    let m = M::default();
    let (q, Q) = tube(&mut rng(1));
    let b = Bounder::default();
    assert!(b.bound(&m, &q, &Q, &QW).is_ok());
    let mut indefinite = Q.clone();
    indefinite[0] = -1.0;
    assert_eq!(
        b.bound(&m, &q, &indefinite, &QW),
        Err(BoundError::NotPositiveDefinite { name: "Q" })
    );
    let mut nan_q = q.clone();
    nan_q[4] = f64::NAN;
    assert_eq!(
        b.bound(&m, &nan_q, &Q, &QW),
        Err(BoundError::NotFinite {
            name: "q",
            index: 4
        })
    );
    assert_eq!(
        b.bound(&m, &q, &Q, &QW[..4]),
        Err(BoundError::WrongSize {
            name: "Q_w",
            expected: 9,
            got: 4
        })
    );
    assert_eq!(
        b.bound(&m, &q[..8], &Q, &QW),
        Err(BoundError::WrongSize {
            name: "q",
            expected: 9,
            got: 8
        })
    );
    let zero_w = [0.0; 9];
    assert_eq!(
        b.bound(&m, &q, &Q, &zero_w),
        Err(BoundError::NotPositiveDefinite { name: "Q_w" })
    );
}
