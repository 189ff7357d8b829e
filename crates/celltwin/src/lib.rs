//! `celltwin`: the command line of the celltwin digital twin, as a library.
//!
//! Glue only: it parses arguments, finds world files (on disk, or the copies embedded in the
//! binary), calls the library crates and prints or writes their results. Errors are reported
//! once, as `celltwin: <what went wrong>` with their causes, and exit with status 2. A command
//! may choose another status for a result (`compare` exits 1 when the candidate regressed).
//!
//! The binary (`src/main.rs`) is [`main`]. [`run_args`] runs one command line and returns
//! the error instead of printing it: the fuzz targets in `fuzz/` call it, so
//! they run exactly the code a user's `celltwin vision ...` runs.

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

use clap::{FromArgMatches as _, Parser, Subcommand};

/// The version line: the crate version and the commit it was built from.
const VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("CELLTWIN_GIT_COMMIT"), ")");

/// What `celltwin help` and `celltwin --help` add below the commands: the cells, and what
/// each command does for each.
const OVERVIEW: &str = "\
The cells (a world's sensor says which cell it is):
  kr16_stereo     a KUKA KR16 picks the named part among look-alikes, recognised from a
                  Bumblebee2 stereo pair (contour, form, depth; Fuzzy ARTMAP)
  bin_picking     a KR16 with a suction cup empties a heap in a bin, seen by depth from
                  defocus (two focus settings, a stripe projector)
  meka_conveyor   a Meka 7-DOF arm tracks a cylinder on a conveyor, seen by an SR4000
                  time-of-flight camera, and never enters the belt's box (MPC)

What each command does for each cell (WORLD defaults to worlds/kr16_stereo.toml; every
command that writes files takes --out DIR, default out/ where it has one):
  run [WORLD]           closed-loop episodes of any cell, scored (episodes.jsonl,
                        summary.json) and recorded for Rerun (<world>.rrd)
  compare BASE CAND     any cell: a candidate batch against its baseline, same seeds
  experiment NAME       kr16-recognition, bin-picking, meka-recognition: a paper's experiment
  render [WORLD]        any cell: what its sensors see, with ground truth, as PNG and JSON
  world [WORLD]         any cell: build the world, let it settle, print what it holds
  pipeline show CELL    any cell: every tunable of its stack, as the TOML a pipeline file sets
  vision ...            perception on image files: describe/train/classify/light/export (KR16),
                        dfd/export-dfd (bin picking), tof/export-tof/train-tof (Meka)
  export bop [WORLD]    any cell: a BOP dataset of its sensor for learning-based peers
  merge DIR             any cell: join the shards of a batch run with --shard I/N
  inspect RRD           any cell's recording: what it holds
  bench [WHAT]          timings beside shared/peers/ (episode --cell kr16|bin|meka)

`-h` gives a command's options in brief, `--help` in full. Bad input exits 2 with a message
naming what and where; `compare` exits 1 when the candidate regressed.";

/// A physics-simulated digital twin of three robotic grasping cells.
#[derive(Debug, Parser)]
#[command(name = "celltwin", version = VERSION, about, long_about = None, after_long_help = OVERVIEW)]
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
    /// Time the twin's jobs on the peers' scenes (physics, render, tof, stereo, episode), to run beside shared/peers/.
    Bench(cmd::bench::BenchArgs),
}

/// The `celltwin` binary: parses the process's arguments (clap prints usage errors and exits
/// with status 2), runs the command, and reports an error once as `celltwin: ...` with
/// status 2.
pub fn main() -> ExitCode {
    let cli = match parse(std::env::args_os()) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    match dispatch(cli.command) {
        Ok(status) => status,
        Err(err) => {
            eprintln!("celltwin: {err:#}");
            ExitCode::from(2)
        }
    }
}

/// Runs the command line `args` (the program name first, as in `std::env::args_os`): the
/// command's exit status when it ran (0, or 1 for a regressed `compare`), or the error the
/// binary would report with status 2 (a usage error included).
pub fn run_args<I, T>(args: I) -> anyhow::Result<ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    dispatch(parse(args)?.command)
}

/// The command line `args` parsed by [`command`].
fn parse<I, T>(args: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    command().try_get_matches_from(args).and_then(|mut m| Cli::from_arg_matches_mut(&mut m))
}

/// The command line, each (sub)command's usage line fixed to the one its `--help` shows:
/// clap's error messages otherwise print a usage made of the arguments given (`Usage:
/// celltwin run <WORLD>` for a world given, where `--help` says `[WORLD]`).
fn command() -> clap::Command {
    fn fix(mut cmd: clap::Command) -> clap::Command {
        let names: Vec<String> = cmd.get_subcommands().map(|c| c.get_name().to_string()).collect();
        for name in names {
            cmd = cmd.mut_subcommand(&name, |sub| {
                let usage = sub.clone().render_usage().to_string();
                let usage = usage.trim_start_matches("Usage:").trim().to_string();
                fix(sub.override_usage(usage))
            });
        }
        cmd
    }
    let mut cmd = <Cli as clap::CommandFactory>::command();
    cmd.build();
    fix(cmd)
}

fn dispatch(command: Command) -> anyhow::Result<ExitCode> {
    let result = match command {
        Command::Inspect(args) => cmd::inspect::run(&args),
        Command::Render(args) => cmd::render::run(&args),
        Command::Run(args) => cmd::run::run(&args),
        Command::Merge(args) => cmd::merge::run(&args),
        Command::World(args) => cmd::world::run(&args),
        Command::Experiment(args) => cmd::experiment::run(&args),
        Command::Vision(args) => cmd::vision::run(&args),
        Command::Pipeline(args) => cmd::pipeline::run(&args),
        Command::Export(args) => cmd::export::run(&args),
        Command::Bench(args) => cmd::bench::run(&args),
        // The one command whose success has two statuses: 0 (no regression) and 1.
        Command::Compare(args) => return cmd::compare::run(&args),
    };
    result.map(|()| ExitCode::SUCCESS)
}
