//! Exact Hessian of `λᵀ x_end(p)` for one RK4 piece (second-order adjoint).
//!
//! For a computation built from nonlinear maps φᵢ(uᵢ) glued by linear ones,
//! `∇²ψ = Σᵢ (∂uᵢ/∂p)ᵀ ∇²(ūᵢᵀ φᵢ)(uᵢ) (∂uᵢ/∂p)`, where ūᵢ is the adjoint of
//! φᵢ's output. In RK4 the only nonlinear maps are the stage rates
//! `k = T F(y, v) = T (f(y) + G v)`, with inputs `(y, v, T)` and
//! `∇²(k̄ᵀ T F) = [[T Σ_r k̄_r ∇²f_r, 0, Aᵀk̄], [0, 0, Gᵀk̄], [k̄ᵀA, k̄ᵀG, 0]]`.
//! The forward pass records every stage's y, `Y = ∂y/∂p` and A; a reverse
//! sweep through the RK4 combinations yields each k̄ (and adds the path terms
//! `μᵀc(x_j)` after inner steps), and the sum above gives the Hessian from
//! the generated `∇²f` with no finite differences.

use super::{Rk4, Trace, n_params};
use crate::Model;

impl Rk4 {
    /// `∇²_p (λᵀ x_end + Σⱼ μⱼᵀ c(x_j))` (p = (x₀, v, T), row-major
    /// `np × np`, added to `out`) for a piece that [`Rk4::piece`] integrated
    /// with `record` set and sensitivities on (its trace taken with
    /// [`Rk4Work::swap_trace`](super::Rk4Work::swap_trace)).
    ///
    /// `path(j, x_j)` gives, for an inner step j, the gradient and Hessian
    /// (NS and NS × NS) of the multiplier-weighted path constraints there.
    pub fn lagrangian_hessian<M: Model>(
        &self,
        m: &M,
        t: f64,
        lambda: &[f64],
        trace: &Trace,
        mut path: impl FnMut(usize, &[f64]) -> Option<(Vec<f64>, Vec<f64>)>,
        out: &mut [f64],
    ) {
        let (ns, nq, np) = (M::NS, M::NQ, n_params::<M>());
        let nz = ns + M::NW;
        let rows = M::HESSIAN_ROWS;
        assert_eq!(
            trace.y.len(),
            self.steps * 4 * ns,
            "no recorded forward pass"
        );
        let h = self.h;
        let u0 = ns - nq;
        let mut hess = vec![0.0; rows.len() * nz * nz];
        let mut xbar = lambda.to_vec();
        let mut m_yy = vec![0.0; ns * ns];
        let mut tmp = vec![0.0; ns * np];
        let w0 = vec![0.0; M::NW];
        // Per-stage adjoints, reused across stages and steps.
        let (mut kbar, mut a_tk) = (vec![0.0; ns], vec![0.0; ns]);
        let (mut ybar_next, mut xbar_step) = (vec![0.0; ns], vec![0.0; ns]);
        // c_i: weight of k_i in x_{n+1}; a_i: weight of k_{i−1} in y_i.
        const C: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
        const A: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for n in (0..self.steps).rev() {
            // Path terms at x_{n+1} (an inner step: not the piece's end).
            if n + 1 < self.steps
                && let Some((g, hc)) = path(n + 1, &trace.x[n * ns..(n + 1) * ns])
            {
                for i in 0..ns {
                    xbar[i] += g[i];
                }
                let dx = &trace.dx[n * ns * np..(n + 1) * ns * np];
                congruence_add(&hc, dx, ns, np, &mut tmp, out);
            }
            // Reverse through the stages: k̄ᵢ = h cᵢ x̄ + h a_{i+1} ȳ_{i+1}.
            ybar_next.fill(0.0);
            xbar_step.copy_from_slice(&xbar);
            for st in (0..4).rev() {
                let idx = n * 4 + st;
                let a = &trace.a[idx * ns * ns..(idx + 1) * ns * ns];
                let y = &trace.y[idx * ns..(idx + 1) * ns];
                let dy = &trace.dy[idx * ns * np..(idx + 1) * ns * np];
                let next_a = if st < 3 { A[st + 1] } else { 0.0 };
                for i in 0..ns {
                    kbar[i] = h * C[st] * xbar[i] + h * next_a * ybar_next[i];
                }
                // Aᵀk̄; ȳ = T Aᵀk̄ is the first-order adjoint of y through this stage.
                for j in 0..ns {
                    a_tk[j] = (0..ns).map(|i| a[i * ns + j] * kbar[i]).sum();
                }
                // Y-block: T Σ_r k̄_r ∇²f_r(y).
                m.hessians(y, &w0, &mut hess);
                m_yy.fill(0.0);
                for (b, &r) in rows.iter().enumerate() {
                    let w = t * kbar[r];
                    if w != 0.0 {
                        for i in 0..ns {
                            for j in 0..ns {
                                m_yy[i * ns + j] += w * hess[b * nz * nz + i * nz + j];
                            }
                        }
                    }
                }
                congruence_add(&m_yy, dy, ns, np, &mut tmp, out);
                // Cross terms with T (column np − 1): (Yᵀ Aᵀk̄) e_Tᵀ + sym, and
                // (Gᵀk̄) between v and T.
                let tcol = np - 1;
                for col in 0..np {
                    let mut c: f64 = (0..ns).map(|i| dy[i * np + col] * a_tk[i]).sum();
                    if (ns..ns + nq).contains(&col) {
                        c += kbar[u0 + col - ns];
                    }
                    out[col * np + tcol] += c;
                    out[tcol * np + col] += c;
                }
                for i in 0..ns {
                    ybar_next[i] = t * a_tk[i];
                    xbar_step[i] += ybar_next[i];
                }
            }
            xbar.copy_from_slice(&xbar_step);
        }
    }
}

/// `out += Dᵀ H D` for a symmetric `H` (n × n) and `D` (n × np), row-major,
/// by nalgebra's matrix products on strided views (no copies): 2–3× faster
/// than the plain loops, and this is the inner loop of the exact Hessian.
fn congruence_add(hm: &[f64], d: &[f64], n: usize, np: usize, tmp: &mut [f64], out: &mut [f64]) {
    use nalgebra::{DMatrixView, DMatrixViewMut};
    let h = DMatrixView::from_slice(hm, n, n);
    let d = DMatrixView::from_slice_with_strides(d, n, np, np, 1);
    let mut hd = DMatrixViewMut::from_slice_with_strides_mut(tmp, n, np, np, 1);
    hd.gemm(1.0, &h, &d, 0.0);
    let mut out = DMatrixViewMut::from_slice_with_strides_mut(out, np, np, np, 1);
    out.gemm_tr(1.0, &d, &hd, 1.0);
}
