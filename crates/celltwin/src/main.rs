//! `celltwin`: the command line of the celltwin digital twin.
//!
//! Glue only: it parses arguments, finds world files (on disk, or the copies embedded in the
//! binary), calls the library crates and prints or writes their results. Errors are reported
//! once, as `celltwin: <what went wrong>` with their causes, and exit with status 2. A command
//! may choose another status for a result (`compare` exits 1 when the candidate regressed).

mod cmd;
mod input;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// A physics-simulated digital twin of three robotic grasping cells.
#[derive(Debug, Parser)]
#[command(name = "celltwin", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// List what an `.rrd` recording holds: recordings, entities, rows, simulated time.
    Inspect(cmd::inspect::InspectArgs),
    /// Render what a world's sensors see, with ground truth, to PNG and JSON files.
    Render(cmd::render::RenderArgs),
    /// Run a batch of closed-loop episodes, score them, and record them for Rerun.
    Run(cmd::run::RunArgs),
    /// Build a world, let it settle, and print what it holds.
    World(cmd::world::WorldArgs),
    /// Run one of the papers' experiments on the twin and compare with the paper.
    Experiment(cmd::experiment::ExperimentArgs),
    /// Recognition on image files: describe, train, classify, light calibration, export from the twin.
    Vision(cmd::vision::VisionArgs),
    /// Compare a candidate batch with its baseline on the same seeds; exit 1 if it regressed.
    Compare(cmd::compare::CompareArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => cmd::inspect::run(&args),
        Command::Render(args) => cmd::render::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::World(args) => cmd::world::run(&args),
        Command::Experiment(args) => cmd::experiment::run(&args),
        Command::Vision(args) => cmd::vision::run(&args),
        // The one command whose success has two statuses: 0 (no regression) and 1.
        Command::Compare(args) => match cmd::compare::run(&args) {
            Ok(status) => return status,
            Err(err) => Err(err),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("celltwin: {err:#}");
            ExitCode::from(2)
        }
    }
}
