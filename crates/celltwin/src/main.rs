//! `celltwin`: the command line of the celltwin digital twin.
//!
//! Glue only: it parses arguments, finds world files (on disk, or the copies embedded in the
//! binary), calls the library crates and prints or writes their results. Errors are reported
//! once, as `celltwin: <what went wrong>` with their causes, and exit with status 2. A command
//! may choose another status for a result (`compare` exits 1 when the candidate regressed).

mod batch_files;
mod build_id;
mod cell_cache;
mod cmd;
mod input;
mod memory;
mod output;
mod resume;
mod shard;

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
    /// Run a batch of closed-loop episodes (or one shard of it), score them, and record them for Rerun.
    Run(cmd::run::RunArgs),
    /// Join the shards of a batch into the files of the unsharded run.
    Merge(cmd::merge::MergeArgs),
    /// Build a world, let it settle, and print what it holds.
    World(cmd::world::WorldArgs),
    /// Run one of the papers' experiments on the twin and compare with the paper.
    Experiment(cmd::experiment::ExperimentArgs),
    /// Show or check a pipeline file: every tunable of a cell's stack.
    Pipeline(cmd::pipeline::PipelineArgs),
    /// Perception on image files, real or exported from the twin: KR16 stereo pairs, bin-picking DFD pairs, Meka SR4000 frames.
    Vision(cmd::vision::VisionArgs),
    /// Compare a candidate batch with its baseline on the same seeds; exit 1 if it regressed.
    Compare(cmd::compare::CompareArgs),
    /// Write a dataset for learning-based peers: the BOP format of a cell's sensor, with ground truth.
    Export(cmd::export::ExportArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Inspect(args) => cmd::inspect::run(&args),
        Command::Render(args) => cmd::render::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Merge(args) => cmd::merge::run(&args),
        Command::World(args) => cmd::world::run(&args),
        Command::Experiment(args) => cmd::experiment::run(&args),
        Command::Vision(args) => cmd::vision::run(&args),
        Command::Pipeline(args) => cmd::pipeline::run(&args),
        Command::Export(args) => cmd::export::run(&args),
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
