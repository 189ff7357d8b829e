//! `celltwin vision tof --distance D.png --amplitude A.png [--confidence C.png] --calib
//! calib.json --net mlp.json --out DIR`: the Meka cell's perception (`ct_vision_tof`: reach
//! threshold, k-NN normals, RANSAC belt and its box, RANSAC cylinder; the fusion stage's
//! regions, GLCM entropy, RSD radii and MLP) on one SR4000 frame, real or exported by
//! `celltwin vision export-tof`. Only these files reach it.
//!
//! # Files read
//! - `D.png`: the radial distance along each pixel's ray (not the depth `z`), a 16-bit grey
//!   PNG, `distance_per_lsb_m` per code (1 mm), 0 = no measurement.
//! - `A.png`: the amplitude, a 16-bit or 8-bit grey PNG, `amplitude_per_lsb` per code (the
//!   twin's unit is the amplitude of its noise-reference wall; the pipeline's grey image maps 2
//!   units to full scale). `--amplitude-per-lsb` overrides the file's scale (for an 8-bit
//!   amplitude image, e.g. the twin's `S_grey.png` with its `grey_amplitude_per_level`).
//! - `C.png` (optional): the confidence, 8-bit (255 = 1) or 16-bit (65535 = 1). Without it
//!   every measured pixel has confidence 1, and flying pixels are not dropped.
//! - `calib.json`: `{"format": "celltwin-tof-calibration/1", "camera": {"intrinsics": {...},
//!   "ambiguity_range_m": 4.997}, "distance_per_lsb_m": 0.001, "amplitude_per_lsb": 0.001,
//!   "reach_m": 1.1, "base_from_camera": null | {"translation_m", "rotation_xyzw"}}`. `camera`
//!   is `ct_vision_tof::TofCalibration`: the SR4000's pinhole (`ct_types::CameraIntrinsics`,
//!   176×144, OpenCV conventions; a distortion is undone per ray) and the non-ambiguity range
//!   of its modulation frequency. `reach_m` is the global threshold (the arm's reach along the
//!   rays; default 1.1 m). `base_from_camera` is the ToF-to-robot calibration (the camera in
//!   the robot's base frame); perception does not need it, and with it `tof.json` also gives
//!   the belt box and the target in the base frame.
//! - `mlp.json`: the trained target classifier (`ct_vision_tof::classifier::TargetClassifier`:
//!   `version`, the `features` settings, the min–max `normaliser`, the `mlp` weights, the
//!   `threshold`), from `celltwin vision train-tof`.
//!
//! # Written: DIR/tof.json
//! `{"format": "celltwin-tof-scene/1", "frame": {...counts}, "cloud": {...}, "belt": null |
//! {"centre_m", "half_extents_m", "axes" (its unit axes, rows, camera frame),
//! "camera_from_box", "plane": {"normal", "offset_m"}, "surface_points", "frame_points"},
//! "target": "none" | {"centre_m", "axis", "radius_m", "height_m", "source": "ransac" |
//! "fusion", "points", "score", "region"}, "regions": [{"index", "pixels", "seed_px",
//! "bbox_px", "centroid_m", "entropy", "rsd_min_radii_m", "class": "target" | "non_target",
//! "score"}], "cylinder_rejections": [...], "in_base": {...} (with base_from_camera)}`, camera
//! frame, metres. Every frame runs the fusion stage, so the regions are listed even when RANSAC
//! found the target (its target wins).
//!
//! # Refused input (exit status 2, the file named)
//! Unreadable, colour or 8-bit distance images; images of different sizes or of another size
//! than the calibration's; an empty frame (fewer than 10 % of the pixels measured, or every
//! amplitude 0) or a saturated one (more pixels saturated — no distance at the frame's highest
//! amplitude — than measured); distances beyond the ambiguity range; a calibration or network
//! file that does not parse or is inconsistent.

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use clap::Args;
use ct_render::export::PoseJson;
use ct_types::{Image, Iso3, Point3, UnitQuat, Vec3, na};
use ct_vision_tof::classifier::TargetClassifier;
use ct_vision_tof::pipeline::RegionClass;
use ct_vision_tof::{TofCalibration, TofFrame, TofPipeline, TofPipelineConfig, TofScene};
use serde::{Deserialize, Serialize};

use super::files::{Grey, PoseIn, read_grey, read_json, read_text, write_json};

/// Format tag of `calib.json`.
pub const CALIB_FORMAT: &str = "celltwin-tof-calibration/1";
/// Format tag of `tof.json`.
const SCENE_FORMAT: &str = "celltwin-tof-scene/1";
/// A frame with fewer measured pixels than this share is empty.
const MIN_MEASURED: f64 = 0.1;

/// Arguments of `celltwin vision tof`.
#[derive(Debug, Args)]
pub struct TofArgs {
    /// Radial distance image (16-bit PNG).
    #[arg(long)]
    pub distance: PathBuf,
    /// Amplitude image (16- or 8-bit PNG).
    #[arg(long)]
    pub amplitude: PathBuf,
    /// Confidence image (8-bit: 255 = 1, or 16-bit); default: 1 wherever a distance was measured.
    #[arg(long)]
    pub confidence: Option<PathBuf>,
    /// The camera's calibration (calib.json).
    #[arg(long)]
    pub calib: PathBuf,
    /// The trained target classifier (mlp.json from train-tof); without it regions are not classified.
    #[arg(long)]
    pub net: Option<PathBuf>,
    /// Amplitude per code of the amplitude image (default: the calibration's amplitude_per_lsb).
    #[arg(long)]
    pub amplitude_per_lsb: Option<f64>,
    /// Output folder (tof.json).
    #[arg(long)]
    pub out: PathBuf,
}

/// `calib.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TofCalibFile {
    /// [`CALIB_FORMAT`].
    pub format: String,
    /// Intrinsics and ambiguity range.
    pub camera: TofCalibration,
    /// Metres per code of the distance image.
    #[serde(default = "milli")]
    pub distance_per_lsb_m: f64,
    /// Amplitude per code of the amplitude image.
    #[serde(default = "milli")]
    pub amplitude_per_lsb: f64,
    /// The global threshold along the rays, metres (default: the Meka cell's).
    #[serde(default)]
    pub reach_m: Option<f64>,
    /// The camera's pose in the robot's base frame (the ToF-to-robot calibration).
    #[serde(default)]
    pub base_from_camera: Option<PoseIn>,
}

fn milli() -> f64 {
    0.001
}

impl TofCalibFile {
    /// The pipeline settings: the Meka cell's, with this reach, every region reported.
    pub fn pipeline_config(&self) -> TofPipelineConfig {
        let mut c = TofPipelineConfig::meka_conveyor();
        if let Some(r) = self.reach_m {
            c.max_range_m = r;
        }
        c.always_segment = true;
        c
    }
}

/// Reads and checks `calib.json`.
pub fn read_calibration(path: &Path) -> Result<TofCalibFile> {
    let c: TofCalibFile = read_json(path, "ToF calibration (calib.json)")?;
    if c.format != CALIB_FORMAT {
        bail!("{}: format {:?}, expected {CALIB_FORMAT:?}", path.display(), c.format);
    }
    c.camera.validate().map_err(|e| anyhow!("{}: camera: {e}", path.display()))?;
    for (field, v) in [("distance_per_lsb_m", c.distance_per_lsb_m), ("amplitude_per_lsb", c.amplitude_per_lsb)] {
        if !(v.is_finite() && v > 0.0) {
            bail!("{}: {field} = {v}: expected a scale > 0", path.display());
        }
    }
    if let Some(r) = c.reach_m
        && !(r.is_finite() && r > 0.0)
    {
        bail!("{}: reach_m = {r}: expected a distance > 0", path.display());
    }
    if let Some(p) = &c.base_from_camera {
        p.to_iso(&format!("{}: base_from_camera", path.display()))?;
    }
    c.pipeline_config().validate().map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(c)
}

/// Reads a classifier file.
pub fn read_net(path: &Path) -> Result<TargetClassifier> {
    TargetClassifier::from_json(&read_text(path, "target classifier")?).map_err(|e| anyhow!("{}: {e}", path.display()))
}

/// The image files of one frame.
pub struct FrameFiles<'a> {
    /// Distance.
    pub distance: &'a Path,
    /// Amplitude.
    pub amplitude: &'a Path,
    /// Confidence, if any.
    pub confidence: Option<&'a Path>,
}

/// Reads one frame and refuses what perception cannot use (module doc), naming the file;
/// `amplitude_per_lsb` overrides the calibration's.
pub fn read_frame(files: &FrameFiles<'_>, calib: &TofCalibFile, amplitude_per_lsb: Option<f64>) -> Result<TofFrame> {
    let (w, h) = calib.camera.size();
    let check_size = |g: &Grey, p: &Path| -> Result<()> {
        if g.size() != (w, h) {
            bail!("{}: the image is {}x{} but the calibration is for {w}x{h} (the SR4000's is 176x144)", p.display(), g.size().0, g.size().1);
        }
        Ok(())
    };
    let d = read_grey(files.distance)?;
    if d.bits() != 16 {
        bail!("{}: an {}-bit image: distances need a 16-bit PNG ({} m per code)", files.distance.display(), d.bits(), calib.distance_per_lsb_m);
    }
    check_size(&d, files.distance)?;
    let a = read_grey(files.amplitude)?;
    check_size(&a, files.amplitude)?;
    let a_scale = amplitude_per_lsb.unwrap_or(calib.amplitude_per_lsb);
    if !(a_scale.is_finite() && a_scale > 0.0) {
        bail!("--amplitude-per-lsb {a_scale}: expected a scale > 0");
    }
    let (dv, av) = (d.values(), a.values());
    let measured = dv.iter().filter(|&&v| v > 0).count();
    let amax = av.iter().copied().max().unwrap_or(0);
    let saturated = dv.iter().zip(&av).filter(|&(&dist, &amp)| dist == 0 && amp == amax && amp > 0).count();
    if amax == 0 {
        bail!("{}: an empty frame: every amplitude is 0 (no light returned)", files.amplitude.display());
    }
    if saturated > measured {
        bail!("{}: a saturated frame: {saturated} of {} pixels have no distance at the frame's highest amplitude, only {measured} were measured (over-exposed: shorten the integration time)", files.distance.display(), w * h);
    }
    if (measured as f64) < MIN_MEASURED * (w * h) as f64 {
        bail!("{}: an empty frame: only {measured} of {} pixels have a distance", files.distance.display(), w * h);
    }
    let to_image = |v: Vec<f32>| Image::from_vec(w, h, v).ok_or_else(|| anyhow!("{}: internal: frame size", files.distance.display()));
    let distance = to_image(dv.iter().map(|&v| (f64::from(v) * calib.distance_per_lsb_m) as f32).collect())?;
    let amplitude = to_image(av.iter().map(|&v| (f64::from(v) * a_scale) as f32).collect())?;
    let confidence = match files.confidence {
        Some(p) => {
            let c = read_grey(p)?;
            check_size(&c, p)?;
            let full = f32::from(c.full_scale());
            to_image(c.values().iter().map(|&v| f32::from(v) / full).collect())?
        }
        None => to_image(dv.iter().map(|&v| if v > 0 { 1.0 } else { 0.0 }).collect())?,
    };
    let frame = TofFrame { distance, amplitude, confidence };
    frame.validate(&calib.camera).map_err(|e| anyhow!("{}: {e}", files.distance.display()))?;
    Ok(frame)
}

fn rotation_of_axes(axes: &[[f64; 3]; 3]) -> UnitQuat {
    let m = na::Matrix3::from_columns(&[Vec3::from(axes[0]), Vec3::from(axes[1]), Vec3::from(axes[2])]);
    UnitQuat::from_rotation_matrix(&na::Rotation3::from_matrix(&m))
}

/// `tof.json` for a perceived frame.
pub fn scene_json(scene: &TofScene, base_from_camera: Option<&Iso3>, measured: usize, files: &FrameFiles<'_>) -> serde_json::Value {
    let belt = scene.belt.as_ref().map(|b| {
        let camera_from_box = Iso3::from_parts(Vec3::from(b.bbox.centre).into(), rotation_of_axes(&b.bbox.axes));
        serde_json::json!({
            "centre_m": b.bbox.centre,
            "half_extents_m": b.bbox.half_extents,
            "axes": b.bbox.axes,
            "camera_from_box": PoseJson::of(&camera_from_box),
            "plane": { "normal": b.plane.normal, "offset_m": b.plane.offset },
            "surface_points": b.surface_points,
            "frame_points": b.frame_points,
        })
    });
    let target = match &scene.target {
        None => serde_json::json!("none"),
        Some(t) => serde_json::json!({
            "centre_m": t.centre,
            "axis": t.axis,
            "radius_m": t.radius_m,
            "height_m": t.height_m,
            "source": t.source,
            "points": t.points,
            "score": t.score,
            "region": t.region,
        }),
    };
    let regions: Vec<serde_json::Value> = scene
        .regions
        .iter()
        .enumerate()
        .map(|(k, r)| {
            serde_json::json!({
                "index": k,
                "pixels": r.pixels,
                "seed_px": r.seed,
                "bbox_px": r.bbox_px,
                "centroid_m": r.centroid,
                "entropy": r.features.get(1),
                "rsd_min_radii_m": r.features.get(2..).unwrap_or_default(),
                "class": match r.class { Some(RegionClass::Target) => "target", Some(RegionClass::NonTarget) => "non_target", None => "unclassified" },
                "score": r.score,
            })
        })
        .collect();
    let mut v = serde_json::json!({
        "format": SCENE_FORMAT,
        "distance": files.distance,
        "amplitude": files.amplitude,
        "confidence": files.confidence,
        "frame": { "measured_pixels": measured },
        "cloud": scene.cloud,
        "belt": belt,
        "target": target,
        "regions": regions,
        "cylinder_rejections": scene.cylinder_rejections,
    });
    if let (Some(base), serde_json::Value::Object(m)) = (base_from_camera, &mut v) {
        let p = |c: [f64; 3]| {
            let q = base * Point3::from(c);
            [q.x, q.y, q.z]
        };
        m.insert(
            "in_base".into(),
            serde_json::json!({
                "base_from_camera": PoseJson::of(base),
                "belt_box": scene.belt.as_ref().map(|b| PoseJson::of(&(base * Iso3::from_parts(Vec3::from(b.bbox.centre).into(), rotation_of_axes(&b.bbox.axes))))),
                "target_centre_m": scene.target.as_ref().map(|t| p(t.centre)),
                "target_axis": scene.target.as_ref().map(|t| { let a = base.rotation * Vec3::from(t.axis); [a.x, a.y, a.z] }),
            }),
        );
    }
    v
}

/// Runs `celltwin vision tof`.
pub fn run(args: &TofArgs) -> Result<()> {
    let calib = read_calibration(&args.calib)?;
    let net = args.net.as_deref().map(read_net).transpose()?;
    let files = FrameFiles { distance: &args.distance, amplitude: &args.amplitude, confidence: args.confidence.as_deref() };
    let frame = read_frame(&files, &calib, args.amplitude_per_lsb)?;
    let base = calib.base_from_camera.map(|p| p.to_iso("base_from_camera")).transpose()?;
    let pipeline = TofPipeline::new(&calib.camera, &calib.pipeline_config(), net.as_ref()).map_err(|e| anyhow!("{}: {e}", args.net.as_deref().unwrap_or(&args.calib).display()))?;
    let scene = pipeline.perceive(&frame).map_err(|e| anyhow!("{}: {e}", args.distance.display()))?;
    let measured = frame.distance.as_slice().iter().filter(|&&d| d > 0.0).count();
    let dir = crate::input::output_dir(&args.out)?;
    write_json(&dir.join("tof.json"), &scene_json(&scene, base.as_ref(), measured, &files))?;
    match &scene.belt {
        Some(b) => crate::outln!("belt box at {} m, half extents {} m", ct_types::human::point(&b.bbox.centre, 3), ct_types::human::list(&b.bbox.half_extents, 3)),
        None => crate::outln!("no belt"),
    }
    match &scene.target {
        Some(t) => crate::outln!("target ({:?}) at {} m, height {} m", t.source, ct_types::human::point(&t.centre, 3), ct_types::human::fixed(t.height_m, 3)),
        None => crate::outln!("target: none"),
    }
    let targets = scene.regions.iter().filter(|r| r.class == Some(RegionClass::Target)).count();
    crate::outln!("{} regions ({targets} classified as target) -> {}", scene.regions.len(), dir.join("tof.json").display());
    Ok(())
}
