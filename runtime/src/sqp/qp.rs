//! The SQP's QP subproblems, solved by Clarabel with a fixed sparsity pattern.
//!
//! `min ½ dᵀPd + qᵀd` s.t. `A d + s = b`, `s ∈ {0}ᵐ⁰ × R₊ᵐ¹`. The patterns of
//! P (upper triangle) and A are fixed when the QP is built; each SQP
//! iteration only writes values, and the Clarabel solver is created once and
//! then updated in place (`presolve` off), so that its symbolic factorisation
//! is reused.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A sparse matrix pattern given as `(row, col)` entries (repeats allowed:
/// their values add up), with the map from entries to CSC slots.
#[derive(Clone, Debug)]
pub(super) struct Pattern {
    matrix: CscMatrix<f64>,
    slot: Vec<usize>,
}

impl Pattern {
    pub(super) fn new(rows: usize, cols: usize, entries: &[(usize, usize)]) -> Self {
        let mut order: Vec<usize> = (0..entries.len()).collect();
        order.sort_by_key(|&k| (entries[k].1, entries[k].0));
        let mut colptr = vec![0; cols + 1];
        let mut rowval = Vec::new();
        let mut slot = vec![0; entries.len()];
        let mut last = None;
        for &k in &order {
            let (r, c) = entries[k];
            assert!(
                r < rows && c < cols,
                "entry ({r}, {c}) outside {rows}×{cols}"
            );
            if last != Some((r, c)) {
                rowval.push(r);
                colptr[c + 1] += 1;
                last = Some((r, c));
            }
            slot[k] = rowval.len() - 1;
        }
        for c in 0..cols {
            colptr[c + 1] += colptr[c];
        }
        let nnz = rowval.len();
        let matrix = CscMatrix::new(rows, cols, colptr, rowval, vec![0.0; nnz]);
        Pattern { matrix, slot }
    }

    /// The matrix (CSC, rows sorted within each column, no repeats).
    pub(super) fn matrix(&self) -> &CscMatrix<f64> {
        &self.matrix
    }

    /// Writes entry values (in entry order) into the matrix.
    pub(super) fn set(&mut self, values: &[f64]) {
        assert_eq!(values.len(), self.slot.len(), "one value per pattern entry");
        self.matrix.nzval.fill(0.0);
        for (&s, &v) in self.slot.iter().zip(values) {
            self.matrix.nzval[s] += v;
        }
    }
}

/// Outcome of one QP solve.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum QpStatus {
    /// Solved (possibly to reduced accuracy).
    Solved,
    /// The constraints are inconsistent.
    Infeasible,
    /// The QP is unbounded below.
    Unbounded,
    /// Clarabel stopped without a solution, with this status (`None`: the
    /// problem data were refused).
    Failed(Option<SolverStatus>),
}

/// A QP of fixed structure.
pub struct Qp {
    p: Pattern,
    a: Pattern,
    q: Vec<f64>,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
    settings: DefaultSettings<f64>,
    solver: Option<DefaultSolver<f64>>,
    /// Primal solution d of the last solve.
    pub x: Vec<f64>,
    /// Dual solution z of the last solve (one per row of A).
    pub z: Vec<f64>,
    /// Slacks `s = b − A d` of the last solve.
    pub s: Vec<f64>,
    /// Interior-point iterations of the last solve.
    pub iterations: u32,
}

impl Qp {
    /// A QP with `n` variables, `m_zero` equality rows followed by `m_nonneg`
    /// inequality rows, P entries (upper triangle, `row ≤ col`) and A entries.
    pub fn new(
        n: usize,
        m_zero: usize,
        m_nonneg: usize,
        p_entries: &[(usize, usize)],
        a_entries: &[(usize, usize)],
    ) -> Self {
        assert!(
            p_entries.iter().all(|(r, c)| r <= c),
            "P entries must be in the upper triangle"
        );
        let m = m_zero + m_nonneg;
        let settings = DefaultSettingsBuilder::default()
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
            .build()
            .expect("valid Clarabel settings");
        Qp {
            p: Pattern::new(n, n, p_entries),
            a: Pattern::new(m, n, a_entries),
            q: vec![0.0; n],
            b: vec![0.0; m],
            cones: vec![
                SupportedConeT::ZeroConeT(m_zero),
                SupportedConeT::NonnegativeConeT(m_nonneg),
            ],
            settings,
            solver: None,
            x: vec![0.0; n],
            z: vec![0.0; m],
            s: vec![0.0; m],
            iterations: 0,
        }
    }

    /// Solves with the given values (entry order of the patterns).
    pub fn solve(&mut self, p: &[f64], q: &[f64], a: &[f64], b: &[f64]) -> QpStatus {
        self.p.set(p);
        self.a.set(a);
        self.q.copy_from_slice(q);
        self.b.copy_from_slice(b);
        let solver = match &mut self.solver {
            Some(s) => {
                let updated = s
                    .update_P(&self.p.matrix.nzval)
                    .and_then(|()| s.update_A(&self.a.matrix.nzval))
                    .and_then(|()| s.update_q(&self.q))
                    .and_then(|()| s.update_b(&self.b));
                if updated.is_err() {
                    return QpStatus::Failed(None);
                }
                s
            }
            None => {
                let created = DefaultSolver::new(
                    &self.p.matrix,
                    &self.q,
                    &self.a.matrix,
                    &self.b,
                    &self.cones,
                    self.settings.clone(),
                );
                match created {
                    Ok(s) => self.solver.insert(s),
                    Err(_) => return QpStatus::Failed(None),
                }
            }
        };
        solver.solve();
        let sol = &solver.solution;
        self.iterations = sol.iterations;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => {
                self.x.copy_from_slice(&sol.x);
                self.z.copy_from_slice(&sol.z);
                self.s.copy_from_slice(&sol.s);
                QpStatus::Solved
            }
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                QpStatus::Unbounded
            }
            other => QpStatus::Failed(Some(other)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `min ½(3x² + 2y²) − x − 4y` s.t. `x + y = 1`, `x ≥ 0.5`: on the line
    /// y = 1 − x the objective's derivative is 5x + 1, zero at x = −0.2 < 0.5,
    /// so the optimum is x = 0.5, y = 0.5.
    #[test]
    fn solves_a_small_qp_and_reuses_its_pattern() {
        let mut qp = Qp::new(2, 1, 1, &[(0, 0), (1, 1)], &[(0, 0), (0, 1), (1, 0)]);
        assert_eq!(
            qp.solve(&[3.0, 2.0], &[-1.0, -4.0], &[1.0, 1.0, -1.0], &[1.0, -0.5]),
            QpStatus::Solved
        );
        assert!(
            (qp.x[0] - 0.5).abs() < 1e-7 && (qp.x[1] - 0.5).abs() < 1e-7,
            "{:?}",
            qp.x
        );
        // Same structure, new values: x + y = 2 → derivative 5x − 1, zero at
        // x = 0.2 < 0.5, so x = 0.5, y = 1.5.
        assert_eq!(
            qp.solve(&[3.0, 2.0], &[-1.0, -4.0], &[1.0, 1.0, -1.0], &[2.0, -0.5]),
            QpStatus::Solved
        );
        assert!(
            (qp.x[0] - 0.5).abs() < 1e-7 && (qp.x[1] - 1.5).abs() < 1e-7,
            "{:?}",
            qp.x
        );
        // Inconsistent: x + y = 1, x ≥ 2, y ≥ 0.
        let mut bad = Qp::new(
            2,
            1,
            2,
            &[(0, 0), (1, 1)],
            &[(0, 0), (0, 1), (1, 0), (2, 1)],
        );
        let status = bad.solve(
            &[1.0, 1.0],
            &[0.0, 0.0],
            &[1.0, 1.0, -1.0, -1.0],
            &[1.0, -2.0, 0.0],
        );
        assert_eq!(status, QpStatus::Infeasible);
    }
}
