//! The nonlinear programs the SQP solver accepts.
//!
//! `min φ(x)` s.t. `g(x) = 0`, `h(x) ≤ 0`, `lb ≤ x ≤ ub`, with a sparse
//! constraint Jacobian of fixed structure and a **partially separable**
//! Lagrangian: `L = Σₑ Lₑ`, each element `e` depending on a few variables
//! only. The solver keeps one small Hessian approximation per element, so the
//! QP Hessian has the sparsity of the problem (block-diagonal in stages for
//! multiple shooting).

/// One element of the Lagrangian: the constraints (rows of `(g, h)`) whose
/// curvature lives in the variables `vars`; if `objective`, φ too.
///
/// Entries of an element's constraints in columns outside `vars` must be
/// linear (e.g. `−s_{k+1}` in a shooting defect): they carry no curvature.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Element {
    /// Variable indices, ascending.
    pub vars: Vec<usize>,
    /// Constraint rows (equalities first, then inequalities, as in `evaluate`).
    pub constraints: Vec<usize>,
    /// Whether φ belongs to this element (at most one element).
    pub objective: bool,
}

/// A smooth NLP with sparse first derivatives.
pub trait Nlp {
    /// Number of variables.
    fn n_vars(&self) -> usize;
    /// Number of equality constraints g.
    fn n_eq(&self) -> usize;
    /// Number of inequality constraints h.
    fn n_ineq(&self) -> usize;
    /// Variable bounds (`±inf` for none; `lb = ub` fixes a variable).
    fn bounds(&self, lb: &mut [f64], ub: &mut [f64]);
    /// A starting point.
    fn initial_guess(&self, x: &mut [f64]);
    /// `φ(x)` and its gradient.
    fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64;
    /// `(row, col)` of every structurally nonzero Jacobian entry; rows are
    /// `g` then `h`. Fixed for the lifetime of the problem.
    fn jacobian_structure(&self) -> Vec<(usize, usize)>;
    /// Constraint values `(g, h)` and, if asked, the Jacobian entries in
    /// `jacobian_structure` order.
    fn constraints(&mut self, x: &[f64], values: &mut [f64], jacobian: Option<&mut [f64]>);
    /// The elements of the Lagrangian.
    fn elements(&self) -> Vec<Element>;

    /// The exact Hessian of each element's Lagrangian `Lₑ = [φ] + Σ zᵢ cᵢ`
    /// at x (dense over `vars`, row-major, one `Vec` per element; `z` holds a
    /// multiplier per constraint row). Returns `false` if not available, in
    /// which case the solver uses quasi-Newton blocks.
    fn lagrangian_hessians(&mut self, x: &[f64], z: &[f64], blocks: &mut [Vec<f64>]) -> bool {
        let _ = (x, z, blocks);
        false
    }
}
