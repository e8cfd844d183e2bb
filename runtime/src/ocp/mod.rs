//! The nominal time-optimal OCP: problem (built and checked by
//! [`OcpSpec::builder`]), multiple-shooting transcription, solution with
//! the between-node check, multi-start.

mod builder;
pub(crate) mod check;
mod multistart;
mod path;
pub mod problem;
mod rest;
mod solution;
mod transcription;
mod validate;

pub use builder::OcpBuilder;
pub use check::{Problem, SpecError};
pub use multistart::{MultiStart, Start, StartReport, solve_multistart, spread_initial_times};
pub use path::piece_scales;
pub use problem::{Backoffs, Bound, Guess, OcpSpec, PathConstraints};
pub use rest::{at_rest, holding_torques};
pub(crate) use solution::solve_valid;
pub use solution::{
    BetweenNodes, Excursion, NominalSolution, Trajectory, resimulate, solve_nominal,
};
pub use transcription::MultipleShooting;
