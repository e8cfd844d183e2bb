//! Turns the arm by 1.875 rad in minimum time and prints how.

use vitrum_example_user::{TurntableArm, turn};

fn main() -> Result<(), vitrum::ocp::SpecError> {
    let arm = TurntableArm::default();
    let solution = turn(&arm, 1.875, 18.0, 12)?;
    println!(
        "{:?} in {} iterations: T = {:.6} s, largest violation between the nodes {:.1e}",
        solution.status, solution.iterations, solution.time, solution.max_violation_between_nodes
    );
    Ok(())
}
