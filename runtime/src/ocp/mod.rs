//! The nominal time-optimal OCP: problem, multiple-shooting transcription,
//! solution with the between-node check, multi-start.

mod multistart;
mod path;
pub mod problem;
mod solution;
mod transcription;

pub use multistart::{MultiStart, Start, StartReport, solve_multistart, spread_initial_times};
pub use path::piece_scales;
pub use problem::{Backoffs, Bound, Guess, GuessError, OcpSpec, PathConstraints};
pub use solution::{
    BetweenNodes, Excursion, NominalSolution, Trajectory, resimulate, solve_nominal,
};
pub use transcription::MultipleShooting;
