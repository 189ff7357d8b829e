//! `celltwin pipeline show [CELL | FILE]`: every setting of a pipeline, the defaults
//! included, as a pipeline file (a starting point for a new one); `celltwin pipeline check
//! FILE`: parse and check a pipeline file, print its name, cell and digest.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::{Args, Subcommand};
use ct_episode::CellKind;

/// Arguments of `celltwin pipeline`.
#[derive(Debug, Args)]
pub struct PipelineArgs {
    #[command(subcommand)]
    pub what: PipelineCommand,
}

/// The pipeline commands.
#[derive(Debug, Subcommand)]
pub enum PipelineCommand {
    /// Print every setting of a pipeline (a cell's default, or a file over the defaults).
    Show {
        /// A cell (kr16_stereo, bin_picking, meka_conveyor) or a pipeline file.
        which: String,
    },
    /// Check a pipeline file: print its name, cell and digest, or what is wrong.
    Check {
        /// The pipeline file.
        file: PathBuf,
    },
}

/// Loads the pipeline `which` names: a cell's default or a file.
pub fn resolve(which: &str) -> Result<ct_episode::Pipeline> {
    if let Some(cell) = [CellKind::Kr16Stereo, CellKind::BinPicking, CellKind::MekaConveyor].into_iter().find(|k| k.name() == which) {
        return Ok(ct_episode::default_pipeline(cell));
    }
    let path = Path::new(which);
    if !path.exists() {
        bail!("{which}: no such pipeline file (or a cell: kr16_stereo, bin_picking, meka_conveyor)");
    }
    Ok(ct_episode::load_pipeline(path)?)
}

/// Runs `celltwin pipeline`.
pub fn run(args: &PipelineArgs) -> Result<()> {
    match &args.what {
        PipelineCommand::Show { which } => {
            let p = resolve(which)?;
            crate::out!("{}", p.to_toml());
            Ok(())
        }
        PipelineCommand::Check { file } => {
            let p = ct_episode::load_pipeline(file)?;
            crate::outln!("{}: pipeline {:?} of the {} cell, digest {}", file.display(), p.name, p.cell(), p.digest());
            Ok(())
        }
    }
}
