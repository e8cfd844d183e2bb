//! The SQP's QP subproblems, solved by Clarabel on the rows that can
//! matter.
//!
//! `min ½ dᵀPd + qᵀd` s.t. `A d + s = b`, `s ∈ {0}ᵐ⁰ × R₊ᵐ¹`. Most inequality
//! rows of a transcription with every path constraint at every RK4 step are
//! far from active, and each one costs Clarabel a row of its KKT system at
//! every interior-point iteration. So the QP is solved on the equalities and
//! the inequalities near active, those whose slack at d = 0 a step like the
//! last one could close: `bᵢ ≤ 2 Σₖ |aᵢₖ| max(|d̄ₖ|, d_min)`, d̄ the last
//! step (rows of one shooting interval see only its variables, so an
//! interval that barely moved keeps only its nearly active rows). The
//! dropped rows are checked at its solution, and any it violates join the
//! kept ones for another solve. The QP is convex, so a solution of the
//! reduced QP that satisfies every dropped row solves the full one (its
//! feasible set is contained in the reduced QP's), with zero multipliers on
//! the dropped rows; a reduced QP that is infeasible says the full one is.
//! Clarabel's patterns are fixed per set of kept rows ([`FixedQp`]), and the
//! set is kept while it still covers the rows near active and is not much
//! larger, so the symbolic factorisation is reused across SQP iterations.
//! Every reduced QP is solved on the scaling of the first full QP
//! ([`Scaling`]).

mod fixed;
mod pattern;
mod scaling;

use clarabel::solver::SolverStatus;
use fixed::FixedQp;
pub(super) use pattern::Pattern;
use scaling::Scaling;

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

/// The near-active test's multiple of the last step …
const REACH_PER_STEP: f64 = 2.0;
/// … whose components count as at least d_min = this …
const MIN_STEP: f64 = 1e-3;
/// … and as this before the first solve.
const FIRST_STEP: f64 = 0.1;
/// The kept rows are rebuilt when they exceed twice the near-active ones
/// plus this.
const SPARE_ROWS: usize = 32;

/// The reduced QP on the kept rows.
struct Reduced {
    qp: FixedQp,
    /// The full A row of each reduced row (the equalities, then the kept
    /// inequalities, ascending).
    rows: Vec<usize>,
    /// The full A entry of each reduced entry.
    entries: Vec<usize>,
}

/// A QP of fixed structure, solved on its near-active rows.
pub struct Qp {
    n: usize,
    m_zero: usize,
    p_entries: Vec<(usize, usize)>,
    a_entries: Vec<(usize, usize)>,
    /// The A entries of each row.
    row_entries: Vec<Vec<usize>>,
    reduced: Option<Reduced>,
    /// The full patterns, to compute the scaling on the first QP.
    full: (Pattern, Pattern),
    scaling: Option<Scaling>,
    /// The last step (a guess before the first).
    last_step: Vec<f64>,
    /// Primal solution d of the last solve.
    pub x: Vec<f64>,
    /// Dual solution z of the last solve (one per row of A).
    pub z: Vec<f64>,
    /// Slacks `s = b − A d` of the last solve.
    pub s: Vec<f64>,
    /// Interior-point iterations of the last solve (over its rounds).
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
        let mut row_entries = vec![Vec::new(); m];
        for (k, &(r, c)) in a_entries.iter().enumerate() {
            assert!(r < m && c < n, "A entry ({r}, {c}) outside {m}×{n}");
            row_entries[r].push(k);
        }
        Qp {
            n,
            m_zero,
            p_entries: p_entries.to_vec(),
            a_entries: a_entries.to_vec(),
            row_entries,
            reduced: None,
            full: (Pattern::new(n, n, p_entries), Pattern::new(m, n, a_entries)),
            scaling: None,
            last_step: vec![FIRST_STEP; n],
            x: vec![0.0; n],
            z: vec![0.0; m],
            s: vec![0.0; m],
            iterations: 0,
        }
    }

    /// Solves with the given values (entry order of the patterns).
    pub fn solve(&mut self, p: &[f64], q: &[f64], a: &[f64], b: &[f64]) -> QpStatus {
        assert_eq!(b.len(), self.row_entries.len(), "one b per row");
        if self.scaling.is_none() {
            let (fp, fa) = &mut self.full;
            fp.set(p.iter().copied());
            fa.set(a.iter().copied());
            self.scaling = Some(Scaling::ruiz(fp, fa, q));
        }
        let near = self.near_active(a, b);
        let covered = self.reduced.as_ref().is_some_and(|r| {
            let kept = &r.rows[self.m_zero..];
            kept.len() <= 2 * near.len() + SPARE_ROWS
                && near.iter().all(|i| kept.binary_search(i).is_ok())
        });
        if !covered {
            self.rebuild(near);
        }
        self.iterations = 0;
        loop {
            let outcome = self.solve_reduced(p, q, a, b);
            let full = self.kept().len() == self.row_entries.len() - self.m_zero;
            match outcome {
                Ok(()) => {}
                Err(QpStatus::Infeasible) => return QpStatus::Infeasible,
                // Dropped rows may bound what the reduced QP cannot.
                Err(_) if !full => {
                    self.rebuild((self.m_zero..self.row_entries.len()).collect());
                    continue;
                }
                Err(status) => return status,
            }
            let violated: Vec<usize> = (self.m_zero..self.row_entries.len())
                .filter(|&i| self.s[i] < 0.0 && self.kept().binary_search(&i).is_err())
                .collect();
            if violated.is_empty() {
                self.last_step.copy_from_slice(&self.x);
                return QpStatus::Solved;
            }
            let mut rows = self.kept().to_vec();
            rows.extend(violated);
            rows.sort_unstable();
            self.rebuild(rows);
        }
    }

    /// The inequality rows near active: `bᵢ ≤ 2 Σₖ |aᵢₖ| max(|d̄ₖ|, d_min)`
    /// with d̄ the last step.
    fn near_active(&self, a: &[f64], b: &[f64]) -> Vec<usize> {
        (self.m_zero..b.len())
            .filter(|&i| {
                let reach: f64 = self.row_entries[i]
                    .iter()
                    .map(|&k| a[k].abs() * self.last_step[self.a_entries[k].1].abs().max(MIN_STEP))
                    .sum();
                b[i] <= REACH_PER_STEP * reach
            })
            .collect()
    }

    /// The inequality rows of the reduced QP.
    fn kept(&self) -> &[usize] {
        self.reduced
            .as_ref()
            .map_or(&[], |r| &r.rows[self.m_zero..])
    }

    /// A reduced QP on the equalities and the inequality rows `kept`
    /// (ascending).
    fn rebuild(&mut self, kept: Vec<usize>) {
        let mut rows: Vec<usize> = (0..self.m_zero).collect();
        rows.extend(kept);
        let (mut entries, mut reduced_entries) = (Vec::new(), Vec::new());
        for (r, &row) in rows.iter().enumerate() {
            for &k in &self.row_entries[row] {
                entries.push(k);
                reduced_entries.push((r, self.a_entries[k].1));
            }
        }
        let m_nonneg = rows.len() - self.m_zero;
        let qp = FixedQp::new(
            self.n,
            self.m_zero,
            m_nonneg,
            &self.p_entries,
            &reduced_entries,
        );
        self.reduced = Some(Reduced { qp, rows, entries });
    }

    /// Solves the reduced QP on the scaled data and spreads its solution
    /// over the full rows: the dropped rows get z = 0 and their slack
    /// `bᵢ − aᵢᵀd`.
    fn solve_reduced(
        &mut self,
        p: &[f64],
        q: &[f64],
        a: &[f64],
        b: &[f64],
    ) -> Result<(), QpStatus> {
        let reduced = self
            .reduced
            .as_mut()
            .expect("a reduced QP is built before solving");
        let Scaling { d, e, c } = self.scaling.as_ref().expect("scaled on the first solve");
        let (p_entries, a_entries) = (&self.p_entries, &self.a_entries);
        let sp = p_entries
            .iter()
            .zip(p)
            .map(|(&(i, j), v)| c * d[i] * d[j] * v);
        let sq: Vec<f64> = q.iter().zip(d).map(|(v, d)| c * d * v).collect();
        let sa = reduced.entries.iter().map(|&k| {
            let (i, j) = a_entries[k];
            e[i] * a[k] * d[j]
        });
        let sb: Vec<f64> = reduced.rows.iter().map(|&r| e[r] * b[r]).collect();
        let sol = reduced.qp.solve(sp, &sq, sa, &sb)?;
        self.iterations += sol.iterations;
        for (x, (xs, d)) in self.x.iter_mut().zip(sol.x.iter().zip(d)) {
            *x = d * xs;
        }
        self.z.fill(0.0);
        for (i, &row) in reduced.rows.iter().enumerate() {
            self.z[row] = e[row] * sol.z[i] / c;
            self.s[row] = sol.s[i] / e[row];
        }
        let mut kept = reduced.rows[self.m_zero..].iter().peekable();
        for row in self.m_zero..b.len() {
            if kept.next_if_eq(&&row).is_some() {
                continue;
            }
            let ad: f64 = self.row_entries[row]
                .iter()
                .map(|&k| a[k] * self.x[a_entries[k].1])
                .sum();
            self.s[row] = b[row] - ad;
        }
        Ok(())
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

    /// The screened QP against Clarabel on every row, on random strictly
    /// convex QPs with one equality (through d = 0) and 300 inequalities whose
    /// slacks at d = 0 span 1e-3…10, and linear terms from small (few rows reached,
    /// the step below the first reach) to large (steps far beyond it, so
    /// the rounds must add the rows the reduced solutions violate).
    #[test]
    fn screening_rows_gives_the_full_qp_solution() {
        use rand::{RngExt, SeedableRng};
        let (n, m) = (6, 300);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let p_entries: Vec<(usize, usize)> = (0..n).map(|i| (i, i)).collect();
        let mut a_entries: Vec<(usize, usize)> = (0..n).map(|c| (0, c)).collect();
        for r in 1..=m {
            for c in 0..n {
                if rng.random_bool(0.5) {
                    a_entries.push((r, c));
                }
            }
        }
        for scale in [1e-2, 1.0, 30.0] {
            let p: Vec<f64> = (0..n).map(|_| rng.random_range(0.5..2.0)).collect();
            let q: Vec<f64> = (0..n)
                .map(|_| scale * rng.random_range(-1.0..1.0))
                .collect();
            let a: Vec<f64> = a_entries
                .iter()
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let mut b: Vec<f64> = vec![0.0];
            b.extend((0..m).map(|_| 10f64.powf(rng.random_range(-3.0..1.0))));
            let mut full = FixedQp::new(n, 1, m, &p_entries, &a_entries);
            let want = full
                .solve(p.iter().copied(), &q, a.iter().copied(), &b)
                .expect("the full QP solves");
            let (want_x, want_z) = (want.x.clone(), want.z.clone());
            let mut screened = Qp::new(n, 1, m, &p_entries, &a_entries);
            assert_eq!(screened.solve(&p, &q, &a, &b), QpStatus::Solved);
            let kept = screened.kept().len();
            assert!(kept < m, "scale {scale}: every row kept");
            for (i, (x, w)) in screened.x.iter().zip(&want_x).enumerate() {
                assert!(
                    (x - w).abs() < 1e-7,
                    "scale {scale}: d[{i}] {x} against {w}"
                );
            }
            for (i, (z, w)) in screened.z.iter().zip(&want_z).enumerate() {
                assert!(
                    (z - w).abs() < 1e-6,
                    "scale {scale}: z[{i}] {z} against {w}"
                );
            }
            let active = want_z.iter().filter(|&&z| z > 1e-6).count();
            eprintln!("scale {scale}: {active} active rows, {kept} kept");
        }
    }
}
