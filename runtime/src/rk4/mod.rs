//! Explicit RK4 on the time-scaled system, with forward sensitivities.
//!
//! On `τ ∈ [0, 1]` with final time T, the controlled model is
//! `dx/dτ = T F(x, v)`, `F(x, v) = f(x, 0) + G v` (G adds v to the u rows).
//! One shooting piece holds v constant and takes `steps` RK4 steps of size h.
//! The sensitivity `S = ∂x/∂p`, `p = (x₀, v, T)`, obeys
//! `dS/dτ = T (A S + G E_v) + F e_Tᵀ` (A = ∂f/∂s) and is integrated by the same
//! RK4 stages (internal differentiation: S is the exact derivative of the
//! discrete map, which is what the SQP needs).

use crate::Model;

mod hessian;

/// Scratch space for [`Rk4::piece`] (allocated once per model size).
#[derive(Clone, Debug)]
pub struct Rk4Work {
    x: Vec<f64>,
    stage: Vec<f64>,
    k: [Vec<f64>; 4],
    s_stage: Vec<f64>,
    ks: [Vec<f64>; 4],
    jac: Vec<f64>,
    w0: Vec<f64>,
    /// Whether [`Rk4::piece`] records a [`Trace`] (for [`Rk4::lagrangian_hessian`]).
    pub record: bool,
    trace: Trace,
}

/// What the second-order adjoint needs of a forward pass: every stage's
/// input y, its sensitivity Y = ∂y/∂p and A = ∂f/∂s(y), and the state and
/// sensitivity after each step.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    y: Vec<f64>,
    dy: Vec<f64>,
    a: Vec<f64>,
    x: Vec<f64>,
    dx: Vec<f64>,
}

impl Rk4Work {
    /// Exchanges the recorded trace of the last piece with `other` (so a
    /// caller can keep one trace per piece without reallocating).
    pub fn swap_trace(&mut self, other: &mut Trace) {
        std::mem::swap(&mut self.trace, other);
    }
}

impl Trace {
    fn clear(&mut self) {
        for v in [
            &mut self.y,
            &mut self.dy,
            &mut self.a,
            &mut self.x,
            &mut self.dx,
        ] {
            v.clear();
        }
    }
}

/// RK4 on one shooting piece of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk4 {
    /// Steps per piece.
    pub steps: usize,
    /// Step size in scaled time τ (`1 / (N · steps)` for N pieces on [0, 1]).
    pub h: f64,
}

/// Number of sensitivity columns: `NS + NQ + 1` (x₀, v, T).
pub fn n_params<M: Model>() -> usize {
    M::NS + M::NQ + 1
}

impl Rk4Work {
    /// Scratch space for model `M`.
    pub fn new<M: Model>() -> Self {
        let (ns, np) = (M::NS, n_params::<M>());
        let v = |n: usize| vec![0.0; n];
        Rk4Work {
            x: v(ns),
            stage: v(ns),
            k: [v(ns), v(ns), v(ns), v(ns)],
            s_stage: v(ns * np),
            ks: [v(ns * np), v(ns * np), v(ns * np), v(ns * np)],
            jac: v(ns * ns),
            w0: v(M::NW),
            record: false,
            trace: Trace::default(),
        }
    }
}

/// `out = T (f(x, 0) + G v)`.
fn rate<M: Model>(m: &M, x: &[f64], v: &[f64], t: f64, w0: &[f64], out: &mut [f64]) {
    m.dynamics(x, w0, out);
    let u0 = M::NS - M::NQ;
    for i in 0..M::NQ {
        out[u0 + i] += v[i];
    }
    for o in out.iter_mut() {
        *o *= t;
    }
}

impl Rk4 {
    /// Integrates one piece from `x0` with control `v` and final time `t`;
    /// writes the end state to `x_end` and, if `sens` is given, `∂x_end/∂p`
    /// (NS × (NS + NQ + 1), row-major) to it. `after_step(j, x, S)` sees the
    /// state (and sensitivity) after each step `j = 1..=steps`.
    #[allow(clippy::too_many_arguments)]
    pub fn piece<M: Model>(
        &self,
        m: &M,
        x0: &[f64],
        v: &[f64],
        t: f64,
        x_end: &mut [f64],
        mut sens: Option<&mut [f64]>,
        work: &mut Rk4Work,
        mut after_step: impl FnMut(usize, &[f64], Option<&[f64]>),
    ) {
        let (ns, np) = (M::NS, n_params::<M>());
        let h = self.h;
        let Rk4Work {
            x,
            stage,
            k,
            s_stage,
            ks,
            jac,
            w0,
            record,
            trace,
        } = work;
        let record = *record && sens.is_some();
        trace.clear();
        x.copy_from_slice(x0);
        if let Some(s) = sens.as_deref_mut() {
            s.fill(0.0);
            for i in 0..ns {
                s[i * np + i] = 1.0;
            }
        }
        const A: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for step in 1..=self.steps {
            for st in 0..4 {
                // stage = x + A[st]·h·k[st−1] (and likewise for S).
                stage.copy_from_slice(x);
                if st > 0 {
                    for (y, kk) in stage.iter_mut().zip(&k[st - 1]) {
                        *y += A[st] * h * kk;
                    }
                }
                rate(m, stage, v, t, w0, &mut k[st]);
                if let Some(s) = sens.as_deref() {
                    s_stage.copy_from_slice(s);
                    if st > 0 {
                        let prev = &ks[st - 1];
                        for (y, kk) in s_stage.iter_mut().zip(prev) {
                            *y += A[st] * h * kk;
                        }
                    }
                    m.jac_s(stage, w0, jac);
                    sensitivity_rate::<M>(jac, s_stage, &k[st], t, &mut ks[st]);
                    if record {
                        trace.y.extend_from_slice(stage);
                        trace.dy.extend_from_slice(s_stage);
                        trace.a.extend_from_slice(jac);
                    }
                }
            }
            for i in 0..ns {
                x[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
            }
            if let Some(s) = sens.as_deref_mut() {
                for i in 0..ns * np {
                    s[i] += h / 6.0 * (ks[0][i] + 2.0 * ks[1][i] + 2.0 * ks[2][i] + ks[3][i]);
                }
            }
            if record && let Some(s) = sens.as_deref() {
                trace.x.extend_from_slice(x);
                trace.dx.extend_from_slice(s);
            }
            after_step(step, x, sens.as_deref());
        }
        x_end.copy_from_slice(x);
    }
}

/// `out = T (A S + G E_v) + (k / T) e_Tᵀ`, where `k = T F` is the stage rate.
///
/// A plain triple loop over the nonzeros of A: the matrices are 9×9 and
/// 9×13, where a general GEMM's dispatch costs more than the arithmetic, and
/// A is sparse (the θ and u rows are structurally trivial).
fn sensitivity_rate<M: Model>(a: &[f64], s: &[f64], k: &[f64], t: f64, out: &mut [f64]) {
    let (ns, np) = (M::NS, n_params::<M>());
    out.fill(0.0);
    for i in 0..ns {
        let row = &mut out[i * np..(i + 1) * np];
        for (l, &ail) in a[i * ns..(i + 1) * ns].iter().enumerate() {
            if ail != 0.0 {
                let ta = t * ail;
                for (o, sv) in row.iter_mut().zip(&s[l * np..(l + 1) * np]) {
                    *o += ta * sv;
                }
            }
        }
    }
    let u0 = ns - M::NQ;
    for i in 0..M::NQ {
        out[(u0 + i) * np + ns + i] += t;
    }
    for i in 0..ns {
        out[i * np + np - 1] += k[i] / t;
    }
}
