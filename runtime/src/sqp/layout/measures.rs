//! What the SQP measures at an iterate and of a step: the constraint
//! violation, the violation the linearisation predicts, the KKT residual.

use super::{BoundRow, Layout};

impl Layout {
    /// Whether a step whose linearised ℓ₁ violation is `predicted` reduces
    /// the current `l1` (by more than 1e-6 relative, with a floor of 1e-9).
    pub fn reduces_violation(l1: f64, predicted: f64) -> bool {
        l1 - predicted > 1e-6 * l1.max(1e-3)
    }

    /// Largest multiplier of a row of g or h (QP multipliers z).
    pub fn max_constraint_multiplier(&self, z: &[f64]) -> f64 {
        z[..self.n_eq]
            .iter()
            .chain(&z[self.ineq_row..self.ineq_row + self.n_ineq])
            .fold(0.0_f64, |m, v| m.max(v.abs()))
    }

    /// `‖g + J d‖₁ + ‖(h + J d)⁺‖₁`: the violation the QP step predicts.
    pub fn linearised_violation(&self, c: &[f64], jac: &[f64], d: &[f64]) -> f64 {
        let mut lin = c.to_vec();
        for (idx, &(r, col)) in self.jac.iter().enumerate() {
            lin[r] += jac[idx] * d[col];
        }
        self.violation(&lin).0
    }

    /// `‖g‖₁ + ‖h⁺‖₁` and `max(‖g‖∞, ‖h⁺‖∞)`.
    pub fn violation(&self, c: &[f64]) -> (f64, f64) {
        let viol = |r: usize, v: f64| if r < self.n_eq { v.abs() } else { v.max(0.0) };
        c.iter().enumerate().fold((0.0, 0.0), |(s, m), (r, &v)| {
            (s + viol(r, v), f64::max(m, viol(r, v)))
        })
    }

    /// `max(‖∇φ + Aᵀz‖∞, max|zᵢ hᵢ|, max|z_b · slack_b|)` at the point:
    /// stationarity and complementarity (feasibility is checked separately).
    /// A fixed variable is a parameter (as IPOPT's default
    /// `fixed_variable_treatment = make_parameter` makes it): its bound's
    /// multiplier is free, so its stationarity holds by choosing it.
    pub fn kkt_residual(&self, x: &[f64], grad: &[f64], c: &[f64], jac: &[f64], z: &[f64]) -> f64 {
        let mut stat = grad.to_vec();
        for (idx, &(r, col)) in self.jac.iter().enumerate() {
            stat[col] += z[self.qp_row(r)] * jac[idx];
        }
        let mut comp: f64 = 0.0;
        for (i, bound) in self.bound_rows.iter().enumerate() {
            match *bound {
                BoundRow::Fixed(_) => stat[i] = 0.0,
                BoundRow::Range { upper, lower } => {
                    if let Some(r) = upper {
                        stat[i] += z[r];
                        comp = comp.max((z[r] * (self.ub[i] - x[i])).abs());
                    }
                    if let Some(r) = lower {
                        stat[i] -= z[r];
                        comp = comp.max((z[r] * (x[i] - self.lb[i])).abs());
                    }
                }
            }
        }
        for r in 0..self.n_ineq {
            comp = comp.max((z[self.ineq_row + r] * c[self.n_eq + r]).abs());
        }
        let stationarity = stat.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        stationarity.max(comp)
    }
}
