//! An SQP iterate with the problem's values there.

use crate::nlp::Nlp;

/// Values of φ, ∇φ, (g, h) and their Jacobian at one point.
#[derive(Clone)]
pub(super) struct Point {
    pub x: Vec<f64>,
    pub phi: f64,
    pub grad: Vec<f64>,
    pub c: Vec<f64>,
    pub jac: Vec<f64>,
}

impl Point {
    /// Evaluates `nlp` at `x`, whose Jacobian has `n_jac` entries.
    pub fn evaluate(nlp: &mut impl Nlp, x: &[f64], n_jac: usize) -> Point {
        let mut grad = vec![0.0; x.len()];
        let phi = nlp.objective(x, &mut grad);
        let mut c = vec![0.0; nlp.n_eq() + nlp.n_ineq()];
        let mut jac = vec![0.0; n_jac];
        nlp.constraints(x, &mut c, Some(&mut jac));
        Point {
            x: x.to_vec(),
            phi,
            grad,
            c,
            jac,
        }
    }

    /// Whether every value is finite.
    pub fn is_finite(&self) -> bool {
        self.phi.is_finite()
            && self.c.iter().all(|v| v.is_finite())
            && self.jac.iter().all(|v| v.is_finite())
    }
}
