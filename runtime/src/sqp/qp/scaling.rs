//! The diagonal scaling of a QP's data: `P̃ = c·DPD`, `q̃ = c·Dq`,
//! `Ã = EAD`, `b̃ = Eb`, so that `d = D d̃`, `z = E z̃ / c`, `s = E⁻¹ s̃`.
//!
//! Clarabel equilibrates the data of a solver when it is created and reuses
//! that scaling at every update. The reduced QPs of [`Qp`](super::Qp) are
//! created at different iterates, so the scaling is computed here, once, on
//! the first QP a [`Qp`](super::Qp) solves, and applied to every reduced QP
//! after (Clarabel's own is off): the QPs of one solve share one scaling,
//! as they would with one Clarabel solver. It is Ruiz's scheme on
//! `K = [P Aᵀ; A 0]` with Clarabel's default limits: each pass divides
//! every column of K by the square root of its ∞-norm (bounded so that D
//! and E stay within [1e-4, 1e4]), then scales the cost by c, the inverse
//! of the larger of the mean column ∞-norm of P̃ and ‖q̃‖∞.

use super::pattern::Pattern;

/// Ruiz passes (Clarabel's `equilibrate_max_iter`).
const PASSES: usize = 10;
/// Bounds of every scaling factor (Clarabel's `equilibrate_{min,max}_scaling`).
const SMALLEST: f64 = 1e-4;
const LARGEST: f64 = 1e4;

/// D (per variable), E (per row of A) and c.
#[derive(Clone, Debug)]
pub(super) struct Scaling {
    pub d: Vec<f64>,
    pub e: Vec<f64>,
    pub c: f64,
}

impl Scaling {
    /// Ruiz's scaling of the QP with these patterns and values.
    pub(super) fn ruiz(p: &Pattern, a: &Pattern, q: &[f64]) -> Scaling {
        let (p, a) = (p.matrix(), a.matrix());
        let (n, m) = (a.n, a.m);
        let mut s = Scaling {
            d: vec![1.0; n],
            e: vec![1.0; m],
            c: 1.0,
        };
        let (mut col, mut row) = (vec![0.0_f64; n], vec![0.0_f64; m]);
        for _ in 0..PASSES {
            s.column_norms(p, a, &mut col, &mut row, true);
            for (d, &norm) in s.d.iter_mut().zip(&col) {
                *d *= factor(norm, *d);
            }
            for (e, &norm) in s.e.iter_mut().zip(&row) {
                *e *= factor(norm, *e);
            }
            s.column_norms(p, a, &mut col, &mut row, false);
            let mean_p = col.iter().sum::<f64>() / n.max(1) as f64;
            let q_norm = q
                .iter()
                .zip(&s.d)
                .fold(0.0_f64, |acc, (q, d)| acc.max((s.c * d * q).abs()));
            if mean_p > 0.0 && q_norm > 0.0 {
                s.c *= (1.0 / mean_p.max(q_norm)).clamp(SMALLEST / s.c, LARGEST / s.c);
            }
        }
        s
    }

    /// The ∞-norms of the columns of the scaled K: over P̃ (symmetric,
    /// stored as its upper triangle) and, with `with_a`, Ã into `col`, and
    /// of Ã's rows into `row`.
    fn column_norms(
        &self,
        p: &clarabel::algebra::CscMatrix<f64>,
        a: &clarabel::algebra::CscMatrix<f64>,
        col: &mut [f64],
        row: &mut [f64],
        with_a: bool,
    ) {
        col.fill(0.0);
        row.fill(0.0);
        for j in 0..p.n {
            for k in p.colptr[j]..p.colptr[j + 1] {
                let i = p.rowval[k];
                let v = (self.c * self.d[i] * self.d[j] * p.nzval[k]).abs();
                col[j] = col[j].max(v);
                col[i] = col[i].max(v);
            }
        }
        if !with_a {
            return;
        }
        for j in 0..a.n {
            for k in a.colptr[j]..a.colptr[j + 1] {
                let i = a.rowval[k];
                let v = (self.e[i] * self.d[j] * a.nzval[k]).abs();
                col[j] = col[j].max(v);
                row[i] = row[i].max(v);
            }
        }
    }
}

/// The next factor of a scaling `current` whose column has ∞-norm `norm`:
/// `1/√norm` (1 for an empty column), bounded so that the product stays in
/// [SMALLEST, LARGEST].
fn factor(norm: f64, current: f64) -> f64 {
    let f = if norm == 0.0 {
        1.0
    } else {
        norm.sqrt().recip()
    };
    f.clamp(SMALLEST / current, LARGEST / current)
}
