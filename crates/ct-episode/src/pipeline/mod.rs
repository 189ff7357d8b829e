//! Pipeline files: every tunable of a cell's stack in one typed, documented TOML file.
//!
//! A pipeline is what an engineer changes when they change an algorithm: recognition
//! settings, classifier and voters, grasp heights and forces, RANSAC tolerances, MPC horizon
//! and margin. A world says *where* the cell is; a pipeline says *how* it works. The defaults
//! are the files in the repository's `pipelines/` directory (embedded in the binary, see
//! [`default_for`]); a file names its cell and overrides only the keys it sets:
//!
//! ```toml
//! name = "single-network"
//! cell = "kr16_stereo"
//!
//! [recognition]
//! classifier = "single"
//! features = "bof+sfs+depth"
//! ```
//!
//! Unknown keys, keys of another cell's tables, values of the wrong type and values out of
//! range are errors that name the file and the field. A pipeline's [`Pipeline::digest`] is a
//! hash of its settings (not of its text: comments and layout do not change it), written in
//! every record so batches of different pipelines are never mistaken for one another.

mod bin;
mod kr16;
mod meka;
mod merge;

use std::path::Path;

use ct_types::Fnv64;
use serde::{Deserialize, Serialize};

pub use bin::{BinPick, BinPipeline};
pub use kr16::{Kr16Classifier, Kr16Grasp, Kr16Pipeline, Kr16Recognition};
pub use meka::{MekaPipeline, MekaTracking, MpcTuning};

use crate::record::CellKind;

/// The default pipeline files, as in the repository's `pipelines/` directory.
pub mod embedded {
    /// `pipelines/kr16_stereo.toml`.
    pub const KR16_STEREO: &str = include_str!("../../../../pipelines/kr16_stereo.toml");
    /// `pipelines/bin_picking.toml`.
    pub const BIN_PICKING: &str = include_str!("../../../../pipelines/bin_picking.toml");
    /// `pipelines/meka_conveyor.toml`.
    pub const MEKA_CONVEYOR: &str = include_str!("../../../../pipelines/meka_conveyor.toml");
}

/// A pipeline file that cannot be used: which file, where, and why.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}{}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default(), field.as_ref().map(|f| format!(": field `{f}`")).unwrap_or_default())]
pub struct PipelineError {
    /// The file.
    pub file: String,
    /// The line, when known.
    pub line: Option<u32>,
    /// The field (dotted path), when known.
    pub field: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl PipelineError {
    fn new(file: &str, field: Option<&str>, message: impl Into<String>) -> Self {
        Self { file: file.to_string(), line: None, field: field.map(str::to_string), message: message.into() }
    }
}

/// A cell's settings.
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PipelineSettings {
    /// The KR16 stereo cell.
    Kr16Stereo(Kr16Pipeline),
    /// The bin-picking cell.
    BinPicking(BinPipeline),
    /// The Meka conveyor cell.
    MekaConveyor(MekaPipeline),
}

/// A parsed, checked pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct Pipeline {
    /// Its name (the file's `name`), written in every record.
    pub name: String,
    /// The cell's settings.
    pub settings: PipelineSettings,
    /// Where it came from, for messages.
    pub origin: String,
}

/// The first keys of every pipeline file.
#[derive(Deserialize)]
struct Header {
    name: Option<String>,
    cell: Option<String>,
}

impl Pipeline {
    /// Which cell the pipeline is for.
    pub fn cell(&self) -> CellKind {
        match self.settings {
            PipelineSettings::Kr16Stereo(_) => CellKind::Kr16Stereo,
            PipelineSettings::BinPicking(_) => CellKind::BinPicking,
            PipelineSettings::MekaConveyor(_) => CellKind::MekaConveyor,
        }
    }

    /// A hash of the settings (and the name), as 16 hex digits.
    pub fn digest(&self) -> String {
        let mut h = Fnv64::new();
        h.write(self.name.as_bytes());
        h.write(b"\0");
        h.write(serde_json::to_string(&self.settings).unwrap_or_default().as_bytes());
        format!("{:016x}", h.finish())
    }

    /// The settings as JSON (for reports and `celltwin pipeline` listings).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::json!({ "name": self.name, "cell": self.cell().name(), "digest": self.digest(), "settings": self.settings })
    }

    /// The whole pipeline as a TOML file: every key with its value, the defaults included.
    pub fn to_toml(&self) -> String {
        let body = match &self.settings {
            PipelineSettings::Kr16Stereo(p) => toml::to_string(p),
            PipelineSettings::BinPicking(p) => toml::to_string(p),
            PipelineSettings::MekaConveyor(p) => toml::to_string(p),
        };
        format!("name = {:?}\ncell = {:?}\n\n{}", self.name, self.cell().name(), body.unwrap_or_else(|e| format!("# cannot write the settings: {e}\n")))
    }

    /// The KR16 settings, or an error naming the cell the pipeline is for.
    pub fn kr16(&self) -> Result<&Kr16Pipeline, PipelineError> {
        match &self.settings {
            PipelineSettings::Kr16Stereo(p) => Ok(p),
            _ => Err(self.wrong_cell(CellKind::Kr16Stereo)),
        }
    }

    /// The bin-picking settings.
    pub fn bin(&self) -> Result<&BinPipeline, PipelineError> {
        match &self.settings {
            PipelineSettings::BinPicking(p) => Ok(p),
            _ => Err(self.wrong_cell(CellKind::BinPicking)),
        }
    }

    /// The Meka settings.
    pub fn meka(&self) -> Result<&MekaPipeline, PipelineError> {
        match &self.settings {
            PipelineSettings::MekaConveyor(p) => Ok(p),
            _ => Err(self.wrong_cell(CellKind::MekaConveyor)),
        }
    }

    fn wrong_cell(&self, wanted: CellKind) -> PipelineError {
        PipelineError::new(&self.origin, Some("cell"), format!("is a pipeline of the {} cell; this world is the {wanted} cell", self.cell()))
    }
}

/// The default pipeline of `cell` (the embedded `pipelines/<cell>.toml`).
pub fn default_for(cell: CellKind) -> Pipeline {
    let (file, text) = match cell {
        CellKind::Kr16Stereo => ("pipelines/kr16_stereo.toml", embedded::KR16_STEREO),
        CellKind::BinPicking => ("pipelines/bin_picking.toml", embedded::BIN_PICKING),
        CellKind::MekaConveyor => ("pipelines/meka_conveyor.toml", embedded::MEKA_CONVEYOR),
    };
    // The embedded files are checked by the tests below; if one were broken, its code
    // defaults are the same settings.
    parse_pipeline(file, text).unwrap_or_else(|_| Pipeline {
        name: "default".into(),
        origin: format!("{file} (embedded)"),
        settings: match cell {
            CellKind::Kr16Stereo => PipelineSettings::Kr16Stereo(Kr16Pipeline::default()),
            CellKind::BinPicking => PipelineSettings::BinPicking(BinPipeline::default()),
            CellKind::MekaConveyor => PipelineSettings::MekaConveyor(MekaPipeline::default()),
        },
    })
}

/// Reads and checks the pipeline file at `path`.
pub fn load_pipeline(path: &Path) -> Result<Pipeline, PipelineError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| PipelineError::new(&file, None, format!("cannot read: {e}")))?;
    if bytes.len() > 1 << 20 {
        return Err(PipelineError::new(&file, None, format!("{} bytes: a pipeline file is at most 1 MiB", bytes.len())));
    }
    let text = String::from_utf8(bytes).map_err(|_| PipelineError::new(&file, None, "not UTF-8 text (expected a TOML pipeline file)"))?;
    parse_pipeline(&file, &text)
}

/// Checks pipeline-file `text` read from `file`.
pub fn parse_pipeline(file: &str, text: &str) -> Result<Pipeline, PipelineError> {
    let user: toml::Table = text.parse().map_err(|e: toml::de::Error| toml_error(file, text, None, &e))?;
    let header: Header = toml::Table::try_into(user.clone()).map_err(|e| PipelineError::new(file, None, e.message().trim().to_string()))?;
    let name = header.name.ok_or_else(|| PipelineError::new(file, Some("name"), "missing: every pipeline is named (records carry the name)"))?;
    check_name(file, &name)?;
    let cell = header.cell.ok_or_else(|| PipelineError::new(file, Some("cell"), "missing: kr16_stereo, bin_picking or meka_conveyor"))?;
    let mut body = user.clone();
    body.remove("name");
    body.remove("cell");
    let settings = match cell.as_str() {
        "kr16_stereo" => PipelineSettings::Kr16Stereo(merge::overlay(file, text, &Kr16Pipeline::default(), body)?),
        "bin_picking" => PipelineSettings::BinPicking(merge::overlay(file, text, &BinPipeline::default(), body)?),
        "meka_conveyor" => PipelineSettings::MekaConveyor(merge::overlay(file, text, &MekaPipeline::default(), body)?),
        other => return Err(PipelineError::new(file, Some("cell"), format!("unknown cell {other:?}: kr16_stereo, bin_picking or meka_conveyor"))),
    };
    let checked = match &settings {
        PipelineSettings::Kr16Stereo(p) => p.validate(),
        PipelineSettings::BinPicking(p) => p.validate(),
        PipelineSettings::MekaConveyor(p) => p.validate(),
    };
    checked.map_err(|(field, message)| {
        let mut e = PipelineError::new(file, Some(&field), message);
        e.line = merge::line_of(text, &field);
        e
    })?;
    Ok(Pipeline { name, settings, origin: file.to_string() })
}

/// Names go into records and reports: short, printable, no path separators.
fn check_name(file: &str, name: &str) -> Result<(), PipelineError> {
    let ok = !name.is_empty() && name.len() <= 64 && name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.+".contains(c)) && !name.starts_with('.');
    if ok { Ok(()) } else { Err(PipelineError::new(file, Some("name"), format!("{name:?}: 1-64 characters of A-Z a-z 0-9 - _ . +, not starting with a dot"))) }
}

fn toml_error(file: &str, text: &str, field: Option<String>, e: &toml::de::Error) -> PipelineError {
    let line = e.span().map(|s| text[..s.start.min(text.len())].matches('\n').count() as u32 + 1);
    PipelineError { file: file.to_string(), line, field, message: e.message().trim().to_string() }
}

/// A range check for [`Kr16Pipeline::validate`] and its siblings: `Err((field, message))`.
pub(crate) fn check_range(field: &str, v: f64, lo: f64, hi: f64) -> Result<(), (String, String)> {
    if v.is_finite() && v >= lo && v <= hi { Ok(()) } else { Err((field.to_string(), format!("{v}: must be in [{lo}, {hi}]"))) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_defaults_are_the_code_defaults() {
        let k = parse_pipeline("kr16", embedded::KR16_STEREO).expect("kr16 file");
        assert_eq!(k.settings, PipelineSettings::Kr16Stereo(Kr16Pipeline::default()));
        let b = parse_pipeline("bin", embedded::BIN_PICKING).expect("bin file");
        assert_eq!(b.settings, PipelineSettings::BinPicking(BinPipeline::default()));
        let m = parse_pipeline("meka", embedded::MEKA_CONVEYOR).expect("meka file");
        assert_eq!(m.settings, PipelineSettings::MekaConveyor(MekaPipeline::default()));
        for p in [&k, &b, &m] {
            assert_eq!(p.name, "default");
        }
    }

    #[test]
    fn a_full_listing_reads_back_as_the_same_pipeline() {
        for cell in [CellKind::Kr16Stereo, CellKind::BinPicking, CellKind::MekaConveyor] {
            let p = default_for(cell);
            let back = parse_pipeline("listing", &p.to_toml()).unwrap_or_else(|e| panic!("{e}\n{}", p.to_toml()));
            assert_eq!(back.settings, p.settings);
        }
    }

    #[test]
    fn a_file_overrides_only_what_it_sets() {
        let p = parse_pipeline("x.toml", "name = \"single\"\ncell = \"kr16_stereo\"\n[recognition]\nclassifier = \"single\"\n").expect("parses");
        let k = p.kr16().expect("kr16");
        assert_eq!(k.recognition.classifier, Kr16Classifier::Single);
        assert_eq!(k.grasp, Kr16Grasp::default());
        assert_ne!(p.digest(), default_for(CellKind::Kr16Stereo).digest());
        let again = parse_pipeline("y.toml", "# same\ncell = \"kr16_stereo\"\nname = \"single\"\n\n[recognition]\nclassifier = \"single\"").expect("parses");
        assert_eq!(p.digest(), again.digest(), "layout and comments do not change the digest");
    }

    #[test]
    fn nested_overrides_reach_the_perception_settings() {
        let p = parse_pipeline("m.toml", "name = \"wide\"\ncell = \"meka_conveyor\"\n[perception.cylinder]\ninlier_band_m = 0.008\n[mpc]\nhorizon = 5\n").expect("parses");
        let m = p.meka().expect("meka");
        assert_eq!(m.perception.cylinder.inlier_band_m, 0.008);
        assert_eq!(m.perception.cylinder.radius_m, MekaPipeline::default().perception.cylinder.radius_m);
        assert_eq!(m.mpc.horizon, 5);
    }

    #[test]
    fn errors_name_the_file_and_the_field() {
        let cases = [
            ("name = \"a\"\ncell = \"kr16_stereo\"\n[grasp]\ngrip_forse_n = 3\n", "grasp.grip_forse_n"),
            ("name = \"a\"\ncell = \"kr16_stereo\"\n[pick]\nlip_margin_m = 0.001\n", "pick"),
            ("name = \"a\"\ncell = \"bin_picking\"\n[perception.matching]\nnonsense = 1\n", "perception.matching"),
            ("name = \"a\"\ncell = \"meka_conveyor\"\n[mpc]\nhorizon = \"ten\"\n", "mpc.horizon"),
            ("name = \"a\"\ncell = \"meka_conveyor\"\n[mpc]\nhorizon = 0\n", "mpc.horizon"),
            ("name = \"a\"\ncell = \"kr16_stereo\"\n[grasp]\ngrip_force_n = 1e300\n", "grasp.grip_force_n"),
            ("name = \"../x\"\ncell = \"kr16_stereo\"\n", "name"),
            ("name = \"a\"\ncell = \"kr17\"\n", "cell"),
            ("cell = \"kr16_stereo\"\n", "name"),
        ];
        for (text, field) in cases {
            let e = parse_pipeline("p.toml", text).expect_err(text);
            let msg = e.to_string();
            assert!(msg.starts_with("p.toml"), "{msg}");
            assert!(msg.contains(field), "{text:?}: {msg}");
        }
        let e = parse_pipeline("p.toml", "name = \"a\"\ncell = \"kr16_stereo\"\n\n[grasp]\ngrip_force_n = -3.0\n").expect_err("negative force");
        assert_eq!(e.line, Some(5), "{e}");
        assert!(parse_pipeline("p.toml", "name = [").is_err());
    }
}
