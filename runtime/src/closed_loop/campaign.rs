//! Monte Carlo campaigns: many seeded runs of one controller, in parallel,
//! and what they add up to.

use super::{ClosedLoop, Controller, Noise, Run, Violations};
use crate::Model;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::ops::Range;

/// The runs `runs` (e.g. `0..200`, or a shard's part of them) of a
/// campaign, a fresh clone of `controller` each, run k under
/// `noises[k % len]` with the generator seeded by `seed + k` (so a run is
/// reproducible alone, in any part and whatever the threads), in parallel;
/// `done` is called after each run (a progress bar).
pub fn campaign<M, C>(
    plant: &ClosedLoop<M>,
    controller: &C,
    noises: &[Noise],
    runs: Range<usize>,
    seed: u64,
    done: impl Fn(&Run) + Sync,
) -> Vec<Run>
where
    M: Model + Sync,
    C: Controller + Clone + Sync,
{
    runs.into_par_iter()
        .map(|k| {
            let mut r = ChaCha8Rng::seed_from_u64(seed.wrapping_add(k as u64));
            let run = plant.run(&mut controller.clone(), noises[k % noises.len()], &mut r);
            done(&run);
            run
        })
        .collect()
}

/// The statistics of a campaign.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Runs.
    pub runs: usize,
    /// Runs with any path-constraint violation (> 0).
    pub violating_runs: usize,
    /// Runs that violated a constraint piece (the strain) …
    pub piece_violating_runs: usize,
    /// … a bound of θ …
    pub theta_violating_runs: usize,
    /// … of θ̇ …
    pub theta_dot_violating_runs: usize,
    /// … of u …
    pub torque_violating_runs: usize,
    /// … of v.
    pub input_violating_runs: usize,
    /// Runs that left their tube (0 without tubes).
    pub tube_escapes: usize,
    /// Runs that stopped early (the integrator failed).
    pub failed_runs: usize,
    /// The largest `|m|/β` of a measure (σ/τ) over all runs.
    pub max_measure_ratio: f64,
    /// The largest `(s − q)ᵀ Q⁻¹ (s − q)` (`None`: no tube).
    pub max_excursion: Option<f64>,
    /// The largest violation of each kind over all runs.
    pub violations: Violations,
    /// Arrival times: smallest, median, largest (s).
    pub arrival: [f64; 3],
    /// Re-plans …
    pub replans: usize,
    /// … and those that kept the old plan.
    pub failed_replans: usize,
    /// Re-solve wall times over all runs: median, 99th percentile, largest
    /// (s; 0 without re-solves).
    pub solve_seconds: [f64; 3],
}

impl Summary {
    /// The statistics of `runs` (at least one).
    pub fn of(runs: &[Run]) -> Summary {
        let count =
            |f: &dyn Fn(&Violations) -> f64| runs.iter().filter(|r| f(&r.violations) > 0.0).count();
        let mut arrival: Vec<f64> = runs.iter().map(|r| r.arrival).collect();
        let mut solves: Vec<f64> = runs.iter().flat_map(|r| r.solve_seconds.clone()).collect();
        let excursions = runs.iter().filter_map(|r| r.excursion);
        Summary {
            runs: runs.len(),
            violating_runs: count(&|v| v.worst()),
            piece_violating_runs: count(&|v| v.pieces),
            theta_violating_runs: count(&|v| v.theta),
            theta_dot_violating_runs: count(&|v| v.theta_dot),
            torque_violating_runs: count(&|v| v.torque),
            input_violating_runs: count(&|v| v.input),
            tube_escapes: runs.iter().filter(|r| r.excursion > Some(1.0)).count(),
            failed_runs: runs.iter().filter(|r| r.error.is_some()).count(),
            max_measure_ratio: runs.iter().map(|r| r.measure_ratio).fold(0.0, f64::max),
            max_excursion: excursions.reduce(f64::max),
            violations: (runs.iter()).fold(Violations::NONE, |a, r| a.max(r.violations)),
            arrival: spread(&mut arrival, 0.5),
            replans: runs.iter().map(|r| r.replans).sum(),
            failed_replans: runs.iter().map(|r| r.failed_replans).sum(),
            solve_seconds: {
                let [_, median, max] = spread(&mut solves, 0.5);
                let [_, p99, _] = spread(&mut solves, 0.99);
                [median, p99, max]
            },
        }
    }
}

/// Smallest, `q`-quantile (nearest rank) and largest of `x` (zeros if empty).
fn spread(x: &mut [f64], q: f64) -> [f64; 3] {
    if x.is_empty() {
        return [0.0; 3];
    }
    x.sort_by(f64::total_cmp);
    let rank = ((q * x.len() as f64).ceil() as usize).clamp(1, x.len());
    [x[0], x[rank - 1], x[x.len() - 1]]
}
