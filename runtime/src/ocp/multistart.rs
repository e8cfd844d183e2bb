//! Multi-start of the nominal OCP: the best minimum, not the first one.
//!
//! The time-optimal OCP has many local minima, and which one the SQP reaches
//! depends on where it starts (bench/README.md). [`solve_multistart`] solves
//! from several starts in parallel and keeps the lowest T; each start is an
//! ordinary [`solve_nominal`], so start i ends exactly where a single solve
//! from it ends, and the result does not depend on the threads' schedule.

use super::check::{self, SpecError};
use super::problem::{Bound, Guess, OcpSpec};
use super::solution::{NominalSolution, solve_valid};
use crate::Model;
use crate::sqp::{IterationLog, SqpSettings, SqpStatus};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::time::Instant;

/// Where one solve of a multi-start begins.
#[derive(Clone, Debug, PartialEq)]
pub enum Start {
    /// The default guess (docs/problems.md) with `T = T₀`: this T₀ in
    /// place of the problem's `initial_time`.
    InitialTime(f64),
    /// A full guess, e.g. an earlier solution.
    Guess(Guess),
}

impl Start {
    /// The T the solve starts from (s).
    pub fn initial_time(&self) -> f64 {
        match self {
            Start::InitialTime(t) => *t,
            Start::Guess(g) => g.time(),
        }
    }
}

/// How one start ended.
#[derive(Clone, Debug, PartialEq)]
pub struct StartReport {
    /// The T it started from (s).
    pub initial_time: f64,
    /// Whether it started from a full [`Guess`].
    pub from_guess: bool,
    /// How its SQP ended.
    pub status: SqpStatus,
    /// Why, when not solved.
    pub message: String,
    /// Its final T (s).
    pub time: f64,
    /// Its SQP iterations.
    pub iterations: usize,
    /// Wall time of its solve and re-simulation (s).
    pub solve_seconds: f64,
}

/// The outcome of [`solve_multistart`].
#[derive(Clone, Debug, PartialEq)]
pub struct MultiStart {
    /// The winning start's solution.
    pub best: NominalSolution,
    /// The winner's index in the starts.
    pub winner: usize,
    /// Every start, in the order given.
    pub starts: Vec<StartReport>,
}

/// The first `k` of a nested sequence of initial times around `t0` within
/// `[lo, hi]` (`0 < lo`): `t0` itself, then factors `2^(±j/2)`
/// (T₀√2, T₀/√2, 2T₀, T₀/2, …) while either side is within the bounds,
/// then the geometric midpoints of those steps (`2^(±(2j−1)/4)`), and so on.
/// Nested, so more starts never drop one; geometric, because the minima lie
/// near T* whatever its scale. Only `t0` if `lo = hi` or `t0` is outside.
pub fn spread_initial_times(t0: f64, (lo, hi): Bound, k: usize) -> Vec<f64> {
    let mut times = vec![t0];
    times.truncate(k);
    let within = |t: f64| (lo..=hi).contains(&t);
    // Round r takes exponents m / 2^(r+1), m = 1, 2, 3, … in round 0 and
    // the odd m (the midpoints) in the later rounds.
    let mut round = 0;
    while times.len() < k && lo < hi && within(t0) {
        let denominator = 2f64.powi(round + 1);
        let mut m = 1;
        while times.len() < k {
            let factor = 2f64.powf(f64::from(m) / denominator);
            let (up, down) = (t0 * factor, t0 / factor);
            if !within(up) && !within(down) {
                break;
            }
            for t in [up, down] {
                if within(t) && times.len() < k {
                    times.push(t);
                }
            }
            m += if round == 0 { 1 } else { 2 };
        }
        round += 1;
    }
    times
}

/// Solves the nominal OCP `spec` from every start in parallel (rayon's
/// pool) and returns the best: the solved start of lowest T, ties to the
/// lower index. If none solved, the best status (max-iterations, then
/// infeasible, then numerical error) of smallest continuity defect, with a
/// message that says so. `log` receives each start's index and iterations.
///
/// `Err` only for bad input, as [`solve_nominal`](super::solve_nominal):
/// the spec, a start (`starts[i]`: an initial time outside `spec.time`, a
/// guess that does not fit), no start at all, no substep.
pub fn solve_multistart<M: Model>(
    model: &M,
    spec: &OcpSpec,
    starts: Vec<Start>,
    settings: &SqpSettings,
    substeps: usize,
    log: impl Fn(usize, &IterationLog) + Sync,
) -> Result<MultiStart, SpecError> {
    spec.validate(model)?;
    let mut found = Vec::new();
    check::at_least_one(&mut found, "starts", starts.len(), "start");
    check::at_least_one(&mut found, "substeps", substeps, "substep");
    for (i, start) in starts.iter().enumerate() {
        match start {
            Start::InitialTime(t) => check::within(
                &mut found,
                format!("starts[{i}]"),
                (*t, None),
                "time",
                spec.time,
            ),
            Start::Guess(g) => {
                if let Err(e) = g.fits(spec, model.ns(), model.nq()) {
                    found.push(SpecError {
                        field: format!("starts[{i}].{}", e.field),
                        problem: e.problem,
                    });
                }
            }
        }
    }
    SpecError::first(found)?;
    let (solutions, starts): (Vec<NominalSolution>, Vec<StartReport>) = starts
        .into_par_iter()
        .enumerate()
        .map(|(i, start)| {
            let (mut spec, initial_time) = (spec.clone(), start.initial_time());
            let from_guess = matches!(start, Start::Guess(_));
            let guess = match start {
                Start::InitialTime(t) => {
                    spec.initial_time = t;
                    None
                }
                Start::Guess(g) => Some(g),
            };
            let started = Instant::now();
            let solution = solve_valid(model, spec, guess, settings, substeps, |l| log(i, l));
            let report = StartReport {
                initial_time,
                from_guess,
                status: solution.status,
                message: solution.message.clone(),
                time: solution.time,
                iterations: solution.iterations,
                solve_seconds: started.elapsed().as_secs_f64(),
            };
            (solution, report)
        })
        .unzip();
    let winner = (0..solutions.len())
        .min_by(|&a, &b| better(&solutions[a], &solutions[b]))
        .expect("at least one start");
    let mut best = solutions.into_iter().nth(winner).expect("the winner");
    if best.status != SqpStatus::Solved && starts.len() > 1 {
        let statuses: Vec<String> = starts.iter().map(|s| format!("{:?}", s.status)).collect();
        best.message = format!(
            "none of the {} starts solved ({}); start {winner} (T₀ = {} s) has the best status: {}",
            starts.len(),
            statuses.join(", "),
            starts[winner].initial_time,
            best.message
        );
    }
    Ok(MultiStart {
        best,
        winner,
        starts,
    })
}

/// Orders solutions best first: by status, then solved ones by T and the
/// others by their continuity defect (the closest to feasible).
fn better(a: &NominalSolution, b: &NominalSolution) -> Ordering {
    let rank = |s: &NominalSolution| match s.status {
        SqpStatus::Solved => 0,
        SqpStatus::MaxIterations => 1,
        SqpStatus::Infeasible => 2,
        SqpStatus::NumericalError => 3,
    };
    let figure = |s: &NominalSolution| match s.status {
        SqpStatus::Solved => s.time,
        _ => s.max_defect,
    };
    (rank(a).cmp(&rank(b))).then(figure(a).total_cmp(&figure(b)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equal to rounding (`powf` need not round as `sqrt` does).
    fn assert_near(a: &[f64], b: &[f64]) {
        let near = |(x, y): (&f64, &f64)| (x - y).abs() <= 1e-15 * y;
        assert!(
            a.len() == b.len() && a.iter().zip(b).all(near),
            "{a:?} vs {b:?}"
        );
    }

    #[test]
    fn initial_times_spread_geometrically_and_nest() {
        let r = 2f64.sqrt();
        let times = spread_initial_times(1.0, (0.05, 10.0), 5);
        assert_near(&times, &[1.0, r, 1.0 / r, 2.0, 0.5]);
        assert_eq!(spread_initial_times(1.0, (0.05, 10.0), 3), times[..3]);
        assert!(spread_initial_times(1.0, (0.05, 10.0), 0).is_empty());
        // At the upper bound only the lower side has room; then midpoints.
        let times = spread_initial_times(1.0, (0.6, 1.0), 4);
        let midpoints = [2f64.powf(-0.25), 2f64.powf(-0.125)];
        assert_near(&times, &[1.0, 1.0 / r, midpoints[0], midpoints[1]]);
        assert!(times.iter().all(|t| (0.6..=1.0).contains(t)));
        // A fixed T, or a T₀ outside the bounds, gives one start only.
        assert_eq!(spread_initial_times(2.0, (2.0, 2.0), 3), [2.0]);
        assert_eq!(spread_initial_times(3.0, (1.0, 2.0), 3), [3.0]);
    }
}
