//! Solving the nominal OCP, and checking the solution between the nodes.

use super::problem::{Guess, OcpSpec};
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
    /// Each constraint's quantity (`M::MEASURES`) at each time.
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
    /// Controls v_k (one per piece).
    pub node_v: Vec<Vec<f64>>,
    /// Each constraint's bound (`M::MEASURES` order).
    pub bounds: Vec<f64>,
    /// The solution re-simulated finely.
    pub fine: Trajectory,
    /// Per constraint: the largest value of its quantity on `fine`.
    pub max_measures: Vec<f64>,
    /// `max(0, max over fine and constraints of quantity − bound)`.
    pub max_violation_between_nodes: f64,
}

/// Solves the nominal OCP, from `guess` if given, and re-simulates the
/// result with `substeps` RK4 steps per integrator step.
pub fn solve_nominal<M: Model>(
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
    let (n, ns, nq) = (spec.pieces, M::NS, M::NQ);
    let x = &result.x;
    let time = x[nlp.t()];
    let node_s: Vec<Vec<f64>> = (0..=n)
        .map(|k| x[MultipleShooting::<M>::s(k)..][..ns].to_vec())
        .collect();
    let node_v: Vec<Vec<f64>> = (0..n)
        .map(|k| x[MultipleShooting::<M>::v(k)..][..nq].to_vec())
        .collect();
    let node_t = (0..=n).map(|k| time * k as f64 / n as f64).collect();
    let max_defect = defects(model, &nlp.rk4(), &node_s, &node_v, time);
    let mut bounds = vec![0.0; M::MEASURES.len()];
    model.bounds(&vec![0.0; ns], &vec![0.0; M::NW], &mut bounds);
    let fine_rk4 = Rk4 {
        steps: spec.steps_per_piece * substeps,
        h: nlp.rk4().h / substeps as f64,
    };
    let fine = resimulate(model, &fine_rk4, &node_s[0], &node_v, time);
    let max_measures: Vec<f64> = (0..M::MEASURES.len())
        .map(|c| {
            fine.measures
                .iter()
                .map(|m| m[c])
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    let max_violation_between_nodes = max_measures
        .iter()
        .zip(&bounds)
        .map(|(m, b)| m - b)
        .fold(0.0, f64::max);
    NominalSolution {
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
        max_measures,
        max_violation_between_nodes,
    }
}

/// `max |Φ(s_k, v_k, T) − s_{k+1}|` over the pieces.
fn defects<M: Model>(model: &M, rk4: &Rk4, s: &[Vec<f64>], v: &[Vec<f64>], t: f64) -> f64 {
    let mut work = Rk4Work::new::<M>();
    let mut end = vec![0.0; M::NS];
    let mut worst: f64 = 0.0;
    for k in 0..v.len() {
        rk4.piece(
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

/// Simulates from `s0` under the piecewise-constant controls `v` (one piece
/// each, `rk4` per piece), from one continuous initial state — not from the
/// nodes — recording every step.
pub fn resimulate<M: Model>(
    model: &M,
    rk4: &Rk4,
    s0: &[f64],
    v: &[Vec<f64>],
    time: f64,
) -> Trajectory {
    let mut work = Rk4Work::new::<M>();
    let w0 = vec![0.0; M::NW];
    let measure = |s: &[f64]| {
        let mut m = vec![0.0; M::MEASURES.len()];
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
    let mut end = vec![0.0; M::NS];
    for (k, vk) in v.iter().enumerate() {
        let t0 = k as f64 * rk4.steps as f64 * dt;
        rk4.piece(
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
