//! Where the QP Hessian comes from: the exact element Hessians, convexified
//! on the active rows' null space near feasibility (`convexify.rs`), else
//! each block made positive definite by mirroring its eigenvalues; or the
//! damped-BFGS blocks.

use super::Sqp;
use crate::nlp::Nlp;

impl Sqp<'_> {
    /// Whether this iteration's QP has the exact element Hessians (then in
    /// `exact_blocks`): once multipliers exist (after the first QP), while
    /// the problem has them; else the BFGS blocks.
    pub(super) fn exact_hessians(&mut self, nlp: &mut impl Nlp, iteration: usize) -> bool {
        let with_multipliers = iteration > 0;
        if self.have_exact && with_multipliers {
            let z = self.lay.constraint_multipliers(&self.z);
            self.have_exact = nlp.lagrangian_hessians(&self.point.x, &z, &mut self.exact_blocks);
        }
        self.have_exact && with_multipliers
    }

    /// Near feasibility, P (in `p_values`) is the exact Hessian convexified
    /// on the active rows' null space (with δI if it has negative curvature
    /// there), which keeps the Newton step: its `(ρ, δ)`. `(0, 0)` far from
    /// feasibility, or if that fails: the blocks are then to be made
    /// positive definite one by one ([`Sqp::positive_hessian`]).
    pub(super) fn convexify(&mut self, exact: bool) -> (f64, f64) {
        let (lay, point) = (&self.lay, &self.point);
        if exact && lay.violation(&point.c).1 <= self.settings.local_violation {
            let regularization = self.settings.regularization;
            lay.assemble(
                |e| &self.exact_blocks[e],
                regularization,
                &mut self.h_values,
            );
            lay.release_fixed(&mut self.h_values, 1.0);
            lay.active_row_term(&point.jac, &self.active, &mut self.row_term);
            lay.release_fixed(&mut self.row_term, 0.0);
            let convexified =
                self.convexifier
                    .convexify(&self.h_values, &self.row_term, &mut self.p_values);
            if let Some(c) = convexified {
                return (c.rho, c.delta);
            }
        }
        (0.0, 0.0)
    }

    /// P (in `p_values`) from positive definite blocks: the exact ones
    /// mirrored, or the BFGS ones.
    pub(super) fn positive_hessian(&mut self, exact: bool) {
        let (lay, settings) = (&self.lay, self.settings);
        if exact {
            for (e, el) in lay.elements.iter().enumerate() {
                mirror(
                    &mut self.exact_blocks[e],
                    el.vars.len(),
                    settings.min_curvature,
                );
            }
            lay.assemble(
                |e| &self.exact_blocks[e],
                settings.regularization,
                &mut self.p_values,
            );
        } else {
            lay.assemble(
                |e| self.bfgs[e].matrix(),
                settings.regularization,
                &mut self.p_values,
            );
        }
        lay.release_fixed(&mut self.p_values, 1.0);
    }
}

/// Makes a symmetric block positive definite by mirroring its eigenvalues:
/// `H = Q Λ Qᵀ → Q max(|Λ|, ε) Qᵀ` (acados' "mirror" regularisation keeps the
/// curvature's magnitude in every direction, so steps stay well scaled).
fn mirror(block: &mut [f64], n: usize, eps: f64) {
    let h = nalgebra::DMatrix::from_row_slice(n, n, block);
    let h = (&h + h.transpose()) * 0.5;
    let eig = h.symmetric_eigen();
    let lambda = eig.eigenvalues.map(|l| l.abs().max(eps));
    let fixed = &eig.eigenvectors
        * nalgebra::DMatrix::from_diagonal(&lambda)
        * eig.eigenvectors.transpose();
    for i in 0..n {
        for j in 0..n {
            block[i * n + j] = fixed[(i, j)];
        }
    }
}
