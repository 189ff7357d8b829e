//! `celltwin export bop` run as a user runs it, and every file it writes read back: the JSON
//! files agree with each other and with the masks, the models projected with `cam_K`,
//! `cam_R_m2c` and `cam_t_m2c` land inside `bbox_obj` and on the mask, the depth at the
//! visible pixels is the model's surface (an independent rasterisation of the PLY here), and
//! the bytes do not depend on the number of threads. Bad input exits 2.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use serde_json::Value;

mod common;
use common::{celltwin, json, refused, s};

fn ok(args: &[&str]) {
    let out = celltwin(args);
    assert!(out.status.success(), "celltwin {}: {}", args.join(" "), String::from_utf8_lossy(&out.stderr));
    eprintln!("{}", String::from_utf8_lossy(&out.stderr).trim());
}

fn tmp(name: &str) -> PathBuf {
    common::scratch_path("export-bop", name)
}

fn world(name: &str) -> String {
    format!("{}/../../worlds/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn nums(v: &Value) -> Vec<f64> {
    v.as_array().unwrap_or_else(|| panic!("{v} is not an array")).iter().map(f).collect()
}

fn gray(p: &Path) -> image::GrayImage {
    image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())).into_luma8()
}

/// A PLY written by the export: vertices (mm) and triangles.
fn ply(p: &Path) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let text = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    let (header, body) = text.split_once("end_header\n").expect("PLY header");
    assert!(header.starts_with("ply\nformat ascii 1.0\n"), "{}", p.display());
    let count = |what: &str| header.lines().find_map(|l| l.strip_prefix(&format!("element {what} "))).and_then(|n| n.parse::<usize>().ok()).expect("element count");
    assert!(header.contains("property float nx"), "BOP models carry vertex normals");
    let (nv, nf) = (count("vertex"), count("face"));
    let lines: Vec<&str> = body.lines().collect();
    assert_eq!(lines.len(), nv + nf, "{}", p.display());
    let v = lines[..nv]
        .iter()
        .map(|l| {
            let x: Vec<f64> = l.split_whitespace().map(|t| t.parse().expect("float")).collect();
            assert_eq!(x.len(), 6);
            let n = (x[3] * x[3] + x[4] * x[4] + x[5] * x[5]).sqrt();
            assert!((n - 1.0).abs() < 1e-3, "unit normals: {l}");
            [x[0], x[1], x[2]]
        })
        .collect();
    let t = lines[nv..]
        .iter()
        .map(|l| {
            let x: Vec<usize> = l.split_whitespace().map(|t| t.parse().expect("index")).collect();
            assert_eq!(x[0], 3);
            assert!(x[1..].iter().all(|i| *i < nv));
            [x[1], x[2], x[3]]
        })
        .collect();
    (v, t)
}

/// Camera coordinates (mm) of model point `p` with row-major `r` and `t` (mm).
fn to_camera(r: &[f64], t: &[f64], p: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| r[3 * i] * p[0] + r[3 * i + 1] * p[1] + r[3 * i + 2] * p[2] + t[i])
}

/// The model's z (mm) per pixel, rasterised here from its triangles (pixel centres at
/// integers, depth interpolated in 1/z): the reference the export's masks and depth are
/// checked against.
fn rasterise(k: &[f64], cam: &[[f64; 3]], tris: &[[usize; 3]], w: usize, h: usize) -> Vec<f64> {
    let mut z = vec![0.0; w * h];
    let uv: Vec<[f64; 3]> = cam.iter().map(|p| [k[0] * p[0] / p[2] + k[2], k[4] * p[1] / p[2] + k[5], 1.0 / p[2]]).collect();
    for t in tris {
        let [a, b, c] = t.map(|i| uv[i]);
        let area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        if area.abs() < 1e-12 {
            continue;
        }
        let (x0, x1) = (a[0].min(b[0]).min(c[0]).ceil().max(0.0) as usize, (a[0].max(b[0]).max(c[0]).floor() as usize).min(w - 1));
        let (y0, y1) = (a[1].min(b[1]).min(c[1]).ceil().max(0.0) as usize, (a[1].max(b[1]).max(c[1]).floor() as usize).min(h - 1));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let (px, py) = (x as f64, y as f64);
                let w0 = ((b[0] - px) * (c[1] - py) - (b[1] - py) * (c[0] - px)) / area;
                let w1 = ((c[0] - px) * (a[1] - py) - (c[1] - py) * (a[0] - px)) / area;
                let w2 = 1.0 - w0 - w1;
                if w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9 {
                    continue;
                }
                let zz = 1.0 / (w0 * a[2] + w1 * b[2] + w2 * c[2]);
                let i = y * w + x;
                if z[i] == 0.0 || zz < z[i] {
                    z[i] = zz;
                }
            }
        }
    }
    z
}

/// What [`check_dataset`] measured.
#[derive(Debug, Default)]
struct Checked {
    frames: usize,
    instances: usize,
    visible_px: usize,
    depth_err_mm: Vec<f64>,
    worst_beyond_px: f64,
    min_iou: f64,
}

/// Reads back every file of the dataset at `root` and checks them against each other.
/// `depth_tolerance_mm` is the largest |depth − model z| allowed at a visible pixel (away from
/// the silhouette's edge) for all but 1 % of them.
fn check_dataset(root: &Path, split: &str, frames: usize, depth_tolerance_mm: f64) -> Checked {
    let mut out = Checked { min_iou: 1.0, ..Checked::default() };
    let scene = root.join(split).join("000000");
    let camera = json(&root.join("camera.json"));
    let (w, h) = (camera["width"].as_u64().expect("width") as usize, camera["height"].as_u64().expect("height") as usize);
    let depth_scale = f(&camera["depth_scale"]);
    let info = json(&root.join("models/models_info.json"));
    let mut models = std::collections::BTreeMap::new();
    for (id, m) in info.as_object().expect("models_info") {
        let (v, t) = ply(&root.join(format!("models/obj_{:06}.ply", id.parse::<u32>().expect("obj id"))));
        for (axis, k) in ["x", "y", "z"].iter().enumerate() {
            let lo = v.iter().map(|p| p[axis]).fold(f64::INFINITY, f64::min);
            let hi = v.iter().map(|p| p[axis]).fold(f64::NEG_INFINITY, f64::max);
            assert!((lo - f(&m[format!("min_{k}")])).abs() < 1e-3 && (hi - lo - f(&m[format!("size_{k}")])).abs() < 1e-3, "obj {id}: {k} box");
            assert!((lo + hi).abs() < 1e-2, "obj {id}: origin at the box centre");
        }
        let d = f(&m["diameter"]);
        let far = v.iter().flat_map(|a| v.iter().map(move |b| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt())).fold(0.0, f64::max);
        assert!((d - far).abs() < 1e-2, "obj {id}: diameter {d} vs {far}");
        models.insert(id.parse::<u64>().expect("id"), (v, t));
    }
    let cams = json(&scene.join("scene_camera.json"));
    let gts = json(&scene.join("scene_gt.json"));
    let infos = json(&scene.join("scene_gt_info.json"));
    let meta = json(&root.join("celltwin_export.json"));
    assert_eq!(meta["frames"].as_u64(), Some(frames as u64));
    let mut files_expected: BTreeSet<String> = BTreeSet::new();
    for im in 0..frames {
        let key = im.to_string();
        let cam = &cams[&key];
        let k = nums(&cam["cam_K"]);
        assert_eq!(k.len(), 9);
        assert_eq!((k[1], k[3], k[6], k[7], k[8]), (0.0, 0.0, 0.0, 0.0, 1.0));
        assert_eq!(f(&cam["depth_scale"]), depth_scale);
        let r_w2c = nums(&cam["cam_R_w2c"]);
        assert_eq!(r_w2c.len(), 9);
        let g = gray(&scene.join(format!("gray/{im:06}.png")));
        assert_eq!((g.width() as usize, g.height() as usize), (w, h));
        assert!(g.as_raw().iter().any(|v| *v > 0), "image {im} is black");
        let depth = image::open(scene.join(format!("depth/{im:06}.png"))).expect("depth").into_luma16();
        assert_eq!((depth.width() as usize, depth.height() as usize), (w, h));
        files_expected.insert(format!("gray/{im:06}.png"));
        files_expected.insert(format!("depth/{im:06}.png"));
        let (gt, gi) = (gts[&key].as_array().expect("gt"), infos[&key].as_array().expect("gt info"));
        assert_eq!(gt.len(), gi.len(), "image {im}");
        let mut visible_anywhere = vec![false; w * h];
        for (j, (a, b)) in gt.iter().zip(gi).enumerate() {
            out.instances += 1;
            let obj = a["obj_id"].as_u64().expect("obj_id");
            let (verts, tris) = models.get(&obj).unwrap_or_else(|| panic!("obj {obj} has no model"));
            let (r, t) = (nums(&a["cam_R_m2c"]), nums(&a["cam_t_m2c"]));
            let rt = [0, 1, 2].map(|i| [0, 1, 2].map(|j| (0..3).map(|m| r[3 * m + i] * r[3 * m + j]).sum::<f64>()));
            assert!((0..3).all(|i| (0..3).all(|j| (rt[i][j] - f64::from(u8::from(i == j))).abs() < 1e-6)), "cam_R_m2c is a rotation");
            files_expected.insert(format!("mask/{im:06}_{j:06}.png"));
            files_expected.insert(format!("mask_visib/{im:06}_{j:06}.png"));
            let mask = gray(&scene.join(format!("mask/{im:06}_{j:06}.png")));
            let visib = gray(&scene.join(format!("mask_visib/{im:06}_{j:06}.png")));
            let full: Vec<bool> = mask.as_raw().iter().map(|v| *v == 255).collect();
            let vis: Vec<bool> = visib.as_raw().iter().map(|v| *v == 255).collect();
            assert!(mask.as_raw().iter().chain(visib.as_raw()).all(|v| *v == 0 || *v == 255), "masks are 0 or 255");
            let (all, nvis) = (full.iter().filter(|m| **m).count(), vis.iter().filter(|m| **m).count());
            let valid = full.iter().zip(depth.as_raw()).filter(|(m, d)| **m && **d > 0).count();
            assert_eq!(b["px_count_all"].as_u64(), Some(all as u64));
            assert_eq!(b["px_count_visib"].as_u64(), Some(nvis as u64));
            assert_eq!(b["px_count_valid"].as_u64(), Some(valid as u64));
            let fract = f(&b["visib_fract"]);
            assert!((0.0..=1.0).contains(&fract) && (fract - nvis as f64 / all as f64).abs() < 1e-12);
            assert!(full.iter().zip(&vis).all(|(m, v)| *m || !*v), "image {im} gt {j}: mask_visib inside mask");
            for (i, v) in vis.iter().enumerate() {
                if *v {
                    assert!(!visible_anywhere[i], "image {im}: two instances visible in one pixel");
                    visible_anywhere[i] = true;
                }
            }
            let bb = |m: &[bool]| {
                let px: Vec<(usize, usize)> = m.iter().enumerate().filter(|(_, v)| **v).map(|(i, _)| (i % w, i / w)).collect();
                if px.is_empty() {
                    return vec![-1.0; 4];
                }
                let (x0, x1) = (px.iter().map(|p| p.0).min().unwrap_or(0), px.iter().map(|p| p.0).max().unwrap_or(0));
                let (y0, y1) = (px.iter().map(|p| p.1).min().unwrap_or(0), px.iter().map(|p| p.1).max().unwrap_or(0));
                vec![x0 as f64, y0 as f64, (x1 - x0 + 1) as f64, (y1 - y0 + 1) as f64]
            };
            assert_eq!(nums(&b["bbox_obj"]), bb(&full));
            assert_eq!(nums(&b["bbox_visib"]), bb(&vis));
            // The model projected with cam_K, R and t: inside bbox_obj, on the mask.
            // Under a part-size tolerance the part is the model scaled about the body origin,
            // which sits `body_from_model_m` from the model's origin: the export records both.
            let scale = meta["images"][im]["conditions"]["part_scale"].as_f64().unwrap_or(1.0);
            let offset = meta["objects"].as_array().expect("objects").iter().find(|o| o["obj_id"].as_u64() == Some(obj)).map(|o| nums(&o["body_from_model_m"])).expect("object offset");
            let cam_pts: Vec<[f64; 3]> = verts.iter().map(|p| to_camera(&r, &t, &[0, 1, 2].map(|i| scale * (p[i] + offset[i] * 1000.0) - offset[i] * 1000.0))).collect();
            let bo = nums(&b["bbox_obj"]);
            let (mut in_image, mut on_mask) = (0, 0);
            for p in &cam_pts {
                assert!(p[2] > 0.0);
                let (u, v) = (k[0] * p[0] / p[2] + k[2], k[4] * p[1] / p[2] + k[5]);
                if u < -0.5 || v < -0.5 || u > w as f64 - 0.5 || v > h as f64 - 0.5 {
                    continue;
                }
                in_image += 1;
                // A pixel is the silhouette's when its centre is: a vertex at an acute corner
                // can lie up to about two pixels beyond the last centre covered (measured:
                // 1.85 px at most on a heap of star and cross prisms), a wrong pose or K by many.
                let beyond = (bo[0] - u).max(u - (bo[0] + bo[2] - 1.0)).max(bo[1] - v).max(v - (bo[1] + bo[3] - 1.0));
                assert!(beyond <= 2.0, "image {im} gt {j}: vertex at ({u:.1}, {v:.1}) outside bbox_obj {bo:?}");
                out.worst_beyond_px = out.worst_beyond_px.max(beyond);
                let (x, y) = (u.round() as i64, v.round() as i64);
                let near = (-1..=1).any(|dy| (-1..=1).any(|dx| {
                    let (xx, yy) = (x + dx, y + dy);
                    xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h && full[yy as usize * w + xx as usize]
                }));
                on_mask += usize::from(near);
            }
            assert!(on_mask * 100 >= in_image * 99, "image {im} gt {j}: {on_mask} of {in_image} projected vertices on the mask");
            // The mask is the model's silhouette and the depth its surface.
            let z = rasterise(&k, &cam_pts, tris, w, h);
            let ours: Vec<bool> = z.iter().map(|v| *v > 0.0).collect();
            let inter = ours.iter().zip(&full).filter(|(a, b)| **a && **b).count();
            let union = ours.iter().zip(&full).filter(|(a, b)| **a || **b).count();
            assert!(inter as f64 >= 0.99 * union as f64, "image {im} gt {j}: mask against the model's silhouette, IoU {inter}/{union}");
            out.min_iou = out.min_iou.min(inter as f64 / union as f64);
            let interior = |i: usize| {
                let (x, y) = (i % w, i / w);
                x > 0 && y > 0 && x + 1 < w && y + 1 < h && [i - 1, i + 1, i - w, i + w].iter().all(|n| vis[*n] && ours[*n])
            };
            for i in (0..w * h).filter(|i| vis[*i] && ours[*i] && interior(*i)) {
                let d = f64::from(depth.as_raw()[i]);
                if d > 0.0 {
                    out.depth_err_mm.push((d * depth_scale - z[i]).abs());
                }
            }
            out.visible_px += nvis;
        }
        out.frames += 1;
    }
    // Exactly the files of the annotations, no more.
    let mut files_found = BTreeSet::new();
    for dir in ["gray", "depth", "mask", "mask_visib"] {
        for e in std::fs::read_dir(scene.join(dir)).expect("dir") {
            files_found.insert(format!("{dir}/{}", e.expect("entry").file_name().to_string_lossy()));
        }
    }
    assert_eq!(files_found, files_expected);
    let mut errs = out.depth_err_mm.clone();
    errs.sort_by(f64::total_cmp);
    assert!(!errs.is_empty(), "no visible interior pixels to check depth on");
    let p99 = errs[errs.len() * 99 / 100];
    assert!(p99 <= depth_tolerance_mm, "depth at visible pixels: 99th percentile |error| {p99:.2} mm > {depth_tolerance_mm} mm");
    let targets = json(&root.join("test_targets_bop19.json"));
    for t in targets.as_array().expect("targets") {
        assert!(t["im_id"].as_u64().expect("im_id") < frames as u64 && t["inst_count"].as_u64().expect("count") >= 1 && t["scene_id"] == 0);
    }
    eprintln!(
        "{}: {} frames, {} instances, {} visible px, depth |error| median {:.3} mm, p99 {p99:.3} mm over {} px; masks against the PLY rasterised here: IoU >= {:.4}; vertices at most {:.2} px beyond bbox_obj's pixel centres",
        root.display(),
        out.frames,
        out.instances,
        out.visible_px,
        errs[errs.len() / 2],
        errs.len(),
        out.min_iou,
        out.worst_beyond_px
    );
    out
}

fn tree_bytes(root: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("dir") {
            let p = e.expect("entry").path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push((p.strip_prefix(root).expect("prefix").display().to_string(), std::fs::read(&p).expect("read")));
            }
        }
    }
    out.sort();
    out
}

#[test]
fn kr16_all_eight_under_shop_floor_reads_back_and_is_independent_of_threads() {
    let (a, b) = (tmp("kr16-a"), tmp("kr16-b"));
    let args = |out: &Path, threads: &str| {
        vec!["export".to_string(), "bop".into(), world("kr16_stereo.toml"), "--frames".into(), "3".into(), "--out".into(), s(out).into(), "--seed".into(), "51001".into(), "--parts".into(), "all-eight".into(), "--conditions".into(), "shop-floor".into(), "--threads".into(), threads.into()]
    };
    ok(&args(&a, "2").iter().map(String::as_str).collect::<Vec<_>>());
    let c = check_dataset(&a, "train", 3, 1.0);
    assert!(c.instances >= 3 * 7, "all eight parts are in view: {} instances", c.instances);
    let meta = json(&a.join("celltwin_export.json"));
    assert_eq!(meta["conditions"]["name"], "shop-floor");
    assert!(meta["images"][0]["conditions"].as_object().is_some_and(|m| m.contains_key("light_scale")), "each image records the conditions it drew");
    ok(&args(&b, "1").iter().map(String::as_str).collect::<Vec<_>>());
    assert!(tree_bytes(&a) == tree_bytes(&b), "the same export on 1 and 2 threads differs");
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn bin_heap_reads_back_with_occlusion() {
    let dir = tmp("bin");
    ok(&["export", "bop", &world("bin_picking.toml"), "--frames", "2", "--out", s(&dir), "--seed", "51002", "--split", "test"]);
    let c = check_dataset(&dir, "test", 2, 1.0);
    let infos = json(&dir.join("test/000000/scene_gt_info.json"));
    let fracts: Vec<f64> = infos.as_object().expect("info").values().flat_map(|v| v.as_array().expect("list").iter().map(|i| f(&i["visib_fract"]))).collect();
    assert!(fracts.iter().any(|v| *v < 0.9), "the world's heap of 30 occludes some part: {fracts:?}");
    assert!(c.instances >= 2 * 20, "{} instances", c.instances);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn meka_depth_is_the_sr4000_measurement() {
    let dir = tmp("meka");
    ok(&["export", "bop", &world("meka_conveyor.toml"), "--frames", "2", "--out", s(&dir), "--seed", "51003"]);
    // Measured ToF depth: noise of a few mm, flying pixels at edges excluded by the interior test.
    let c = check_dataset(&dir, "train", 2, 30.0);
    let mut e = c.depth_err_mm.clone();
    e.sort_by(f64::total_cmp);
    assert!(e[e.len() / 2] < 10.0, "median ToF depth error {} mm", e[e.len() / 2]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_exits_2() {
    let dir = tmp("bad");
    let kr16 = world("kr16_stereo.toml");
    let d = s(&dir);
    assert!(refused(&["export", "bop", &kr16, "--frames", "0", "--out", d]).contains("--frames"));
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d, "--split", "../x"]).contains("--split"));
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d, "--heap-parts", "4"]).contains("--heap-parts"));
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d, "--dfd-gray", "near"]).contains("--dfd-gray"));
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d, "--conditions", "nonesuch"]).contains("nonesuch"));
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d, "--seed", "7", "--evaluation"]).contains("development seed"));
    assert!(refused(&["export", "bop", "/nonexistent/world.toml", "--frames", "1", "--out", d]).contains("world.toml"));
    std::fs::create_dir_all(dir.join("train/000000")).expect("dir");
    std::fs::write(dir.join("train/000000/scene_gt.json"), "{}").expect("file");
    assert!(refused(&["export", "bop", &kr16, "--frames", "1", "--out", d]).contains("already holds"));
    let _ = std::fs::remove_dir_all(&dir);
}
