//! The paper's Algorithm 1, as printed — for comparison; it is not shown to
//! be a valid bound.
//!
//! For each component: `H = ∇²g(c)` (regularised, [`regularise`]),
//! `W = (H⁻¹(HQ'²H)^{1/2}H⁻¹)^{1/2}` with `Q' = diag(P₁, …, P_k)` the block
//! diagonal of the domain's shapes, an interval Hessian 𝐇 over the domain's
//! bounding box, `γ = sup ‖𝐇W‖_F` and `b = ½ γ ‖W⁻¹Q'‖_F`, combined as
//! `Ω_n = diag(bᵢ²)` ([`Bounder::omega`](super::Bounder::omega)).
//!
//! Why it is not shown valid: Cauchy–Schwarz gives
//! `|δᵀHδ| = |⟨HW, δ(W⁻¹δ)ᵀ⟩_F| ≤ ‖HW‖_F ‖W⁻¹δ‖ ‖δ‖`, whose supremum over
//! `δ ∈ E(0, Q')` is at most `‖HW‖_F ‖W⁻¹Q'^{1/2}‖₂ ‖Q'^{1/2}‖₂`; the printed
//! `‖W⁻¹Q'‖_F` replaces that product by a different quantity, not shown to
//! dominate it. It ranges over `E(0, Q')`, which does not contain the
//! product of the tube and W. And `diag(bᵢ²)` does not contain the box
//! `|rᵢ| ≤ bᵢ` once two or more bᵢ are nonzero (its corner has
//! `Σ bᵢ²/bᵢ² > 1`).

use super::domain::Domain;
use super::interval::cover;
use super::map::SmoothMap;
use super::rigorous::symmetric_eigen;
use nalgebra::DMatrix;
use vitrum_scalar::{Interval, Scalar};

/// Eigenvalues of the point Hessian smaller in magnitude than this fraction
/// of the largest are raised to it (keeping their sign).
const REGULARISATION: f64 = 1e-6;

/// The printed `bᵢ = ½ γᵢ ‖Wᵢ⁻¹Q'‖_F` for every component of g. γᵢ is
/// taken over the bounding box, or over the sub-boxes the certified
/// bounder's [`cover`] needs where the interval Hessian is unbounded over
/// the whole box (the printed recipe would give `γ = ∞` there).
pub(super) fn bound_rows<G: SmoothMap>(g: &G, domain: &Domain) -> Vec<f64> {
    let n = g.dim();
    let mut point = vec![0.0; g.rows() * n * n];
    g.hessians(&domain.centre, &mut point);
    let q2 = &domain.shape * &domain.shape;
    let weights: Vec<Option<(DMatrix<f64>, f64)>> = point
        .chunks_exact(n * n)
        .map(|h| weight(&DMatrix::from_row_slice(n, n, h), &domain.shape, &q2))
        .collect();
    let gamma = cover(g, domain, 0, |i, h| match &weights[i] {
        Some((w, _)) => weighted_frobenius(h, w),
        None => f64::INFINITY,
    });
    gamma
        .iter()
        .zip(&weights)
        .map(|(gamma, w)| w.as_ref().map_or(f64::INFINITY, |(_, f)| 0.5 * gamma * f))
        .collect()
}

/// `W = (H⁻¹(HQ'²H)^{1/2}H⁻¹)^{1/2}` for the point Hessian h (regularised)
/// and `‖W⁻¹Q'‖_F`, with `q2 = Q'²`; `None` if a step is not finite.
fn weight(
    h: &DMatrix<f64>,
    shape: &DMatrix<f64>,
    q2: &DMatrix<f64>,
) -> Option<(DMatrix<f64>, f64)> {
    let (h, h_inv) = regularise(h)?;
    let root = spectral(&(&h * q2 * &h), |x| x.max(0.0).sqrt())?;
    let w2 = &h_inv * root * &h_inv;
    let w = spectral(&w2, |x| x.max(0.0).sqrt())?;
    let w_inv = spectral(&w2, |x| 1.0 / x.sqrt())?;
    Some((w, (w_inv * shape).norm()))
}

/// `sup ‖𝐇W‖_F` over the interval matrix 𝐇 (point W), rounded up.
fn weighted_frobenius(h: &DMatrix<Interval>, w: &DMatrix<f64>) -> f64 {
    let n = h.nrows();
    let mut sum = Interval::point(0.0);
    for i in 0..n {
        for k in 0..n {
            let e = (0..n).fold(Interval::point(0.0), |s, j| {
                s + h[(i, j)] * Interval::point(w[(j, k)])
            });
            sum = sum + e.sqr();
        }
    }
    sum.sqrt().hi()
}

/// `V f(Λ) Vᵀ` for a symmetric `m = VΛVᵀ`, `None` if a value is not finite.
fn spectral(m: &DMatrix<f64>, f: impl Fn(f64) -> f64) -> Option<DMatrix<f64>> {
    let eig = symmetric_eigen(&(m + m.transpose()).scale(0.5))?;
    let v = &eig.eigenvectors;
    let r = v * DMatrix::from_diagonal(&eig.eigenvalues.map(f)) * v.transpose();
    r.iter().all(|x| x.is_finite()).then_some(r)
}

/// H with its eigenvalues λ replaced by `sign(λ)·max(|λ|, ε·max|λ|)`
/// (`ε` = [`REGULARISATION`], sign(0) = +1), and its inverse; the identity
/// if H is zero. The printed W needs H⁻¹, and the youBot's acceleration
/// rows do not depend on w, so their Hessians in (s, w) have zero w rows
/// and columns and are always singular; this keeps its eigenvectors and the sign
/// pattern and changes only its numerically null directions.
fn regularise(h: &DMatrix<f64>) -> Option<(DMatrix<f64>, DMatrix<f64>)> {
    let eig = symmetric_eigen(h)?;
    let top = eig.eigenvalues.amax();
    let fix = |x: f64| {
        if top == 0.0 {
            1.0
        } else {
            x.signum() * x.abs().max(REGULARISATION * top)
        }
    };
    let v = &eig.eigenvectors;
    let d = eig.eigenvalues.map(fix);
    Some((
        v * DMatrix::from_diagonal(&d) * v.transpose(),
        v * DMatrix::from_diagonal(&d.map(|x| 1.0 / x)) * v.transpose(),
    ))
}
