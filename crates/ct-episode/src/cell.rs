//! One interface for every cell: [`prepare`] sets a cell up from its world (calibrations,
//! training; [`crate::measured`] splits it in two), and the prepared [`Cell`] runs episodes, each scored into an
//! [`EpisodeRecord`]. Batches, summaries, recordings and the command line work on any cell
//! through it; adding a cell means writing its stack and its `Cell` implementation.

use std::sync::Arc;

use ct_scene::WorldSpec;
use ct_types::PartKind;
use ct_types::sensor::SensorModel;

use crate::error::EpisodeError;
use crate::observer::Observer;
use crate::pipeline::Pipeline;
use crate::placement::PartSet;
use crate::record::{CellKind, EpisodeRecord};

/// A prepared cell: what every episode of a batch shares.
pub trait Cell: Sync {
    /// Which cell this is.
    fn kind(&self) -> CellKind;
    /// The world it was prepared from.
    fn world(&self) -> &WorldSpec;
    /// How preparation went (calibration residuals, training), for reports.
    fn preparation(&self) -> serde_json::Value;
    /// The same in one line for a person.
    fn preparation_summary(&self) -> String;
    /// Runs episode `index` of a batch seeded with `batch_seed`, showing it to `observer`.
    fn run_episode(&self, index: usize, batch_seed: u64, observer: &mut dyn Observer) -> EpisodeRecord;
}

/// Choices a batch makes about its episodes. Each applies to some cells only; a cell given
/// one that does not apply refuses it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CellOptions {
    /// KR16: which parts are laid out.
    pub parts: Option<PartSet>,
    /// KR16: the part to pick (default: drawn per episode).
    pub target: Option<PartKind>,
    /// Bin picking: parts in the heap (default: the world's `[heap] count`).
    pub heap_parts: Option<usize>,
    /// Meka: the controller, `mpc` or `ik` (default `mpc`).
    pub controller: Option<String>,
    /// Meka: the episode's simulated duration, seconds (default 30).
    pub duration_s: Option<f64>,
    /// Every cell: the conditions episodes are drawn under (default nominal).
    pub conditions: Option<crate::conditions::ConditionSet>,
    /// Every cell: the faults episodes run under (default none).
    pub faults: Option<crate::faults::FaultSet>,
}

/// The cell a world describes, from its sensor: a stereo pair is the KR16 cell, a
/// depth-from-defocus sensor the bin-picking cell, a time-of-flight camera the Meka cell.
pub fn cell_kind(world: &WorldSpec) -> Result<CellKind, EpisodeError> {
    let kinds: Vec<CellKind> = world
        .sensors
        .iter()
        .map(|s| match s.model {
            SensorModel::Stereo(_) => CellKind::Kr16Stereo,
            SensorModel::Defocus(_) => CellKind::BinPicking,
            SensorModel::Tof(_) => CellKind::MekaConveyor,
        })
        .collect();
    match kinds.as_slice() {
        [] => Err(EpisodeError::World { world: world.name.clone(), message: "has no sensor, so it is none of the cells (a stereo pair, a depth-from-defocus or a time-of-flight sensor)".into() }),
        [first, rest @ ..] if rest.iter().all(|k| k == first) => Ok(*first),
        _ => Err(EpisodeError::World { world: world.name.clone(), message: "has sensors of different cells; a world is one cell".into() }),
    }
}

/// Checks `options` against the cell `world` describes, before anything is prepared: an
/// option of another cell, a KR16 target that is not laid out, a heap size, controller or
/// duration out of range. [`prepare`] checks the same first; the command line calls this
/// before the output directory is made.
pub fn check_options(world: &WorldSpec, options: &CellOptions) -> Result<(), EpisodeError> {
    let kind = cell_kind(world)?;
    if (options.controller.is_some() || options.duration_s.is_some()) && kind != CellKind::MekaConveyor {
        return Err(EpisodeError::Options(format!("--controller and --duration apply to the Meka cell only, not to the {kind} cell of world {:?}", world.name)));
    }
    if options.heap_parts.is_some() && kind != CellKind::BinPicking {
        return Err(EpisodeError::Options(format!("--heap-parts applies to the bin-picking cell only, not to the {kind} cell of world {:?}", world.name)));
    }
    let refuse = |what: &str| EpisodeError::Options(format!("{what} applies to the KR16 cell only, not to the {kind} cell of world {:?}", world.name));
    if kind != CellKind::Kr16Stereo {
        if options.parts.is_some() {
            return Err(refuse("--parts"));
        }
        if options.target.is_some() {
            return Err(refuse("--target"));
        }
    }
    if kind == CellKind::Kr16Stereo
        && let Some(target) = options.target
    {
        let parts = options.parts.unwrap_or(crate::kr16::Kr16EpisodeConfig::default().parts);
        if !parts.kinds().contains(&target) {
            let laid_out: Vec<&str> = parts.kinds().iter().map(|k| k.name()).collect();
            return Err(EpisodeError::Options(format!("--target {target}: not among the parts --parts {} lays out ({})", parts.name(), laid_out.join(", "))));
        }
    }
    if let Some(n) = options.heap_parts
        && (n == 0 || n > 200)
    {
        return Err(EpisodeError::Options(format!("--heap-parts {n}: between 1 and 200")));
    }
    if let Some(c) = &options.controller {
        c.parse::<ct_control::TrackerKind>().map_err(|e| EpisodeError::Options(format!("--controller: {e}")))?;
    }
    if let Some(d) = options.duration_s
        && !(d.is_finite() && d > 0.0 && d <= 3600.0)
    {
        return Err(EpisodeError::Options(format!("--duration {d}: seconds in (0, 3600]")));
    }
    Ok(())
}

/// Prepares the cell `world` describes with `pipeline` (the cell's default when `None`),
/// drawing from `seed`: [`crate::measured::measure`] (calibrations, training), then
/// [`crate::measured::assemble`].
pub fn prepare(world: Arc<WorldSpec>, seed: u64, options: &CellOptions, pipeline: Option<&Pipeline>) -> Result<Box<dyn Cell>, EpisodeError> {
    check_options(&world, options)?;
    let measured = crate::measured::measure(&world, seed, pipeline)?;
    crate::measured::assemble(world, options, pipeline, measured)
}
