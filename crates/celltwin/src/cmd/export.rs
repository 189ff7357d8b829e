//! `celltwin export ...`: datasets for learning-based peers, rendered by the twin with their
//! ground truth.
//!
//! - `bop [WORLD] --frames N --out DIR`: the BOP format (module `bop`; models in `bop_model`).

mod bop;
mod bop_model;

use anyhow::Result;
use clap::{Args, Subcommand};

/// Arguments of `celltwin export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    pub which: Export,
}

/// The export formats.
#[derive(Debug, Subcommand)]
pub enum Export {
    /// A BOP dataset (models, gray, depth, masks, poses) of a cell's sensor: frame k is the scene episode k of `celltwin run` with the same world, seed and conditions starts from.
    Bop(bop::BopArgs),
}

/// Runs `celltwin export`.
pub fn run(args: &ExportArgs) -> Result<()> {
    match &args.which {
        Export::Bop(a) => bop::run(a),
    }
}
