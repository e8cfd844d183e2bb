//! The feasibility-restoration step: IPOPT's remedy when the filter line
//! search accepts no step, here a single QP.
//!
//! The elastic QP without the objective and with a proximal term,
//!
//! `min ½‖d‖² + ν Σ(p + m + t)` s.t. `g + J d = p − m`, `h + J d ≤ t`,
//! `lb ≤ x + d ≤ ub`,
//!
//! has d = 0 as its solution exactly when x is a stationary point of the
//! linearised ℓ₁ violation (the quadratic term has no gradient at 0), so a
//! step that predicts no reduction says the problem is locally infeasible.
//! A stalled elastic QP *with* the objective says only that ν is small
//! against ∇φ. The identity rather than the Lagrangian's curvature keeps
//! large multipliers from shrinking the predicted reduction.

use super::SqpSettings;
use super::layout::Layout;
use super::point::Point;
use super::qp::{Qp, QpStatus};

/// A restoration step and what its QP cost.
pub(super) struct Restoration {
    pub d: Vec<f64>,
    pub qp_iterations: u32,
}

/// The restoration step at `point` on the elastic QP `qp_el`, or `None` if
/// it predicts no reduction of the ℓ₁ violation ([`Layout::reduces_violation`]).
pub(super) fn restoration_step(
    lay: &Layout,
    qp_el: &mut Qp,
    point: &Point,
    settings: &SqpSettings,
) -> Result<Option<Restoration>, QpStatus> {
    let (n, n_el) = (lay.n, lay.n_elastic());
    // P: 0 but for the identity on the diagonal of d, and the elastic diagonal.
    let mut p = vec![0.0; lay.p_entries.len()];
    p[lay.diagonal_entries()].fill(1.0);
    p.extend(std::iter::repeat_n(settings.regularization, n_el));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    lay.a_and_b(&point.x, &point.c, &point.jac, true, &mut a, &mut b);
    let mut q = vec![0.0; n];
    q.extend(std::iter::repeat_n(settings.elastic_penalty, n_el));
    let status = qp_el.solve(&p, &q, &a, &b);
    if status != QpStatus::Solved {
        return Err(status);
    }
    let d = qp_el.x[..n].to_vec();
    let (l1, _) = lay.violation(&point.c);
    let predicted = lay.linearised_violation(&point.c, &point.jac, &d);
    Ok(
        Layout::reduces_violation(l1, predicted).then_some(Restoration {
            d,
            qp_iterations: qp_el.iterations,
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::{Element, Nlp};

    /// `g(x) = x² + 1 = 0`: infeasible, and the violation x² + 1 is
    /// stationary at x = 0 only.
    struct NoRoot;

    impl Nlp for NoRoot {
        fn n_vars(&self) -> usize {
            1
        }
        fn n_eq(&self) -> usize {
            1
        }
        fn n_ineq(&self) -> usize {
            0
        }
        fn bounds(&self, lb: &mut [f64], ub: &mut [f64]) {
            lb[0] = -10.0;
            ub[0] = 10.0;
        }
        fn initial_guess(&self, x: &mut [f64]) {
            x[0] = 1.0;
        }
        fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
            grad[0] = 1.0;
            x[0]
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0)]
        }
        fn constraints(&mut self, x: &[f64], c: &mut [f64], jac: Option<&mut [f64]>) {
            c[0] = x[0] * x[0] + 1.0;
            if let Some(j) = jac {
                j[0] = 2.0 * x[0];
            }
        }
        fn elements(&self) -> Vec<Element> {
            vec![Element {
                vars: vec![0],
                constraints: vec![0],
                objective: true,
            }]
        }
    }

    fn step_at(x: f64) -> Option<Restoration> {
        let mut nlp = NoRoot;
        let lay = Layout::new(&nlp);
        let mut qp = lay.qp(true);
        let point = Point::evaluate(&mut nlp, &[x], 1);
        restoration_step(&lay, &mut qp, &point, &SqpSettings::default()).expect("QP solved")
    }

    /// At x = 1 the linearisation 2 + 2d reaches 0 at d = −1, which is
    /// also the minimiser of ½d² + ν|2 + 2d| for ν = 100 (the subgradient
    /// 2ν[−1, 1] holds −d = 1).
    #[test]
    fn steps_towards_feasibility_where_the_violation_can_decrease() {
        let step = step_at(1.0).expect("a restoration step");
        assert!((step.d[0] + 1.0).abs() < 1e-6, "d = {}", step.d[0]);
    }

    /// At x = 0 the violation is stationary: no step, i.e. infeasible.
    #[test]
    fn certifies_a_stationary_point_of_the_violation() {
        assert!(step_at(0.0).is_none());
    }
}
