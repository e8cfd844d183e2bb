//! The active-row term `ρ/2 Σ_{i∈W} (aᵢᵀd − bᵢ)²` of the convexified QP
//! (see [`convexify`](super::super::convexify)) in the layout's terms: the
//! rows W, the term's P entries and linear part, and the multipliers of the
//! QP without it.

use super::Layout;

impl Layout {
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
    /// QP was not the plain one.) Without this the KKT test would see the
    /// QP's primal residual times ρ.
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::{Element, Nlp};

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
