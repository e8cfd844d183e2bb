//! The QP layout of an NLP: which QP row holds which constraint or bound,
//! the sparsity patterns of P and A, and the maps to Lagrangian elements.
//! The measures of an iterate and a step (violation, KKT residual) are in
//! [`measures`], the algebra of the active-row term of the convexification
//! in [`active_rows`].
//!
//! QP rows: equalities g, then fixed variables (Clarabel's zero cone), then
//! inequalities h, then a row per finite bound of the other variables; in
//! elastic mode also the sign rows of the elastic variables.

mod active_rows;
mod measures;

use super::qp::Qp;
use crate::nlp::{Element, Nlp};

/// Where a variable's bound rows sit in the QP.
#[derive(Clone, Copy, Debug)]
enum BoundRow {
    Fixed(usize),
    Range {
        upper: Option<usize>,
        lower: Option<usize>,
    },
}

impl BoundRow {
    /// The QP rows with their coefficient `±1` of the variable.
    fn rows(self) -> impl Iterator<Item = (usize, f64)> {
        let (upper, lower) = match self {
            BoundRow::Fixed(r) => (Some(r), None),
            BoundRow::Range { upper, lower } => (upper, lower),
        };
        let upper = upper.map(|r| (r, 1.0));
        upper.into_iter().chain(lower.map(|r| (r, -1.0)))
    }
}

/// The QP layout of an NLP: rows of A, entries of P, element maps.
pub(super) struct Layout {
    pub n: usize,
    pub n_eq: usize,
    pub n_ineq: usize,
    pub lb: Vec<f64>,
    pub ub: Vec<f64>,
    pub jac: Vec<(usize, usize)>,
    bound_rows: Vec<BoundRow>,
    /// First QP row of the inequalities.
    ineq_row: usize,
    /// Zero-cone rows (equalities, fixed variables).
    pub n_rows_zero: usize,
    /// Rows without the elastic sign rows.
    pub n_rows: usize,
    pub elements: Vec<Element>,
    /// For each Jacobian entry: (element, position of its column in the element).
    entry_element: Vec<Option<(usize, usize)>>,
    /// P entries: element blocks (upper triangles), then each position
    /// `(cₐ, c_b)` of a pair of columns of a Jacobian row, once (for the
    /// active-row term of [`convexify`](super::convexify)), then the
    /// diagonal from `diagonal`.
    pub p_entries: Vec<(usize, usize)>,
    /// Per constraint row: its Jacobian entries by ascending column, and
    /// the index of its column set in `pair_slots`.
    row_entries: Vec<Vec<usize>>,
    row_class: Vec<usize>,
    /// Per distinct column set of a row, the P entry of each pair of its
    /// columns `(k, l)`, `k ≤ l`, in row-major order. Rows of one shooting
    /// interval share a column set, so this grows with the intervals, where one
    /// entry per row and pair would grow with rows × entries² (long rows of
    /// the robust OCP, each after every RK4 step).
    pair_slots: Vec<Vec<usize>>,
    diagonal: usize,
    /// The P entries in a row or column of a fixed variable (`lb = ub`).
    fixed_entries: Vec<usize>,
}

impl Layout {
    pub fn new(nlp: &impl Nlp) -> Layout {
        let (n, n_eq, n_ineq) = (nlp.n_vars(), nlp.n_eq(), nlp.n_ineq());
        let (mut lb, mut ub) = (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]);
        nlp.bounds(&mut lb, &mut ub);
        let fixed: Vec<usize> = (0..n).filter(|&i| lb[i] == ub[i]).collect();
        let n_rows_zero = n_eq + fixed.len();
        let ineq_row = n_rows_zero;
        let mut row = ineq_row + n_ineq;
        let mut bound_rows = Vec::with_capacity(n);
        let mut fixed_row = n_eq;
        for i in 0..n {
            if lb[i] == ub[i] {
                bound_rows.push(BoundRow::Fixed(fixed_row));
                fixed_row += 1;
                continue;
            }
            let mut next = |finite: bool| {
                finite.then(|| {
                    row += 1;
                    row - 1
                })
            };
            let upper = next(ub[i].is_finite());
            let lower = next(lb[i].is_finite());
            bound_rows.push(BoundRow::Range { upper, lower });
        }
        let elements = nlp.elements();
        let jac = nlp.jacobian_structure();
        let mut element_of_row = vec![None; n_eq + n_ineq];
        for (e, el) in elements.iter().enumerate() {
            for &c in &el.constraints {
                assert!(
                    element_of_row[c].is_none(),
                    "constraint {c} is in two elements"
                );
                element_of_row[c] = Some(e);
            }
        }
        let entry_element = jac
            .iter()
            .map(|&(r, c)| {
                let e = element_of_row[r]?;
                elements[e].vars.binary_search(&c).ok().map(|k| (e, k))
            })
            .collect();
        let mut p_entries = Vec::new();
        for el in &elements {
            for (a, &i) in el.vars.iter().enumerate() {
                for &j in &el.vars[a..] {
                    p_entries.push((i.min(j), i.max(j)));
                }
            }
        }
        let mut row_entries = vec![Vec::new(); n_eq + n_ineq];
        for (idx, &(r, _)) in jac.iter().enumerate() {
            row_entries[r].push(idx);
        }
        let mut classes: std::collections::HashMap<Vec<usize>, usize> = Default::default();
        let mut slot_of: std::collections::HashMap<(usize, usize), usize> = Default::default();
        let (mut row_class, mut pair_slots) = (Vec::with_capacity(n_eq + n_ineq), Vec::new());
        for (r, entries) in row_entries.iter_mut().enumerate() {
            entries.sort_by_key(|&e| jac[e].1);
            let cols: Vec<usize> = entries.iter().map(|&e| jac[e].1).collect();
            assert!(
                cols.windows(2).all(|w| w[0] < w[1]),
                "repeated Jacobian entry in row {r}"
            );
            if let Some(&class) = classes.get(&cols) {
                row_class.push(class);
                continue;
            }
            let mut slots = Vec::with_capacity(cols.len() * (cols.len() + 1) / 2);
            for (k, &ca) in cols.iter().enumerate() {
                for &cb in &cols[k..] {
                    let slot = *slot_of.entry((ca, cb)).or_insert_with(|| {
                        p_entries.push((ca, cb));
                        p_entries.len() - 1
                    });
                    slots.push(slot);
                }
            }
            pair_slots.push(slots);
            classes.insert(cols, pair_slots.len() - 1);
            row_class.push(pair_slots.len() - 1);
        }
        let diagonal = p_entries.len();
        p_entries.extend((0..n).map(|i| (i, i)));
        let is_fixed = |i: usize| lb[i] == ub[i];
        let fixed_entries = (p_entries.iter().enumerate())
            .filter(|(_, (i, j))| is_fixed(*i) || is_fixed(*j))
            .map(|(k, _)| k)
            .collect();
        Layout {
            n,
            n_eq,
            n_ineq,
            lb,
            ub,
            jac,
            bound_rows,
            ineq_row,
            n_rows_zero,
            n_rows: row,
            elements,
            entry_element,
            p_entries,
            row_entries,
            row_class,
            pair_slots,
            diagonal,
            fixed_entries,
        }
    }

    /// Replaces the rows and columns of the fixed variables in the P values
    /// `values` (entry order) by those of `diagonal · I`. Every QP fixes
    /// their steps at 0 (the iterates start clamped into the bounds), so
    /// the QP's solution does not change; but the exact Hessian's curvature
    /// there (e.g. of `√(kᵀQk)` at the robust OCP's `Q(0) = εI`) no longer
    /// decides whether P is positive definite.
    pub fn release_fixed(&self, values: &mut [f64], diagonal: f64) {
        for &k in &self.fixed_entries {
            let (i, j) = self.p_entries[k];
            let on_diagonal = i == j && k >= self.diagonal;
            values[k] = if on_diagonal { diagonal } else { 0.0 };
        }
    }

    /// P values (entry order) from the element blocks (row-major, dense
    /// over each element's variables), the active-row pairs at 0 and the
    /// diagonal at `regularization`.
    pub fn assemble<'b>(
        &self,
        block: impl Fn(usize) -> &'b [f64],
        regularization: f64,
        out: &mut Vec<f64>,
    ) {
        out.clear();
        for (e, el) in self.elements.iter().enumerate() {
            let (k, m) = (el.vars.len(), block(e));
            for a in 0..k {
                out.extend_from_slice(&m[a * k + a..(a + 1) * k]);
            }
        }
        out.resize(self.diagonal, 0.0);
        out.extend(std::iter::repeat_n(regularization, self.n));
    }

    /// The P entries of the diagonal, `(i, i)` for every variable i in order
    /// (where [`Layout::assemble`] writes the regularization).
    pub fn diagonal_entries(&self) -> std::ops::Range<usize> {
        self.diagonal..self.diagonal + self.n
    }

    /// Number of elastic variables: `p, m ≥ 0` per equality, `t ≥ 0` per inequality.
    pub fn n_elastic(&self) -> usize {
        2 * self.n_eq + self.n_ineq
    }

    /// A entries: the Jacobian (its rows moved to their QP rows), ±1 for
    /// bounds; in elastic mode also `−p + m` on equality rows, `−t` on
    /// inequality rows and `−(p, m, t) ≤ 0` rows after the bounds.
    pub fn a_entries(&self, elastic: bool) -> Vec<(usize, usize)> {
        let mut a: Vec<(usize, usize)> =
            self.jac.iter().map(|&(r, c)| (self.qp_row(r), c)).collect();
        for (i, b) in self.bound_rows.iter().enumerate() {
            match *b {
                BoundRow::Fixed(r) => a.push((r, i)),
                BoundRow::Range { upper, lower } => {
                    a.extend(upper.map(|r| (r, i)));
                    a.extend(lower.map(|r| (r, i)));
                }
            }
        }
        if elastic {
            let n = self.n;
            for r in 0..self.n_eq {
                a.push((r, n + r));
                a.push((r, n + self.n_eq + r));
            }
            for r in 0..self.n_ineq {
                a.push((self.ineq_row + r, n + 2 * self.n_eq + r));
            }
            for k in 0..self.n_elastic() {
                a.push((self.n_rows + k, n + k));
            }
        }
        a
    }

    /// The QP of this layout: the variables d, then in elastic mode
    /// `(p, m, t) ≥ 0` with a diagonal P block (see [`Layout::a_entries`]).
    pub fn qp(&self, elastic: bool) -> Qp {
        let (n, n_el) = (self.n, if elastic { self.n_elastic() } else { 0 });
        let mut p_entries = self.p_entries.clone();
        p_entries.extend((n..n + n_el).map(|i| (i, i)));
        Qp::new(
            n + n_el,
            self.n_rows_zero,
            self.n_rows - self.n_rows_zero + n_el,
            &p_entries,
            &self.a_entries(elastic),
        )
    }

    /// The QP row of constraint `constraint` (in `(g, h)` order).
    pub fn qp_row(&self, constraint: usize) -> usize {
        if constraint < self.n_eq {
            constraint
        } else {
            self.ineq_row + constraint - self.n_eq
        }
    }

    /// The multipliers of `(g, h)` among the QP multipliers z.
    pub fn constraint_multipliers(&self, z: &[f64]) -> Vec<f64> {
        (0..self.n_eq + self.n_ineq)
            .map(|r| z[self.qp_row(r)])
            .collect()
    }

    /// A values and b for the QP at x with constraint values c and Jacobian j
    /// (in `a_entries(elastic)` order).
    pub fn a_and_b(
        &self,
        x: &[f64],
        c: &[f64],
        j: &[f64],
        elastic: bool,
        a: &mut Vec<f64>,
        b: &mut Vec<f64>,
    ) {
        a.clear();
        a.extend_from_slice(j);
        b.clear();
        b.resize(
            self.n_rows + if elastic { self.n_elastic() } else { 0 },
            0.0,
        );
        for (r, &cv) in c.iter().enumerate() {
            b[self.qp_row(r)] = -cv;
        }
        for (i, bound) in self.bound_rows.iter().enumerate() {
            match *bound {
                BoundRow::Fixed(r) => {
                    a.push(1.0);
                    b[r] = self.lb[i] - x[i];
                }
                BoundRow::Range { upper, lower } => {
                    if let Some(r) = upper {
                        a.push(1.0);
                        b[r] = self.ub[i] - x[i];
                    }
                    if let Some(r) = lower {
                        a.push(-1.0);
                        b[r] = x[i] - self.lb[i];
                    }
                }
            }
        }
        if elastic {
            for _ in 0..self.n_eq {
                a.extend([-1.0, 1.0]);
            }
            a.extend(std::iter::repeat_n(-1.0, self.n_ineq + self.n_elastic()));
        }
    }

    /// Gradient of each element's Lagrangian at (x, multipliers z of the
    /// constraint rows), concatenated element by element.
    pub fn element_gradients(
        &self,
        grad_phi: &[f64],
        jac: &[f64],
        z: &[f64],
        out: &mut Vec<Vec<f64>>,
    ) {
        out.resize_with(self.elements.len(), Vec::new);
        for (e, el) in self.elements.iter().enumerate() {
            out[e].clear();
            out[e].resize(el.vars.len(), 0.0);
            if el.objective {
                for (k, &v) in el.vars.iter().enumerate() {
                    out[e][k] = grad_phi[v];
                }
            }
        }
        for (idx, &(r, _)) in self.jac.iter().enumerate() {
            if let Some((e, k)) = self.entry_element[idx] {
                out[e][k] += z[self.qp_row(r)] * jac[idx];
            }
        }
    }
}
