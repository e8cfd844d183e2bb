//! Rigorous upper bounds of quadratic forms over interval matrices.
//!
//! Every bound here holds for the exact real quantities: sums and products
//! are [`Interval`] operations (outward rounded), and the floating-point
//! eigenvectors that make the bounds tight only choose a basis or a test
//! vector — the inequalities they enter hold for any choice.

use nalgebra::{DMatrix, Dyn, SymmetricEigen};
use std::ops::Range;
use vitrum_scalar::{Interval, Scalar};

/// Iterations allowed to the symmetric QR algorithm per dimension.
const EIGEN_ITERATIONS: usize = 1000;

/// Floor of the Collatz–Wielandt test vector, relative to its largest entry
/// (it must be positive; the floor only matters for entries that are
/// numerically zero).
const PERRON_FLOOR: f64 = 1e-8;

/// The eigen-decomposition of a symmetric matrix, or `None` if an entry is
/// not finite or the QR iteration does not converge (nalgebra's `new` would
/// loop or panic).
pub(super) fn symmetric_eigen(m: &DMatrix<f64>) -> Option<SymmetricEigen<f64, Dyn>> {
    if m.iter().any(|x| !x.is_finite()) {
        return None;
    }
    SymmetricEigen::try_new(m.clone(), f64::EPSILON, EIGEN_ITERATIONS * m.nrows().max(1))
}

/// `sup |x|` over an interval.
fn mag(x: Interval) -> f64 {
    x.lo().abs().max(x.hi().abs())
}

/// `a + b` rounded up.
fn add_up(a: f64, b: f64) -> f64 {
    (Interval::point(a) + Interval::point(b)).hi()
}

/// The largest row sum of |X| (`‖X‖_∞` of every matrix in X), rounded up.
pub(super) fn max_row_sum(x: &DMatrix<Interval>) -> f64 {
    x.row_iter()
        .map(|row| row.iter().fold(0.0, |s, &v| add_up(s, mag(v))))
        .fold(0.0, f64::max)
}

/// An enclosure of `{L⁻¹B : B ∈ 𝐁}` for a point lower-triangular L, by
/// forward substitution in interval arithmetic (each entry encloses the
/// exact solution because every operation does).
pub(super) fn forward_substitute(l: &DMatrix<f64>, b: &DMatrix<Interval>) -> DMatrix<Interval> {
    let (n, k) = b.shape();
    let mut x = DMatrix::from_element(n, k, Interval::point(0.0));
    for c in 0..k {
        for i in 0..n {
            let mut acc = b[(i, c)];
            for j in 0..i {
                acc = acc - Interval::point(l[(i, j)]) * x[(j, c)];
            }
            x[(i, c)] = acc / Interval::point(l[(i, i)]);
        }
    }
    x
}

/// An enclosure of `{AᵀHA : H ∈ 𝐇}` for a point A. Computed as `(AᵀH)A`;
/// with A a point matrix there is no dependency problem, so the result's
/// midpoint is `AᵀH_cA` and its radius `|A|ᵀH_r|A|` up to rounding.
pub(super) fn congruence(a: &DMatrix<f64>, h: &DMatrix<Interval>) -> DMatrix<Interval> {
    let zero = Interval::point(0.0);
    let dot = |x: &mut dyn Iterator<Item = Interval>| x.fold(zero, |s, v| s + v);
    let (n, m) = a.shape();
    let ah = DMatrix::from_fn(m, n, |i, k| {
        dot(&mut (0..n).map(|j| Interval::point(a[(j, i)]) * h[(j, k)]))
    });
    DMatrix::from_fn(m, m, |i, k| {
        dot(&mut (0..n).map(|j| ah[(i, j)] * Interval::point(a[(j, k)])))
    })
}

/// `𝐒ᵢⱼ ∩ 𝐒ⱼᵢ`: an enclosure of a set of *symmetric* matrices encloses each
/// entry twice, so the intersection still contains it.
fn symmetrise(s: &DMatrix<Interval>) -> DMatrix<Interval> {
    DMatrix::from_fn(s.nrows(), s.ncols(), |i, j| s[(i, j)].intersect(s[(j, i)]))
}

/// An upper bound of `sup {|νᵀSν| : ‖ν‖ ≤ 1, S ∈ 𝐒}` for an interval
/// enclosure 𝐒 of a set of symmetric matrices.
///
/// With `S = S_c + Δ`, `|Δ| ≤ S_r` entrywise (midpoint and radius, the
/// radius rounded up so that 𝐒 ⊆ [S_c − S_r, S_c + S_r]):
/// `|νᵀSν| ≤ |νᵀS_cν| + |ν|ᵀS_r|ν| ≤ ρ(S_c) + ρ(S_r)`; see [`centre_bound`]
/// and [`radius_bound`] for the two rigorous spectral radii. `+∞` when an
/// entry is unbounded.
pub(super) fn quadratic_form_bound(s: &DMatrix<Interval>) -> f64 {
    let s = symmetrise(s);
    if s.iter()
        .any(|x| !(x.lo().is_finite() && x.hi().is_finite()))
    {
        return f64::INFINITY;
    }
    let centre = s.map(|x| x.mid());
    let radius = DMatrix::from_fn(s.nrows(), s.ncols(), |i, j| {
        let (x, c) = (s[(i, j)], Interval::point(centre[(i, j)]));
        (Interval::point(x.hi()) - c)
            .hi()
            .max((c - Interval::point(x.lo())).hi())
    });
    add_up(centre_bound(&centre), radius_bound(&radius))
}

/// An upper bound of `sup |νᵀSν|` over `ν = (ν₁, …, ν_k)` with every
/// `‖νₐ‖ ≤ 1` (a product of unit balls, split by `blocks`), S ∈ 𝐒 symmetric.
///
/// `νᵀSν = Σₐ νₐᵀSₐₐνₐ + 2 Σ_{a<b} νₐᵀSₐᵦνᵦ`. The diagonal blocks are bounded
/// by [`quadratic_form_bound`]; for an off-diagonal block,
/// `sup_{‖x‖,‖y‖≤1} |xᵀSₐᵦy| = ‖Sₐᵦ‖₂ = ρ([[0, Sₐᵦ], [Sₐᵦᵀ, 0]])`, so the same
/// bound applies to that symmetric embedding. Blocks that are exactly zero
/// (the disturbance directions of the youBot's Hessians) contribute 0.
pub(super) fn product_bound(s: &DMatrix<Interval>, blocks: &[Range<usize>]) -> f64 {
    let zero = Interval::point(0.0);
    let mut total = 0.0;
    for (a, ra) in blocks.iter().enumerate() {
        let diagonal = s.view((ra.start, ra.start), (ra.len(), ra.len()));
        total = add_up(total, quadratic_form_bound(&diagonal.into_owned()));
        for rb in &blocks[a + 1..] {
            let off = s.view((ra.start, rb.start), (ra.len(), rb.len()));
            if off.iter().all(|x| *x == zero) {
                continue;
            }
            let (na, nb) = (ra.len(), rb.len());
            let embed = DMatrix::from_fn(na + nb, na + nb, |i, j| match (i < na, j < na) {
                (true, false) => off[(i, j - na)],
                (false, true) => off[(j, i - na)],
                _ => zero,
            });
            let b = quadratic_form_bound(&embed);
            total = add_up(total, add_up(b, b));
        }
    }
    total
}

/// A rigorous `ρ(C)` for a symmetric point matrix C.
///
/// With V the computed eigenvectors (any invertible V would do), `ν = Vμ`:
/// `|νᵀCν| = |μᵀ(VᵀCV)μ| ≤ ‖|VᵀCV|‖_∞ ‖μ‖²`, and `‖ν‖² = μᵀ(VᵀV)μ ≥
/// (1 − g)‖μ‖²` with `g = ‖|VᵀV − I|‖_∞` (Gershgorin). Both matrices are
/// enclosed in interval arithmetic, so `ρ(C) ≤ ‖|VᵀCV|‖_∞ / (1 − g)` holds
/// exactly; as VᵀCV ≈ diag(λ) it is `max|λᵢ|` to a few ulps. Gershgorin on
/// C itself (`ρ(C) ≤ ‖C‖_∞`) is the fallback when the eigensolver fails or
/// `g ≥ 1`, and caps the result.
fn centre_bound(c: &DMatrix<f64>) -> f64 {
    let ci = c.map(Interval::point);
    let gershgorin = max_row_sum(&ci);
    let Some(eig) = symmetric_eigen(c) else {
        return gershgorin;
    };
    let v = &eig.eigenvectors;
    let n = c.nrows();
    let d = max_row_sum(&symmetrise(&congruence(v, &ci)));
    let gram = congruence(
        v,
        &DMatrix::from_fn(n, n, |i, j| Interval::point(f64::from(i == j))),
    );
    let g = max_row_sum(&DMatrix::from_fn(n, n, |i, j| {
        gram[(i, j)] - Interval::point(f64::from(i == j))
    }));
    if g >= 1.0 {
        return gershgorin;
    }
    (Interval::point(d) / (Interval::point(1.0) - Interval::point(g)))
        .hi()
        .min(gershgorin)
}

/// A rigorous `ρ(R)` for a symmetric nonnegative matrix R (the radius):
/// `|ν|ᵀR|ν| ≤ ρ(R)‖ν‖²`, and by Collatz–Wielandt `ρ(R) ≤ maxᵢ (Rx)ᵢ/xᵢ` for
/// every positive x. The test vector is the computed Perron vector (its
/// absolute values, floored), which makes the bound tight; the Frobenius
/// norm caps it and is the fallback.
fn radius_bound(r: &DMatrix<f64>) -> f64 {
    let ri = r.map(Interval::point);
    let frobenius = ri
        .iter()
        .fold(Interval::point(0.0), |s, &x| s + x.sqr())
        .sqrt()
        .hi();
    let Some(eig) = symmetric_eigen(r) else {
        return frobenius;
    };
    let top = eig.eigenvalues.imax();
    let v = eig.eigenvectors.column(top).abs();
    let floor = PERRON_FLOOR * v.max();
    if floor.is_nan() || floor <= 0.0 {
        return frobenius;
    }
    let x = v.map(|e| e.max(floor));
    let collatz = (0..r.nrows())
        .map(|i| {
            let rx = (0..r.ncols()).fold(Interval::point(0.0), |s, j| {
                s + ri[(i, j)] * Interval::point(x[j])
            });
            (rx / Interval::point(x[i])).hi()
        })
        .fold(0.0, f64::max);
    collatz.min(frobenius)
}
