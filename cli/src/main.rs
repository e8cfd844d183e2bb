//! `vitrum`: evaluate, expand and solve Vitrum models.

mod controllers;
mod eval;
mod expand;
mod figures;
mod merge;
mod models;
mod mpc;
mod nominal;
mod paper;
mod paper_report;
mod partial;
mod report;
mod robust;
mod robust_guess;
mod run_record;
mod scenario_file;
mod shard;
mod simulate;
mod starts;
mod view;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "vitrum",
    version,
    about = "Time-optimal, robust MPC for arms carrying fragile payloads"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate a model's functions at one state and print them as JSON.
    Eval(eval::EvalArgs),
    /// Solve the nominal time-optimal OCP of a scenario; write JSON, CSV and figures.
    Nominal(nominal::NominalArgs),
    /// Solve the robust time-optimal problem of a scenario's `[robust]`
    /// table; write robust.json, the tube as CSV and figures.
    Robust(robust::RobustArgs),
    /// Simulate a controller in closed loop with the plant under noise,
    /// many times (Monte Carlo); write simulate_<controller>.json.
    Simulate(simulate::SimulateArgs),
    /// Combine the partial results of `simulate --shard I/N` into the
    /// report of the whole campaign; write simulate_<controller>.json.
    Merge(merge::MergeArgs),
    /// Run a controller for a real control loop: one JSON measurement per
    /// line on stdin, one JSON control per line on stdout.
    Mpc(mpc::MpcArgs),
    /// The whole case study: both plans, the three controllers in closed
    /// loop under noise; write montecarlo.json, the figures and a report.
    Paper(paper::PaperArgs),
    /// List the built-in models: name, states, inputs, disturbances,
    /// constraint pieces.
    Models,
    /// Print the Rust generated from a spec file, or its errors.
    Expand {
        /// The spec file.
        spec: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Eval(args) => eval::run(&args),
        Command::Nominal(args) => nominal::run(&args),
        Command::Robust(args) => robust::run(&args),
        Command::Simulate(args) => simulate::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Mpc(args) => mpc::run(&args),
        Command::Paper(args) => paper::run(&args),
        Command::Models => models::run(),
        Command::Expand { spec } => expand::run(&spec),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("{message}");
            ExitCode::FAILURE
        }
    }
}
