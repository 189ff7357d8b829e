//! Reading what the `vision` commands are given — grey PNGs, the rig's calibration, the light
//! calibration, folders of labelled pairs — and refusing what recognition cannot use, with
//! errors that name the file and what was wrong.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use ct_types::{GrayImage, StereoCalibration};
use ct_vision::sfs::LightCalibration;
use ct_vision::stereo::StereoMatchConfig;
use image::DynamicImage;

/// Reads `path` as an 8-bit grey image. Grey PNGs of 8 or 16 bits (with or without alpha)
/// are read as they are (16 bits keep their high byte); colour PNGs only if every pixel is
/// grey (R = G = B), as some tools save grey images.
pub fn grey_png(path: &Path) -> Result<GrayImage> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read the image", path.display()))?;
    let decoded = super::files::decode_png(&bytes, path)?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let grey: Vec<u8> = match decoded {
        DynamicImage::ImageLuma8(i) => i.into_raw(),
        DynamicImage::ImageLumaA8(i) => i.pixels().map(|p| p.0[0]).collect(),
        DynamicImage::ImageLuma16(i) => i.pixels().map(|p| (p.0[0] >> 8) as u8).collect(),
        DynamicImage::ImageLumaA16(i) => i.pixels().map(|p| (p.0[0] >> 8) as u8).collect(),
        DynamicImage::ImageRgb8(i) => grey_from_rgb(path, "RGB8", i.pixels().map(|p| [p.0[0], p.0[1], p.0[2]]))?,
        DynamicImage::ImageRgba8(i) => grey_from_rgb(path, "RGBA8", i.pixels().map(|p| [p.0[0], p.0[1], p.0[2]]))?,
        other => bail!("{}: pixel format {:?} cannot be read as a grey image (expected an 8-bit grey PNG)", path.display(), other.color()),
    };
    GrayImage::from_vec(w, h, grey).ok_or_else(|| anyhow!("{}: decoded size {w}x{h} does not match its pixels", path.display()))
}

fn grey_from_rgb(path: &Path, format: &str, pixels: impl Iterator<Item = [u8; 3]>) -> Result<Vec<u8>> {
    let mut out = Vec::new();
    for (i, [r, g, b]) in pixels.enumerate() {
        if r != g || g != b {
            bail!("{}: a colour image ({format}, pixel {i} is ({r}, {g}, {b})); recognition reads the rig's rectified grey images: convert it to grey first", path.display());
        }
        out.push(r);
    }
    Ok(out)
}

/// Reads a JSON file into `T`, naming the file and the line of a syntax or field error.
fn json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the {what}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: not a valid {what}: {e}", path.display()))
}

/// Reads the rig's calibration: the serde form of [`StereoCalibration`],
/// `{"intrinsics": {"width", "height", "fx", "fy", "cx", "cy", "distortion": {"k1", "k2",
/// "p1", "p2", "k3"}}, "baseline_m"}` (pixels and metres, OpenCV conventions), of the
/// **rectified** pair: a calibration with distortion is refused, since the images it
/// describes are not rectified.
pub fn calibration(path: &Path) -> Result<StereoCalibration> {
    let cal: StereoCalibration = json(path, "stereo calibration (StereoCalibration JSON)")?;
    if !cal.intrinsics.distortion.is_none() {
        bail!(
            "{}: the calibration has lens distortion {:?}: the pair is not rectified (recognition needs rectified images, whose calibration has zero distortion)",
            path.display(),
            cal.intrinsics.distortion
        );
    }
    cal.validate().map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(cal)
}

/// Reads a light calibration: the serde form of [`LightCalibration`],
/// `{"direction_in_camera": [x, y, z], "albedo_grey": null | g, "ambient_grey": a}`.
pub fn light(path: &Path) -> Result<LightCalibration> {
    let light: LightCalibration = json(path, "light calibration (LightCalibration JSON)")?;
    light.validate().map_err(|e| anyhow!("{}: {e}", path.display()))?;
    Ok(light)
}

/// The light calibration of `given`, else `DIR/light.json` when `dir` has one, else a light
/// along the view (with a note on standard error).
pub fn light_or_default(given: Option<&Path>, dir: Option<&Path>) -> Result<LightCalibration> {
    if let Some(p) = given {
        return light(p);
    }
    if let Some(p) = dir.map(|d| d.join("light.json")).filter(|p| p.is_file()) {
        return light(&p);
    }
    eprintln!("celltwin: no light calibration given (--light): shape from shading assumes a light along the view");
    Ok(LightCalibration::from_camera())
}

/// The calibration of `given`, else `DIR/rig.json`.
pub fn calibration_in(given: Option<&Path>, dir: &Path) -> Result<StereoCalibration> {
    match given {
        Some(p) => calibration(p),
        None => {
            let p = dir.join("rig.json");
            if !p.is_file() {
                bail!("{}: no rig.json (the stereo calibration) in the folder; give one with --calib", dir.display());
            }
            calibration(&p)
        }
    }
}

/// Reads a rectified pair and checks it against `cal`: both images the calibration's size,
/// and the rows aligned (see [`row_offset`]).
pub fn pair(left: &Path, right: &Path, cal: &StereoCalibration, stereo: &StereoMatchConfig) -> Result<(GrayImage, GrayImage)> {
    let (l, r) = (grey_png(left)?, grey_png(right)?);
    let (w, h) = (cal.intrinsics.width as usize, cal.intrinsics.height as usize);
    for (img, path) in [(&l, left), (&r, right)] {
        if (img.width(), img.height()) != (w, h) {
            bail!("{}: the image is {}x{} but the calibration says {w}x{h}", path.display(), img.width(), img.height());
        }
    }
    if let Some(RowOffset { rows, matches }) = row_offset(&l, &r, stereo)
        && rows != 0
    {
        bail!(
            "{}: not rectified with {}: its features lie {} {} {} than in the left image (median of {matches} matches); rectified pairs have their matches on the same row",
            right.display(),
            left.display(),
            rows.abs(),
            if rows.abs() == 1 { "row" } else { "rows" },
            if rows > 0 { "lower" } else { "higher" }
        );
    }
    Ok((l, r))
}

/// How far the right image's rows are off the left's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RowOffset {
    /// Median vertical shift of the matches, rows (positive: the right image is lower).
    pub rows: i32,
    /// Matches it is the median of.
    pub matches: usize,
}

/// Largest vertical shift searched, rows.
const MAX_ROW_SHIFT: i32 = 6;
/// Half size of the matched blocks, pixels.
const HALF: i32 = 4;
/// Corners matched at most.
const MAX_POINTS: usize = 300;

/// The vertical misalignment of a pair: textured corners of the left image (the 300
/// strongest of a grid of points with gradients in both directions) are matched in the
/// right image over the disparity range of `stereo` and ±6 rows, by the sum of absolute
/// differences of mean-removed 9×9 blocks; a match counts when its best shift is clearly
/// better (by 20 %) than the best shift two or more rows away. `None` when fewer than 12
/// points matched (too little texture to tell).
pub fn row_offset(left: &GrayImage, right: &GrayImage, stereo: &StereoMatchConfig) -> Option<RowOffset> {
    let (w, h) = (left.width() as i32, left.height() as i32);
    if !left.same_size(right) {
        return None;
    }
    let px = |img: &GrayImage, x: i32, y: i32| i32::from(*img.get(x as usize, y as usize));
    let block = |img: &GrayImage, x: i32, y: i32| {
        let mut v = Vec::with_capacity(((2 * HALF + 1) * (2 * HALF + 1)) as usize);
        for dy in -HALF..=HALF {
            for dx in -HALF..=HALF {
                v.push(px(img, x + dx, y + dy));
            }
        }
        let mean = v.iter().sum::<i32>() / v.len() as i32;
        v.iter_mut().for_each(|p| *p -= mean);
        v
    };
    let (d0, nd) = (stereo.min_disparity as i32, stereo.num_disparities as i32);
    let margin = HALF + MAX_ROW_SHIFT + 1;
    // Candidates on a grid, strongest corners first.
    let mut candidates: Vec<(i64, i32, i32)> = Vec::new();
    let step = 8;
    let n = i64::from((2 * HALF + 1) * (2 * HALF + 1));
    let mut y = margin;
    while y < h - margin {
        let mut x = margin + d0;
        while x < w - margin {
            // Corner strength: gradient energy in both directions over the block.
            let (mut gx, mut gy) = (0i64, 0i64);
            for dy in -HALF..=HALF {
                for dx in -HALF..=HALF {
                    let ex = px(left, x + dx + 1, y + dy) - px(left, x + dx - 1, y + dy);
                    let ey = px(left, x + dx, y + dy + 1) - px(left, x + dx, y + dy - 1);
                    gx += i64::from(ex * ex);
                    gy += i64::from(ey * ey);
                }
            }
            if gx.min(gy) >= 9 * n {
                candidates.push((gx.min(gy), x, y));
            }
            x += step;
        }
        y += step;
    }
    candidates.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    candidates.truncate(MAX_POINTS);
    let mut shifts = Vec::new();
    for &(_, x, y) in &candidates {
        let a = block(left, x, y);
        let mut best_per_row = vec![i64::MAX; (2 * MAX_ROW_SHIFT + 1) as usize];
        for (k, dy) in (-MAX_ROW_SHIFT..=MAX_ROW_SHIFT).enumerate() {
            for d in d0..d0 + nd {
                let xr = x - d;
                if xr < margin {
                    break;
                }
                let b = block(right, xr, y + dy);
                let cost: i64 = a.iter().zip(&b).map(|(p, q)| i64::from((p - q).abs())).sum();
                best_per_row[k] = best_per_row[k].min(cost);
            }
        }
        if let Some((k, &best)) = best_per_row.iter().enumerate().min_by_key(|(_, c)| **c) {
            let runner_up = best_per_row.iter().enumerate().filter(|(j, _)| (*j as i32 - k as i32).abs() >= 2).map(|(_, c)| *c).min().unwrap_or(i64::MAX);
            if best < i64::MAX && (best as f64) < 0.8 * runner_up as f64 {
                shifts.push(k as i32 - MAX_ROW_SHIFT);
            }
        }
    }
    if shifts.len() < 12 {
        return None;
    }
    shifts.sort_unstable();
    Some(RowOffset { rows: shifts[shifts.len() / 2], matches: shifts.len() })
}

/// A pair of a folder: `<stem>_left.png` and `<stem>_right.png`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PairFiles {
    /// The file-name stem.
    pub stem: String,
    /// The class (the folder it is in), for labelled folders.
    pub class: Option<String>,
    /// Left image.
    pub left: PathBuf,
    /// Right image.
    pub right: PathBuf,
}

/// The pairs directly in `dir`, sorted by stem; a left image without its right one is an
/// error.
fn pairs_in(dir: &Path, class: Option<&str>) -> Result<Vec<PairFiles>> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("{}: cannot list the folder", dir.display()))? {
        let path = entry.with_context(|| format!("{}: cannot list the folder", dir.display()))?.path();
        let Some(name) = path.file_name().and_then(|n| n.to_str()) else { continue };
        if let Some(stem) = name.strip_suffix("_left.png") {
            let right = dir.join(format!("{stem}_right.png"));
            if !right.is_file() {
                bail!("{}: no matching right image {}", path.display(), right.display());
            }
            out.push(PairFiles { stem: stem.to_string(), class: class.map(str::to_string), left: path.clone(), right });
        }
    }
    out.sort_by(|a, b| a.stem.cmp(&b.stem));
    Ok(out)
}

/// The pairs of a folder: labelled (`DIR/<class>/<stem>_left.png` + `_right.png`, classes
/// sorted by name) when it has class subfolders with pairs, else the pairs directly in it
/// (unlabelled).
pub fn folder(dir: &Path) -> Result<Vec<PairFiles>> {
    if !dir.is_dir() {
        bail!("{}: not a folder", dir.display());
    }
    let mut classes: Vec<(String, PathBuf)> = Vec::new();
    for entry in std::fs::read_dir(dir).with_context(|| format!("{}: cannot list the folder", dir.display()))? {
        let path = entry.with_context(|| format!("{}: cannot list the folder", dir.display()))?.path();
        if path.is_dir()
            && let Some(name) = path.file_name().and_then(|n| n.to_str())
        {
            classes.push((name.to_string(), path.clone()));
        }
    }
    classes.sort();
    let mut out = Vec::new();
    for (name, path) in &classes {
        out.extend(pairs_in(path, Some(name))?);
    }
    if out.is_empty() {
        out = pairs_in(dir, None)?;
    }
    if out.is_empty() {
        bail!("{}: no image pairs (<name>_left.png + <name>_right.png, in class subfolders for training)", dir.display());
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ct_types::{CameraIntrinsics, Image};

    fn tmp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("celltwin-vision-load-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        dir
    }

    fn write_png(path: &Path, img: &GrayImage) {
        std::fs::write(path, ct_render::export::png8("test", img).expect("encode")).expect("write");
    }

    fn rig(w: u32, h: u32) -> StereoCalibration {
        StereoCalibration { intrinsics: CameraIntrinsics::ideal(w, h, 300.0), baseline_m: 0.12 }
    }

    /// A random-dot pair, 200×160, background disparity 20, a patch at 30.
    fn dots() -> (GrayImage, GrayImage) {
        let (l, r, _) = ct_vision::synth::random_dot_pair(200, 160, [60, 140, 40, 120], 20.0, 30.0, 3, 1.0);
        (l, r)
    }

    fn stereo() -> StereoMatchConfig {
        StereoMatchConfig { min_disparity: 16, num_disparities: 32, ..StereoMatchConfig::peer_default() }
    }

    #[test]
    fn reads_a_rectified_pair() {
        let dir = tmp("ok");
        let (l, r) = dots();
        write_png(&dir.join("a_left.png"), &l);
        write_png(&dir.join("a_right.png"), &r);
        let (l2, r2) = pair(&dir.join("a_left.png"), &dir.join("a_right.png"), &rig(200, 160), &stereo()).expect("reads");
        assert_eq!((&l2, &r2), (&l, &r));
        assert_eq!(row_offset(&l, &r, &stereo()).map(|o| o.rows), Some(0));
    }

    #[test]
    fn rows_off_by_three_are_not_rectified() {
        let dir = tmp("rows");
        let (l, r) = dots();
        // The right camera's rows three lower: row y of the image shows row y − 3 of the scene.
        let shifted = Image::from_fn(r.width(), r.height(), |x, y| *r.get(x, y.saturating_sub(3)));
        let offset = row_offset(&l, &shifted, &stereo()).expect("enough texture");
        assert_eq!(offset.rows, 3, "{offset:?}");
        write_png(&dir.join("a_left.png"), &l);
        write_png(&dir.join("a_right.png"), &shifted);
        let err = pair(&dir.join("a_left.png"), &dir.join("a_right.png"), &rig(200, 160), &stereo()).expect_err("refused");
        let msg = format!("{err:#}");
        assert!(msg.contains("a_right.png") && msg.contains("not rectified") && msg.contains("3 rows lower"), "{msg}");
    }

    #[test]
    fn wrong_sizes_unreadable_files_and_colour_are_refused_by_name() {
        let dir = tmp("bad");
        let (l, r) = dots();
        write_png(&dir.join("a_left.png"), &l);
        write_png(&dir.join("a_right.png"), &r);
        let msg = format!("{:#}", pair(&dir.join("a_left.png"), &dir.join("a_right.png"), &rig(640, 480), &stereo()).expect_err("size"));
        assert!(msg.contains("a_left.png") && msg.contains("200x160") && msg.contains("640x480"), "{msg}");

        std::fs::write(dir.join("junk_left.png"), b"not a png").expect("write");
        let msg = format!("{:#}", grey_png(&dir.join("junk_left.png")).expect_err("junk"));
        assert!(msg.contains("junk_left.png") && msg.contains("not a readable PNG"), "{msg}");
        let msg = format!("{:#}", grey_png(&dir.join("missing.png")).expect_err("missing"));
        assert!(msg.contains("missing.png") && msg.contains("cannot read"), "{msg}");

        let colour = image::RgbImage::from_fn(8, 8, |x, _| image::Rgb([x as u8 * 30, 10, 10]));
        colour.save(dir.join("colour.png")).expect("save");
        let msg = format!("{:#}", grey_png(&dir.join("colour.png")).expect_err("colour"));
        assert!(msg.contains("colour.png") && msg.contains("colour image"), "{msg}");
        // Grey stored as RGB is fine.
        let grey_rgb = image::RgbImage::from_fn(8, 8, |x, _| image::Rgb([x as u8; 3]));
        grey_rgb.save(dir.join("grey_rgb.png")).expect("save");
        assert_eq!(*grey_png(&dir.join("grey_rgb.png")).expect("grey").get(5, 0), 5);
    }

    #[test]
    fn calibrations_with_distortion_or_bad_json_are_refused() {
        let dir = tmp("cal");
        let mut cal = rig(200, 160);
        std::fs::write(dir.join("rig.json"), serde_json::to_string(&cal).expect("json")).expect("write");
        assert_eq!(calibration(&dir.join("rig.json")).expect("reads"), cal);
        cal.intrinsics.distortion.k1 = -0.2;
        std::fs::write(dir.join("distorted.json"), serde_json::to_string(&cal).expect("json")).expect("write");
        let msg = format!("{:#}", calibration(&dir.join("distorted.json")).expect_err("distorted"));
        assert!(msg.contains("distorted.json") && msg.contains("not rectified"), "{msg}");
        std::fs::write(dir.join("broken.json"), "{\"intrinsics\": 3}").expect("write");
        let msg = format!("{:#}", calibration(&dir.join("broken.json")).expect_err("broken"));
        assert!(msg.contains("broken.json") && msg.contains("line 1"), "{msg}");
    }

    #[test]
    fn folders_are_labelled_by_subfolder() {
        let dir = tmp("folder");
        let (l, r) = dots();
        for class in ["b", "a"] {
            std::fs::create_dir_all(dir.join(class)).expect("mkdir");
            write_png(&dir.join(class).join("v1_left.png"), &l);
            write_png(&dir.join(class).join("v1_right.png"), &r);
        }
        let pairs = folder(&dir).expect("pairs");
        assert_eq!(pairs.iter().map(|p| p.class.as_deref()).collect::<Vec<_>>(), vec![Some("a"), Some("b")]);
        write_png(&dir.join("a").join("v2_left.png"), &l);
        let msg = format!("{:#}", folder(&dir).expect_err("unmatched"));
        assert!(msg.contains("v2_left.png") && msg.contains("no matching right image"), "{msg}");
    }
}
