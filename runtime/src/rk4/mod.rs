//! Explicit RK4 on the time-scaled system, with forward sensitivities.
//!
//! On `τ ∈ [0, 1]` with final time T, an interval integrates
//! `dx/dτ = T F(x, p)` ([`IntervalOde`]; for the nominal OCP
//! `F(x, v) = f(x, 0) + G v`, [`NominalOde`]) with p constant, taking
//! `steps` RK4 steps of size h. The sensitivity `S = ∂x/∂(x₀, p, T)` obeys
//! `dS/dτ = T (∂F/∂x S + ∂F/∂p E) + F e_Tᵀ` and is integrated by the same
//! RK4 stages (internal differentiation: S is the exact derivative of the
//! discrete map, which is what the SQP needs).

use crate::Model;

mod hessian;
mod interval_ode;

pub use interval_ode::{IntervalOde, NominalOde};
/// Scratch space for [`Rk4::interval`] (allocated once per model size).
#[derive(Clone, Debug)]
pub struct Rk4Work {
    x: Vec<f64>,
    stage: Vec<f64>,
    k: [Vec<f64>; 4],
    s_stage: Vec<f64>,
    ks: [Vec<f64>; 4],
    /// Whether [`Rk4::interval`] records a [`Trace`] (for
    /// [`Rk4::lagrangian_hessian`]).
    pub record: bool,
    trace: Trace,
}

/// What the second-order adjoint needs of a forward pass: every stage's
/// input y and its sensitivity Y = ∂y/∂(x₀, p, T), and the state and
/// sensitivity after each step.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    y: Vec<f64>,
    dy: Vec<f64>,
    x: Vec<f64>,
    dx: Vec<f64>,
}

impl Rk4Work {
    /// Exchanges the recorded trace of the last interval with `other` (so a
    /// caller can keep one trace per interval without reallocating).
    pub fn swap_trace(&mut self, other: &mut Trace) {
        std::mem::swap(&mut self.trace, other);
    }
}

impl Trace {
    fn clear(&mut self) {
        for v in [&mut self.y, &mut self.dy, &mut self.x, &mut self.dx] {
            v.clear();
        }
    }
}

/// RK4 on one shooting interval of a model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rk4 {
    /// Steps per interval.
    pub steps: usize,
    /// Step size in scaled time τ (`1 / (N · steps)` for N intervals on
    /// [0, 1]).
    pub h: f64,
}

/// Number of sensitivity columns: `ns + nq + 1` (x₀, v, T).
pub fn n_params<M: Model>(model: &M) -> usize {
    model.ns() + model.nq() + 1
}

impl Rk4Work {
    /// Scratch space for the nominal ODE of `model`.
    pub fn new<M: Model>(model: &M) -> Self {
        Self::with_dims(model.ns(), model.nq())
    }

    /// Scratch space for an [`IntervalOde`] with `nx` states and `np`
    /// parameters.
    pub fn with_dims(nx: usize, np: usize) -> Self {
        let nc = nx + np + 1;
        let v = |n: usize| vec![0.0; n];
        Rk4Work {
            x: v(nx),
            stage: v(nx),
            k: [v(nx), v(nx), v(nx), v(nx)],
            s_stage: v(nx * nc),
            ks: [v(nx * nc), v(nx * nc), v(nx * nc), v(nx * nc)],
            record: false,
            trace: Trace::default(),
        }
    }
}

impl Rk4 {
    /// Integrates one interval of the nominal ODE of `m` ([`Rk4::integrate`]
    /// with [`NominalOde`]).
    #[allow(clippy::too_many_arguments)]
    pub fn interval<M: Model>(
        &self,
        m: &M,
        x0: &[f64],
        v: &[f64],
        t: f64,
        x_end: &mut [f64],
        sens: Option<&mut [f64]>,
        work: &mut Rk4Work,
        after_step: impl FnMut(usize, &[f64], Option<&[f64]>),
    ) {
        let mut ode = NominalOde::new(m);
        self.integrate(&mut ode, x0, v, t, x_end, sens, work, after_step);
    }

    /// Integrates one interval from `x0` with parameters `p` and final time
    /// `t`; writes the end state to `x_end` and, if `sens` is given,
    /// `∂x_end/∂(x₀, p, T)` (nx × (nx + np + 1), row-major) to it.
    /// `after_step(j, x, S)` sees the state (and sensitivity) after each step
    /// `j = 1..=steps`.
    #[allow(clippy::too_many_arguments)]
    pub fn integrate<O: IntervalOde>(
        &self,
        ode: &mut O,
        x0: &[f64],
        p: &[f64],
        t: f64,
        x_end: &mut [f64],
        mut sens: Option<&mut [f64]>,
        work: &mut Rk4Work,
        mut after_step: impl FnMut(usize, &[f64], Option<&[f64]>),
    ) {
        let (nx, np) = (ode.nx(), ode.np());
        let nc = nx + np + 1;
        let h = self.h;
        let Rk4Work {
            x,
            stage,
            k,
            s_stage,
            ks,
            record,
            trace,
        } = work;
        let record = *record && sens.is_some();
        trace.clear();
        x.copy_from_slice(x0);
        if let Some(s) = sens.as_deref_mut() {
            s.fill(0.0);
            for i in 0..nx {
                s[i * nc + i] = 1.0;
            }
        }
        const A: [f64; 4] = [0.0, 0.5, 0.5, 1.0];
        for step in 1..=self.steps {
            ode.begin_step(step - 1);
            for st in 0..4 {
                // stage = x + A[st]·h·k[st−1] (and likewise for S).
                stage.copy_from_slice(x);
                if st > 0 {
                    for (y, kk) in stage.iter_mut().zip(&k[st - 1]) {
                        *y += A[st] * h * kk;
                    }
                }
                ode.rate(stage, p, &mut k[st]);
                if let Some(s) = sens.as_deref() {
                    s_stage.copy_from_slice(s);
                    if st > 0 {
                        let prev = &ks[st - 1];
                        for (y, kk) in s_stage.iter_mut().zip(prev) {
                            *y += A[st] * h * kk;
                        }
                    }
                    // dS/dτ = T (∂F/∂x S + ∂F/∂p E) + F e_Tᵀ.
                    ode.tangents(stage, p, s_stage, nc, &mut ks[st]);
                    for i in 0..nx {
                        for o in &mut ks[st][i * nc..(i + 1) * nc] {
                            *o *= t;
                        }
                        ks[st][i * nc + nc - 1] += k[st][i];
                    }
                    if record {
                        trace.y.extend_from_slice(stage);
                        trace.dy.extend_from_slice(s_stage);
                    }
                }
                for kk in k[st].iter_mut() {
                    *kk *= t;
                }
            }
            for i in 0..nx {
                x[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
            }
            if let Some(s) = sens.as_deref_mut() {
                for i in 0..nx * nc {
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
