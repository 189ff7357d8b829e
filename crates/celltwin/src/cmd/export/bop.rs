//! `celltwin export bop [WORLD] --frames N --out DIR`: a BOP dataset (BOP-scenewise format,
//! as the BOP toolkit's `docs/bop_datasets_format.md` describes it) of the cell's sensor.
//!
//! ```text
//! DIR/camera.json                       the sensor as installed: fx, fy, cx, cy, width, height, depth_scale
//! DIR/models/obj_OOOOOO.ply             each part the frames can show: ASCII, mm, vertex normals,
//! DIR/models/models_info.json             origin at the bounding box's centre; diameter, min_x, size_x, ...
//! DIR/test_targets_bop19.json           im_id, obj_id, inst_count of the instances at least 10 % visible
//! DIR/celltwin_export.json              what made it: world, cell, seed and its role, conditions,
//!                                         per frame the episode seed and the conditions drawn, obj_id → part
//! DIR/SPLIT/000000/scene_camera.json    per image: cam_K (row-major), depth_scale, cam_R_w2c, cam_t_w2c (mm)
//! DIR/SPLIT/000000/scene_gt.json        per image, per instance: obj_id, cam_R_m2c (row-major), cam_t_m2c (mm)
//! DIR/SPLIT/000000/scene_gt_info.json   bbox_obj, bbox_visib (x, y, w, h), px_count_all, px_count_valid,
//!                                         px_count_visib, visib_fract
//! DIR/SPLIT/000000/gray/IIIIII.png      8-bit grey
//! DIR/SPLIT/000000/depth/IIIIII.png     16-bit, z along the optical axis = value × depth_scale mm
//! DIR/SPLIT/000000/mask/IIIIII_GGGGGG.png        the instance's full silhouette (rendered alone)
//! DIR/SPLIT/000000/mask_visib/IIIIII_GGGGGG.png  the part of it visible in the image
//! ```
//!
//! What each cell's images are: KR16, the left (reference) image of the rectified Bumblebee2
//! pair and the rendered depth; bin picking, by default the stripe-free intensity image the
//! cell segments (the near-focused image averaged over one stripe period across the stripes;
//! `--dfd-gray near|far` for a raw focus image, stripes and all) and the rendered depth;
//! Meka, the SR4000 amplitude as grey (fixed gain: [`TOF_GREY_PER_AMPLITUDE`] levels per unit
//! of the reference amplitude) and its *measured* radial distance turned into z (noise,
//! flying pixels and dropouts included: a real ToF camera's depth). Instances are the parts
//! whose silhouette has at least one pixel in the image, in instance-id order.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};
use ct_episode::dataset::{DatasetScenes, SceneFrame};
use ct_episode::{CellKind, CellOptions, PartSet};
use ct_render::{Camera, Renderer, SensorOutput};
use ct_types::sensor::SensorModel;
use ct_types::{BodyClass, CameraIntrinsics, GrayImage, Image, Iso3, SceneSnapshot};
use serde_json::{Value, json};

use super::bop_model::{BopModel, json_by_id};
use crate::cmd::run::Parts;

/// Millimetres per depth unit in every export (16 bits reach 6.55 m).
pub const DEPTH_SCALE_MM: f64 = 0.1;
/// Grey levels per unit of the SR4000's reference amplitude (a white wall at 1.3 m is 1).
pub const TOF_GREY_PER_AMPLITUDE: f64 = 100.0;
/// Instances at least this visible are BOP'19 test targets.
const TARGET_VISIB: f64 = 0.1;
/// Most frames one export writes.
const MAX_FRAMES: usize = 100_000;

/// The bin-picking cell's grey image.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum DfdGray {
    /// The near-focused image averaged over one stripe period across the stripes (what the cell segments).
    StripeFree,
    /// The near-focused image as the sensor delivers it (stripes included).
    Near,
    /// The far-focused image as the sensor delivers it (stripes included).
    Far,
}

/// Arguments of `celltwin export bop`.
#[derive(Debug, Args)]
pub struct BopArgs {
    /// World file (default: the embedded worlds/kr16_stereo.toml); its sensor says which cell.
    pub world: Option<PathBuf>,
    /// Number of frames (images); frame k is episode k's scene.
    #[arg(long)]
    pub frames: usize,
    /// Output directory (the dataset's root).
    #[arg(long)]
    pub out: PathBuf,
    /// Batch seed (default: the world's own seed, a development seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Refuse a development seed.
    #[arg(long)]
    pub evaluation: bool,
    /// Conditions frames are drawn under: nominal (default), paper-table-3, shop-floor, or a TOML file.
    #[arg(long)]
    pub conditions: Option<String>,
    /// KR16 cell: parts laid out in each frame (default: square-pair).
    #[arg(long, value_enum)]
    pub parts: Option<Parts>,
    /// Bin-picking cell: parts in each frame's heap (default: the world's [heap] count).
    #[arg(long)]
    pub heap_parts: Option<usize>,
    /// The split directory under DIR: train, val or test, optionally with a suffix (train_pbr, test_primesense).
    #[arg(long, default_value = "train")]
    pub split: String,
    /// Bin-picking cell: which image is the grey image.
    #[arg(long, value_enum, default_value_t = DfdGray::StripeFree)]
    pub dfd_gray: DfdGray,
    /// Worker threads (default: all cores); the files do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
}

/// What every frame's export shares.
struct Job {
    scenes: DatasetScenes,
    models: Vec<BopModel>,
    scene_dir: PathBuf,
    dfd_gray: DfdGray,
}

/// One frame's annotations (its images are written by then).
struct FrameOut {
    camera: Value,
    intrinsics: CameraIntrinsics,
    gt: Vec<Value>,
    info: Vec<Value>,
    targets: Vec<(u32, f64)>,
    meta: Value,
    bytes: u64,
}

fn check_split(split: &str) -> Result<()> {
    let (base, suffix) = split.split_once('_').unwrap_or((split, ""));
    let suffix_ok = suffix.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') && suffix.len() <= 32;
    if !["train", "val", "test"].contains(&base) || !suffix_ok || split.ends_with('_') {
        bail!("--split {split:?}: train, val or test, optionally followed by _SUFFIX (letters, digits, _)");
    }
    Ok(())
}

/// Runs `celltwin export bop`.
pub fn run(args: &BopArgs) -> Result<()> {
    let wall = std::time::Instant::now();
    if args.frames == 0 || args.frames > MAX_FRAMES {
        bail!("--frames {}: between 1 and {MAX_FRAMES}", args.frames);
    }
    check_split(&args.split)?;
    let threads = crate::input::threads(args.threads)?;
    let (spec, origin) = crate::input::load_world(args.world.as_deref())?;
    let seed = args.seed.unwrap_or(spec.seed);
    if args.evaluation && ct_episode::seed_role(seed) != ct_episode::SeedRole::Evaluation {
        bail!("--evaluation: seed {seed} is a development seed (evaluation seeds are {}-{}, not among those looked at while tuning)", ct_episode::seeds::EVALUATION_MIN, ct_episode::seeds::EVALUATION_MAX);
    }
    let options = CellOptions {
        parts: args.parts.map(|p| match p {
            Parts::SquarePair => PartSet::SquarePair,
            Parts::AllEight => PartSet::AllEight,
        }),
        heap_parts: args.heap_parts,
        conditions: args.conditions.as_deref().map(ct_episode::ConditionSet::resolve).transpose().map_err(|e| anyhow::anyhow!("--conditions {e}"))?,
        ..CellOptions::default()
    };
    let scenes = DatasetScenes::new(std::sync::Arc::new(spec), &options, seed).with_context(|| origin.clone())?;
    if args.dfd_gray != DfdGray::StripeFree && scenes.kind != CellKind::BinPicking {
        bail!("--dfd-gray applies to the bin-picking cell only, not to the {} cell of {origin}", scenes.kind);
    }
    let kinds = scenes.kinds();
    if kinds.is_empty() {
        bail!("{origin}: no part can appear in its frames (no parts, heap or spawner)");
    }
    let root = crate::input::output_dir(&args.out)?;
    let scene_dir = root.join(&args.split).join("000000");
    if scene_dir.exists() && std::fs::read_dir(&scene_dir).map(|mut d| d.next().is_some()).unwrap_or(true) {
        bail!("{}: already holds a scene (an earlier export?); remove it or choose another --out", scene_dir.display());
    }
    for sub in ["gray", "depth", "mask", "mask_visib"] {
        std::fs::create_dir_all(scene_dir.join(sub)).with_context(|| format!("{}: cannot create", scene_dir.join(sub).display()))?;
    }
    let models: Vec<BopModel> = kinds.iter().map(|k| BopModel::of(*k)).collect();
    let ctx = Job { scenes, models, scene_dir, dfd_gray: args.dfd_gray };
    eprintln!("celltwin: {origin}: exporting {} frames of the {} cell (seed {seed}, {}, conditions {:?}) to {}", args.frames, ctx.scenes.kind, ct_episode::seed_role(seed), ctx.scenes.conditions.name, root.display());

    // Frames in parallel, one renderer per worker; each frame's files depend on its index only.
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<FrameOut>>>> = Mutex::new((0..args.frames).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..threads.min(args.frames) {
            s.spawn(|| {
                let mut renderer = Renderer::new();
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= args.frames {
                        break;
                    }
                    let r = export_frame(&ctx, &mut renderer, k).with_context(|| format!("frame {k}"));
                    let failed = r.is_err();
                    if let Ok(mut v) = results.lock() {
                        v[k] = Some(r);
                    }
                    if failed {
                        next.store(args.frames, Ordering::Relaxed);
                    }
                }
            });
        }
    });
    let results = results.into_inner().map_err(|_| anyhow::anyhow!("a worker panicked"))?;
    let mut frames = Vec::with_capacity(args.frames);
    for r in results.into_iter().flatten() {
        frames.push(r?);
    }
    if frames.len() != args.frames {
        bail!("only {} of {} frames were exported", frames.len(), args.frames);
    }

    // The scene's JSON files, the models and the dataset's root files.
    let mut bytes: u64 = frames.iter().map(|f| f.bytes).sum();
    let by_im = |f: &dyn Fn(&FrameOut) -> Value| -> String { json_by_id(&frames.iter().enumerate().map(|(k, fr)| (k as u64, f(fr))).collect::<Vec<_>>()) };
    let mut write = |path: &Path, text: &[u8]| -> Result<()> {
        bytes += text.len() as u64;
        write_file(path, text)
    };
    write(&ctx.scene_dir.join("scene_camera.json"), by_im(&|f: &FrameOut| f.camera.clone()).as_bytes())?;
    write(&ctx.scene_dir.join("scene_gt.json"), by_im(&|f: &FrameOut| Value::Array(f.gt.clone())).as_bytes())?;
    write(&ctx.scene_dir.join("scene_gt_info.json"), by_im(&|f: &FrameOut| Value::Array(f.info.clone())).as_bytes())?;
    let models_dir = root.join("models");
    std::fs::create_dir_all(&models_dir).with_context(|| format!("{}: cannot create", models_dir.display()))?;
    for m in &ctx.models {
        write(&models_dir.join(format!("obj_{:06}.ply", m.obj_id)), m.ply().as_bytes())?;
    }
    write(&models_dir.join("models_info.json"), json_by_id(&ctx.models.iter().map(|m| (u64::from(m.obj_id), m.info())).collect::<Vec<_>>()).as_bytes())?;
    let k0 = frames[0].intrinsics;
    let camera = json!({"cx": k0.cx, "cy": k0.cy, "depth_scale": DEPTH_SCALE_MM, "fx": k0.fx, "fy": k0.fy, "height": k0.height, "width": k0.width});
    write(&root.join("camera.json"), pretty(&camera).as_bytes())?;
    let mut targets = Vec::new();
    for (k, f) in frames.iter().enumerate() {
        let mut ids: Vec<u32> = f.targets.iter().filter(|(_, v)| *v >= TARGET_VISIB).map(|(o, _)| *o).collect();
        ids.sort_unstable();
        for o in ids.iter().copied().collect::<std::collections::BTreeSet<u32>>() {
            targets.push(json!({"im_id": k, "inst_count": ids.iter().filter(|i| **i == o).count(), "obj_id": o, "scene_id": 0}));
        }
    }
    write(&root.join("test_targets_bop19.json"), pretty(&Value::Array(targets)).as_bytes())?;
    let meta = json!({
        "format": "celltwin-bop-export-1",
        "world": ctx.scenes.world.name,
        "world_file": origin,
        "cell": ctx.scenes.kind.to_string(),
        "sensor": ctx.scenes.sensor.name,
        "seed": seed,
        "seed_role": ct_episode::seed_role(seed).to_string(),
        "frames": args.frames,
        "split": args.split,
        "scene_id": 0,
        "frame_is": "frame k is the scene episode k of `celltwin run` with this world, seed, options and conditions starts from, at its first capture",
        "gray": match ctx.scenes.kind {
            CellKind::Kr16Stereo => "left rectified Bumblebee2 image".to_string(),
            CellKind::BinPicking => format!("DFD {}", match ctx.dfd_gray { DfdGray::StripeFree => "near-focused image, stripe-free (one stripe period averaged across the stripes)", DfdGray::Near => "near-focused image (stripes included)", DfdGray::Far => "far-focused image (stripes included)" }),
            CellKind::MekaConveyor => format!("SR4000 amplitude, {TOF_GREY_PER_AMPLITUDE} grey levels per unit of the reference amplitude"),
        },
        "depth": if ctx.scenes.kind == CellKind::MekaConveyor { "SR4000 measured radial distance turned into z (sensor noise included)" } else { "rendered z (ground truth)" },
        "depth_scale_mm": DEPTH_SCALE_MM,
        "parts": (ctx.scenes.kind == CellKind::Kr16Stereo).then(|| format!("{:?}", ctx.scenes.parts)),
        "heap_parts": ctx.scenes.heap_parts,
        "meka_time_s": (ctx.scenes.kind == CellKind::MekaConveyor).then_some(ct_episode::dataset::MEKA_TIME_S),
        "conditions": serde_json::to_value(&ctx.scenes.conditions).unwrap_or(Value::Null),
        "objects": ctx.models.iter().map(|m| json!({"obj_id": m.obj_id, "part": m.kind.name(), "body_from_model_m": m.body_from_model.translation.vector.as_slice()})).collect::<Vec<_>>(),
        "images": frames.iter().map(|f| f.meta.clone()).collect::<Vec<_>>(),
        "celltwin_version": env!("CARGO_PKG_VERSION"),
    });
    write(&root.join("celltwin_export.json"), pretty(&meta).as_bytes())?;
    let seconds = wall.elapsed().as_secs_f64();
    let instances: usize = frames.iter().map(|f| f.gt.len()).sum();
    eprintln!("celltwin: {origin}: {} frames, {instances} instances, {:.1} MB in {seconds:.1} s ({:.2} s per frame on {threads} threads)", args.frames, bytes as f64 / 1e6, seconds / args.frames as f64);
    crate::outln!("{}", root.display());
    Ok(())
}

fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = std::fs::File::create(path).with_context(|| format!("{}: cannot write", path.display()))?;
    f.write_all(bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// Row-major rotation and translation in millimetres of `a_from_b`.
fn r_t_mm(a_from_b: &Iso3) -> (Vec<f64>, Vec<f64>) {
    let m = a_from_b.rotation.to_rotation_matrix();
    let r = (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).map(|(i, j)| m[(i, j)]).collect();
    let t = a_from_b.translation.vector.iter().map(|v| v * 1000.0).collect();
    (r, t)
}

/// `[x, y, w, h]` of the set pixels of `mask`, or `[-1, -1, -1, -1]` if none (as BOP).
fn bbox(mask: &[bool], width: usize) -> [i64; 4] {
    let (mut x0, mut y0, mut x1, mut y1) = (usize::MAX, usize::MAX, 0, 0);
    for (i, _) in mask.iter().enumerate().filter(|(_, m)| **m) {
        let (x, y) = (i % width, i / width);
        (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
    }
    if x0 == usize::MAX { [-1; 4] } else { [x0 as i64, y0 as i64, (x1 - x0 + 1) as i64, (y1 - y0 + 1) as i64] }
}

fn mask_png(file: &str, mask: &[bool], w: usize, h: usize) -> Result<Vec<u8>> {
    let img = Image::from_vec(w, h, mask.iter().map(|&m| if m { 255u8 } else { 0 }).collect()).context("mask size")?;
    Ok(ct_render::export::png8(file, &img)?)
}

/// 16-bit depth codes of z in millimetres (0: no depth).
fn depth_codes(z_mm: impl Iterator<Item = f64>, w: usize, h: usize) -> Result<Image<u16>> {
    let codes = z_mm.map(|z| {
        let q = (z / DEPTH_SCALE_MM).round();
        if q.is_finite() && q > 0.0 && q <= 65535.0 { q as u16 } else { 0 }
    });
    Image::from_vec(w, h, codes.collect()).context("depth size")
}

/// Renders frame `k`, writes its images and returns its annotations.
fn export_frame(ctx: &Job, renderer: &mut Renderer, k: usize) -> Result<FrameOut> {
    let frame: SceneFrame = ctx.scenes.frame(k)?;
    let f = renderer.render_sensor(&frame.snapshot, &frame.sensor, frame.episode_seed, frame.noise_frame)?;
    let gt = &f.ground_truth;
    let k_cam = gt.intrinsics;
    let (w, h) = (gt.depth.width(), gt.depth.height());
    let (gray, depth): (GrayImage, Image<u16>) = match &f.output {
        SensorOutput::Stereo(s) => (s.left.clone(), depth_codes(gt.depth.as_slice().iter().map(|z| f64::from(*z) * 1000.0), w, h)?),
        SensorOutput::Defocus(d) => {
            let gray = match ctx.dfd_gray {
                DfdGray::Near => d.near.clone(),
                DfdGray::Far => d.far.clone(),
                DfdGray::StripeFree => {
                    let SensorModel::Defocus(cfg) = &frame.sensor.model else { bail!("the bin cell's sensor is not a DFD sensor") };
                    let config = ct_vision_bin::intensity::IntensityConfig { stripe_period_px: cfg.projector.period_px, horizontal_stripes: cfg.projector.horizontal, source: ct_vision_bin::intensity::ImageSource::Near };
                    ct_vision_bin::intensity::segmentation_image(&d.near, &d.far, &config).map_err(|e| anyhow::anyhow!("stripe-free image: {e}"))?
                }
            };
            (gray, depth_codes(gt.depth.as_slice().iter().map(|z| f64::from(*z) * 1000.0), w, h)?)
        }
        SensorOutput::Tof(t) => {
            let gray = t.amplitude.map(|a| (f64::from(*a) * TOF_GREY_PER_AMPLITUDE).round().clamp(0.0, 255.0) as u8);
            // Radial distance along the pixel's ray → z: d / |((u − cx)/fx, (v − cy)/fy, 1)|.
            let z = t.distance.as_slice().iter().enumerate().map(|(i, d)| {
                let (u, v) = ((i % w) as f64, (i / w) as f64);
                let (x, y) = ((u - k_cam.cx) / k_cam.fx, (v - k_cam.cy) / k_cam.fy);
                f64::from(*d) * 1000.0 / (x * x + y * y + 1.0).sqrt()
            });
            (gray, depth_codes(z, w, h)?)
        }
    };
    let name = |dir: &str, file: String| ctx.scene_dir.join(dir).join(file);
    let mut bytes = 0u64;
    let mut put = |path: PathBuf, data: Vec<u8>| -> Result<()> {
        bytes += data.len() as u64;
        write_file(&path, &data)
    };
    put(name("gray", format!("{k:06}.png")), ct_render::export::png8("gray", &gray)?)?;
    put(name("depth", format!("{k:06}.png")), ct_render::export::png16("depth", &depth)?)?;

    let camera_from_world = gt.world_from_camera.inverse();
    let (r_w2c, t_w2c) = r_t_mm(&camera_from_world);
    let camera_json = json!({"cam_K": [k_cam.fx, 0.0, k_cam.cx, 0.0, k_cam.fy, k_cam.cy, 0.0, 0.0, 1.0], "depth_scale": DEPTH_SCALE_MM, "cam_R_w2c": r_w2c, "cam_t_w2c": t_w2c});
    // Silhouettes are sampled where the sensor's ground truth is: a ToF pixel's instance is
    // its centre sub-sample of the supersampled raster, so the full masks are drawn on that
    // raster too (else a pixel on an edge could be visible but outside its own silhouette).
    let (silhouette_k, step) = match &frame.sensor.model {
        SensorModel::Tof(c) if c.supersample > 1 => (k_cam.scaled(f64::from(c.supersample)), c.supersample as usize),
        _ => (k_cam, 1),
    };
    let camera = Camera::new(&frame.sensor.name, silhouette_k, gt.world_from_camera)?;
    let (mut gts, mut infos, mut targets) = (Vec::new(), Vec::new(), Vec::new());
    for body in &frame.snapshot.bodies {
        let BodyClass::Part { kind } = body.class else { continue };
        let Some(model) = ctx.models.iter().find(|m| m.kind == kind) else { continue };
        // The full silhouette: the part rendered alone from the same camera.
        let alone = SceneSnapshot { time_s: frame.snapshot.time_s, bodies: vec![body.clone()], robots: Vec::new(), sensors: Vec::new(), lighting: frame.snapshot.lighting.clone() };
        let (_, instance_alone) = renderer.render_geometry(&alone, &camera)?;
        let full: Vec<bool> = (0..w * h).map(|i| *instance_alone.get((i % w) * step + step / 2, (i / w) * step + step / 2) == body.id.0).collect();
        let all = full.iter().filter(|m| **m).count();
        if all == 0 {
            continue;
        }
        let visib: Vec<bool> = gt.instance.as_slice().iter().map(|&i| i == body.id.0).collect();
        let n_visib = visib.iter().filter(|m| **m).count();
        let valid = full.iter().zip(depth.as_slice()).filter(|(m, d)| **m && **d > 0).count();
        let g = gts.len();
        put(name("mask", format!("{k:06}_{g:06}.png")), mask_png("mask", &full, w, h)?)?;
        put(name("mask_visib", format!("{k:06}_{g:06}.png")), mask_png("mask_visib", &visib, w, h)?)?;
        let (r, t) = r_t_mm(&(camera_from_world * body.world_from_body * model.body_from_model));
        gts.push(json!({"cam_R_m2c": r, "cam_t_m2c": t, "obj_id": model.obj_id}));
        let fract = n_visib as f64 / all as f64;
        infos.push(json!({"bbox_obj": bbox(&full, w), "bbox_visib": bbox(&visib, w), "px_count_all": all, "px_count_valid": valid, "px_count_visib": n_visib, "visib_fract": fract}));
        targets.push((model.obj_id, fract));
    }
    let meta = json!({"im_id": k, "episode_seed": frame.episode_seed, "noise_frame": frame.noise_frame, "time_s": frame.snapshot.time_s, "conditions": frame.conditions});
    Ok(FrameOut { camera: camera_json, intrinsics: k_cam, gt: gts, info: infos, targets, meta, bytes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_splits_and_depth_codes() {
        let mut m = vec![false; 12];
        m[5] = true;
        m[10] = true;
        assert_eq!(bbox(&m, 4), [1, 1, 2, 2]);
        assert_eq!(bbox(&[false; 4], 2), [-1; 4]);
        for ok in ["train", "test", "val", "train_pbr", "test_sr4000"] {
            check_split(ok).expect(ok);
        }
        for bad in ["", "training", "train_", "../x", "train/x", "test_a b"] {
            assert!(check_split(bad).is_err(), "{bad}");
        }
        let d = depth_codes([0.0, 1234.56, -1.0, 7000.0, f64::NAN].into_iter(), 5, 1).expect("codes");
        assert_eq!(d.as_slice(), &[0, 12346, 0, 0, 0]);
    }
}
