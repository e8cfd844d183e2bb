//! Exact Hessian of `λᵀ x_end(p)` for one RK4 interval (second-order adjoint).
//!
//! For a computation built from nonlinear maps φᵢ(uᵢ) glued by linear ones,
//! `∇²ψ = Σᵢ (∂uᵢ/∂p)ᵀ ∇²(ūᵢᵀ φᵢ)(uᵢ) (∂uᵢ/∂p)`, where ūᵢ is the adjoint of
//! φᵢ's output. In RK4 the only nonlinear maps are the stage rates
//! `k = T F(y, p)`, with inputs `(y, p, T)` and
//! `∇²(k̄ᵀ T F) = [[T ∇²_{(y,p)}(k̄ᵀF), ∇_{(y,p)}(k̄ᵀF)], [·ᵀ, 0]]`.
//! The forward pass records every stage's y and `Y = ∂y/∂(x₀, p, T)`; a
//! reverse sweep through the RK4 combinations yields each k̄ (and adds the
//! path terms `μᵀc(x_j, p)` after inner steps), and the sum above gives the
//! Hessian from the ODE's own second derivatives ([`IntervalOde`]) with no
//! finite differences.

use super::{IntervalOde, NominalOde, Rk4, Trace};
use crate::Model;

/// A path term's gradient and Hessian over `(x, p)` at an inner step.
pub type PathTerm = (Vec<f64>, Vec<f64>);

impl Rk4 {
    /// [`Rk4::integrated_hessian`] for the nominal ODE of `m`, with path
    /// terms over the state only: `path(j, x_j)` gives the gradient and
    /// Hessian (NS and NS × NS) of the multiplier-weighted path constraints
    /// after inner step j (it is not asked at the interval's end, which the
    /// next node's constraints cover).
    pub fn lagrangian_hessian<M: Model>(
        &self,
        m: &M,
        t: f64,
        lambda: &[f64],
        trace: &Trace,
        mut path: impl FnMut(usize, &[f64]) -> Option<(Vec<f64>, Vec<f64>)>,
        out: &mut [f64],
    ) {
        let (ns, nt) = (m.ns(), m.ns() + m.nq());
        let mut ode = NominalOde::new(m);
        self.integrated_hessian(
            &mut ode,
            &vec![0.0; m.nq()],
            t,
            lambda,
            trace,
            |j, x| {
                let inner = j < self.steps;
                inner.then(|| path(j, x)).flatten().map(|(g, h)| {
                    let mut gp = g;
                    gp.resize(nt, 0.0);
                    let mut hp = vec![0.0; nt * nt];
                    for a in 0..ns {
                        hp[a * nt..a * nt + ns].copy_from_slice(&h[a * ns..(a + 1) * ns]);
                    }
                    (gp, hp)
                })
            },
            out,
        );
    }

    /// `∇²_{(x₀,p,T)} (λᵀ x_end + Σⱼ μⱼᵀ c(x_j, p))` (row-major
    /// `nc × nc`, nc = nx + np + 1, added to `out`) for an interval that
    /// [`Rk4::integrate`] integrated with `record` set and sensitivities on
    /// (its trace taken with [`Rk4Work::swap_trace`](super::Rk4Work::swap_trace)).
    ///
    /// `path(j, x_j)` gives, after step j (`1..=steps`, the last one being
    /// the interval's end), the gradient and Hessian over `(x, p)` (nx + np and
    /// its square) of the multiplier-weighted path constraints there.
    #[allow(clippy::too_many_arguments)]
    pub fn integrated_hessian<O: IntervalOde>(
        &self,
        ode: &mut O,
        p: &[f64],
        t: f64,
        lambda: &[f64],
        trace: &Trace,
        mut path: impl FnMut(usize, &[f64]) -> Option<PathTerm>,
        out: &mut [f64],
    ) {
        let (nx, np) = (ode.nx(), ode.np());
        let (nt, nc) = (nx + np, nx + np + 1);
        assert_eq!(
            trace.y.len(),
            self.steps * 4 * nx,
            "no recorded forward pass"
        );
        let h = self.h;
        let mut xbar = lambda.to_vec();
        let mut hess = vec![0.0; nt * nt];
        let mut lifted = vec![0.0; nt * nc];
        let mut tmp = vec![0.0; nt * nc];
        let (mut gx, mut gp) = (vec![0.0; nx], vec![0.0; np]);
        let mut kbar = vec![0.0; nx];
        let (mut ybar_next, mut xbar_step) = (vec![0.0; nx], vec![0.0; nx]);
        // c_i: weight of k_i in x_{n+1}; a_i: weight of k_{i−1} in y_i.
        const C: [f64; 4] = [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0];
        const A: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        // [Y; E]: the stage sensitivity stacked on the parameters' identity.
        for r in 0..np {
            lifted[(nx + r) * nc + nx + r] = 1.0;
        }
        for n in (0..self.steps).rev() {
            ode.begin_step(n);
            // Path terms at x_{n+1}.
            if let Some((g, hc)) = path(n + 1, &trace.x[n * nx..(n + 1) * nx]) {
                for i in 0..nx {
                    xbar[i] += g[i];
                }
                lifted[..nx * nc].copy_from_slice(&trace.dx[n * nx * nc..(n + 1) * nx * nc]);
                congruence_add(&hc, &lifted, nt, nc, &mut tmp, out);
            }
            // Reverse through the stages: k̄ᵢ = h cᵢ x̄ + h a_{i+1} ȳ_{i+1}.
            ybar_next.fill(0.0);
            xbar_step.copy_from_slice(&xbar);
            for st in (0..4).rev() {
                let idx = n * 4 + st;
                let y = &trace.y[idx * nx..(idx + 1) * nx];
                let dy = &trace.dy[idx * nx * nc..(idx + 1) * nx * nc];
                let next_a = if st < 3 { A[st + 1] } else { 0.0 };
                for i in 0..nx {
                    kbar[i] = h * C[st] * xbar[i] + h * next_a * ybar_next[i];
                }
                ode.adjoint(y, p, &kbar, &mut gx, &mut gp);
                ode.weighted_hessian(y, p, &kbar, &mut hess);
                for v in hess.iter_mut() {
                    *v *= t;
                }
                lifted[..nx * nc].copy_from_slice(dy);
                congruence_add(&hess, &lifted, nt, nc, &mut tmp, out);
                // Cross terms with T (last column): ([Y; E]ᵀ ∇(k̄ᵀF)) e_Tᵀ + sym.
                let tcol = nc - 1;
                for col in 0..nc {
                    let mut c: f64 = (0..nx).map(|i| dy[i * nc + col] * gx[i]).sum();
                    if (nx..nx + np).contains(&col) {
                        c += gp[col - nx];
                    }
                    out[col * nc + tcol] += c;
                    out[tcol * nc + col] += c;
                }
                for i in 0..nx {
                    ybar_next[i] = t * gx[i];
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
