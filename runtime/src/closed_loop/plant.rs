//! The nonlinear plant in closed loop with a [`Controller`], under noise.
//!
//! One run starts at s₀ and asks the controller for a law at the start of
//! every interval. The plant `ṡ = f(s, w) + G µ(t, s)` — with the law's
//! reference q integrated beside it when the law feeds back — is integrated
//! by the adaptive Dormand–Prince 5(4) ([`Dopri5`]) between check points:
//! each of the law's samples cut into `substeps`, the disturbance constant
//! between two of them. At every check point the run records the largest
//! violation of each kind of path constraint, and at the samples of a law
//! with a tube the excursion `(s − q)ᵀ Q⁻¹ (s − q)` (> 1: the run left it).
//! The run ends at the arrival time the last decision planned.

use super::{Controller, Decision, Disturbance, Law, Noise};
use crate::Model;
use crate::dopri5::Dopri5;
use crate::ocp::{Bound, OcpSpec, piece_scales};
use rand::Rng;

/// The largest violation of each kind of path constraint over a run
/// (≤ 0: none; `NEG_INFINITY` before any check).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violations {
    /// Constraint pieces (the strain), as a fraction of their bound.
    pub pieces: f64,
    /// Joint angles θ (rad).
    pub theta: f64,
    /// Joint rates θ̇ (rad/s).
    pub theta_dot: f64,
    /// Torques u (N·m).
    pub torque: f64,
    /// Torque rates v (N·m/s).
    pub input: f64,
}

impl Violations {
    /// Before any check.
    pub const NONE: Violations = Violations {
        pieces: f64::NEG_INFINITY,
        theta: f64::NEG_INFINITY,
        theta_dot: f64::NEG_INFINITY,
        torque: f64::NEG_INFINITY,
        input: f64::NEG_INFINITY,
    };

    /// The worse of both, kind by kind.
    pub fn max(self, o: Violations) -> Violations {
        Violations {
            pieces: self.pieces.max(o.pieces),
            theta: self.theta.max(o.theta),
            theta_dot: self.theta_dot.max(o.theta_dot),
            torque: self.torque.max(o.torque),
            input: self.input.max(o.input),
        }
    }

    /// The largest over the kinds.
    pub fn worst(&self) -> f64 {
        [
            self.pieces,
            self.theta,
            self.theta_dot,
            self.torque,
            self.input,
        ]
        .into_iter()
        .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// What one run recorded.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    /// The noise it ran under.
    pub noise: Noise,
    /// When it ended: the last decision's planned arrival (s).
    pub arrival: f64,
    /// The state then.
    pub final_state: Vec<f64>,
    /// The largest violations at the check points.
    pub violations: Violations,
    /// The largest `|m|/β` of the model's measures with a finite bound β
    /// (σ/τ for the strain; 0 for a model without).
    pub measure_ratio: f64,
    /// The largest `(s − q)ᵀ Q⁻¹ (s − q)` at the samples of laws with a
    /// tube (`None`: no law had one).
    pub excursion: Option<f64>,
    /// Re-solves that replaced the plan …
    pub replans: usize,
    /// … and those that made none (the old plan kept).
    pub failed_replans: usize,
    /// Wall time of each re-solve (s).
    pub solve_seconds: Vec<f64>,
    /// Why each failed re-solve was not used, and what each used one
    /// reported (e.g. the excess of soft rows).
    pub messages: Vec<String>,
    /// `(t, s)` at every check point, when recording.
    pub trajectory: Vec<(f64, Vec<f64>)>,
    /// Why the run stopped before its arrival (the integrator failed, or
    /// the controller made no progress); `None` if it did not.
    pub error: Option<String>,
}

/// The plant and what a run checks.
pub struct ClosedLoop<'a, M: Model> {
    model: &'a M,
    spec: &'a OcpSpec,
    disturbance: Disturbance,
    /// Check points per sample of a law (≥ 1).
    pub substeps: usize,
    /// The unit of [`Noise`]'s switching (s).
    pub noise_period: f64,
    /// Integrator tolerances.
    pub integrator: Dopri5,
    /// Whether runs keep their trajectory.
    pub record: bool,
    piece_scale: Vec<f64>,
    measure_bounds: Vec<f64>,
    state_bounds: Vec<Bound>,
}

/// Decisions of one run at most: a controller that stops making progress
/// ends the run with an error rather than looping.
const MAX_DECISIONS: usize = 100_000;
/// Relative tolerance of [`arrived`].
const ARRIVAL_TOLERANCE: f64 = 1e-12;

impl<'a, M: Model> ClosedLoop<'a, M> {
    /// The plant of `model` under `W = E(0, disturbance)` (NW × NW,
    /// row-major), with the bounds and s₀ of `spec`; `None` unless Q_w is
    /// positive definite and s₀ fully given.
    pub fn new(
        model: &'a M,
        spec: &'a OcpSpec,
        disturbance: &[f64],
        substeps: usize,
        noise_period: f64,
    ) -> Option<Self> {
        if disturbance.len() != model.nw() * model.nw() || spec.initial.iter().any(Option::is_none)
        {
            return None;
        }
        let mut measure_bounds = vec![0.0; model.measure_names().len()];
        model.measure_bounds(
            &vec![0.0; model.ns()],
            &vec![0.0; model.nw()],
            &mut measure_bounds,
        );
        Some(ClosedLoop {
            model,
            spec,
            disturbance: Disturbance::new(disturbance)?,
            substeps: substeps.max(1),
            noise_period,
            integrator: Dopri5::default(),
            record: false,
            piece_scale: piece_scales(model),
            measure_bounds,
            state_bounds: spec.state_bounds(),
        })
    }

    /// One run of `controller` under `noise`.
    pub fn run(&self, controller: &mut impl Controller, noise: Noise, r: &mut impl Rng) -> Run {
        let mut s: Vec<f64> = self.spec.initial.iter().map(|x| x.unwrap_or(0.0)).collect();
        let mut run = Run {
            noise,
            arrival: 0.0,
            final_state: Vec::new(),
            violations: Violations::NONE,
            measure_ratio: 0.0,
            excursion: None,
            replans: 0,
            failed_replans: 0,
            solve_seconds: Vec::new(),
            messages: Vec::new(),
            trajectory: Vec::new(),
            error: None,
        };
        let mut noise_state = NoiseState::new(self.model.nw());
        let mut t = 0.0;
        self.check(&mut run, t, &s, None);
        for decisions in 1.. {
            if decisions > MAX_DECISIONS {
                run.error = Some(format!(
                    "more than {MAX_DECISIONS} decisions before t = {t} s"
                ));
                break;
            }
            let d = controller.decide(t, &s);
            record_decision(&mut run, &d);
            run.arrival = d.arrival;
            if d.law.end <= t {
                if !arrived(t, d.arrival) {
                    run.error = Some(format!(
                        "the controller's law at t = {t} s ends at {} s, before its arrival {} s",
                        d.law.end, d.arrival
                    ));
                }
                break;
            }
            if let Err(e) = self.follow(&d.law, &mut s, &mut noise_state, noise, &mut run, r) {
                run.error = Some(e);
                break;
            }
            t = d.law.end;
            if arrived(t, d.arrival) {
                break;
            }
        }
        run.final_state = s;
        run
    }

    /// Integrates the plant from `s` at `law.start` to `law.end` under the law.
    fn follow(
        &self,
        law: &Law,
        s: &mut [f64],
        noise_state: &mut NoiseState,
        noise: Noise,
        run: &mut Run,
        r: &mut impl Rng,
    ) -> Result<(), String> {
        let (n, nq) = (self.model.ns(), self.model.nq());
        let m = self.model;
        let feedback = law.is_feedback();
        let mut y = s.to_vec();
        if feedback {
            y.extend_from_slice(&law.centre);
        }
        let w0 = vec![0.0; self.model.nw()];
        let mut v = vec![0.0; nq];
        let mut step = 0.0;
        let parts = law.samples.max(1);
        let dt = (law.end - law.start) / (parts * self.substeps) as f64;
        for i in 0..parts {
            for j in 0..self.substeps {
                let a = law.start + (i * self.substeps + j) as f64 * dt;
                let b = if i + 1 == parts && j + 1 == self.substeps {
                    law.end
                } else {
                    a + dt
                };
                let shape = law.inverse_shapes.get(i).map(Vec::as_slice);
                let w = noise_state.at(self, noise, a, &y, shape, r);
                let rate = |_: f64, y: &[f64], out: &mut [f64]| {
                    let (x, rest) = y.split_at(n);
                    let q = if feedback { rest } else { x };
                    m.dynamics(x, &w, &mut out[..n]);
                    law.control(x, q, &mut v);
                    for i in 0..nq {
                        out[n - nq + i] += v[i];
                    }
                    if feedback {
                        m.dynamics(q, &w0, &mut out[n..]);
                        for i in 0..nq {
                            out[2 * n - nq + i] += law.v_ref[i];
                        }
                    }
                };
                self.integrator
                    .solve(a, &mut y, b, &mut step, rate, |_, _| {})
                    .map_err(|e| e.to_string())?;
                let q = if feedback { &y[n..] } else { &y[..n] };
                law.control(&y[..n], q, &mut v);
                self.check(run, b, &y[..n], Some(&v));
            }
            if let Some(inverse) = law.inverse_shapes.get(i + 1) {
                let e: Vec<f64> = (0..n).map(|k| y[k] - y[n + k]).collect();
                let ex = quadratic(inverse, &e);
                run.excursion = Some(run.excursion.map_or(ex, |x| x.max(ex)));
            }
        }
        s.copy_from_slice(&y[..n]);
        Ok(())
    }

    /// Records the violations at state `s` with control `v` (none at s₀).
    fn check(&self, run: &mut Run, t: f64, s: &[f64], v: Option<&[f64]>) {
        let (m, nq, parts) = (
            self.model,
            self.model.nq(),
            crate::model::state_parts(self.model),
        );
        let w0 = vec![0.0; self.model.nw()];
        let mut c = vec![0.0; self.piece_scale.len()];
        m.constraints(s, &w0, &mut c);
        let mut measures = vec![0.0; self.model.measure_names().len()];
        m.measures(s, &w0, &mut measures);
        for (x, b) in measures.iter().zip(&self.measure_bounds) {
            if b.is_finite() && *b != 0.0 {
                run.measure_ratio = run.measure_ratio.max((x / b).abs());
            }
        }
        let over = |range: std::ops::Range<usize>, x: &[f64], bounds: &[Bound]| {
            range.fold(f64::NEG_INFINITY, |worst, i| {
                let (lo, hi) = bounds[i];
                worst.max(x[i] - hi).max(lo - x[i])
            })
        };
        let b = &self.state_bounds;
        let here = Violations {
            pieces: (c.iter().zip(&self.piece_scale))
                .map(|(c, k)| c * k)
                .fold(f64::NEG_INFINITY, f64::max),
            theta: over(parts[0].clone(), s, b),
            theta_dot: over(parts[1].clone(), s, b),
            torque: over(parts[2].clone(), s, b),
            input: v.map_or(f64::NEG_INFINITY, |v| over(0..nq, v, &self.spec.v)),
        };
        run.violations = run.violations.max(here);
        if self.record {
            run.trajectory.push((t, s.to_vec()));
        }
    }

    /// `Bᵀ g` at state s, B = ∂f/∂w (NS × NW).
    fn through_b(&self, s: &[f64], g: &[f64]) -> Vec<f64> {
        let (n, nw) = (self.model.ns(), self.model.nw());
        let mut b = vec![0.0; n * nw];
        self.model.jac_w(s, &vec![0.0; nw], &mut b);
        (0..nw)
            .map(|a| (0..n).map(|i| b[i * nw + a] * g[i]).sum())
            .collect()
    }

    /// The gradient of the most active scaled constraint piece at s (`None`
    /// for a model without pieces).
    fn most_active_gradient(&self, s: &[f64]) -> Option<Vec<f64>> {
        let (n, nc) = (self.model.ns(), self.piece_scale.len());
        let w0 = vec![0.0; self.model.nw()];
        let (mut c, mut jac) = (vec![0.0; nc], vec![0.0; nc * n]);
        self.model.constraints(s, &w0, &mut c);
        self.model.constraint_jac(s, &w0, &mut jac);
        let scale = &self.piece_scale;
        let k = (0..nc).max_by(|&a, &b| (c[a] * scale[a]).total_cmp(&(c[b] * scale[b])))?;
        Some(jac[k * n..(k + 1) * n].to_vec())
    }
}

/// The disturbance of a run between switches.
struct NoiseState {
    w: Vec<f64>,
    /// The switching block the current draw belongs to.
    block: Option<usize>,
}

impl NoiseState {
    fn new(nw: usize) -> Self {
        NoiseState {
            w: vec![0.0; nw],
            block: None,
        }
    }

    /// The disturbance from time `t` on, at the augmented state y = (s, q)
    /// (or s) and the tube's `Q⁻¹` there, if any.
    fn at<M: Model>(
        &mut self,
        plant: &ClosedLoop<M>,
        noise: Noise,
        t: f64,
        y: &[f64],
        inverse_shape: Option<&[f64]>,
        r: &mut impl Rng,
    ) -> Vec<f64> {
        let n = plant.model.ns();
        let w_space = &plant.disturbance;
        let period = (t / plant.noise_period + 1e-9).floor() as usize;
        let mut redraw = |switch: usize, boundary: bool| {
            let block = period / switch.max(1);
            if self.block != Some(block) {
                self.block = Some(block);
                self.w = w_space.draw(r, boundary);
            }
            self.w.clone()
        };
        match noise {
            Noise::Zero => vec![0.0; self.w.len()],
            Noise::Uniform { switch } => redraw(switch, false),
            Noise::Boundary { switch } => redraw(switch, true),
            Noise::Greedy if inverse_shape.is_some() && y.len() == 2 * n => {
                let inverse = inverse_shape.expect("checked");
                let g: Vec<f64> = (0..n)
                    .map(|i| (0..n).map(|k| inverse[i * n + k] * (y[k] - y[n + k])).sum())
                    .collect();
                w_space.along(&plant.through_b(&y[..n], &g), r)
            }
            Noise::Greedy | Noise::GreedyStrain => match plant.most_active_gradient(&y[..n]) {
                Some(g) => w_space.along(&plant.through_b(&y[..n], &g), r),
                None => w_space.draw(r, true),
            },
        }
    }
}

/// Whether time t has reached `arrival`, up to rounding (the end of a
/// plan's last interval and its T differ in the last bits).
fn arrived(t: f64, arrival: f64) -> bool {
    t >= arrival - ARRIVAL_TOLERANCE * arrival.abs().max(1.0)
}

/// `eᵀ A e` for A (row-major).
fn quadratic(a: &[f64], e: &[f64]) -> f64 {
    let n = e.len();
    (0..n)
        .map(|i| e[i] * (0..n).map(|k| a[i * n + k] * e[k]).sum::<f64>())
        .sum()
}

fn record_decision(run: &mut Run, d: &Decision) {
    if d.status.is_some() {
        run.solve_seconds.push(d.solve_seconds);
        if d.replanned {
            run.replans += 1;
        } else {
            run.failed_replans += 1;
        }
        if !d.message.is_empty() {
            run.messages.push(d.message.clone());
        }
    }
}
