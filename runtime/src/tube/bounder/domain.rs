//! The set a remainder is bounded over: a product of ellipsoids
//! `c + E(0, P₁) × … × E(0, P_k)`, `E(0, P) = {δ : δᵀP⁻¹δ ≤ 1}`, checked on
//! construction and parametrised as `δ = Lν` with `L = diag(L₁, …, L_k)`,
//! `LₐLₐᵀ ≈ Pₐ` and `‖νₐ‖ ≤ 1` for every block.
//!
//! For the dynamics the blocks are the tube `E(q, Q)` and the disturbance
//! set `W = E(0, Q_w)`: s and w range independently, so the pair ranges
//! over their product, which is *not* inside `E(0, diag(Q, Q_w))` (a point
//! on both boundaries has `δᵀdiag(Q, Q_w)⁻¹δ = 2`).

use super::BoundError;
use super::rigorous::{forward_substitute, max_row_sum};
use nalgebra::{Cholesky, DMatrix};
use std::ops::Range;
use vitrum_scalar::{Interval, Scalar};

/// Relative asymmetry `|Pᵢⱼ − Pⱼᵢ| ≤ SYMMETRY · max |P|` accepted in a shape
/// matrix (rounding in whatever produced it); the block is then the
/// ellipsoid of `(P + Pᵀ)/2`.
const SYMMETRY: f64 = 1e-10;

/// A validated product of ellipsoids around a centre.
#[derive(Clone, Debug)]
pub(super) struct Domain {
    /// Centre c.
    pub centre: Vec<f64>,
    /// The coordinates of each block.
    pub blocks: Vec<Range<usize>>,
    /// `diag(P₁, …, P_k)` (each block symmetric positive definite).
    pub shape: DMatrix<f64>,
    /// `diag(L₁, …, L_k)`, the computed Cholesky factors (lower triangular).
    pub factor: DMatrix<f64>,
}

impl Domain {
    /// `centre + E(0, P₁) × … × E(0, P_k)` from row-major shapes whose
    /// dimensions add up to the centre's; the names label errors.
    pub fn new(
        centre: (&'static str, Vec<f64>),
        shapes: &[(&'static str, &[f64])],
    ) -> Result<Self, BoundError> {
        let (centre_name, centre) = centre;
        let n = centre.len();
        if let Some(index) = centre.iter().position(|x| !x.is_finite()) {
            return Err(BoundError::NotFinite {
                name: centre_name,
                index,
            });
        }
        let mut shape = DMatrix::zeros(n, n);
        let mut factor = DMatrix::zeros(n, n);
        let mut blocks = Vec::with_capacity(shapes.len());
        let mut start = 0;
        for &(name, data) in shapes {
            let m = (data.len() as f64).sqrt().round() as usize;
            if m * m != data.len() || start + m > n {
                return Err(BoundError::WrongSize {
                    name,
                    expected: (n - start.min(n)).pow(2),
                    got: data.len(),
                });
            }
            let (p, l) = spd(name, m, data)?;
            shape.view_mut((start, start), (m, m)).copy_from(&p);
            factor.view_mut((start, start), (m, m)).copy_from(&l);
            blocks.push(start..start + m);
            start += m;
        }
        if start != n {
            return Err(BoundError::WrongSize {
                name: centre_name,
                expected: start,
                got: n,
            });
        }
        Ok(Domain {
            centre,
            blocks,
            shape,
            factor,
        })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.centre.len()
    }

    /// `c + Lν` into `out`.
    pub fn point(&self, nu: &[f64], out: &mut [f64]) {
        for i in 0..self.dim() {
            out[i] = self.centre[i] + (0..=i).map(|j| self.factor[(i, j)] * nu[j]).sum::<f64>();
        }
    }

    /// Projects ν onto the product of unit balls (each block longer than 1
    /// scaled back to norm 1).
    pub fn project(&self, nu: &mut [f64]) {
        self.normalise_blocks(nu, |norm| norm > 1.0);
    }

    /// `v` with every nonzero block scaled to norm 1: a point on the
    /// boundary of the product of unit balls.
    pub fn to_boundary(&self, v: &[f64]) -> Vec<f64> {
        let mut nu = v.to_vec();
        self.normalise_blocks(&mut nu, |norm| norm > 0.0);
        nu
    }

    /// Divides each block of ν by its norm where `select(norm)`.
    fn normalise_blocks(&self, nu: &mut [f64], select: impl Fn(f64) -> bool) {
        for b in &self.blocks {
            let norm = nu[b.clone()].iter().map(|x| x * x).sum::<f64>().sqrt();
            if select(norm) {
                nu[b.clone()].iter_mut().for_each(|x| *x /= norm);
            }
        }
    }

    /// The bounding box `cⱼ ± √Pⱼⱼ`, rounded outwards: `sup |δⱼ|` over an
    /// ellipsoid is `√(eⱼᵀPeⱼ)` (Cauchy–Schwarz in the P⁻¹ inner product,
    /// attained at `δ = Peⱼ/√Pⱼⱼ`), and a product of sets has the product of
    /// their boxes.
    pub fn bounding_box(&self) -> Vec<Interval> {
        (0..self.dim())
            .map(|j| {
                let r = Interval::point(self.shape[(j, j)]).sqrt().hi();
                Interval::point(self.centre[j]) + Interval::new(-r, r)
            })
            .collect()
    }

    /// A rigorous `t ≥ maxₐ sup {‖Lₐ⁻¹δ‖² : δᵀPₐ⁻¹δ ≤ 1} = maxₐ λmax(Lₐ⁻¹PₐLₐ⁻ᵀ)`,
    /// so that the domain lies in `{c + Lν : ‖νₐ‖² ≤ t for every block}`
    /// although the computed factors only have `LₐLₐᵀ ≈ Pₐ`.
    ///
    /// `X = L⁻¹(L⁻¹P)ᵀ` (P is symmetric; X is block diagonal) is enclosed by
    /// two interval forward substitutions with the point matrix L, each of
    /// which contains the exact solution; `λmax(X) ≤ ‖X‖_∞ ≤` the largest row
    /// sum of |X|, rounded up. For a well-computed factor
    /// `t = 1 + O(n·u·cond P)`.
    pub fn inflation(&self) -> f64 {
        let y = forward_substitute(&self.factor, &self.shape.map(Interval::point));
        let x = forward_substitute(&self.factor, &y.transpose());
        max_row_sum(&x)
    }
}

/// The m × m row-major `data` as a symmetric positive definite matrix and
/// its Cholesky factor, or why not.
fn spd(
    name: &'static str,
    m: usize,
    data: &[f64],
) -> Result<(DMatrix<f64>, DMatrix<f64>), BoundError> {
    if let Some(index) = data.iter().position(|x| !x.is_finite()) {
        return Err(BoundError::NotFinite { name, index });
    }
    let p = DMatrix::from_row_slice(m, m, data);
    let scale = p.amax();
    for i in 0..m {
        for j in 0..i {
            if (p[(i, j)] - p[(j, i)]).abs() > SYMMETRY * scale {
                return Err(BoundError::NotSymmetric {
                    name,
                    row: i,
                    col: j,
                });
            }
        }
    }
    let p = (&p + p.transpose()) * 0.5;
    let l = Cholesky::new(p.clone())
        .ok_or(BoundError::NotPositiveDefinite { name })?
        .unpack();
    Ok((p, l))
}
