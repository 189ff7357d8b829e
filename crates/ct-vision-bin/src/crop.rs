//! The local window of one region (a crop of the region map around its bounding box) and the
//! size checks shared by the per-region stages.

use ct_types::CameraIntrinsics;

use crate::error::check_not_empty;
use crate::{BinVisionError, DepthMap, Region, RegionMap, Result};

/// Checks that the depth map and the region map have the camera's size.
pub(crate) fn check_sizes(depth: &DepthMap, regions: &RegionMap, intrinsics: &CameraIntrinsics) -> Result<()> {
    intrinsics.validate().map_err(|e| BinVisionError::Calibration(format!("intrinsics: {e}")))?;
    let (w, h) = (intrinsics.width as usize, intrinsics.height as usize);
    for (what, iw, ih) in [
        ("depth map", depth.depth_m.width(), depth.depth_m.height()),
        ("confidence map", depth.confidence.width(), depth.confidence.height()),
        ("region map", regions.labels.width(), regions.labels.height()),
    ] {
        check_not_empty(what, iw, ih)?;
        if (iw, ih) != (w, h) {
            return Err(BinVisionError::SizeMismatch {
                what,
                got_width: iw,
                got_height: ih,
                expected_from: "camera intrinsics",
                expected_width: w,
                expected_height: h,
            });
        }
    }
    Ok(())
}

/// The local window of one region: a crop of the region map around its bounding box.
pub(crate) struct RegionCrop {
    /// Crop origin in the image.
    pub x0: usize,
    /// Crop origin in the image.
    pub y0: usize,
    /// Crop width.
    pub w: usize,
    /// Crop height.
    pub h: usize,
    /// 1 inside the region (after growing), row-major.
    pub inside: Vec<u8>,
}

impl RegionCrop {
    /// The crop of `region` with a margin of `margin` pixels; `grow` pixels of growth into
    /// label-0 pixels.
    pub fn new(regions: &RegionMap, region: &Region, margin: usize, grow: usize) -> Result<Self> {
        let (iw, ih) = (regions.labels.width(), regions.labels.height());
        let [bx0, by0, bx1, by1] = region.bbox;
        if region.label == 0 || bx0 > bx1 || by0 > by1 || bx1 >= iw || by1 >= ih {
            return Err(BinVisionError::Surface {
                label: region.label,
                reason: format!("bounding box {:?} is not inside the {iw}x{ih} region map", region.bbox),
            });
        }
        let (x0, y0) = (bx0.saturating_sub(margin), by0.saturating_sub(margin));
        let (x1, y1) = ((bx1 + margin).min(iw - 1), (by1 + margin).min(ih - 1));
        let (w, h) = (x1 - x0 + 1, y1 - y0 + 1);
        let mut inside = vec![0u8; w * h];
        let mut count = 0usize;
        for y in 0..h {
            for (x, &l) in regions.labels.row(y0 + y)[x0..=x1].iter().enumerate() {
                if l == region.label {
                    inside[y * w + x] = 1;
                    count += 1;
                }
            }
        }
        if count == 0 {
            return Err(BinVisionError::Surface { label: region.label, reason: "no pixel of the region map carries this label".into() });
        }
        for _ in 0..grow {
            let prev = inside.clone();
            for y in 0..h {
                for x in 0..w {
                    if prev[y * w + x] == 0 && *regions.labels.get(x0 + x, y0 + y) == 0 && neighbours8(&prev, w, h, x, y).any(|v| v == 1) {
                        inside[y * w + x] = 1;
                    }
                }
            }
        }
        Ok(Self { x0, y0, w, h, inside })
    }

    /// `inside` eroded `r` times with the 8-neighbourhood (outside the crop counts as outside).
    pub fn eroded(&self, r: usize) -> Vec<u8> {
        let (w, h) = (self.w, self.h);
        let mut cur = self.inside.clone();
        for _ in 0..r {
            let prev = cur.clone();
            for y in 0..h {
                for x in 0..w {
                    let k = y * w + x;
                    if prev[k] == 0 {
                        continue;
                    }
                    let edge = x == 0 || y == 0 || x + 1 == w || y + 1 == h;
                    if edge
                        || (prev[k - w - 1]
                            & prev[k - w]
                            & prev[k - w + 1]
                            & prev[k - 1]
                            & prev[k + 1]
                            & prev[k + w - 1]
                            & prev[k + w]
                            & prev[k + w + 1])
                            == 0
                    {
                        cur[k] = 0;
                    }
                }
            }
        }
        cur
    }

    /// Whether the bilinearly interpolated region indicator at image coordinates `(u, v)`
    /// is at least 0.5.
    #[inline]
    pub fn covers(&self, u: f64, v: f64) -> bool {
        let (fx, fy) = (u - self.x0 as f64, v - self.y0 as f64);
        if !(fx >= 0.0 && fy >= 0.0 && fx < (self.w - 1) as f64 && fy < (self.h - 1) as f64) {
            // The crop's outermost pixels are never inside a region with a margin of one:
            // anything beyond its interior is outside.
            return false;
        }
        let (ix, iy) = (fx as usize, fy as usize);
        let (tx, ty) = (fx - ix as f64, fy - iy as f64);
        let k = iy * self.w + ix;
        let row0 = &self.inside[k..k + 2];
        let row1 = &self.inside[k + self.w..k + self.w + 2];
        let (a, b, c, d) = (f64::from(row0[0]), f64::from(row0[1]), f64::from(row1[0]), f64::from(row1[1]));
        (1.0 - ty) * (a + tx * (b - a)) + ty * (c + tx * (d - c)) >= 0.5
    }
}

/// The 8 neighbours' values of `(x, y)` inside a `w × h` buffer.
fn neighbours8(buf: &[u8], w: usize, h: usize, x: usize, y: usize) -> impl Iterator<Item = u8> + '_ {
    const OFFSETS: [(isize, isize); 8] = [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)];
    OFFSETS.iter().filter_map(move |&(dx, dy)| {
        let (xx, yy) = (x as isize + dx, y as isize + dy);
        (xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h).then(|| buf[yy as usize * w + xx as usize])
    })
}
