//! `celltwin vision export-dfd [WORLD] --out DIR [--seed S] [--heaps N] [--heap-parts N]
//! [--kinds K,K]`: the files a real bin-picking sensor would hand `celltwin vision dfd`, made
//! by the twin. The bin cell of WORLD (default: the embedded `worlds/bin_picking.toml`) is
//! prepared exactly as `celltwin run` prepares it — the DFD calibration on a matte plate at 27
//! distances, hand–eye calibration, the models trained on every face of the heap's part kinds
//! (`--kinds` narrows them) — and heaps of the world's kind are dropped, settled and captured
//! with the arm parked.
//!
//! # Files written in DIR
//! - `dfd.json`, `models.json`, `faces.json`: the calibration, the recognition models and the
//!   part frame of each trained face, in the formats `dfd` describes.
//! - `pipeline.json`: the settings the cell perceives with (`BinPipelineConfig`).
//! - `heap_NN_near.png`, `heap_NN_far.png`: the DFD pair of heap `NN` (8-bit grey).
//! - `truth/heap_NN.json` — ground truth, which a real cell does not have; never read by
//!   `dfd`: `{"format": "celltwin-dfd-truth/1", "heap", "seed", "world_from_camera", "parts":
//!   [{"id", "name", "class", "visible_pixels", "camera_from_part", "faces_toward_camera":
//!   [{"centroid_in_camera_m", "normal_in_camera", "area_m2"}]}]}` (poses in the near image's
//!   camera frame; the part's planar faces of 3 cm² or more whose outward normal points toward
//!   the camera, the most frontal first — visible or hidden by other parts);
//!   `truth/heap_NN_depth_mm.png` (true depth, 16-bit mm, 0 = none) and
//!   `truth/heap_NN_instance.png` (16-bit instance id per pixel, as `id`).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ct_episode::binpick::BinCell;
use ct_physics::SimWorld;
use ct_render::export::PoseJson;
use ct_render::{Renderer, SensorOutput};
use ct_types::{BodyClass, Iso3, PartKind, Point3, Vec3};
use serde::Serialize;

use super::dfd::{CALIB_FORMAT, DfdCalibFile, FACES_FORMAT, FaceEntry, FacesFile};
use super::files::{PoseIn, quantize16, write, write_json, write_png8, write_png16};

/// Format tag of the truth files.
const TRUTH_FORMAT: &str = "celltwin-dfd-truth/1";

/// Arguments of `celltwin vision export-dfd`.
#[derive(Debug, Args)]
pub struct ExportDfdArgs {
    /// World file (default: the embedded worlds/bin_picking.toml).
    pub world: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the preparation and the heaps (default: the world's own seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Heaps to capture.
    #[arg(long, default_value_t = 3)]
    pub heaps: usize,
    /// Parts per heap (default: the world's [heap] count).
    #[arg(long)]
    pub heap_parts: Option<usize>,
    /// Part kinds of the heaps and of the training, joined by ',' (default: the world's).
    #[arg(long)]
    pub kinds: Option<String>,
}

/// One part of a truth file.
#[derive(Debug, Serialize)]
struct TruthPart {
    id: u32,
    name: String,
    class: String,
    visible_pixels: u64,
    camera_from_part: PoseJson,
    faces_toward_camera: Vec<TruthFace>,
}

/// A planar face of a part turned toward the camera.
#[derive(Debug, Serialize)]
struct TruthFace {
    centroid_in_camera_m: [f64; 3],
    normal_in_camera: [f64; 3],
    area_m2: f64,
}

/// The planar faces of `kind` at `camera_from_part` turned toward the camera (faces of at
/// least 3 cm², as the cell trains), the one whose outward normal is nearest the camera's `−z`
/// first.
fn faces_toward_camera(kind: PartKind, camera_from_part: &Iso3) -> Vec<TruthFace> {
    let mesh = kind.model().mesh;
    let p = |i: u32| {
        let v = mesh.positions[i as usize];
        Vec3::new(f64::from(v[0]), f64::from(v[1]), f64::from(v[2]))
    };
    // Patches: (normal, offset, area, area-weighted centroid sum).
    let mut patches: Vec<(Vec3, f64, f64, Vec3)> = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(p);
        let cross = (b - a).cross(&(c - a));
        let area = cross.norm() / 2.0;
        if area < 1e-12 {
            continue;
        }
        let n = cross / (2.0 * area);
        let offset = n.dot(&a);
        let centroid = (a + b + c) / 3.0;
        match patches.iter_mut().find(|q| q.0.dot(&n) > 1.0 - 1e-6 && (q.1 - offset).abs() < 1e-6) {
            Some(q) => {
                q.2 += area;
                q.3 += centroid * area;
            }
            None => patches.push((n, offset, area, centroid * area)),
        }
    }
    let mut faces: Vec<TruthFace> = patches
        .iter()
        .filter(|q| q.2 >= 3e-4)
        .map(|q| (camera_from_part.rotation * q.0, camera_from_part * Point3::from(q.3 / q.2), q.2))
        .filter(|(n, c, _)| n.dot(&c.coords) < 0.0)
        .map(|(n, c, area)| TruthFace { centroid_in_camera_m: [c.x, c.y, c.z], normal_in_camera: [n.x, n.y, n.z], area_m2: area })
        .collect();
    faces.sort_by(|a, b| a.normal_in_camera[2].total_cmp(&b.normal_in_camera[2]));
    faces
}

fn parse_kinds(s: &str) -> Result<Vec<PartKind>> {
    let kinds = s
        .split(',')
        .map(|k| k.trim().parse::<PartKind>().map_err(|_| anyhow!("--kinds {s}: {k:?} is not a part kind (square_prism, triangle_prism, cross_prism, star_prism, cube, ...)")))
        .collect::<Result<Vec<_>>>()?;
    if kinds.is_empty() {
        bail!("--kinds {s}: no part kind");
    }
    Ok(kinds)
}

/// Runs `celltwin vision export-dfd`.
pub fn run(args: &ExportDfdArgs) -> Result<()> {
    let world = args.world.clone().unwrap_or_else(|| PathBuf::from("worlds/bin_picking.toml"));
    let (mut spec, origin) = crate::input::load_world(Some(&world))?;
    let seed = args.seed.unwrap_or(spec.seed);
    {
        let heap = spec.heap.as_mut().ok_or_else(|| anyhow!("{origin}: no [heap]: not a bin-picking world"))?;
        if let Some(k) = &args.kinds {
            heap.kinds = parse_kinds(k)?;
        }
        if let Some(n) = args.heap_parts {
            heap.count = n;
        }
    }
    let dir = crate::input::output_dir(&args.out)?;
    eprintln!("celltwin: {origin}: preparing the bin cell (DFD calibration, hand-eye, training)");
    let cell = BinCell::prepare(Arc::new(spec), seed).with_context(|| format!("{origin}: cannot prepare the bin cell"))?;
    eprintln!("celltwin: {}", ct_episode::Cell::preparation_summary(&cell));
    write_cell_files(&dir, &cell)?;
    let mut renderer = Renderer::new();
    for h in 0..args.heaps {
        let heap_seed = ct_episode::episode_seed(seed, h);
        let mut w = SimWorld::build(cell.world.clone(), heap_seed).with_context(|| format!("{origin}: heap {h}"))?;
        let settle = w.settle();
        if let Some(id) = settle.diverged {
            bail!("{origin}: heap {h} diverged while settling (body {id:?})");
        }
        let frame = renderer.render_sensor(&w.snapshot(), &cell.sensor, heap_seed, 0).with_context(|| format!("{origin}: heap {h}: cannot render"))?;
        let SensorOutput::Defocus(images) = &frame.output else { bail!("{origin}: sensor {:?} is not a DFD sensor", cell.sensor.name) };
        let name = format!("heap_{h:02}");
        write_png8(&dir.join(format!("{name}_near.png")), &images.near)?;
        write_png8(&dir.join(format!("{name}_far.png")), &images.far)?;
        write_truth(&dir.join("truth"), &name, h, heap_seed, &frame)?;
        crate::outln!("{name}: {} parts, {} {:.2} s", frame.ground_truth.instances.iter().filter(|b| matches!(b.class, BodyClass::Part { .. })).count(), if settle.settled { "settled in" } else { "still moving after" }, settle.time_s);
    }
    crate::outln!("dfd.json, models.json, faces.json, pipeline.json, {} heaps (truth/ holds the ground truth) in {}", args.heaps, dir.display());
    if args.heaps > 0 {
        crate::outln!("try: celltwin vision dfd --near {0}/heap_00_near.png --far {0}/heap_00_far.png --calib {0}/dfd.json --models {0}/models.json --faces {0}/faces.json --out {0}/heap_00", dir.display());
    }
    Ok(())
}

fn write_cell_files(dir: &Path, cell: &BinCell) -> Result<()> {
    let calib = DfdCalibFile { format: CALIB_FORMAT.into(), intrinsics: cell.models.intrinsics, dfd: cell.models.dfd.clone() };
    write_json(&dir.join("dfd.json"), &calib)?;
    write(&dir.join("models.json"), (cell.models.recognition.to_json() + "\n").as_bytes())?;
    let faces = FacesFile {
        format: FACES_FORMAT.into(),
        faces: cell
            .faces
            .values()
            .map(|f| {
                let p = PoseJson::of(&f.face_from_part);
                FaceEntry {
                    class: f.kind.name().to_string(),
                    face: f.face.clone(),
                    symmetry_order: f.symmetry,
                    face_from_part: PoseIn { translation_m: p.translation_m, rotation_xyzw: p.rotation_xyzw },
                    depth_below_m: f.depth_below_m,
                    training_views: f.views,
                }
            })
            .collect(),
    };
    write_json(&dir.join("faces.json"), &faces)?;
    write_json(&dir.join("pipeline.json"), &cell.config)
}

fn write_truth(dir: &Path, name: &str, heap: usize, seed: u64, frame: &ct_render::SensorFrame) -> Result<()> {
    let gt = &frame.ground_truth;
    let parts: Vec<TruthPart> = gt
        .instances
        .iter()
        .filter_map(|b| match b.class {
            BodyClass::Part { kind } => Some(TruthPart {
                id: b.id.0,
                name: b.name.clone(),
                class: kind.name().to_string(),
                visible_pixels: b.visible_pixels,
                camera_from_part: PoseJson::of(&b.camera_from_body),
                faces_toward_camera: faces_toward_camera(kind, &b.camera_from_body),
            }),
            _ => None,
        })
        .collect();
    let truth = serde_json::json!({
        "format": TRUTH_FORMAT,
        "heap": heap,
        "seed": seed,
        "world_from_camera": PoseJson::of(&gt.world_from_camera),
        "parts": parts,
    });
    write_json(&dir.join(format!("{name}.json")), &truth)?;
    write_png16(&dir.join(format!("{name}_depth_mm.png")), &gt.depth.map(|&z| quantize16(f64::from(z), 0.001)))?;
    if gt.instance.as_slice().iter().any(|&id| id > u32::from(u16::MAX)) {
        bail!("{}: instance ids above 65535 do not fit a 16-bit PNG", dir.display());
    }
    write_png16(&dir.join(format!("{name}_instance.png")), &gt.instance.map(|&id| id as u16))
}
