//! Convexification of the exact QP Hessian that keeps the Newton step.
//!
//! Clarabel needs a convex QP, but the exact Lagrangian Hessian H is often
//! indefinite where a time-optimal solution is a minimum only on the null
//! space of its active constraints. Mirroring the eigenvalues of each
//! element block changes exactly that reduced curvature, and SQP then
//! converges linearly. Instead, for the rows W expected active (every
//! equality, and the inequalities whose last QP multiplier exceeds their
//! slack), the QP objective gets
//!
//! `ρ/2 Σ_{i∈W} (aᵢᵀd − bᵢ)²`, i.e. `P = H + ρ Σ aᵢaᵢᵀ`, `q = ∇φ − ρ Σ bᵢaᵢ`,
//!
//! which vanishes with its gradient wherever W holds: if W is the QP's active
//! set, the step and the multipliers are those of the exact-Hessian QP
//! (the multipliers after [`Layout::unshift_multipliers`](super::layout::Layout::unshift_multipliers)). By
//! Finsler's lemma P is positive definite for ρ large enough exactly when H
//! is positive definite on the null space of W's rows (the second-order
//! sufficient condition at a strict minimum). The smallest such ρ of a
//! geometric sequence is found by trial sparse Cholesky factorisations
//! (faer; symbolic analysis once), then taken [`RHO_MARGIN`] times larger
//! for a better-conditioned QP.
//!
//! Where H has negative curvature on that null space (away from a minimum:
//! along the youBot's valleys, almost everywhere before the end game), no ρ
//! helps; then `P = H + ρ_max Σ aᵢaᵢᵀ + δI` with IPOPT's inertia-correction
//! rule for δ (Wächter & Biegler 2006, §3.1): the last δ/3 first, then ×8
//! (×100 the first time) until P is positive definite. The step is then a
//! damped Newton step on the null space, not the mirrored one.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{SymbolicCholesky, factorize_symbolic_cholesky};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Par, Side};

use super::qp::Pattern;

/// ρ tried: `10^k` for k in this range (beyond 10⁴ Clarabel's QPs lose accuracy).
const RHO_EXPONENTS: std::ops::RangeInclusive<i32> = -8..=4;
/// The ρ used is this multiple of the smallest that gives a positive
/// definite P (the QP's solution does not depend on it when W is right).
const RHO_MARGIN: f64 = 10.0;
/// IPOPT's δ rule: first trial, decrease from the last δ, increases (the
/// first time, later), smallest and largest δ.
const DELTA_FIRST: f64 = 1e-4;
const DELTA_DECREASE: f64 = 1.0 / 3.0;
const DELTA_INCREASE_FIRST: f64 = 100.0;
const DELTA_INCREASE: f64 = 8.0;
const DELTA_MIN: f64 = 1e-20;
const DELTA_MAX: f64 = 1e6;

/// The convexification found: `P = H + ρA + δI`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Convexified {
    pub rho: f64,
    pub delta: f64,
}

/// Trial Cholesky factorisations of `H + ρA + δI` on a fixed pattern.
pub struct Convexifier {
    pattern: Pattern,
    /// The entries that hold the diagonal (one per variable).
    diagonal: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<f64>,
    stack: MemBuffer,
    trial: Vec<f64>,
    /// The last δ > 0 used (0 before the first).
    last_delta: f64,
}

impl Convexifier {
    /// For `n × n` matrices given by upper-triangle entries (repeats add
    /// up); `entries[diagonal]` are `(0, 0), (1, 1), …`, where δ goes.
    pub fn new(n: usize, entries: &[(usize, usize)], diagonal: std::ops::Range<usize>) -> Self {
        let pattern = Pattern::new(n, n, entries);
        let m = pattern.matrix();
        let structure = SymbolicSparseColMatRef::new_checked(m.n, m.n, &m.colptr, None, &m.rowval);
        let symbolic = factorize_symbolic_cholesky(
            structure,
            Side::Upper,
            Default::default(),
            Default::default(),
        )
        .expect("the symbolic Cholesky of a valid pattern");
        let stack = MemBuffer::new(
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        assert!(
            diagonal.len() == n
                && diagonal
                    .clone()
                    .all(|k| entries[k] == (k - diagonal.start, k - diagonal.start)),
            "entries[diagonal] must be the diagonal"
        );
        let diagonal: Vec<usize> = diagonal.collect();
        Convexifier {
            factor: vec![0.0; symbolic.len_val()],
            pattern,
            diagonal,
            symbolic,
            stack,
            trial: vec![0.0; entries.len()],
            last_delta: 0.0,
        }
    }

    /// Whether the matrix with these entry values is positive definite.
    fn is_positive_definite(&mut self, values: &[f64]) -> bool {
        self.pattern.set(values.iter().copied());
        let m = self.pattern.matrix();
        let a = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(m.n, m.n, &m.colptr, None, &m.rowval),
            &m.nzval,
        );
        self.symbolic
            .factorize_numeric_llt(
                &mut self.factor,
                a,
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .is_ok()
    }

    /// Writes into `p` the entry values of `H + ρA + δI` for H (`h`) and
    /// the active-row term A (`a`) in entry order, and returns (ρ, δ): with
    /// δ = 0 the smallest ρ of the sequence that makes P positive definite,
    /// times the margin; else ρ_max and δ by IPOPT's rule. `None` (and `p`
    /// untouched) if not even δ_max does.
    pub fn convexify(&mut self, h: &[f64], a: &[f64], p: &mut Vec<f64>) -> Option<Convexified> {
        let mut trial = std::mem::take(&mut self.trial);
        let diagonal = std::mem::take(&mut self.diagonal);
        let fill = |rho: f64, delta: f64, out: &mut Vec<f64>| {
            out.clear();
            out.extend(h.iter().zip(a).map(|(h, a)| h + rho * a));
            for &k in &diagonal {
                out[k] += delta;
            }
        };
        let rho_max = 10f64.powi(*RHO_EXPONENTS.end());
        // A ⪰ 0, so H + ρA positive definite stays so for larger ρ: if ρ_max
        // fails, every ρ does (and δ is needed).
        fill(rho_max, 0.0, &mut trial);
        let mut found = if self.is_positive_definite(&trial) {
            RHO_EXPONENTS.map(|k| 10f64.powi(k)).find_map(|rho| {
                fill(rho, 0.0, &mut trial);
                self.is_positive_definite(&trial).then_some(Convexified {
                    rho: (rho * RHO_MARGIN).min(rho_max),
                    delta: 0.0,
                })
            })
        } else {
            None
        };
        if found.is_none() {
            let (mut delta, increase) = if self.last_delta == 0.0 {
                (DELTA_FIRST, DELTA_INCREASE_FIRST)
            } else {
                (
                    (self.last_delta * DELTA_DECREASE).max(DELTA_MIN),
                    DELTA_INCREASE,
                )
            };
            while delta <= DELTA_MAX {
                fill(rho_max, delta, &mut trial);
                if self.is_positive_definite(&trial) {
                    self.last_delta = delta;
                    found = Some(Convexified {
                        rho: rho_max,
                        delta,
                    });
                    break;
                }
                delta *= increase;
            }
        }
        self.trial = trial;
        let c = found;
        if let Some(c) = c {
            fill(c.rho, c.delta, p);
        }
        self.diagonal = diagonal;
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `H = diag(1, −1)` is indefinite, but positive definite on the null
    /// space of the active row `a = (0, 1)`: `H + ρ aaᵀ = diag(1, ρ − 1)`
    /// needs ρ > 1, and no δ.
    #[test]
    fn finds_rho_when_the_reduced_hessian_is_positive() {
        let mut c = Convexifier::new(2, &[(0, 0), (1, 1)], 0..2);
        let mut p = Vec::new();
        let found = c.convexify(&[1.0, -1.0], &[0.0, 1.0], &mut p).unwrap();
        assert_eq!(found.delta, 0.0);
        assert!(
            found.rho > 1.0 && found.rho <= 10.0 * RHO_MARGIN,
            "{found:?}"
        );
        assert_eq!(p, [1.0, found.rho - 1.0]);
    }

    /// With the active row along the positive direction no ρ helps, and
    /// `diag(1 + ρ + δ, δ − 1)` needs δ > 1: IPOPT's sequence 1e-4, 1e-2, 1,
    /// 100 stops at 100; the next call starts from 100/3, which suffices.
    #[test]
    fn adds_delta_when_the_reduced_hessian_is_indefinite() {
        let mut c = Convexifier::new(2, &[(0, 0), (1, 1)], 0..2);
        let mut p = Vec::new();
        let rho_max = 1e4;
        for expected in [100.0, 100.0 / 3.0] {
            let found = c.convexify(&[1.0, -1.0], &[1.0, 0.0], &mut p).unwrap();
            assert_eq!(found.rho, rho_max);
            assert!((found.delta - expected).abs() < 1e-9, "{found:?}");
            assert_eq!(p, [1.0 + rho_max + found.delta, found.delta - 1.0]);
        }
    }

    /// Curvature −1e7 is beyond δ_max: no convexification, `p` untouched.
    #[test]
    fn refuses_beyond_the_largest_delta() {
        let mut c = Convexifier::new(2, &[(0, 0), (1, 1)], 0..2);
        let mut p = vec![7.0];
        assert_eq!(c.convexify(&[1.0, -1e7], &[1.0, 0.0], &mut p), None);
        assert_eq!(p, [7.0]);
    }
}
