//! Light calibration from an image of a matte sphere (the classic "light probe"): the
//! direction and strength of a distant light, and the ambient level, for [`crate::sfs`].
//!
//! The sphere's silhouette (segmented as one blob, so it must stand out from the
//! background on its dark side too, e.g. thanks to ambient light) gives its centre and
//! radius; every lit pixel then has a known normal `n` (orthographic approximation) and
//! obeys `I = a + L·n` with `L = gain · s`. Linear least squares on the lit pixels gives
//! `a` and `L`; pixels that the first fit predicts to be in attached shadow are dropped and
//! the fit repeated.

use ct_types::GrayImage;
use ct_types::na::{Matrix4, Vector4};

use crate::error::{Result, VisionError};
use crate::segment::{SegmentConfig, segment_objects};
use crate::sfs::LightCalibration;

/// Estimates the light from `image` showing one matte sphere, segmented with `segment`.
/// The largest blob is taken as the sphere.
pub fn estimate_from_sphere(image: &GrayImage, segment: &SegmentConfig) -> Result<LightCalibration> {
    let blobs = segment_objects(image, segment)?;
    let sphere = blobs
        .iter()
        .max_by_key(|b| b.area_px)
        .ok_or(VisionError::TooFewPixels { what: "light calibration sphere", got: 0, need: 100 })?;
    if sphere.area_px < 100 {
        return Err(VisionError::TooFewPixels { what: "light calibration sphere", got: sphere.area_px, need: 100 });
    }
    check_disc(sphere)?;
    let [cx, cy] = sphere.centroid_px;
    // Area of a digital disc of radius R, pixel centres inside: ≈ πR².
    let radius = (sphere.area_px as f64 / std::f64::consts::PI).sqrt();
    let samples: Vec<([f64; 3], f64)> = sphere
        .pixels()
        .filter_map(|(x, y)| {
            let (u, v) = ((x as f64 - cx) / radius, (y as f64 - cy) / radius);
            let rho2 = u * u + v * v;
            (rho2 < 0.9 * 0.9).then(|| ([u, v, (1.0 - rho2).sqrt()], f64::from(*image.get(x, y))))
        })
        .collect();
    let fit = |keep: &dyn Fn(&[f64; 3], f64) -> bool| -> Option<Vector4<f64>> {
        let mut ata = Matrix4::<f64>::zeros();
        let mut atb = Vector4::<f64>::zeros();
        let mut n = 0usize;
        for (normal, grey) in &samples {
            if keep(normal, *grey) {
                let row = Vector4::new(1.0, normal[0], normal[1], normal[2]);
                ata += row * row.transpose();
                atb += row * *grey;
                n += 1;
            }
        }
        if n < 20 { None } else { ata.lu().solve(&atb) }
    };
    let max_grey = samples.iter().map(|s| s.1).fold(0.0, f64::max);
    let min_grey = samples.iter().map(|s| s.1).fold(255.0, f64::min);
    let first = fit(&|_, g| g > min_grey + 0.2 * (max_grey - min_grey))
        .ok_or(VisionError::TooFewPixels { what: "lit sphere pixels", got: 0, need: 20 })?;
    let refined = {
        let l = [first[1], first[2], first[3]];
        let norm = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
        fit(&|n, _| (n[0] * l[0] + n[1] * l[1] + n[2] * l[2]) > 0.1 * norm).unwrap_or(first)
    };
    let (ambient, l) = (refined[0], [refined[1], refined[2], refined[3]]);
    let gain = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
    if !(gain.is_finite() && gain > 1.0) {
        return Err(VisionError::TooFewPixels { what: "light calibration (no shading on the sphere)", got: 0, need: 1 });
    }
    // Height frame (x right, y down, toward the camera) → camera frame: flip z.
    let calib = LightCalibration {
        direction_in_camera: [l[0] / gain, l[1] / gain, -l[2] / gain],
        albedo_grey: Some((ambient + gain) as f32),
        ambient_grey: ambient as f32,
    };
    calib.validate()?;
    Ok(calib)
}

/// Most a sphere's outline may be stretched (bounding box, longer over shorter side): a
/// sphere off the optical axis projects to a slight ellipse.
const MAX_DISC_ASPECT: f64 = 1.25;
/// Range of a disc's area over its bounding ellipse's, `π·w·h/4` (1 for an ideal disc; the
/// pixel grid and a shadowed rim move it a little).
const DISC_FILL: std::ops::RangeInclusive<f64> = 0.85..=1.12;
/// Most the outline's distance from the centre may vary over its mean (plus 2 px for the
/// pixel grid).
const MAX_RADIUS_SPREAD: f64 = 0.12;

/// `Ok` when `blob` is round: a calibration sphere, not a part or a reflection.
fn check_disc(blob: &crate::segment::Blob) -> Result<()> {
    let (w, h) = (blob.bbox.width() as f64, blob.bbox.height() as f64);
    let aspect = w.max(h) / w.min(h).max(1.0);
    let fill = blob.area_px as f64 / (std::f64::consts::PI * w * h / 4.0);
    // A disc's outline keeps its distance from the centre; a rounded square's swings by a
    // fifth between its sides and its corners.
    let [cx, cy] = blob.centroid_px;
    let radii: Vec<f64> = blob.boundary.iter().map(|&[x, y]| (f64::from(x) - cx).hypot(f64::from(y) - cy)).collect();
    let mean = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let spread = radii.iter().copied().fold(f64::NEG_INFINITY, f64::max) - radii.iter().copied().fold(f64::INFINITY, f64::min);
    let why = if aspect > MAX_DISC_ASPECT {
        Some(format!("{aspect:.2} times as long as wide, at most {MAX_DISC_ASPECT}"))
    } else if !DISC_FILL.contains(&fill) {
        Some(format!("it fills {:.0} % of its bounding ellipse, a disc {:.0}-{:.0} %", fill * 100.0, DISC_FILL.start() * 100.0, DISC_FILL.end() * 100.0))
    } else if spread > MAX_RADIUS_SPREAD * mean + 2.0 {
        Some(format!("its outline lies {:.1}-{:.1} px from its centre, a disc's within {:.0} % + 2 px", mean - spread / 2.0, mean + spread / 2.0, MAX_RADIUS_SPREAD * 100.0))
    } else {
        None
    };
    match why {
        None => Ok(()),
        Some(why) => Err(VisionError::NotASphere { area_px: blob.area_px, x: blob.bbox.x0, y: blob.bbox.y0, width: blob.bbox.width(), height: blob.bbox.height(), why }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::segment::{Polarity, Threshold};
    use crate::synth;

    #[test]
    fn recovers_a_known_light() {
        for light in [[0.0f64, 0.0, -1.0], [0.4, -0.2, -0.89], [-0.6, 0.3, -0.74]] {
            let n: f64 = (light[0] * light[0] + light[1] * light[1] + light[2] * light[2]).sqrt();
            let truth = [light[0] / n, light[1] / n, light[2] / n];
            let img = synth::lambertian(200, 200, &synth::sphere(100.0, 95.0, 70.0), truth, 200.0, 25.0, 5);
            let seg = SegmentConfig { threshold: Threshold::Fixed(15), polarity: Polarity::Bright, ..SegmentConfig::default() };
            let cal = estimate_from_sphere(&img, &seg).expect("calibrates");
            let d = cal.direction_in_camera;
            let angle = (d[0] * truth[0] + d[1] * truth[1] + d[2] * truth[2]).clamp(-1.0, 1.0).acos().to_degrees();
            assert!(angle < 1.5, "light {truth:?}: estimated {d:?}, {angle:.2}° off");
            assert!((cal.ambient_grey - 25.0).abs() < 3.0, "ambient {}", cal.ambient_grey);
            assert!((cal.albedo_grey.expect("set") - 225.0).abs() < 5.0, "albedo {:?}", cal.albedo_grey);
        }
    }

    #[test]
    fn a_shaded_pyramid_is_not_a_sphere() {
        // A square pyramid lit from the side: its four faces are shaded differently, so a
        // Lambertian fit finds a light, but the object is no sphere.
        let pyramid = |x: f64, y: f64| {
            let (dx, dy) = (x - 100.0, y - 100.0);
            let r = dx.abs().max(dy.abs());
            (r < 60.0).then(|| {
                let (hx, hy) = if dx.abs() >= dy.abs() { (-dx.signum() * 0.8, 0.0) } else { (0.0, -dy.signum() * 0.8) };
                ((60.0 - r) * 0.8, hx, hy)
            })
        };
        let img = synth::lambertian(200, 200, &pyramid, [0.4, -0.2, -0.89], 200.0, 25.0, 5);
        let seg = SegmentConfig { threshold: Threshold::Fixed(15), polarity: Polarity::Bright, ..SegmentConfig::default() };
        let e = estimate_from_sphere(&img, &seg).expect_err("a square is not a disc");
        assert!(matches!(&e, VisionError::NotASphere { .. }) && e.to_string().contains("fills"), "{e}");
        // The same light on a sphere calibrates.
        let sphere = synth::lambertian(200, 200, &synth::sphere(100.0, 100.0, 60.0), [0.4, -0.2, -0.89], 200.0, 25.0, 5);
        estimate_from_sphere(&sphere, &seg).expect("a sphere calibrates");
    }

    #[test]
    fn no_sphere_is_an_error() {
        let img = GrayImage::filled(50, 50, 0);
        assert!(estimate_from_sphere(&img, &SegmentConfig::default()).is_err());
    }
}
