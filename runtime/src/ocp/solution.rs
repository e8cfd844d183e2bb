//! Solving the nominal OCP, and checking the solution between the nodes.

use super::check::{self, SpecError};
use super::problem::{Bound, Guess, OcpSpec};
use super::transcription::MultipleShooting;
use crate::Model;
use crate::rk4::{Rk4, Rk4Work};
use crate::sqp::{self, IterationLog, SqpSettings, SqpStatus};

/// A trajectory sampled in time, with the constraints' quantities.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// Times (s).
    pub t: Vec<f64>,
    /// States s(t).
    pub s: Vec<Vec<f64>>,
    /// Each constraint's quantity ([`Model::measure_names`]) at each time.
    pub measures: Vec<Vec<f64>>,
}

/// The solution of the nominal OCP.
#[derive(Clone, Debug, PartialEq)]
pub struct NominalSolution {
    /// How the SQP ended.
    pub status: SqpStatus,
    /// Why, when not solved.
    pub message: String,
    /// Final time T (s).
    pub time: f64,
    /// SQP iterations.
    pub iterations: usize,
    /// KKT residual at the solution.
    pub kkt_residual: f64,
    /// Largest continuity defect.
    pub max_defect: f64,
    /// Node times (s).
    pub node_t: Vec<f64>,
    /// Node states s_k.
    pub node_s: Vec<Vec<f64>>,
    /// Controls v_k (one per interval).
    pub node_v: Vec<Vec<f64>>,
    /// The multipliers of the NLP's rows (defects, then path rows) from the
    /// last QP.
    pub multipliers: Vec<f64>,
    /// Each constraint's bound ([`Model::measure_names`] order).
    pub bounds: Vec<f64>,
    /// The solution re-simulated finely.
    pub fine: Trajectory,
    /// Every path constraint on `fine`.
    pub between_nodes: BetweenNodes,
    /// The largest violation on `fine` of any path constraint
    /// ([`BetweenNodes::max_violation`]).
    pub max_violation_between_nodes: f64,
}

/// The range of one quantity on a trajectory against its bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Excursion {
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Lower bound (−∞ for none).
    pub lo: f64,
    /// Upper bound (∞ for none).
    pub hi: f64,
}

impl Excursion {
    /// The range of `values` against `[lo, hi]`.
    pub fn of(values: impl Iterator<Item = f64>, (lo, hi): Bound) -> Self {
        let (min, max) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        Excursion { min, max, lo, hi }
    }

    /// How far the range leaves the bounds: `max(0, max − hi, lo − min)`.
    pub fn violation(&self) -> f64 {
        (self.max - self.hi).max(self.lo - self.min).max(0.0)
    }
}

/// Every path constraint on a (finely sampled) trajectory, per kind. v is
/// piecewise constant, so its bounds hold between the nodes if they hold at
/// them, and it has no entry.
#[derive(Clone, Debug, PartialEq)]
pub struct BetweenNodes {
    /// Each θᵢ against its bounds (NQ).
    pub theta: Vec<Excursion>,
    /// Each θ̇ᵢ against its bounds (NQ; ±∞ where unbounded, never violated).
    pub theta_dot: Vec<Excursion>,
    /// Each uᵢ against its bounds (NQ).
    pub u: Vec<Excursion>,
    /// Each constraint's quantity ([`Model::measure_names`] order, e.g. |σx|) against
    /// `[−∞, its bound]`.
    pub measures: Vec<Excursion>,
}

impl BetweenNodes {
    /// The path constraints of `spec` on `traj`; `bounds` are the model's
    /// constraint bounds ([`Model::measure_names`] order).
    pub fn of(traj: &Trajectory, spec: &OcpSpec, bounds: &[f64]) -> Self {
        let state = |offset: usize, bounds: &[Bound]| -> Vec<Excursion> {
            (bounds.iter().enumerate())
                .map(|(i, &b)| Excursion::of(traj.s.iter().map(|s| s[offset + i]), b))
                .collect()
        };
        let (nx, nv) = (spec.theta.len(), spec.theta_dot.len());
        BetweenNodes {
            theta: state(0, &spec.theta),
            theta_dot: state(nx, &spec.theta_dot),
            u: state(nx + nv, &spec.u),
            measures: (bounds.iter().enumerate())
                .map(|(c, &b)| {
                    let values = traj.measures.iter().map(|m| m[c]);
                    Excursion::of(values, (f64::NEG_INFINITY, b))
                })
                .collect(),
        }
    }

    /// The largest violation of any path constraint, each in its own unit
    /// (rad, rad/s, N·m, the measure's): zero exactly when all hold; the
    /// entries say which and by how much.
    pub fn max_violation(&self) -> f64 {
        (self.theta.iter())
            .chain(&self.theta_dot)
            .chain(&self.u)
            .chain(&self.measures)
            .map(Excursion::violation)
            .fold(0.0, f64::max)
    }
}

/// Solves the nominal OCP, from `guess` if given, and re-simulates the
/// result with `substeps` RK4 steps per integrator step; `log` sees every
/// SQP iteration.
///
/// `Err` only for bad input: a spec that [`OcpSpec::validate`] refuses for
/// `model`, a guess that does not [fit](Guess::fits) it, or no substep. A
/// solve that fails is `Ok`, with its [`NominalSolution::status`] and
/// message.
pub fn solve_nominal<M: Model>(
    model: &M,
    spec: OcpSpec,
    guess: Option<Guess>,
    settings: &SqpSettings,
    substeps: usize,
    log: impl FnMut(&IterationLog),
) -> Result<NominalSolution, SpecError> {
    spec.validate(model)?;
    if let Some(guess) = &guess {
        guess.fits(&spec, model.ns(), model.nq())?;
    }
    let mut found = Vec::new();
    check::at_least_one(&mut found, "substeps", substeps, "substep");
    SpecError::first(found)?;
    Ok(solve_valid(model, spec, guess, settings, substeps, log))
}

/// [`solve_nominal`] of a spec and guess known to be valid (checked, or
/// derived from a checked spec by the crate's schemes).
pub(crate) fn solve_valid<M: Model>(
    model: &M,
    spec: OcpSpec,
    guess: Option<Guess>,
    settings: &SqpSettings,
    substeps: usize,
    log: impl FnMut(&IterationLog),
) -> NominalSolution {
    let mut nlp = MultipleShooting::new(model, spec);
    if let Some(guess) = guess {
        nlp.warm_start(guess);
    }
    let result = sqp::solve(&mut nlp, settings, log);
    let spec = nlp.spec().clone();
    let (n, ns) = (spec.intervals, model.ns());
    let (node_s, node_v, time) = nlp.unpack(&result.x);
    let node_t = (0..=n).map(|k| time * k as f64 / n as f64).collect();
    let max_defect = defects(model, &nlp.rk4(), &node_s, &node_v, time);
    let mut bounds = vec![0.0; model.measure_names().len()];
    model.measure_bounds(&vec![0.0; ns], &vec![0.0; model.nw()], &mut bounds);
    let fine_rk4 = Rk4 {
        steps: spec.steps_per_interval * substeps,
        h: nlp.rk4().h / substeps as f64,
    };
    let fine = resimulate(model, &fine_rk4, &node_s[0], &node_v, time);
    let between_nodes = BetweenNodes::of(&fine, &spec, &bounds);
    NominalSolution {
        multipliers: result.multipliers,
        status: result.status,
        message: result.message,
        time,
        iterations: result.iterations,
        kkt_residual: result.kkt_residual,
        max_defect,
        node_t,
        node_s,
        node_v,
        bounds,
        fine,
        max_violation_between_nodes: between_nodes.max_violation(),
        between_nodes,
    }
}

/// `max |Φ(s_k, v_k, T) − s_{k+1}|` over the intervals.
fn defects<M: Model>(model: &M, rk4: &Rk4, s: &[Vec<f64>], v: &[Vec<f64>], t: f64) -> f64 {
    let mut work = Rk4Work::new(model);
    let mut end = vec![0.0; model.ns()];
    let mut worst: f64 = 0.0;
    for k in 0..v.len() {
        rk4.interval(
            model,
            &s[k],
            &v[k],
            t,
            &mut end,
            None,
            &mut work,
            |_, _, _| {},
        );
        worst = end
            .iter()
            .zip(&s[k + 1])
            .fold(worst, |m, (a, b)| m.max((a - b).abs()));
    }
    worst
}

/// Simulates from `s0` under the piecewise-constant controls `v` (one
/// interval each, `rk4` per interval), from one continuous initial state —
/// not from the nodes — recording every step.
pub fn resimulate<M: Model>(
    model: &M,
    rk4: &Rk4,
    s0: &[f64],
    v: &[Vec<f64>],
    time: f64,
) -> Trajectory {
    let mut work = Rk4Work::new(model);
    let w0 = vec![0.0; model.nw()];
    let measure = |s: &[f64]| {
        let mut m = vec![0.0; model.measure_names().len()];
        model.measures(s, &w0, &mut m);
        m
    };
    let dt = time * rk4.h;
    let mut traj = Trajectory {
        t: vec![0.0],
        s: vec![s0.to_vec()],
        measures: vec![measure(s0)],
    };
    let mut x = s0.to_vec();
    let mut end = vec![0.0; model.ns()];
    for (k, vk) in v.iter().enumerate() {
        let t0 = k as f64 * rk4.steps as f64 * dt;
        rk4.interval(
            model,
            &x,
            vk,
            time,
            &mut end,
            None,
            &mut work,
            |j, xj, _| {
                traj.t.push(t0 + j as f64 * dt);
                traj.s.push(xj.to_vec());
                traj.measures.push(measure(xj));
            },
        );
        x.copy_from_slice(&end);
    }
    traj
}
