//! One Clarabel QP of fixed structure: the patterns of P (upper triangle)
//! and A are fixed when it is built; each solve only writes values, and the
//! Clarabel solver is created once and then updated in place (`presolve`
//! off), so that its symbolic factorisation is reused.

use super::QpStatus;
use super::pattern::Pattern;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolution, DefaultSolver, IPSolver,
    SolverStatus, SupportedConeT,
};

/// `min ½ dᵀPd + qᵀd` s.t. `A d + s = b`, `s ∈ {0}ᵐ⁰ × R₊ᵐ¹`, of fixed
/// patterns.
pub(super) struct FixedQp {
    p: Pattern,
    a: Pattern,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    solver: Option<DefaultSolver<f64>>,
}

impl FixedQp {
    /// A QP with `n` variables, `m_zero` equality rows followed by `m_nonneg`
    /// inequality rows, P entries (upper triangle) and A entries.
    pub(super) fn new(
        n: usize,
        m_zero: usize,
        m_nonneg: usize,
        p_entries: &[(usize, usize)],
        a_entries: &[(usize, usize)],
    ) -> Self {
        FixedQp {
            p: Pattern::new(n, n, p_entries),
            a: Pattern::new(m_zero + m_nonneg, n, a_entries),
            q: vec![0.0; n],
            b: vec![0.0; m_zero + m_nonneg],
            cones: vec![
                SupportedConeT::ZeroConeT(m_zero),
                SupportedConeT::NonnegativeConeT(m_nonneg),
            ],
            solver: None,
        }
    }

    /// Solves with the given values (entry order of the patterns); the
    /// solution, if Clarabel ran.
    pub(super) fn solve(
        &mut self,
        p: impl ExactSizeIterator<Item = f64>,
        q: &[f64],
        a: impl ExactSizeIterator<Item = f64>,
        b: &[f64],
    ) -> Result<&DefaultSolution<f64>, QpStatus> {
        self.p.set(p);
        self.a.set(a);
        self.q.copy_from_slice(q);
        self.b.copy_from_slice(b);
        if let Some(s) = &mut self.solver {
            let updated = s
                .update_P(&self.p.matrix().nzval)
                .and_then(|()| s.update_A(&self.a.matrix().nzval))
                .and_then(|()| s.update_q(&self.q))
                .and_then(|()| s.update_b(&self.b));
            if updated.is_err() {
                return Err(QpStatus::Failed(None));
            }
        } else {
            let created = DefaultSolver::new(
                self.p.matrix(),
                &self.q,
                self.a.matrix(),
                &self.b,
                &self.cones,
                settings(),
            );
            self.solver = Some(created.map_err(|_| QpStatus::Failed(None))?);
        }
        let solver = self.solver.as_mut().expect("created above");
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => Ok(sol),
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                Err(QpStatus::Infeasible)
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                Err(QpStatus::Unbounded)
            }
            other => Err(QpStatus::Failed(Some(other))),
        }
    }
}

/// Clarabel's settings for the SQP's QPs.
fn settings() -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .presolve_enable(false)
        .max_iter(200)
        // Tighter than Clarabel's defaults: the SQP's KKT test (1e-6)
        // reads the QP's multipliers, and its feasibility test (1e-9) the
        // steps' linearised residuals, so both must be accurate below
        // those; 1e-9 would move T* too close to the feasibility
        // tolerance, and tighter ones only cost time (bench/README.md).
        .tol_gap_abs(1e-10)
        .tol_gap_rel(1e-10)
        .tol_feas(1e-10)
        .tol_ktratio(1e-9)
        // No iterative refinement: each interior-point step corrects the
        // residuals anyway, so it costs time and changes no iterate
        // (bench/README.md).
        .iterative_refinement_enable(false)
        // One thread: faer's parallel LDLᵀ (Clarabel's default, 0 =
        // every core) spins in rayon's scheduler on these small KKT
        // systems; deterministic, and the caller can parallelise whole
        // solves instead.
        .max_threads(1)
        // The caller scales the data (`scaling.rs`).
        .equilibrate_enable(false)
        .build()
        .expect("valid Clarabel settings")
}
