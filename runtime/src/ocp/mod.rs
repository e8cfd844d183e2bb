//! The nominal time-optimal OCP: problem, multiple-shooting transcription,
//! solution with the between-node check.

pub mod problem;
mod path;
mod solution;
mod transcription;

pub use problem::{Bound, Guess, GuessError, OcpSpec, PathConstraints};
pub use solution::{NominalSolution, Trajectory, resimulate, solve_nominal};
pub use transcription::MultipleShooting;
