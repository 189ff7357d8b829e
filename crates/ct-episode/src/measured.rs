//! The two halves of preparing a cell: what it *measures and trains* — calibrations and
//! classifiers, seconds of rendering and fitting, drawn from the preparation seed — and what
//! it *takes from its world and pipeline* — the robot's chain and IK, sensor settings, the
//! bins, the episode options — rebuilt in microseconds.
//!
//! [`measure`] does the first and returns it as plain, serialisable data ([`Measured`]);
//! [`assemble`] builds the cell from it and the world; [`crate::prepare`] is the two in a row.
//! A caller may keep a [`Measured`] and assemble cells from it again: the command line caches
//! it on disk, keyed by the world's files, the pipeline, the seed and the build. A cell
//! assembled from a [`Measured`] read back with [`Measured::from_json`] is the cell `prepare`
//! gives, when [`Measured::to_json`] round-trips (see [`Measured::round_trips`]).

use std::sync::Arc;

use ct_scene::WorldSpec;
use serde::{Deserialize, Serialize};

use crate::binpick::{BinCell, BinMeasured};
use crate::cell::{Cell, CellOptions, cell_kind, check_options};
use crate::error::EpisodeError;
use crate::kr16::{Kr16Cell, Kr16Measured};
use crate::meka::{MekaCell, MekaMeasured};
use crate::pipeline::{Pipeline, PipelineError};
use crate::record::CellKind;

/// What preparing a cell measured and trained, by cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Measured {
    /// The KR16 stereo cell: light, hand–eye estimate, classifier.
    Kr16Stereo(Kr16Measured),
    /// The bin-picking cell: DFD calibration, hand–eye estimate, recognition models.
    BinPicking(BinMeasured),
    /// The Meka conveyor cell: ToF-to-robot estimate, MLP.
    MekaConveyor(MekaMeasured),
}

impl Measured {
    /// The cell it was measured for.
    pub fn cell(&self) -> CellKind {
        match self {
            Measured::Kr16Stereo(_) => CellKind::Kr16Stereo,
            Measured::BinPicking(_) => CellKind::BinPicking,
            Measured::MekaConveyor(_) => CellKind::MekaConveyor,
        }
    }

    /// As JSON (floats written so that [`Self::from_json`] reads back the same bits).
    pub fn to_json(&self) -> Result<String, String> {
        serde_json::to_string(self).map_err(|e| e.to_string())
    }

    /// Read back from [`Self::to_json`]'s text, checked, with what serialising leaves out
    /// rebuilt (the bin cell's normalised database entries).
    pub fn from_json(json: &str) -> Result<Self, String> {
        let m: Self = serde_json::from_str(json).map_err(|e| e.to_string())?;
        match m {
            Measured::BinPicking(b) => Ok(Measured::BinPicking(b.validated().map_err(|e| e.to_string())?)),
            other => Ok(other),
        }
    }

    /// Its JSON, if reading that back gives this value and the same text again: exact
    /// floats, no field lost. `Err` says what does not round-trip (a value that cannot be
    /// written as JSON, such as a NaN, is one); such a value must not be stored.
    pub fn round_trips(&self) -> Result<String, String> {
        let json = self.to_json()?;
        let back = Self::from_json(&json).map_err(|e| format!("does not read back: {e}"))?;
        if &back != self {
            return Err("reads back as another value".into());
        }
        if back.to_json()? != json {
            return Err("reads back as a value written otherwise".into());
        }
        Ok(json)
    }
}

/// `pipeline`, or the default of the cell `world` describes.
fn resolve(world: &WorldSpec, pipeline: Option<&Pipeline>) -> Result<(CellKind, Pipeline), EpisodeError> {
    let kind = cell_kind(world)?;
    let pipeline = pipeline.cloned().unwrap_or_else(|| crate::pipeline::default_for(kind));
    Ok((kind, pipeline))
}

fn wrong(e: PipelineError) -> EpisodeError {
    EpisodeError::Options(e.to_string())
}

/// Measures and trains what the cell `world` describes needs, with `pipeline` (the cell's
/// default when `None`), drawing from `seed`: the slow half of [`crate::prepare`].
pub fn measure(world: &Arc<WorldSpec>, seed: u64, pipeline: Option<&Pipeline>) -> Result<Measured, EpisodeError> {
    let (kind, pipeline) = resolve(world, pipeline)?;
    Ok(match kind {
        CellKind::Kr16Stereo => Measured::Kr16Stereo(Kr16Cell::measure(world, seed, pipeline.kr16().map_err(wrong)?)?),
        CellKind::BinPicking => Measured::BinPicking(BinCell::measure(world, seed, pipeline.bin().map_err(wrong)?)?),
        CellKind::MekaConveyor => Measured::MekaConveyor(MekaCell::measure(world, seed, pipeline.meka().map_err(wrong)?)?),
    })
}

/// The cell `world` describes, with `pipeline` (the cell's default when `None`) and
/// `options`, from what [`measure`] measured for that world and pipeline: the fast half of
/// [`crate::prepare`]. A [`Measured`] of another cell is refused; one measured for another
/// world or pipeline of the same cell is not detected (the caller keys what it keeps).
pub fn assemble(world: Arc<WorldSpec>, options: &CellOptions, pipeline: Option<&Pipeline>, measured: Measured) -> Result<Box<dyn Cell>, EpisodeError> {
    check_options(&world, options)?;
    let (kind, pipeline) = resolve(&world, pipeline)?;
    if measured.cell() != kind {
        return Err(EpisodeError::World { world: world.name.clone(), message: format!("is the {kind} cell; the preparation given is of the {} cell", measured.cell()) });
    }
    match measured {
        Measured::Kr16Stereo(m) => {
            let mut cell = Kr16Cell::assemble(world, pipeline.kr16().map_err(wrong)?, &pipeline.name, m)?;
            if let Some(parts) = options.parts {
                cell.episode.parts = parts;
            }
            if options.target.is_some() {
                cell.episode.target = options.target;
            }
            if let Some(c) = &options.conditions {
                cell.conditions = c.clone();
            }
            if let Some(f) = &options.faults {
                cell.faults = f.clone();
            }
            Ok(Box::new(cell))
        }
        Measured::BinPicking(m) => {
            let mut cell = BinCell::assemble(world, pipeline.bin().map_err(wrong)?, &pipeline.name, m)?;
            if let Some(n) = options.heap_parts {
                cell.episode.parts = Some(n);
            }
            if let Some(c) = &options.conditions {
                cell.conditions = c.clone();
            }
            if let Some(f) = &options.faults {
                cell.faults = f.clone();
            }
            Ok(Box::new(cell))
        }
        Measured::MekaConveyor(m) => {
            let mut cell = MekaCell::assemble(world, pipeline.meka().map_err(wrong)?, &pipeline.name, m)?;
            if let Some(c) = &options.controller {
                cell.episode.controller = c.clone();
            }
            if let Some(d) = options.duration_s {
                cell.episode.duration_s = d;
            }
            if let Some(c) = &options.conditions {
                cell.conditions = c.clone();
            }
            if let Some(f) = &options.faults {
                cell.faults = f.clone();
            }
            Ok(Box::new(cell))
        }
    }
}
