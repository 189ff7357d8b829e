//! `celltwin vision ...`: each cell's recognition stack on image files, real or exported from
//! the twin. Only the images and the calibration and model files named on the command line
//! reach perception; ground truth is written by the export commands, beside the images, for
//! scoring by hand or by tests.
//!
//! - KR16 cell (rectified Bumblebee2 pairs; files and formats in `kr16`): `describe`,
//!   `train`, `classify`, `light`, `export DIR [WORLD]`.
//! - Bin-picking cell (DFD near/far pairs; files and formats in `dfd`):
//!   `dfd --near N.png --far F.png --calib dfd.json --models models.json --out DIR` writes the
//!   depth, confidence, edges, regions and the recognised parts with their poses;
//!   `export-dfd [WORLD] --out DIR` writes heaps rendered by the twin with the calibration and
//!   models the bin cell prepares itself (module `dfd_export`).
//! - Meka cell (SR4000 frames; files and formats in `tof`):
//!   `tof --distance D.png --amplitude A.png --calib calib.json --net mlp.json --out DIR`
//!   writes the belt box, the target and the regions with their class;
//!   `export-tof [WORLD] --out DIR` writes labelled frames rendered by the twin and the
//!   camera's calibration; `train-tof DIR --out mlp.json` trains the target classifier on such
//!   a folder, the way the Meka cell trains it (module `tof_export`).
//!
//! Every command refuses bad input with an error that names the file (and the field or pixel)
//! and exits with status 2.
//! An image of more than 16 Mpx is refused by its header, before its pixels are decoded
//! (`files::MAX_IMAGE_PIXELS`).

mod dfd;
mod dfd_export;
mod files;
mod kr16;
mod kr16_net;
pub(crate) mod load;
mod tof;
mod tof_export;

use anyhow::Result;
use clap::{Args, Subcommand};

/// Arguments of `celltwin vision`.
#[derive(Debug, Args)]
pub struct VisionArgs {
    #[command(subcommand)]
    pub which: Vision,
}

/// The vision commands.
#[derive(Debug, Subcommand)]
pub enum Vision {
    /// KR16: print the descriptor of the largest object of a rectified stereo pair as JSON.
    Describe(kr16::DescribeArgs),
    /// KR16: train a Fuzzy ARTMAP network on a folder of labelled pairs (DIR/<class>/<name>_left.png + _right.png, DIR/rig.json).
    Train(kr16_net::TrainArgs),
    /// KR16: classify the largest object of a pair, or of every pair of a folder.
    Classify(kr16_net::ClassifyArgs),
    /// KR16: measure the light direction from an image of a matte sphere (for shape from shading).
    Light(kr16::LightArgs),
    /// KR16: write labelled pairs rendered by the twin (the recognition experiment's views).
    Export(kr16::ExportArgs),
    /// Bin picking: depth from defocus and part recognition on a near/far image pair.
    Dfd(dfd::DfdArgs),
    /// Bin picking: write heaps rendered by the twin, the DFD calibration and the recognition models.
    ExportDfd(dfd_export::ExportDfdArgs),
    /// Meka: the belt box, the target cylinder and the classified regions of an SR4000 frame.
    Tof(tof::TofArgs),
    /// Meka: write labelled SR4000 frames rendered by the twin and the camera's calibration.
    ExportTof(tof_export::ExportTofArgs),
    /// Meka: train the target classifier (MLP) on a folder of labelled frames.
    TrainTof(tof_export::TrainTofArgs),
}

/// Runs `celltwin vision ...`.
pub fn run(args: &VisionArgs) -> Result<()> {
    match &args.which {
        Vision::Describe(a) => kr16::describe(a),
        Vision::Train(a) => kr16_net::train(a),
        Vision::Classify(a) => kr16_net::classify(a),
        Vision::Light(a) => kr16::light(a),
        Vision::Export(a) => kr16::export(a),
        Vision::Dfd(a) => dfd::run(a),
        Vision::ExportDfd(a) => dfd_export::run(a),
        Vision::Tof(a) => tof::run(a),
        Vision::ExportTof(a) => tof_export::export(a),
        Vision::TrainTof(a) => tof_export::train(a),
    }
}
