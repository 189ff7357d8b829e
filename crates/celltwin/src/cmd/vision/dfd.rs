//! `celltwin vision dfd --near N.png --far F.png --calib dfd.json --models models.json --out DIR
//! [--faces faces.json] [--config pipeline.json]`: the bin-picking cell's perception
//! (`ct_vision_bin::pipeline::perceive`) on the two images of an active depth-from-defocus
//! sensor, real or exported by `celltwin vision export-dfd`. Only these files reach it.
//!
//! # Files read
//! - `N.png`, `F.png`: the near- and far-focused images, grey PNGs of 8 or 16 bits (16 bits
//!   keep their high byte), the same size, the projector's stripes on.
//! - `dfd.json`: the sensor's calibration, `{"format": "celltwin-dfd-calibration/1",
//!   "intrinsics": {...}, "dfd": {...}}`. `intrinsics` is the near image's pinhole
//!   (`ct_types::CameraIntrinsics`: `width`, `height`, `fx`, `fy`, `cx`, `cy`, `distortion`
//!   `{k1, k2, p1, p2, k3}`; pixels, OpenCV conventions; the optics are telecentric, so the far
//!   image shares its grid). `dfd` is `ct_vision_bin::dfd::DfdCalibration`: `width`, `height`;
//!   `operator` (`stripe_period_px`, `horizontal_stripes`, `window_across_px`,
//!   `window_along_px`: the focus operator it was made with, which must be the pipeline's); and
//!   `plates`, one knot per image pair of a matte plate perpendicular to the optical axis:
//!   `distance_m`, `ratio` (the median normalised focus ratio `q = (g_n − g_f)/(g_n + g_f)`
//!   over the plate), `ratio_spread`, `amplitude`, `valid_fraction`. Depth is a monotone curve
//!   through the knots `(q, 1/z)`: only ratios between the plates' give depth.
//! - `models.json`: the recognition models, `ct_vision_bin::pipeline::RecognitionModels` —
//!   `{"database": the macro-feature database (z-scored area, perimeter, shape factor, least
//!   and largest radius of every training view of every face, rejection distance), "eigenspaces":
//!   [the PCA eigenspace of each face whose rotation can be estimated]}` — as the bin cell
//!   trains them.
//! - `faces.json` (optional, written by `export-dfd`): `{"format": "celltwin-bin-faces/1",
//!   "faces": [{"class", "face", "symmetry_order", "face_from_part": {"translation_m",
//!   "rotation_xyzw"}, "depth_below_m", "training_views"}]}` — the part's frame in the frame
//!   of each face's angle-0 training view. With it each part also gets `camera_from_part`.
//! - `pipeline.json` (optional): every tunable, `ct_vision_bin::pipeline::BinPipelineConfig`
//!   (missing fields take the defaults, which are the bin cell's).
//!
//! # Files written in DIR
//! - `depth_mm.png`: 16-bit, depth along the optical axis in millimetres, 0 = no depth.
//! - `confidence.png`: 8-bit, the depth's confidence × 255, 0 where there is no depth.
//! - `intensity.png`: 8-bit, the stripe-free intensity image the edges are found in.
//! - `edges.png`: 8-bit, 255 on the linked edges that close the regions, 128 on ISEF edges that
//!   linking removed (unconnected segments), 0 elsewhere.
//! - `regions.png`: 16-bit, each pixel's region label (as `region` in `parts.json`), 0 on edges
//!   and on pixels of no region.
//! - `parts.json`, `{"format": "celltwin-dfd-parts/1", ...}`: `parts`, the recognised parts,
//!   nearest first — every one passed the topmost test (`topmost: true`, the paper matches only
//!   those) and `pick_order` 0 is the nearest; for each: `class`, `face`, `region`,
//!   `centroid_px`, the face's pose in the camera frame (`centroid_in_camera_m`,
//!   `normal_in_camera` toward the camera, `camera_from_face` with `+z` into the part and the
//!   rotation as quaternion and matrix), `z_rotation_deg` about the normal (defined modulo
//!   `360 / symmetry_order`), the tilts `ax_deg`/`ay_deg`, `match_distance` (z units) with the
//!   rejection distance, `margin` to the nearest other class, `pose_distance` (PCA), the
//!   occlusion estimate (`occluded_fraction`: share of the ring around the face above its plane;
//!   `area_ratio`: measured over model area, below 1 when part of it is hidden), and
//!   `camera_from_part` with `faces.json` (defined up to the part's symmetries: a prism's top
//!   and bottom are one face of the models, so either pose may be given). `refused`: every
//!   other region of at least
//!   `min_region_px` pixels with the `reason` it was not taken for a part (`touches_border`,
//!   `unaligned`, `too_large`, `no_features`, `occluded`, `rejected`, `ambiguous`,
//!   `no_eigenspace`, `no_angle`), a `detail` sentence and the nearest model face when one was
//!   matched: a surface that cannot be recognised is refused, never guessed.
//!
//! # Refused input (exit status 2, the file named)
//! Unreadable or colour images; images of different sizes or of another size than the
//! calibration's; an empty image (every pixel the same value) or a pair without stripes; a
//! calibration or models file that does not parse or is inconsistent; a calibration that does
//! not cover the measured focus ratios (more than a quarter of the pixels with stripes outside
//! the plates' ratio range; more than 5 % gives a warning, and those pixels no depth).

use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use clap::Args;
use ct_render::export::PoseJson;
use ct_types::{CameraIntrinsics, GrayImage, Image, Iso3};
use ct_vision_bin::dfd::{DfdCalibration, focus_ratio};
use ct_vision_bin::pipeline::{BinModels, BinPipelineConfig, BinScene, RecognisedPart, RecognitionModels, SurfaceResult, SurfaceStatus, perceive};
use serde::{Deserialize, Serialize};

use super::files::{PoseIn, quantize16, read_json, read_text, write_json, write_png8, write_png16};
use super::load;

/// Format tag of `dfd.json`.
pub const CALIB_FORMAT: &str = "celltwin-dfd-calibration/1";
/// Format tag of `faces.json`.
pub const FACES_FORMAT: &str = "celltwin-bin-faces/1";
/// Format tag of `parts.json`.
pub const PARTS_FORMAT: &str = "celltwin-dfd-parts/1";

/// Above this share of the pixels with stripes outside the calibrated ratios, the calibration
/// does not cover the scene (in the bin cell's captures the share is 0: its plates span the bin
/// from rim to floor; a near image paired with another scene's far image gives about 0.3).
const MAX_OUTSIDE: f64 = 0.25;
/// Above this share, a warning.
const WARN_OUTSIDE: f64 = 0.05;
/// Fewer pixels with stripes than this share of the image: no stripes.
const MIN_STRIPED: f64 = 0.01;

/// Arguments of `celltwin vision dfd`.
#[derive(Debug, Args)]
pub struct DfdArgs {
    /// The near-focused image (8- or 16-bit grey PNG).
    #[arg(long)]
    pub near: PathBuf,
    /// The far-focused image, the same size.
    #[arg(long)]
    pub far: PathBuf,
    /// The sensor's calibration (dfd.json: intrinsics and the plates' ratio-to-depth knots).
    #[arg(long)]
    pub calib: PathBuf,
    /// The recognition models (models.json: feature database and eigenspaces).
    #[arg(long)]
    pub models: PathBuf,
    /// Output folder (depth_mm.png, confidence.png, intensity.png, edges.png, regions.png, parts.json).
    #[arg(long)]
    pub out: PathBuf,
    /// The part frame of each face (faces.json from export-dfd), to report part poses too.
    #[arg(long)]
    pub faces: Option<PathBuf>,
    /// Pipeline settings (BinPipelineConfig JSON; default: the bin cell's).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// `dfd.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DfdCalibFile {
    /// [`CALIB_FORMAT`].
    pub format: String,
    /// The near image's pinhole.
    pub intrinsics: CameraIntrinsics,
    /// Ratio-to-depth knots from the plate views.
    pub dfd: DfdCalibration,
}

/// One face of `faces.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FaceEntry {
    /// Part class (catalog name).
    pub class: String,
    /// Face name, as in the models.
    pub face: String,
    /// Rotational symmetry order of the face.
    pub symmetry_order: u32,
    /// The part's frame in the frame of the face's angle-0 training view.
    pub face_from_part: PoseIn,
    /// How far the part extends below the face, metres.
    pub depth_below_m: f64,
    /// Training views of the face.
    pub training_views: usize,
}

/// `faces.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FacesFile {
    /// [`FACES_FORMAT`].
    pub format: String,
    /// The faces.
    pub faces: Vec<FaceEntry>,
}

/// Reads and checks `dfd.json`.
pub fn read_calibration(path: &Path) -> Result<DfdCalibFile> {
    let c: DfdCalibFile = read_json(path, "DFD calibration (dfd.json)")?;
    if c.format != CALIB_FORMAT {
        bail!("{}: format {:?}, expected {CALIB_FORMAT:?}", path.display(), c.format);
    }
    c.intrinsics.validate().map_err(|e| anyhow!("{}: intrinsics: {e}", path.display()))?;
    c.dfd.validate().map_err(|e| anyhow!("{}: dfd: {e}", path.display()))?;
    let k = &c.intrinsics;
    if (c.dfd.width, c.dfd.height) != (k.width as usize, k.height as usize) {
        bail!("{}: the plates were imaged at {}x{} but the intrinsics are for {}x{}", path.display(), c.dfd.width, c.dfd.height, k.width, k.height);
    }
    Ok(c)
}

/// Reads `faces.json`: the face frames by `class/face`.
fn read_faces(path: &Path) -> Result<Vec<(String, Iso3)>> {
    let f: FacesFile = read_json(path, "face table (faces.json)")?;
    if f.format != FACES_FORMAT {
        bail!("{}: format {:?}, expected {FACES_FORMAT:?}", path.display(), f.format);
    }
    f.faces
        .iter()
        .map(|e| Ok((format!("{}/{}", e.class, e.face), e.face_from_part.to_iso(&format!("{}: face {}/{} face_from_part", path.display(), e.class, e.face))?)))
        .collect()
}

/// Refuses an image whose pixels all have one value.
fn check_not_empty(img: &GrayImage, path: &Path) -> Result<()> {
    let v = img.as_slice().first().copied().unwrap_or(0);
    if img.as_slice().iter().all(|&p| p == v) {
        bail!("{}: an empty image: all {} pixels are {v} (no scene, no projector stripes)", path.display(), img.as_slice().len());
    }
    Ok(())
}

/// Focus ratios against the calibration's range: `(pixels with stripes, share outside)`.
fn ratio_coverage(near: &GrayImage, far: &GrayImage, calib: &DfdCalibration, config: &BinPipelineConfig, args: &DfdArgs) -> Result<(usize, f64)> {
    let (q, amplitude) = focus_ratio(near, far, &config.dfd).map_err(|e| anyhow!("{}: {e}", args.near.display()))?;
    let (w, h) = (q.width(), q.height());
    let b = config.dfd.border_px;
    let mut striped: Vec<f32> = Vec::new();
    for y in b..h.saturating_sub(b) {
        for x in b..w.saturating_sub(b) {
            if f64::from(*amplitude.get(x, y)) >= config.dfd.min_amplitude && q.get(x, y).is_finite() {
                striped.push(*q.get(x, y));
            }
        }
    }
    if (striped.len() as f64) < MIN_STRIPED * (w * h) as f64 {
        bail!(
            "{} and {}: only {} of {} pixels carry the projector's stripes (amplitude >= {} grey levels): are the projector on and these the sensor's near- and far-focused images?",
            args.near.display(),
            args.far.display(),
            striped.len(),
            w * h,
            config.dfd.min_amplitude
        );
    }
    let (lo, hi) = calib.ratio_range();
    let outside = striped.iter().filter(|&&v| f64::from(v) < lo || f64::from(v) > hi).count();
    let share = outside as f64 / striped.len() as f64;
    if share > WARN_OUTSIDE {
        striped.sort_by(f32::total_cmp);
        let at = |f: f64| striped[((striped.len() - 1) as f64 * f) as usize];
        let (d0, d1) = calib.depth_range_m();
        let message = format!(
            "{}: {:.0} % of the {} pixels with stripes have a focus ratio outside the calibrated {lo:.4} to {hi:.4} (plates at {d0:.3}-{d1:.3} m); the measured ratios span {:.4} to {:.4} (5th-95th percentile)",
            args.calib.display(),
            100.0 * share,
            striped.len(),
            at(0.05),
            at(0.95)
        );
        if share > MAX_OUTSIDE {
            bail!("{message}: the calibration does not cover this scene (calibrate with plates spanning its depths)");
        }
        eprintln!("celltwin: warning: {message}; those pixels get no depth");
    }
    Ok((striped.len(), share))
}

/// Runs `celltwin vision dfd`.
pub fn run(args: &DfdArgs) -> Result<()> {
    let near = load::grey_png(&args.near)?;
    let far = load::grey_png(&args.far)?;
    if !near.same_size(&far) {
        bail!("{}: the far image is {}x{} but the near image {} is {}x{}: a DFD pair has one size", args.far.display(), far.width(), far.height(), args.near.display(), near.width(), near.height());
    }
    check_not_empty(&near, &args.near)?;
    check_not_empty(&far, &args.far)?;
    let calib = read_calibration(&args.calib)?;
    if (near.width(), near.height()) != (calib.dfd.width, calib.dfd.height) {
        bail!("{}: the image is {}x{} but {} is for {}x{} images", args.near.display(), near.width(), near.height(), args.calib.display(), calib.dfd.width, calib.dfd.height);
    }
    let config = match &args.config {
        Some(p) => BinPipelineConfig::from_json(&read_text(p, "pipeline settings")?).map_err(|e| anyhow!("{}: {e}", p.display()))?,
        None => BinPipelineConfig::default(),
    };
    let recognition = RecognitionModels::from_json(&read_text(&args.models, "recognition models")?).map_err(|e| anyhow!("{}: {e}", args.models.display()))?;
    let faces = args.faces.as_deref().map(read_faces).transpose()?;
    let (striped, outside) = ratio_coverage(&near, &far, &calib.dfd, &config, args)?;
    let models = BinModels::new(calib.intrinsics, calib.dfd.clone(), recognition).map_err(|e| anyhow!("{}: {e}", args.calib.display()))?;
    let scene = perceive(&near, &far, &models, &config).map_err(|e| anyhow!("{} with {}: {e}", args.near.display(), args.calib.display()))?;
    let dir = crate::input::output_dir(&args.out)?;
    write_images(&dir, &scene)?;
    let report = parts_json(args, &scene, &models, &config, faces.as_deref(), striped, outside);
    write_json(&dir.join("parts.json"), &report)?;
    let refused = report["refused"].as_array().map_or(0, Vec::len);
    crate::outln!("{} parts recognised, {refused} surfaces refused, {} regions -> {}", scene.parts.len(), scene.regions.regions.len(), dir.display());
    for p in &scene.parts {
        let [x, y, z] = p.centroid_in_camera;
        crate::outln!(
            "  {}/{} at {} mm, z rotation {} deg, match distance {}",
            p.class,
            p.face,
            ct_types::human::point(&[x * 1e3, y * 1e3, z * 1e3], 1),
            ct_types::human::fixed(p.z_angle_rad.to_degrees(), 1),
            ct_types::human::fixed(p.distance, 2)
        );
    }
    Ok(())
}

fn write_images(dir: &Path, scene: &BinScene) -> Result<()> {
    let d = &scene.depth;
    write_png16(&dir.join("depth_mm.png"), &d.depth_m.map(|&z| quantize16(f64::from(z), 0.001)))?;
    write_png8(&dir.join("confidence.png"), &d.confidence.map(|&c| (c * 255.0).round().clamp(0.0, 255.0) as u8))?;
    write_png8(&dir.join("intensity.png"), &scene.image)?;
    let (w, h) = (scene.linked.edges.width(), scene.linked.edges.height());
    let edges = Image::from_fn(w, h, |x, y| {
        if *scene.linked.edges.get(x, y) {
            255
        } else if *scene.edges.edges.get(x, y) {
            128
        } else {
            0
        }
    });
    write_png8(&dir.join("edges.png"), &edges)?;
    let labels = &scene.regions.labels;
    if let Some(&big) = labels.as_slice().iter().find(|&&l| l > u32::from(u16::MAX)) {
        bail!("{}: region label {big} does not fit a 16-bit PNG", dir.join("regions.png").display());
    }
    write_png16(&dir.join("regions.png"), &labels.map(|&l| l as u16))
}

fn round(v: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (v * s).round() / s
}

fn part_json(rank: usize, p: &RecognisedPart, s: Option<&SurfaceResult>, reject: f64, faces: Option<&[(String, Iso3)]>) -> serde_json::Value {
    let mut v = serde_json::json!({
        "pick_order": rank,
        "region": p.region_label,
        "class": p.class,
        "face": p.face,
        "topmost": true,
        "centroid_px": s.map(|s| s.region.centroid_px.map(|c| round(c, 2))),
        "area_px": s.map(|s| s.region.area_px),
        "centroid_in_camera_m": p.centroid_in_camera,
        "normal_in_camera": p.normal_in_camera,
        "camera_from_face": PoseJson::of(&p.camera_from_face),
        "z_rotation_deg": p.z_angle_rad.to_degrees(),
        "symmetry_order": p.symmetry_order,
        "z_rotation_period_deg": 360.0 / f64::from(p.symmetry_order.max(1)),
        "ax_deg": p.ax_rad.to_degrees(),
        "ay_deg": p.ay_rad.to_degrees(),
        "match_distance": p.distance,
        "reject_distance": reject,
        "margin": p.margin,
        "second_class": p.second_class,
        "pose_distance": p.pose_distance,
        "occluded_fraction": p.occluded_fraction,
        "area_ratio": p.area_ratio,
    });
    if let (Some(faces), serde_json::Value::Object(m)) = (faces, &mut v) {
        let key = format!("{}/{}", p.class, p.face);
        let pose = faces.iter().find(|f| f.0 == key).map(|f| PoseJson::of(&(p.camera_from_face * f.1)));
        m.insert("camera_from_part".into(), serde_json::json!(pose));
    }
    v
}

/// Why a surface was refused: the reason's name and a sentence.
fn refusal(s: &SurfaceResult, reject: f64) -> (&'static str, String) {
    let nearest = s.matched.as_ref().map(|m| format!("{}/{} at distance {:.2}", m.class, m.face, m.distance)).unwrap_or_default();
    match &s.status {
        SurfaceStatus::Recognised => ("recognised", String::new()),
        SurfaceStatus::TooSmall => ("too_small", "fewer pixels than the smallest face".into()),
        SurfaceStatus::TouchesBorder => ("touches_border", "touches the image border, where no edge closes it".into()),
        SurfaceStatus::Unaligned(e) => ("unaligned", format!("no plane or orthographic alignment: {e}")),
        SurfaceStatus::TooLarge => ("too_large", "larger than the alignment window: not a part's face".into()),
        SurfaceStatus::NoFeatures(e) => ("no_features", format!("no macro features: {e}")),
        SurfaceStatus::Occluded => ("occluded", format!("not topmost: {:.0} % of the ring around it lies above its plane", 100.0 * s.occlusion.map_or(0.0, |o| o.occluded_fraction))),
        SurfaceStatus::Rejected => ("rejected", format!("the nearest model face is {nearest}, beyond the rejection distance {reject:.2}")),
        SurfaceStatus::Ambiguous => (
            "ambiguous",
            format!("the nearest model face is {nearest}, but {} is too close to tell them apart", s.matched.as_ref().and_then(|m| m.second.as_ref()).map(|x| format!("{}/{} at {:.2}", x.0, x.1, x.2)).unwrap_or_else(|| "a face shared with another part".into())),
        ),
        SurfaceStatus::NoEigenspace => ("no_eigenspace", format!("matched {nearest}, a face whose rotation the models cannot estimate")),
        SurfaceStatus::NoAngle(e) => ("no_angle", format!("matched {nearest}, but its rotation cannot be estimated: {e}")),
    }
}

fn parts_json(args: &DfdArgs, scene: &BinScene, models: &BinModels, config: &BinPipelineConfig, faces: Option<&[(String, Iso3)]>, striped: usize, outside: f64) -> serde_json::Value {
    let reject = config.matching.max_distance.unwrap_or(models.recognition.database.reject_distance());
    let surface = |label: u32| scene.surfaces.iter().find(|s| s.region.label == label);
    let parts: Vec<serde_json::Value> = scene.parts.iter().enumerate().map(|(k, p)| part_json(k, p, surface(p.region_label), reject, faces)).collect();
    let mut refused = Vec::new();
    let mut small = 0;
    for s in &scene.surfaces {
        if s.status == SurfaceStatus::Recognised {
            continue;
        }
        if s.status == SurfaceStatus::TooSmall {
            small += 1;
            continue;
        }
        let (reason, detail) = refusal(s, reject);
        refused.push(serde_json::json!({
            "region": s.region.label,
            "area_px": s.region.area_px,
            "centroid_px": s.region.centroid_px.map(|c| round(c, 2)),
            "bbox_px": s.region.bbox,
            "reason": reason,
            "detail": detail,
            "nearest": s.matched.as_ref().map(|m| serde_json::json!({"class": m.class, "face": m.face, "distance": m.distance})),
            "centroid_in_camera_m": s.surface.as_ref().map(|a| a.centroid_in_camera),
            "occluded_fraction": s.occlusion.map(|o| o.occluded_fraction),
        }));
    }
    let z: Vec<f32> = scene.depth.depth_m.as_slice().iter().copied().filter(|&z| z > 0.0).collect();
    let (lo, hi) = models.dfd.ratio_range();
    serde_json::json!({
        "format": PARTS_FORMAT,
        "near": args.near,
        "far": args.far,
        "calib": args.calib,
        "models": args.models,
        "width": scene.depth.depth_m.width(),
        "height": scene.depth.depth_m.height(),
        "depth": {
            "pixels": z.len(),
            "min_m": z.iter().copied().reduce(f32::min),
            "max_m": z.iter().copied().reduce(f32::max),
        },
        "focus_ratio": { "pixels_with_stripes": striped, "outside_calibration": outside, "calibrated_range": [lo, hi] },
        "regions": scene.regions.regions.len(),
        "parts": parts,
        "refused": refused,
        "regions_too_small": small,
        "min_region_px": config.matching.min_region_px,
    })
}
