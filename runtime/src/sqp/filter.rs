//! The filter of a line-search filter method (Wächter & Biegler 2005, the
//! globalisation of IPOPT), here for SQP steps.
//!
//! A trial point is judged by the pair (θ, φ): constraint violation
//! `θ = ‖g‖₁ + ‖h⁺‖₁` and objective φ. It must not be dominated by any pair
//! in the filter, and must improve on the current iterate: by Armijo on φ
//! when the step is a descent step that promises more decrease of φ than
//! θ is large (the "switching condition", an f-type step), otherwise by a
//! fraction of θ in θ or in φ (an h-type step, after which the filter grows).
//! Unlike a penalty merit function, this takes steps along a curved valley
//! that raise θ a little while they lower φ; the next steps restore θ.

/// Margins and exponents (IPOPT's defaults).
pub(super) const GAMMA_THETA: f64 = 1e-5;
const GAMMA_PHI: f64 = 1e-8;
const SWITCH_DELTA: f64 = 1.0;
const S_THETA: f64 = 1.1;
const S_PHI: f64 = 2.3;
const ARMIJO: f64 = 1e-8;

/// Which test a step passed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepKind {
    /// Armijo decrease of φ (the filter stays).
    Objective,
    /// Sufficient decrease of θ or φ (the filter grows).
    Feasibility,
}

/// The filter: forbidden corners `{θ ≥ θⱼ, φ ≥ φⱼ}`.
#[derive(Clone, Debug, PartialEq)]
pub struct Filter {
    entries: Vec<(f64, f64)>,
    theta_max: f64,
    theta_min: f64,
}

impl Filter {
    /// The filter for a solve starting with violation θ₀: it refuses
    /// θ ≥ 10⁴ max(1, θ₀) and asks for Armijo only below 10⁻⁴ max(1, θ₀).
    pub fn new(theta0: f64) -> Self {
        let scale = theta0.max(1.0);
        Filter {
            entries: Vec::new(),
            theta_max: 1e4 * scale,
            theta_min: 1e-4 * scale,
        }
    }

    /// Whether the trial `(φ, θ)`, at step length α along a step with
    /// `∇φᵀd = slope` from the iterate `(φ₀, θ₀)`, is acceptable, and how.
    pub fn accepts(
        &self,
        (phi0, theta0): (f64, f64),
        slope: f64,
        alpha: f64,
        (phi, theta): (f64, f64),
    ) -> Option<StepKind> {
        if !self.admits((phi, theta)) {
            return None;
        }
        let switching =
            slope < 0.0 && alpha * (-slope).powf(S_PHI) > SWITCH_DELTA * theta0.powf(S_THETA);
        if switching && theta0 <= self.theta_min {
            return (phi <= phi0 + ARMIJO * alpha * slope).then_some(StepKind::Objective);
        }
        let better = theta <= (1.0 - GAMMA_THETA) * theta0 || phi <= phi0 - GAMMA_PHI * theta0;
        better.then_some(StepKind::Feasibility)
    }

    /// Whether `(φ, θ)` is finite, below θ_max and not in a forbidden corner
    /// (the entries already carry the margins, see [`Filter::augment`]).
    pub fn admits(&self, (phi, theta): (f64, f64)) -> bool {
        phi.is_finite()
            && theta.is_finite()
            && theta < self.theta_max
            && !self.entries.iter().any(|&(t, p)| theta >= t && phi >= p)
    }

    /// Adds the iterate's corner after an h-type step.
    pub fn augment(&mut self, (phi0, theta0): (f64, f64)) {
        let corner = ((1.0 - GAMMA_THETA) * theta0, phi0 - GAMMA_PHI * theta0);
        self.entries
            .retain(|&(t, p)| !(t >= corner.0 && p >= corner.1));
        self.entries.push(corner);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_refused_and_progress_is_taken() {
        let mut f = Filter::new(1.0);
        let here = (1.0, 0.5);
        // Less violation at a higher objective: an h-type step.
        assert_eq!(
            f.accepts(here, 1.0, 1.0, (1.2, 0.1)),
            Some(StepKind::Feasibility)
        );
        // Worse in both: refused.
        assert_eq!(f.accepts(here, 1.0, 1.0, (1.2, 0.6)), None);
        f.augment(here);
        // Now a point worse than the corner in both is dominated, even from
        // a better iterate.
        assert_eq!(f.accepts((0.0, 0.0), -1.0, 1.0, (1.1, 0.6)), None);
        // Near feasibility a descent step needs Armijo on φ.
        let feasible = (1.0, 0.0);
        assert_eq!(
            f.accepts(feasible, -1.0, 1.0, (0.5, 1e-6)),
            Some(StepKind::Objective)
        );
        assert_eq!(f.accepts(feasible, -1.0, 1.0, (1.0, 0.0)), None);
        // Too much violation is never taken.
        assert_eq!(f.accepts(here, 1.0, 1.0, (-1e9, 2e4)), None);
    }
}
