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
//! set, the step and the multipliers are those of the exact-Hessian QP. By
//! Finsler's lemma P is positive definite for ρ large enough exactly when H
//! is positive definite on the null space of W's rows (the second-order
//! sufficient condition at a strict minimum). The smallest such ρ of a
//! geometric sequence is found by trial sparse Cholesky factorisations
//! (faer; symbolic analysis once), then taken [`RHO_MARGIN`] times larger
//! for a better-conditioned QP. If none works, the caller mirrors instead.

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

/// Trial Cholesky factorisations of `H + ρA` on a fixed pattern.
pub struct Convexifier {
    pattern: Pattern,
    symbolic: SymbolicCholesky<usize>,
    factor: Vec<f64>,
    stack: MemBuffer,
    trial: Vec<f64>,
}

impl Convexifier {
    /// For `n × n` matrices given by upper-triangle entries (repeats add up).
    pub fn new(n: usize, entries: &[(usize, usize)]) -> Self {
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
        Convexifier {
            factor: vec![0.0; symbolic.len_val()],
            pattern,
            symbolic,
            stack,
            trial: vec![0.0; entries.len()],
        }
    }

    /// Whether the matrix with these entry values is positive definite.
    fn is_positive_definite(&mut self, values: &[f64]) -> bool {
        self.pattern.set(values);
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

    /// Writes into `p` the entry values of `H + ρA` and returns ρ: the
    /// smallest of the sequence that makes it positive definite, times the
    /// margin, for H (`h`) and the active-row term A (`a`) in entry order.
    /// `None` (and `p` untouched) if no ρ does: H is then not positive
    /// definite on the null space of the active rows.
    pub fn convexify(&mut self, h: &[f64], a: &[f64], p: &mut Vec<f64>) -> Option<f64> {
        let mut trial = std::mem::take(&mut self.trial);
        let fill = |rho: f64, out: &mut Vec<f64>| {
            out.clear();
            out.extend(h.iter().zip(a).map(|(h, a)| h + rho * a));
        };
        let found = RHO_EXPONENTS.map(|k| 10f64.powi(k)).find(|&rho| {
            fill(rho, &mut trial);
            self.is_positive_definite(&trial)
        });
        self.trial = trial;
        let rho = (found? * RHO_MARGIN).min(10f64.powi(*RHO_EXPONENTS.end()));
        fill(rho, p);
        Some(rho)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `H = diag(1, −1)` is indefinite, but positive definite on the null
    /// space of the active row `a = (0, 1)`: `H + ρ aaᵀ = diag(1, ρ − 1)`
    /// needs ρ > 1.
    #[test]
    fn finds_rho_when_the_reduced_hessian_is_positive() {
        let mut c = Convexifier::new(2, &[(0, 0), (1, 1)]);
        let mut p = Vec::new();
        let rho = c.convexify(&[1.0, -1.0], &[0.0, 1.0], &mut p).unwrap();
        assert!(rho > 1.0 && rho <= 10.0 * RHO_MARGIN, "{rho}");
        assert_eq!(p, [1.0, rho - 1.0]);
    }

    /// With the active row along the positive direction, no ρ helps.
    #[test]
    fn refuses_when_the_reduced_hessian_is_indefinite() {
        let mut c = Convexifier::new(2, &[(0, 0), (1, 1)]);
        let mut p = vec![7.0];
        assert_eq!(c.convexify(&[1.0, -1.0], &[1.0, 0.0], &mut p), None);
        assert_eq!(p, [7.0]);
    }
}
