//! The files of the bin-picking and Meka commands: grey PNGs read with their bit depth, PNGs
//! and JSON written (folders created), JSON read with the file named in every error, and poses
//! as the files hold them.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use ct_types::{GrayImage, Image, Iso3, UnitQuat, na};
use image::DynamicImage;
use serde::{Deserialize, Serialize};

/// A grey image as stored: 8 or 16 bits per pixel.
#[derive(Clone, Debug, PartialEq)]
pub enum Grey {
    /// 8-bit.
    Eight(GrayImage),
    /// 16-bit.
    Sixteen(Image<u16>),
}

impl Grey {
    /// Width and height.
    pub fn size(&self) -> (usize, usize) {
        match self {
            Grey::Eight(i) => (i.width(), i.height()),
            Grey::Sixteen(i) => (i.width(), i.height()),
        }
    }

    /// Bits per pixel.
    pub fn bits(&self) -> u32 {
        match self {
            Grey::Eight(_) => 8,
            Grey::Sixteen(_) => 16,
        }
    }

    /// Every raw value, row-major.
    pub fn values(&self) -> Vec<u16> {
        match self {
            Grey::Eight(i) => i.as_slice().iter().map(|&v| u16::from(v)).collect(),
            Grey::Sixteen(i) => i.as_slice().to_vec(),
        }
    }

    /// The largest raw value a pixel can hold.
    pub fn full_scale(&self) -> u16 {
        match self {
            Grey::Eight(_) => u16::from(u8::MAX),
            Grey::Sixteen(_) => u16::MAX,
        }
    }
}

/// Most pixels of an image the vision commands read (16 Mpx, 4096 × 4096; the sensors' are
/// 0.3 Mpx): perception keeps several images of that size, so this bounds its memory.
pub const MAX_IMAGE_PIXELS: u64 = 4096 * 4096;

/// Decodes the PNG `bytes` of `path`, refusing one of more than [`MAX_IMAGE_PIXELS`] pixels
/// by its header, before its pixels are decoded.
pub fn decode_png(bytes: &[u8], path: &Path) -> Result<DynamicImage> {
    let unreadable = |e: image::ImageError| anyhow!("{}: not a readable PNG image: {e}", path.display());
    let reader = || image::ImageReader::new(std::io::Cursor::new(bytes)).with_guessed_format().map_err(|e| anyhow!("{}: cannot read the image: {e}", path.display()));
    let (w, h) = reader()?.into_dimensions().map_err(unreadable)?;
    if u64::from(w) * u64::from(h) > MAX_IMAGE_PIXELS {
        bail!("{}: the image is {w}x{h}, more than the {} Mpx an image may have", path.display(), MAX_IMAGE_PIXELS >> 20);
    }
    reader()?.decode().map_err(unreadable)
}

/// Reads a grey PNG of 8 or 16 bits (an alpha channel is ignored; RGB only if every pixel is
/// grey), keeping its bit depth.
pub fn read_grey(path: &Path) -> Result<Grey> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read the image", path.display()))?;
    let decoded = decode_png(&bytes, path)?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let size_error = || anyhow!("{}: decoded size {w}x{h} does not match its pixels", path.display());
    let grey_rgb = |pixels: Vec<[u16; 3]>| -> Result<Vec<u16>> {
        pixels
            .into_iter()
            .enumerate()
            .map(|(i, [r, g, b])| {
                if r == g && g == b {
                    Ok(r)
                } else {
                    Err(anyhow!("{}: a colour image (pixel {i} is ({r}, {g}, {b})): the sensor's images are grey", path.display()))
                }
            })
            .collect()
    };
    Ok(match decoded {
        DynamicImage::ImageLuma8(i) => Grey::Eight(GrayImage::from_vec(w, h, i.into_raw()).ok_or_else(size_error)?),
        DynamicImage::ImageLumaA8(i) => Grey::Eight(GrayImage::from_vec(w, h, i.pixels().map(|p| p.0[0]).collect()).ok_or_else(size_error)?),
        DynamicImage::ImageLuma16(i) => Grey::Sixteen(Image::from_vec(w, h, i.into_raw()).ok_or_else(size_error)?),
        DynamicImage::ImageLumaA16(i) => Grey::Sixteen(Image::from_vec(w, h, i.pixels().map(|p| p.0[0]).collect()).ok_or_else(size_error)?),
        DynamicImage::ImageRgb8(i) => {
            let v = grey_rgb(i.pixels().map(|p| p.0.map(u16::from)).collect())?;
            Grey::Eight(GrayImage::from_vec(w, h, v.into_iter().map(|x| x as u8).collect()).ok_or_else(size_error)?)
        }
        DynamicImage::ImageRgb16(i) => Grey::Sixteen(Image::from_vec(w, h, grey_rgb(i.pixels().map(|p| p.0).collect())?).ok_or_else(size_error)?),
        other => bail!("{}: pixel format {:?} cannot be read as a grey image (expected an 8- or 16-bit grey PNG)", path.display(), other.color()),
    })
}

/// Writes `bytes` to `path`, creating its folder.
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).with_context(|| format!("{}: cannot create the folder", parent.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes an 8-bit grey PNG.
pub fn write_png8(path: &Path, image: &GrayImage) -> Result<()> {
    write(path, &ct_render::export::png8(&path.display().to_string(), image)?)
}

/// Writes a 16-bit grey PNG.
pub fn write_png16(path: &Path, image: &Image<u16>) -> Result<()> {
    write(path, &ct_render::export::png16(&path.display().to_string(), image)?)
}

/// Writes `value` as pretty JSON with a final newline.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).with_context(|| format!("{}: cannot serialise", path.display()))? + "\n";
    write(path, text.as_bytes())
}

/// Reads a JSON file's text.
pub fn read_text(path: &Path, what: &str) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("{}: cannot read the {what}", path.display()))
}

/// Reads a JSON file into `T`, naming the file and the line of a syntax or field error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<T> {
    let text = read_text(path, what)?;
    serde_json::from_str(&text).map_err(|e| anyhow!("{}: not a valid {what}: {e}", path.display()))
}

/// `value / scale` rounded into a 16-bit code; 0 (none) for values ≤ 0, non-finite or too
/// large.
pub fn quantize16(value: f64, scale: f64) -> u16 {
    let q = (value / scale).round();
    if q.is_finite() && q > 0.0 && q <= 65535.0 { q as u16 } else { 0 }
}

/// A pose as the files hold it: `{"translation_m": [x, y, z], "rotation_xyzw": [x, y, z, w]}`
/// (the files written also carry `matrix_row_major`, which is ignored on reading).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PoseIn {
    /// Translation, metres.
    pub translation_m: [f64; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub rotation_xyzw: [f64; 4],
}

impl PoseIn {
    /// The pose, or an error naming `what` if a value is not finite or the quaternion is not
    /// of unit length (within 1e-3).
    pub fn to_iso(&self, what: &str) -> Result<Iso3> {
        let [x, y, z, w] = self.rotation_xyzw;
        let norm = (x * x + y * y + z * z + w * w).sqrt();
        if !(self.translation_m.iter().all(|v| v.is_finite()) && norm.is_finite() && (norm - 1.0).abs() < 1e-3) {
            bail!("{what}: not a pose (a finite translation and a unit quaternion [x, y, z, w]; the quaternion's length is {norm})");
        }
        let q = UnitQuat::from_quaternion(na::Quaternion::new(w, x, y, z));
        let [tx, ty, tz] = self.translation_m;
        Ok(Iso3::from_parts(na::Translation3::new(tx, ty, tz), q))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn images_past_the_pixel_limit_are_refused_by_their_header() {
        let dir = std::env::temp_dir().join(format!("celltwin-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        // 4097 × 4096 pixels: one row of pixels too many (the PNG of zeros is a few kB).
        let big = dir.join("big.png");
        image::GrayImage::new(4097, 4096).save(&big).expect("save");
        let msg = format!("{:#}", read_grey(&big).expect_err("too big"));
        assert!(msg.contains("big.png: the image is 4097x4096, more than the 16 Mpx"), "{msg}");
        let ok = dir.join("ok.png");
        image::GrayImage::new(64, 48).save(&ok).expect("save");
        assert_eq!(read_grey(&ok).expect("reads").size(), (64, 48));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
