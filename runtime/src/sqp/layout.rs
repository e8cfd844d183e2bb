//! The QP layout of an NLP: which QP row holds which constraint or bound,
//! the sparsity patterns of P and A, the maps to Lagrangian elements, and
//! the quantities computed from them (violation, KKT residual).
//!
//! QP rows: equalities g, then fixed variables (Clarabel's zero cone), then
//! inequalities h, then a row per finite bound of the other variables; in
//! elastic mode also the sign rows of the elastic variables.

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
    /// piece share a column set, so this grows with the pieces, where one
    /// entry per row and pair would grow with rows × entries² (long rows of
    /// the robust OCP, each after every RK4 step).
    pair_slots: Vec<Vec<usize>>,
    diagonal: usize,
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

    /// Whether a step whose linearised ℓ₁ violation is `predicted` reduces
    /// the current `l1` (by more than 1e-6 relative, with a floor of 1e-9).
    pub fn reduces_violation(l1: f64, predicted: f64) -> bool {
        l1 - predicted > 1e-6 * l1.max(1e-3)
    }

    /// Rows expected active in the next QP: every equality, and each
    /// inequality or bound whose last QP multiplier exceeds its slack.
    pub fn update_active(&self, z: &[f64], slack: &[f64], active: &mut [bool]) {
        for r in 0..self.n_rows {
            active[r] = r < self.n_rows_zero || z[r] > slack[r];
        }
    }

    /// `Σ_{i∈W} aᵢaᵢᵀ` in P entry order (zero on the element blocks).
    pub fn active_row_term(&self, jac: &[f64], active: &[bool], out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.p_entries.len(), 0.0);
        for (r, entries) in self.row_entries.iter().enumerate() {
            if !active[self.qp_row(r)] {
                continue;
            }
            let mut slots = self.pair_slots[self.row_class[r]].iter();
            for (k, &a) in entries.iter().enumerate() {
                for &b in &entries[k..] {
                    let slot = *slots.next().expect("one slot per pair");
                    out[slot] += jac[a] * jac[b];
                }
            }
        }
        for (i, bound) in self.bound_rows.iter().enumerate() {
            for (r, _) in bound.rows() {
                if active[r] {
                    out[self.diagonal + i] += 1.0;
                }
            }
        }
    }

    /// `q = ∇φ − ρ Σ_{i∈W} bᵢaᵢ` (first n entries), the linear part of the
    /// active-row term for the QP right-hand side b.
    pub fn shifted_gradient(
        &self,
        grad: &[f64],
        jac: &[f64],
        b: &[f64],
        active: &[bool],
        rho: f64,
        q: &mut [f64],
    ) {
        q[..self.n].copy_from_slice(grad);
        if rho == 0.0 {
            return;
        }
        for (idx, &(r, c)) in self.jac.iter().enumerate() {
            let row = self.qp_row(r);
            if active[row] {
                q[c] -= rho * b[row] * jac[idx];
            }
        }
        for (i, bound) in self.bound_rows.iter().enumerate() {
            for (r, sign) in bound.rows() {
                if active[r] {
                    q[i] -= rho * b[r] * sign;
                }
            }
        }
    }

    /// The multipliers of the QP without the active-row term, from those of
    /// the QP with it: the term adds `ρ Σ_{i∈W} aᵢ(aᵢᵀd − bᵢ)` to the QP's
    /// stationarity in d, so `zᵢ + ρ(aᵢᵀd − bᵢ)` (i ∈ W) satisfy the plain
    /// one exactly. (An inequality in W that the QP left inactive has
    /// `aᵢᵀd < bᵢ`; its multiplier is clamped at 0, and there the shifted
    /// QP was not the plain one.) Without this the KKT test
    /// sees the QP's primal residual times ρ (on the youBot a plateau at
    /// 6.9e-7 with ρ = 1e4).
    pub fn unshift_multipliers(
        &self,
        jac: &[f64],
        d: &[f64],
        b: &[f64],
        active: &[bool],
        rho: f64,
        z: &mut [f64],
    ) {
        if rho == 0.0 {
            return;
        }
        let mut residual: Vec<f64> = b[..self.n_rows].iter().map(|v| -v).collect();
        for (idx, &(r, c)) in self.jac.iter().enumerate() {
            residual[self.qp_row(r)] += jac[idx] * d[c];
        }
        for (i, bound) in self.bound_rows.iter().enumerate() {
            for (r, sign) in bound.rows() {
                residual[r] += sign * d[i];
            }
        }
        for r in 0..self.n_rows {
            if active[r] {
                z[r] += rho * residual[r];
                if r >= self.n_rows_zero {
                    z[r] = z[r].max(0.0);
                }
            }
        }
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

    pub fn qp_row(&self, constraint: usize) -> usize {
        if constraint < self.n_eq {
            constraint
        } else {
            self.ineq_row + constraint - self.n_eq
        }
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

    /// `max(‖∇φ + Aᵀz‖∞, max|zᵢ hᵢ|, max|z_b · slack_b|)` at the point:
    /// stationarity and complementarity (feasibility is checked separately).
    pub fn kkt_residual(&self, x: &[f64], grad: &[f64], c: &[f64], jac: &[f64], z: &[f64]) -> f64 {
        let mut stat = grad.to_vec();
        for (idx, &(r, col)) in self.jac.iter().enumerate() {
            stat[col] += z[self.qp_row(r)] * jac[idx];
        }
        let mut comp: f64 = 0.0;
        for (i, bound) in self.bound_rows.iter().enumerate() {
            match *bound {
                BoundRow::Fixed(r) => stat[i] += z[r],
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

#[cfg(test)]
mod tests {
    use super::*;

    /// `g = x₀ + x₁x₂ − 1`, `h = x₀² + x₂ − 2`, `−1 ≤ x₀ ≤ 2`, `x₁ ≥ 0`.
    struct Small;

    impl Nlp for Small {
        fn n_vars(&self) -> usize {
            3
        }
        fn n_eq(&self) -> usize {
            1
        }
        fn n_ineq(&self) -> usize {
            1
        }
        fn bounds(&self, lb: &mut [f64], ub: &mut [f64]) {
            lb.copy_from_slice(&[-1.0, 0.0, f64::NEG_INFINITY]);
            ub.copy_from_slice(&[2.0, f64::INFINITY, f64::INFINITY]);
        }
        fn initial_guess(&self, x: &mut [f64]) {
            x.fill(0.0);
        }
        fn objective(&mut self, x: &[f64], grad: &mut [f64]) -> f64 {
            grad.copy_from_slice(&[1.0, 0.0, 0.0]);
            x[0]
        }
        fn jacobian_structure(&self) -> Vec<(usize, usize)> {
            vec![(0, 0), (0, 1), (0, 2), (1, 0), (1, 2)]
        }
        fn constraints(&mut self, x: &[f64], c: &mut [f64], jac: Option<&mut [f64]>) {
            c[0] = x[0] + x[1] * x[2] - 1.0;
            c[1] = x[0] * x[0] + x[2] - 2.0;
            if let Some(j) = jac {
                j.copy_from_slice(&[1.0, x[2], x[1], 2.0 * x[0], 1.0]);
            }
        }
        fn elements(&self) -> Vec<Element> {
            vec![Element {
                vars: vec![0, 1, 2],
                constraints: vec![0, 1],
                objective: true,
            }]
        }
    }

    /// `M v` for a symmetric M given by upper-triangle entries.
    fn symmetric_product(entries: &[(usize, usize)], values: &[f64], v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; v.len()];
        for (&(i, j), &m) in entries.iter().zip(values) {
            out[i] += m * v[j];
            if i != j {
                out[j] += m * v[i];
            }
        }
        out
    }

    /// With every row in W, the QP with the active-row term and multipliers
    /// z′ and the plain QP with the unshifted z have the same stationarity
    /// residual at any d: `ρ Σaaᵀ d + (q − ∇φ) + Aᵀz′ = Aᵀz` (H cancels).
    #[test]
    fn unshifted_multipliers_keep_the_stationarity_of_the_plain_qp() {
        let mut nlp = Small;
        let lay = Layout::new(&nlp);
        let x = [0.5, 0.8, -0.3];
        let (mut grad, mut c, mut jac) = (vec![0.0; 3], vec![0.0; 2], vec![0.0; 5]);
        nlp.objective(&x, &mut grad);
        nlp.constraints(&x, &mut c, Some(&mut jac));
        let (mut a, mut b) = (Vec::new(), Vec::new());
        lay.a_and_b(&x, &c, &jac, false, &mut a, &mut b);
        let active = vec![true; lay.n_rows];
        let (rho, d) = (3.0, [0.1, -0.2, 0.05]);
        let mut term = Vec::new();
        lay.active_row_term(&jac, &active, &mut term);
        let mut q = vec![0.0; 3];
        lay.shifted_gradient(&grad, &jac, &b, &active, rho, &mut q);
        let z_shifted: Vec<f64> = (0..lay.n_rows).map(|r| 10.0 + r as f64).collect();
        let mut z = z_shifted.clone();
        lay.unshift_multipliers(&jac, &d, &b, &active, rho, &mut z);

        let a_t = |z: &[f64]| {
            let mut out = vec![0.0; 3];
            for (&(r, col), &v) in lay.a_entries(false).iter().zip(&a) {
                out[col] += v * z[r];
            }
            out
        };
        let term_d = symmetric_product(&lay.p_entries, &term, &d);
        let (with_term, plain) = (a_t(&z_shifted), a_t(&z));
        for i in 0..3 {
            let lhs = rho * term_d[i] + (q[i] - grad[i]) + with_term[i];
            assert!((lhs - plain[i]).abs() < 1e-12, "{i}: {lhs} vs {}", plain[i]);
        }
        assert_ne!(z, z_shifted);

        // A row outside W keeps its multiplier; an inequality in W that the
        // step leaves inactive (aᵀd < b by more than z′/ρ) is clamped at 0.
        let inequality = lay.qp_row(1);
        let mut partly = active.clone();
        partly[0] = false;
        let mut z = z_shifted.clone();
        z[inequality] = 1e-3;
        let far = [-10.0, 0.0, -10.0];
        lay.unshift_multipliers(&jac, &far, &b, &partly, rho, &mut z);
        assert_eq!(z[0], z_shifted[0]);
        assert_eq!(z[inequality], 0.0);
    }
}
