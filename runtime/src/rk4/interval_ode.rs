//! The ODEs one shooting interval integrates: `dx/dt = F(x, p)` with the
//! interval's parameters p held constant, and the derivatives RK4's
//! sensitivities and second-order adjoint need.

use crate::Model;

/// A controlled ODE `dx/dt = F(x, p)` on one shooting interval.
///
/// Columns of a sensitivity matrix are `(x₀, p, T)` (nx + np + 1): column
/// `nx + r` moves `p_r`, the last one the final time.
pub trait IntervalOde {
    /// State dimension.
    fn nx(&self) -> usize;
    /// Parameter dimension.
    fn np(&self) -> usize;
    /// Called before integrator step `step` (0-based) of an interval, for data
    /// that change from step to step.
    fn begin_step(&mut self, step: usize) {
        let _ = step;
    }
    /// `F(x, p)` into `out` (nx).
    fn rate(&mut self, x: &[f64], p: &[f64], out: &mut [f64]);
    /// `∂F/∂x · S + ∂F/∂p · E` for the `nc` columns of `s` (nx × nc,
    /// row-major; E: column `nx + r` moves `p_r`) into `out` (nx × nc).
    fn tangents(&mut self, x: &[f64], p: &[f64], s: &[f64], nc: usize, out: &mut [f64]);
    /// `(∂F/∂x)ᵀ k̄` into `gx` (nx) and `(∂F/∂p)ᵀ k̄` into `gp` (np).
    fn adjoint(&mut self, x: &[f64], p: &[f64], kbar: &[f64], gx: &mut [f64], gp: &mut [f64]);
    /// `∇²_{(x,p)}(k̄ᵀF)` ((nx + np)², row-major) into `out`.
    fn weighted_hessian(&mut self, x: &[f64], p: &[f64], kbar: &[f64], out: &mut [f64]);
}

/// A model's nominal dynamics `F(s, v) = f(s, 0) + G v` (G adds v to the u
/// rows), the ODE of the nominal OCP.
pub struct NominalOde<'m, M: Model> {
    model: &'m M,
    w0: Vec<f64>,
    a: Vec<f64>,
    hess: Vec<f64>,
}

impl<'m, M: Model> NominalOde<'m, M> {
    /// The nominal ODE of `model`.
    pub fn new(model: &'m M) -> Self {
        let nz = model.ns() + model.nw();
        NominalOde {
            model,
            w0: vec![0.0; model.nw()],
            a: vec![0.0; model.ns() * model.ns()],
            hess: vec![0.0; model.hessian_rows().len() * nz * nz],
        }
    }
}

impl<M: Model> IntervalOde for NominalOde<'_, M> {
    fn nx(&self) -> usize {
        self.model.ns()
    }

    fn np(&self) -> usize {
        self.model.nq()
    }

    fn rate(&mut self, x: &[f64], v: &[f64], out: &mut [f64]) {
        self.model.dynamics(x, &self.w0, out);
        let u0 = self.model.ns() - self.model.nq();
        for i in 0..self.model.nq() {
            out[u0 + i] += v[i];
        }
    }

    /// `A S + G E`: a plain loop over the nonzeros of A, since the matrices
    /// are 9×9 and 9×13 (a general GEMM's dispatch costs more than the
    /// arithmetic) and A is sparse (the θ and u rows are structurally trivial).
    fn tangents(&mut self, x: &[f64], _v: &[f64], s: &[f64], nc: usize, out: &mut [f64]) {
        let ns = self.model.ns();
        self.model.jac_s(x, &self.w0, &mut self.a);
        out[..ns * nc].fill(0.0);
        for i in 0..ns {
            let row = &mut out[i * nc..(i + 1) * nc];
            for (l, &ail) in self.a[i * ns..(i + 1) * ns].iter().enumerate() {
                if ail != 0.0 {
                    for (o, sv) in row.iter_mut().zip(&s[l * nc..(l + 1) * nc]) {
                        *o += ail * sv;
                    }
                }
            }
        }
        let u0 = ns - self.model.nq();
        for i in 0..self.model.nq() {
            out[(u0 + i) * nc + ns + i] += 1.0;
        }
    }

    fn adjoint(&mut self, x: &[f64], _v: &[f64], kbar: &[f64], gx: &mut [f64], gv: &mut [f64]) {
        let ns = self.model.ns();
        self.model.jac_s(x, &self.w0, &mut self.a);
        for j in 0..ns {
            gx[j] = (0..ns).map(|i| self.a[i * ns + j] * kbar[i]).sum();
        }
        gv.copy_from_slice(&kbar[ns - self.model.nq()..]);
    }

    /// `Σᵣ k̄ᵣ ∇²_s fᵣ` in the s-block (F is linear in v).
    fn weighted_hessian(&mut self, x: &[f64], _v: &[f64], kbar: &[f64], out: &mut [f64]) {
        let (ns, nz) = (self.model.ns(), self.model.ns() + self.model.nw());
        let nt = ns + self.model.nq();
        out.fill(0.0);
        self.model.hessians(x, &self.w0, &mut self.hess);
        for (b, &r) in self.model.hessian_rows().iter().enumerate() {
            let w = kbar[r];
            if w != 0.0 {
                for i in 0..ns {
                    for j in 0..ns {
                        out[i * nt + j] += w * self.hess[b * nz * nz + i * nz + j];
                    }
                }
            }
        }
    }
}
