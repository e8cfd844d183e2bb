//! The zero-order robust scheme: a robust tube with the feedback fixed.
//!
//! Each iteration takes the nominal optimum of the OCP tightened by the last
//! backoffs, the time-varying LQR gains along it ([`super::lqr`]), the tube
//! of that law ([`super::propagate`], λ and κ by the trace rule), and the
//! backoffs that tube needs at every sample: `√(∇cᵀQ∇c) + Ω_c` for a
//! piece, `√Qᵢᵢ` for a state bound (each plus its rise between the
//! samples, [`super::between`]), `max √(KᵢQKᵢᵀ)` over an interval for an
//! input bound (the rows of (11)–(13) less the nominal values). It stops
//! when its tube's centres — which the law follows, and which drift from the
//! optimum where the model is unstable — meet the constraints tightened by
//! that tube's backoffs (the *check*, a fraction of each constraint's range;
//! ≤ 0 passes), T has settled (it moved by at most `time_tolerance` since
//! an iteration that was itself tightened by a tube), the tube ends inside
//! `E(s_T, Q_T)` and every step's tube lies inside the one its Ω was
//! computed on (`containment`): then the tube is one of Theorem 1 for that
//! law and every tightened constraint holds at every
//! step — a feasible point of (14) with K, λ, κ fixed, as valid as the
//! bounder's Ω.
//!
//! The OCP is tightened by the backoffs, widened by how far the tube's
//! centres lay from the optimum, times `1 + margin`, so that the next tube,
//! a little different, still fits. The first iteration has no
//! tube yet: it narrows only the inputs, to `fraction · k_L`, which leaves
//! the feedback room and slows the first trajectory, whose tube is then
//! smaller — unless the scheme starts from an earlier solution
//! ([`RobustGuess`]), whose law's tube gives the first backoffs.

use super::between::{Rise, rise};
use super::bounder::Bounder;
use super::lqr::{LqrWeights, lqr_gains};
use super::propagate::{IntervalFeedback, Propagation, Tube, containment, propagate};
use super::start::RobustGuess;
use super::support::support;
use crate::Model;
use crate::ocp::{
    Backoffs, Guess, NominalSolution, OcpSpec, PathConstraints, SpecError, piece_scales,
    solve_valid,
};
use crate::sqp::{SqpSettings, SqpStatus};

/// Settings of [`solve_zero_order`].
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOrderSettings {
    /// The bounder of the remainders.
    pub bounder: Bounder,
    /// `Q_w` (NW × NW).
    pub disturbance: Vec<f64>,
    /// `Q(0)` (NS × NS).
    pub initial_shape: Vec<f64>,
    /// `Q_T` (NS × NS): the tube must end inside `E(s_T, Q_T)`.
    pub terminal: Vec<f64>,
    /// β of [`Propagation::inflation`].
    pub inflation: f64,
    /// [`Propagation::substeps`].
    pub substeps: usize,
    /// The trace rule's weights (NS).
    pub trace_weights: Vec<f64>,
    /// Bounds of λ and κ.
    pub lambda: crate::ocp::Bound,
    /// Bounds of κ.
    pub kappa: crate::ocp::Bound,
    /// Weights of the LQR gains.
    pub lqr: LqrWeights,
    /// The first iteration's input bounds are this fraction of k_L.
    pub input_fraction: f64,
    /// The OCP's backoffs are the tube's times `1 + margin`.
    pub margin: f64,
    /// The scheme stops once T changes by at most this fraction between
    /// iterations (and the check passes).
    pub time_tolerance: f64,
    /// Iteration limit (at least one iteration runs).
    pub max_iterations: usize,
    /// Settings of each nominal solve.
    pub sqp: SqpSettings,
}

/// How [`solve_zero_order`] ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ZeroOrderStatus {
    /// The check passed and the tube ends inside `E(s_T, Q_T)`.
    Solved,
    /// A tightened OCP has no solution, the tube diverges, or it cannot end
    /// inside `E(s_T, Q_T)`: the message says which.
    Infeasible,
    /// The iteration limit was reached before the check passed.
    MaxIterations,
    /// A nominal solve or the bounder failed.
    NumericalError,
}

/// One iteration of [`solve_zero_order`].
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOrderIteration {
    /// Iteration (0-based).
    pub iteration: usize,
    /// T of the tightened OCP's optimum (s).
    pub time: f64,
    /// SQP iterations of its solve.
    pub sqp_iterations: usize,
    /// The check (≤ 0 passes), `None` if no tube was found.
    pub check: Option<f64>,
    /// [`terminal_ratio`] (≤ 1 passes).
    pub terminal: Option<f64>,
}

/// The outcome of [`solve_zero_order`].
#[derive(Clone, Debug, PartialEq)]
pub struct ZeroOrder {
    /// How it ended.
    pub status: ZeroOrderStatus,
    /// Why, when not solved.
    pub message: String,
    /// Every iteration.
    pub iterations: Vec<ZeroOrderIteration>,
    /// The last nominal optimum (the tube's centre).
    pub nominal: NominalSolution,
    /// The last law and its tube (empty if none was found).
    pub law: Vec<IntervalFeedback>,
    /// The tube, sampled after every RK4 step.
    pub tube: Option<Tube>,
}

/// Runs the zero-order scheme on `spec` (path constraints as it says;
/// `steps` makes the check cover every integrator step), from `start` if
/// given. `log` sees each iteration. `Err` if the spec, the settings or the
/// start do not fit the model ([`OcpSpec::problems`],
/// [`ZeroOrderSettings::problems`], [`RobustGuess::fits`]); how a valid
/// problem ends is the result's status.
pub fn solve_zero_order<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: Option<&RobustGuess>,
    log: impl FnMut(&ZeroOrderIteration),
) -> Result<ZeroOrder, SpecError> {
    check_problem(model, spec, settings)?;
    if let Some(start) = start {
        start.fits(spec, (model.ns(), model.nq()))?;
    }
    Ok(solve_checked(model, spec, settings, start, log))
}

/// `Ok` if `spec` and `settings` fit `model`; else the first problem.
pub(super) fn check_problem<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
) -> Result<(), SpecError> {
    SpecError::first(spec.problems(model))?;
    SpecError::first(settings.problems(model))
}

/// [`solve_zero_order`] of a checked problem.
pub(super) fn solve_checked<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: Option<&RobustGuess>,
    mut log: impl FnMut(&ZeroOrderIteration),
) -> ZeroOrder {
    let (ns, nq) = (model.ns(), model.nq());
    let first = start.and_then(|start| first_backoffs(model, spec, settings, start));
    // The T of the solve whose tube tightens the next one, if there was one.
    let mut tightened_from = first
        .as_ref()
        .map(|_| start.expect("a start").centre().time());
    let mut backoffs = first.unwrap_or_else(|| narrowed_inputs(model, spec, settings));
    let mut guess: Option<Guess> = start.map(|start| start.centre().clone());
    let mut iterations = Vec::new();
    let end = |status, message: String, iterations, nominal, law, tube| ZeroOrder {
        status,
        message,
        iterations,
        nominal,
        law,
        tube,
    };
    let limit = settings.max_iterations.max(1);
    for iteration in 0..limit {
        let mut tightened = spec.clone();
        tightened.backoffs = Some(backoffs.clone());
        let nominal = solve_valid(model, tightened, guess.take(), &settings.sqp, 1, |_| {});
        let mut entry = ZeroOrderIteration {
            iteration,
            time: nominal.time,
            sqp_iterations: nominal.iterations,
            check: None,
            terminal: None,
        };
        if nominal.status != SqpStatus::Solved {
            log(&entry);
            iterations.push(entry);
            let status = match nominal.status {
                SqpStatus::Infeasible => ZeroOrderStatus::Infeasible,
                _ => ZeroOrderStatus::NumericalError,
            };
            let message = format!(
                "the OCP tightened by the tube of iteration {} has no solution: {}",
                iteration.saturating_sub(1),
                nominal.message
            );
            return end(status, message, iterations, nominal, Vec::new(), None);
        }
        let law = feedback_law(
            model,
            spec,
            &nominal.fine.s,
            &nominal.node_v,
            nominal.time,
            &settings.lqr,
        );
        let s0 = &nominal.fine.s[0];
        let anchors = Some(nominal.node_s.clone());
        let tube = match tube_of(model, spec, settings, s0, nominal.time, &law, None, anchors) {
            Ok(tube) => tube,
            Err(message) => {
                log(&entry);
                iterations.push(entry);
                let status = ZeroOrderStatus::Infeasible;
                return end(status, message, iterations, nominal, law, None);
            }
        };
        // Checked on the tube's own centres, which the law follows: they
        // drift from the plan where the model is unstable.
        let needed = tube_backoffs(model, spec, &tube, &law);
        let check = check(model, spec, &tube.q, &nominal.node_v, &needed);
        let terminal = terminal_ratio(&tube, &settings.terminal, &spec.target);
        entry.check = Some(check);
        entry.terminal = Some(terminal);
        log(&entry);
        iterations.push(entry);
        if !terminal.is_finite() || terminal > 1.0 {
            let (offset, _) = terminal_parts(&tube, &settings.terminal, &spec.target);
            // The centre more than half Q_T's radius from s_T: the drift is
            // the cause, not the tube's size.
            let remedy = if offset > 0.5 {
                "the tube's centre drifts from the plan: integrate the plan more finely \
                 (steps_per_interval)"
            } else {
                "Q_T is out of reach of this feedback"
            };
            let message = format!(
                "the tube ends outside E(s_T, Q_T): {terminal:.3} > 1 ({}); {remedy}",
                terminal_excess(&tube, &settings.terminal, &spec.target)
            );
            return end(
                ZeroOrderStatus::Infeasible,
                message,
                iterations,
                nominal,
                law,
                Some(tube),
            );
        }
        // Settled: the OCP was tightened by a tube (not only the first
        // narrowing of the inputs) and T moved little.
        let settled = tightened_from.is_some_and(|before| {
            (nominal.time - before).abs() <= settings.time_tolerance * nominal.time
        });
        tightened_from = Some(nominal.time);
        if check <= 0.0 && settled {
            if tube.containment > 1.0 {
                let message = format!(
                    "a step's tube leaves the one its Ω was computed on (containment {:.3} > 1): \
                     raise the inflation β",
                    tube.containment
                );
                let status = ZeroOrderStatus::NumericalError;
                return end(status, message, iterations, nominal, law, Some(tube));
            }
            return end(
                ZeroOrderStatus::Solved,
                String::new(),
                iterations,
                nominal,
                law,
                Some(tube),
            );
        }
        if let Some(what) = out_of_range(spec, &needed) {
            return end(
                ZeroOrderStatus::Infeasible,
                what,
                iterations,
                nominal,
                law,
                Some(tube),
            );
        }
        backoffs = scaled(
            &widened_by_drift(model, &needed, &tube.q, &nominal.fine.s),
            1.0 + settings.margin,
        );
        guess = Guess::new(
            spec,
            ns,
            nq,
            nominal.node_s.clone(),
            nominal.node_v.clone(),
            nominal.time,
        )
        .ok();
        if iteration + 1 == limit {
            let message = format!(
                "not settled after {limit} iterations: check {check:.3e} (≤ 0 passes), \
                 T = {:.6} s",
                nominal.time
            );
            return end(
                ZeroOrderStatus::MaxIterations,
                message,
                iterations,
                nominal,
                law,
                Some(tube),
            );
        }
    }
    unreachable!("the loop returns at its last iteration")
}

/// The first iteration's backoffs without a start: none on the states and
/// pieces, the inputs narrowed to `input_fraction · k_L`.
fn narrowed_inputs<M: Model>(model: &M, spec: &OcpSpec, settings: &ZeroOrderSettings) -> Backoffs {
    let samples = spec.intervals * spec.steps_per_interval + 1;
    let half_width = |&(lo, hi): &(f64, f64)| (1.0 - settings.input_fraction) * 0.5 * (hi - lo);
    Backoffs {
        pieces: vec![vec![0.0; model.piece_names().len()]; samples],
        states: vec![vec![0.0; model.ns()]; samples],
        inputs: vec![spec.v.iter().map(half_width).collect(); spec.intervals],
    }
}

/// The first iteration's backoffs from `start`: those of its law's tube
/// under `settings`, times `1 + margin`; `None` if that law has no tube
/// here (the scheme then narrows the inputs, as without a start).
fn first_backoffs<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    start: &RobustGuess,
) -> Option<Backoffs> {
    // The start's first node, with the components the spec fixes.
    let s0: Vec<f64> = (spec.initial.iter().zip(&start.centre().s()[0]))
        .map(|(fixed, &guessed)| fixed.unwrap_or(guessed))
        .collect();
    let time = start.centre().time();
    let anchors = Some(start.centre().s().to_vec());
    let tube = tube_of(model, spec, settings, &s0, time, start.law(), None, anchors).ok()?;
    let needed = tube_backoffs(model, spec, &tube, start.law());
    Some(scaled(&needed, 1.0 + settings.margin))
}

/// The LQR law along a trajectory sampled after every RK4 step
/// (`samples`, over final time `time`) under the controls `v` (per interval):
/// those controls with the gains.
pub(crate) fn feedback_law<M: Model>(
    model: &M,
    spec: &OcpSpec,
    samples: &[Vec<f64>],
    v: &[Vec<f64>],
    time: f64,
    weights: &LqrWeights,
) -> Vec<IntervalFeedback> {
    let steps = spec.steps_per_interval;
    let dt = time / (spec.intervals * steps) as f64;
    let gains = lqr_gains(model, samples, dt, steps, weights);
    v.iter()
        .zip(gains)
        .map(|(v, gain)| IntervalFeedback {
            v_ref: v.clone(),
            gain,
        })
        .collect()
}

impl ZeroOrderSettings {
    /// How [`propagate`] integrates the tube of `spec` over final time
    /// `time` under these settings, with λ, κ per interval (`rates`) or by
    /// the trace rule and the centre moved back onto `anchors` if given.
    pub fn propagation(
        &self,
        spec: &OcpSpec,
        time: f64,
        rates: Option<Vec<(f64, f64)>>,
        anchors: Option<Vec<Vec<f64>>>,
    ) -> Propagation {
        Propagation {
            bounder: self.bounder,
            disturbance: self.disturbance.clone(),
            interval_time: time / spec.intervals as f64,
            steps_per_interval: spec.steps_per_interval,
            substeps: self.substeps,
            inflation: self.inflation,
            trace_weights: self.trace_weights.clone(),
            lambda: self.lambda,
            kappa: self.kappa,
            rates,
            anchors,
        }
    }
}

/// The tube along `law` from `E(s₀, Q(0))` over final time `time`, with
/// λ, κ per interval (`rates`) or by the trace rule, its centre moved back
/// onto `anchors` (the plan's nodes) at each interval start if given, or
/// why there is none.
#[allow(clippy::too_many_arguments)]
pub(super) fn tube_of<M: Model>(
    model: &M,
    spec: &OcpSpec,
    settings: &ZeroOrderSettings,
    s0: &[f64],
    time: f64,
    law: &[IntervalFeedback],
    rates: Option<Vec<(f64, f64)>>,
    anchors: Option<Vec<Vec<f64>>>,
) -> Result<Tube, String> {
    let propagation = settings.propagation(spec, time, rates, anchors);
    propagate(model, &propagation, s0, &settings.initial_shape, law).map_err(|e| e.to_string())
}

/// The backoffs the tube needs at every sample, each row's rise between
/// the samples ([`rise`]) included.
pub fn tube_backoffs<M: Model>(
    model: &M,
    spec: &OcpSpec,
    tube: &Tube,
    law: &[IntervalFeedback],
) -> Backoffs {
    let (ns, nq) = (model.ns(), model.nq());
    let nc = model.piece_names().len();
    let steps = spec.steps_per_interval;
    let w0 = vec![0.0; model.nw()];
    let mut cjac = vec![0.0; nc * ns];
    // At nodes only, the steps' interiors are not claimed.
    let rise = match spec.path_constraints {
        PathConstraints::Steps => rise(model, tube, law),
        _ => Rise {
            states: vec![vec![0.0; ns]; tube.q.len()],
            pieces: vec![vec![0.0; nc]; tube.q.len()],
        },
    };
    let mut pieces = Vec::with_capacity(tube.q.len());
    let mut states = Vec::with_capacity(tube.q.len());
    for (j, (q, shape)) in tube.q.iter().zip(&tube.shape).enumerate() {
        model.constraint_jac(q, &w0, &mut cjac);
        let omega = tube.omega_c_at(j);
        pieces.push(
            (0..nc)
                .map(|i| support(shape, &cjac[i * ns..(i + 1) * ns]) + omega[i] + rise.pieces[j][i])
                .collect(),
        );
        states.push(
            (0..ns)
                .map(|i| shape[i * ns + i].max(0.0).sqrt() + rise.states[j][i])
                .collect(),
        );
    }
    let inputs = law
        .iter()
        .enumerate()
        .map(|(k, interval)| {
            (0..nq)
                .map(|i| {
                    let row = &interval.gain[i * ns..(i + 1) * ns];
                    (k * steps..=(k + 1) * steps)
                        .map(|j| support(&tube.shape[j], row))
                        .fold(0.0, f64::max)
                })
                .collect()
        })
        .collect();
    Backoffs {
        pieces,
        states,
        inputs,
    }
}

/// The largest violation of the constraints tightened by `backoffs` at the
/// samples `centres` (states) under the controls `v_ref` (per interval), as a
/// fraction of each constraint's range (piece: of its strength; bound: of
/// its width, or absolute if one-sided). Only the rows the OCP imposes
/// count (all of them with `steps`).
pub(super) fn check<M: Model>(
    model: &M,
    spec: &OcpSpec,
    centres: &[Vec<f64>],
    v_ref: &[Vec<f64>],
    b: &Backoffs,
) -> f64 {
    let (ns, nq) = (model.ns(), model.nq());
    let scale = piece_scales(model);
    let mut c = vec![0.0; model.piece_names().len()];
    let w0 = vec![0.0; model.nw()];
    let bounds = spec.state_bounds();
    let steps = spec.steps_per_interval;
    let mut worst = f64::NEG_INFINITY;
    let imposed = |j: usize| match spec.path_constraints {
        PathConstraints::Steps => true,
        _ => j.is_multiple_of(steps),
    };
    for (j, s) in centres.iter().enumerate().filter(|(j, _)| imposed(*j)) {
        model.constraints(s, &w0, &mut c);
        for (i, ci) in c.iter().enumerate() {
            worst = worst.max((ci + b.pieces[j][i]) * scale[i]);
        }
        for (i, &(lo, hi)) in bounds.iter().enumerate().take(ns) {
            let width = if (hi - lo).is_finite() { hi - lo } else { 1.0 };
            let d = b.states[j][i];
            worst = worst
                .max((s[i] + d - hi) / width)
                .max((lo - s[i] + d) / width);
        }
    }
    for (k, v) in v_ref.iter().enumerate() {
        for i in 0..nq {
            let (lo, hi) = spec.v[i];
            let d = b.inputs[k][i];
            worst = worst
                .max((v[i] + d - hi) / (hi - lo))
                .max((lo - v[i] + d) / (hi - lo));
        }
    }
    worst
}

/// Why no trajectory can meet these backoffs, if that is clear already: a
/// backoff wider than its range.
fn out_of_range(spec: &OcpSpec, b: &Backoffs) -> Option<String> {
    let names = ["θ", "θ̇", "u"];
    let nq = spec.v.len();
    for (j, states) in b.states.iter().enumerate() {
        for (i, &(lo, hi)) in spec.state_bounds().iter().enumerate() {
            if 2.0 * states[i] > hi - lo {
                return Some(format!(
                    "the tube is wider than the bounds of {}{} at sample {j}: semi-axis {:.3} against [{lo}, {hi}]",
                    names[i / nq],
                    i % nq + 1,
                    states[i]
                ));
            }
        }
    }
    for (k, inputs) in b.inputs.iter().enumerate() {
        for (i, &(lo, hi)) in spec.v.iter().enumerate() {
            if 2.0 * inputs[i] > hi - lo {
                return Some(format!(
                    "the feedback needs more than the input range on interval {k}: √(KᵢQKᵢᵀ) = {:.3} against v{} ∈ [{lo}, {hi}]",
                    inputs[i],
                    i + 1
                ));
            }
        }
    }
    None
}

fn scaled(b: &Backoffs, factor: f64) -> Backoffs {
    let s = |rows: &[Vec<f64>]| -> Vec<Vec<f64>> {
        rows.iter()
            .map(|r| r.iter().map(|v| v * factor).collect())
            .collect()
    };
    Backoffs {
        pieces: s(&b.pieces),
        states: s(&b.states),
        inputs: s(&b.inputs),
    }
}

/// `b` widened by how far the tube's centres `q` lie from the plan's samples
/// `s`: at each sample by `|qᵢ − sᵢ|` on every state row and by
/// `c(q) − c(s)` on every piece where that is positive. The plan that this
/// tightens then leaves room for its tube's centre to drift from it as this
/// one's did (the zero-order assumption, as for the backoffs themselves).
fn widened_by_drift<M: Model>(model: &M, b: &Backoffs, q: &[Vec<f64>], s: &[Vec<f64>]) -> Backoffs {
    let w0 = vec![0.0; model.nw()];
    let pieces = |x: &[f64]| {
        let mut c = vec![0.0; model.piece_names().len()];
        model.constraints(x, &w0, &mut c);
        c
    };
    let widen = |rows: &[Vec<f64>], drift: &dyn Fn(usize) -> Vec<f64>| -> Vec<Vec<f64>> {
        (rows.iter().enumerate())
            .map(|(j, row)| row.iter().zip(drift(j)).map(|(b, d)| b + d).collect())
            .collect()
    };
    let state_drift = |j: usize| {
        (q[j].iter().zip(&s[j]))
            .map(|(a, b)| (a - b).abs())
            .collect()
    };
    let piece_drift = |j: usize| {
        (pieces(&q[j]).iter().zip(pieces(&s[j])))
            .map(|(a, b)| (a - b).max(0.0))
            .collect()
    };
    Backoffs {
        states: widen(&b.states, &state_drift),
        pieces: widen(&b.pieces, &piece_drift),
        inputs: b.inputs.clone(),
    }
}

/// Whether the tube ends inside `E(s_T, Q_T)`, as
/// `(√(dᵀQ_T⁻¹d) + √λ_max(Q_T^{-1/2} Q(T) Q_T^{-1/2}))²` with `d = q(T) − s_T`
/// on the target's fixed entries (a free entry is taken where the centre
/// ends): ≤ 1 implies `E(q(T), Q(T)) ⊆ E(s_T, Q_T)`,
/// since a point `q + Q^{1/2}u` with `|u| ≤ 1` is at most
/// `|Q_T^{-1/2}d| + |Q_T^{-1/2}Q^{1/2}u|` from s_T in Q_T's metric. With the
/// centre at s_T it is `λ_max`, ≤ 1 iff `Q(T) ⪯ Q_T`; the centre misses s_T
/// when it drifts from the plan.
pub fn terminal_ratio(tube: &Tube, terminal: &[f64], target: &[Option<f64>]) -> f64 {
    let (offset, shape) = terminal_parts(tube, terminal, target);
    (offset + shape.max(0.0).sqrt()).powi(2)
}

/// `(√(dᵀQ_T⁻¹d), λ_max(Q_T^{-1/2} Q(T) Q_T^{-1/2}))` of [`terminal_ratio`].
fn terminal_parts(tube: &Tube, terminal: &[f64], target: &[Option<f64>]) -> (f64, f64) {
    let q = tube.q.last().expect("a sample");
    let n = q.len();
    let d = (q.iter().zip(target)).map(|(&qi, t)| t.map_or(0.0, |t| qi - t));
    let d = nalgebra::DVector::from_iterator(n, d);
    let offset = match nalgebra::DMatrix::from_row_slice(n, n, terminal).cholesky() {
        Some(c) => d.dot(&c.solve(&d)).max(0.0).sqrt(),
        None => f64::INFINITY,
    };
    (
        offset,
        containment(terminal, tube.shape.last().expect("a sample"), 0.0),
    )
}

/// The components whose terminal semi-axis exceeds Q_T's and the centre's
/// offset from s_T, for messages.
fn terminal_excess(tube: &Tube, terminal: &[f64], target: &[Option<f64>]) -> String {
    let shape = tube.shape.last().expect("a sample");
    let n = tube.q[0].len();
    let mut over: Vec<String> = (0..n)
        .filter(|&i| shape[i * n + i] > terminal[i * n + i])
        .map(|i| {
            format!(
                "s{}: √Q(T) = {:.3} > √Q_T = {:.3}",
                i + 1,
                shape[i * n + i].sqrt(),
                terminal[i * n + i].sqrt()
            )
        })
        .collect();
    let (offset, _) = terminal_parts(tube, terminal, target);
    if offset > 1e-3 {
        let centre = tube.q.last().expect("a sample");
        let far: Vec<String> = (0..n)
            .filter_map(|i| target[i].map(|t| (i, centre[i] - t)))
            .filter(|&(i, d)| d.abs() > 0.1 * terminal[i * n + i].sqrt())
            .map(|(i, d)| format!("s{} {d:+.3}", i + 1))
            .collect();
        let far = if far.is_empty() {
            String::new()
        } else {
            format!(" ({})", far.join(", "))
        };
        over.push(format!(
            "its centre is {offset:.3} of Q_T's radius from s_T{far}, drifted from the plan"
        ));
    }
    if over.is_empty() {
        "every diagonal entry fits; the excess is off the diagonal".into()
    } else {
        over.join("; ")
    }
}
