//! Binarisation, object selection and contour tracing (paper §3.1).
//!
//! [`segment_objects`] thresholds a grey image (Otsu's method or a fixed level), labels the
//! 8-connected foreground components and returns them as [`Blob`]s **in the paper's order**:
//! a raster scan from top to bottom (first criterion) and left to right (second criterion)
//! meets each object at its topmost-then-leftmost pixel, so the object whose highest pixel is
//! nearest the top of the image comes first and ties go to the one further left.
//!
//! Each blob carries its outer boundary, traced from that first pixel **clockwise as seen on
//! the screen** (image `x` right, `y` down) with 8-connected Moore-neighbour tracing and
//! Jacob's stopping criterion, so one-pixel-wide necks and spurs are walked in full.

use ct_types::{GrayImage, Image};
use serde::{Deserialize, Serialize};

use crate::error::{Result, VisionError, check_nonempty};

/// How the grey image is binarised.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Threshold {
    /// Otsu's method on the whole image (or the region of interest).
    Otsu,
    /// A fixed grey level: pixels strictly above it are bright.
    Fixed(u8),
}

/// Which side of the threshold the objects are on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Polarity {
    /// Objects are brighter than the background (the paper's "white pixels").
    Bright,
    /// Objects are darker than the background.
    Dark,
    /// The class that covers most of the image border (or ROI border) is background.
    Auto,
}

/// An axis-aligned pixel rectangle, bounds inclusive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct BBox {
    /// Leftmost column.
    pub x0: usize,
    /// Topmost row.
    pub y0: usize,
    /// Rightmost column (inclusive).
    pub x1: usize,
    /// Bottom row (inclusive).
    pub y1: usize,
}

impl BBox {
    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.x1 + 1 - self.x0
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.y1 + 1 - self.y0
    }

    /// Whether pixel `(x, y)` is inside.
    pub fn contains(&self, x: usize, y: usize) -> bool {
        x >= self.x0 && x <= self.x1 && y >= self.y0 && y <= self.y1
    }
}

/// Parameters of [`segment_objects`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SegmentConfig {
    /// Binarisation rule.
    pub threshold: Threshold,
    /// Which class the objects are.
    pub polarity: Polarity,
    /// Components with fewer pixels are noise and dropped.
    pub min_area_px: usize,
    /// Fill holes inside each object before measuring it (area then counts the filled form).
    pub fill_holes: bool,
    /// Drop objects that touch the image (or ROI) border: their contour is cut.
    pub drop_border_touching: bool,
    /// Only look inside this rectangle (the paper's ROI); `None` = whole image.
    pub roi: Option<BBox>,
}

impl Default for SegmentConfig {
    /// Otsu, automatic polarity, 50 px minimum area, holes filled, border objects dropped.
    fn default() -> Self {
        Self {
            threshold: Threshold::Otsu,
            polarity: Polarity::Auto,
            min_area_px: 50,
            fill_holes: true,
            drop_border_touching: true,
            roi: None,
        }
    }
}

/// One segmented object.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Position in the paper's selection order (0 = first found).
    pub index: usize,
    /// Number of object pixels (paper eq. 2).
    pub area_px: usize,
    /// Centroid `(x, y)` in pixel coordinates, pixel centres at integers (paper eq. 3).
    pub centroid_px: [f64; 2],
    /// Bounding box.
    pub bbox: BBox,
    /// Outer boundary pixels `(x, y)`, clockwise on screen, starting at the topmost-leftmost
    /// pixel; consecutive entries are 8-neighbours, the last is a neighbour of the first. A
    /// pixel on a one-pixel-wide neck appears once per pass.
    pub boundary: Vec<[u32; 2]>,
    /// Number of distinct boundary pixels (the paper's perimeter, eq. 1).
    pub perimeter_px: usize,
    /// Length of the boundary chain: 1 per axial step, √2 per diagonal step, pixels.
    pub perimeter_length_px: f64,
    /// Object pixels inside `bbox`: `mask.get(x - bbox.x0, y - bbox.y0)`.
    pub mask: Image<bool>,
}

impl Blob {
    /// Whether image pixel `(x, y)` belongs to the object.
    pub fn contains(&self, x: usize, y: usize) -> bool {
        self.bbox.contains(x, y) && *self.mask.get(x - self.bbox.x0, y - self.bbox.y0)
    }

    /// The object's pixels `(x, y)` in raster order.
    pub fn pixels(&self) -> impl Iterator<Item = (usize, usize)> + '_ {
        let b = self.bbox;
        (b.y0..=b.y1).flat_map(move |y| (b.x0..=b.x1).map(move |x| (x, y))).filter(move |&(x, y)| self.contains(x, y))
    }

    /// The mask eroded `radius_px` times with a 3×3 square (pixels whose whole
    /// `(2r+1)²` neighbourhood is in the object), in bbox coordinates.
    pub fn eroded_mask(&self, radius_px: usize) -> Image<bool> {
        let mut mask = self.mask.clone();
        for _ in 0..radius_px {
            mask = erode3(&mask);
        }
        mask
    }
}

/// `mask` eroded once with a 3×3 square: pixels whose whole 3×3 neighbourhood is set
/// (outside the image counts as unset).
pub(crate) fn erode3(mask: &Image<bool>) -> Image<bool> {
    Image::from_fn(mask.width(), mask.height(), |x, y| {
        let (x, y) = (x as isize, y as isize);
        (-1..=1).all(|dy| (-1..=1).all(|dx| matches!(mask.try_get(x + dx, y + dy), Some(true))))
    })
}

/// `mask` dilated once with a 3×3 square: pixels with any set pixel in their 3×3
/// neighbourhood.
pub(crate) fn dilate3(mask: &Image<bool>) -> Image<bool> {
    Image::from_fn(mask.width(), mask.height(), |x, y| {
        let (x, y) = (x as isize, y as isize);
        (-1..=1).any(|dy| (-1..=1).any(|dx| matches!(mask.try_get(x + dx, y + dy), Some(true))))
    })
}

/// Otsu's threshold: the level `t` maximising the between-class variance of `{≤ t}` and `{> t}`.
/// Returns 127 for a constant image.
pub fn otsu_threshold(histogram: &[u64; 256]) -> u8 {
    let total: u64 = histogram.iter().sum();
    if total == 0 {
        return 127;
    }
    let sum_all: f64 = histogram.iter().enumerate().map(|(i, &c)| i as f64 * c as f64).sum();
    let (mut w0, mut sum0) = (0.0f64, 0.0f64);
    let (mut best_t, mut best_var) = (127u8, -1.0f64);
    for (t, &count) in histogram.iter().enumerate().take(255) {
        w0 += count as f64;
        sum0 += t as f64 * count as f64;
        let w1 = total as f64 - w0;
        if w0 == 0.0 || w1 == 0.0 {
            continue;
        }
        let (m0, m1) = (sum0 / w0, (sum_all - sum0) / w1);
        let var = w0 * w1 * (m0 - m1) * (m0 - m1);
        if var > best_var {
            best_var = var;
            best_t = t as u8;
        }
    }
    best_t
}

/// The grey-level histogram of `image` inside `roi`.
pub fn histogram(image: &GrayImage, roi: BBox) -> [u64; 256] {
    let mut hist = [0u64; 256];
    for y in roi.y0..=roi.y1 {
        for &v in &image.row(y)[roi.x0..=roi.x1] {
            hist[usize::from(v)] += 1;
        }
    }
    hist
}

fn checked_roi(image: &GrayImage, roi: Option<BBox>) -> Result<BBox> {
    let full = BBox { x0: 0, y0: 0, x1: image.width() - 1, y1: image.height() - 1 };
    match roi {
        None => Ok(full),
        Some(r) if r.x0 <= r.x1 && r.y0 <= r.y1 && r.x1 < image.width() && r.y1 < image.height() => Ok(r),
        Some(r) => Err(VisionError::Config {
            field: "SegmentConfig.roi",
            value: format!("{r:?}"),
            expected: "a non-empty rectangle inside the image",
        }),
    }
}

/// Binarises `image`: `true` = object. Returns the mask (full image size, `false` outside
/// the ROI) and the grey threshold used.
pub fn binarize(image: &GrayImage, config: &SegmentConfig) -> Result<(Image<bool>, u8)> {
    check_nonempty("image", image)?;
    let roi = checked_roi(image, config.roi)?;
    let t = match config.threshold {
        Threshold::Fixed(t) => t,
        Threshold::Otsu => otsu_threshold(&histogram(image, roi)),
    };
    let bright_is_object = match config.polarity {
        Polarity::Bright => true,
        Polarity::Dark => false,
        Polarity::Auto => {
            let (mut bright, mut total) = (0usize, 0usize);
            let mut count = |x: usize, y: usize| {
                total += 1;
                bright += usize::from(*image.get(x, y) > t);
            };
            for x in roi.x0..=roi.x1 {
                count(x, roi.y0);
                count(x, roi.y1);
            }
            for y in roi.y0..=roi.y1 {
                count(roi.x0, y);
                count(roi.x1, y);
            }
            // The border is mostly background: objects are the other class.
            2 * bright <= total
        }
    };
    let mask = Image::from_fn(image.width(), image.height(), |x, y| {
        roi.contains(x, y) && ((*image.get(x, y) > t) == bright_is_object)
    });
    Ok((mask, t))
}

/// Segments `image` into objects, in the paper's order (see the module doc).
pub fn segment_objects(image: &GrayImage, config: &SegmentConfig) -> Result<Vec<Blob>> {
    let (mask, _) = binarize(image, config)?;
    let roi = checked_roi(image, config.roi)?;
    Ok(blobs_from_mask(&mask, roi, config))
}

/// The 8 neighbour offsets, clockwise on screen starting East (`y` grows downward).
const DIRS: [(isize, isize); 8] = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1)];

/// Labels the 8-connected components of `mask` inside `roi` and measures them.
pub fn blobs_from_mask(mask: &Image<bool>, roi: BBox, config: &SegmentConfig) -> Vec<Blob> {
    let (w, h) = (mask.width(), mask.height());
    let mut seen = Image::filled(w, h, false);
    let mut blobs = Vec::new();
    let mut stack = Vec::new();
    let mut pixels = Vec::new();
    for y in roi.y0..=roi.y1 {
        for x in roi.x0..=roi.x1 {
            if !*mask.get(x, y) || *seen.get(x, y) {
                continue;
            }
            // Flood fill the component of (x, y), the first pixel a raster scan meets.
            pixels.clear();
            stack.push((x, y));
            seen.set(x, y, true);
            while let Some((px, py)) = stack.pop() {
                pixels.push((px, py));
                for (dx, dy) in DIRS {
                    let (nx, ny) = (px as isize + dx, py as isize + dy);
                    if nx < roi.x0 as isize || ny < roi.y0 as isize || nx > roi.x1 as isize || ny > roi.y1 as isize {
                        continue;
                    }
                    let (nx, ny) = (nx as usize, ny as usize);
                    if *mask.get(nx, ny) && !*seen.get(nx, ny) {
                        seen.set(nx, ny, true);
                        stack.push((nx, ny));
                    }
                }
            }
            if pixels.len() < config.min_area_px.max(1) {
                continue;
            }
            let bbox = BBox {
                x0: pixels.iter().map(|p| p.0).min().unwrap_or(x),
                y0: y,
                x1: pixels.iter().map(|p| p.0).max().unwrap_or(x),
                y1: pixels.iter().map(|p| p.1).max().unwrap_or(y),
            };
            let touches = bbox.x0 == roi.x0 || bbox.y0 == roi.y0 || bbox.x1 == roi.x1 || bbox.y1 == roi.y1;
            if config.drop_border_touching && touches {
                continue;
            }
            let mut local = Image::filled(bbox.width(), bbox.height(), false);
            for &(px, py) in &pixels {
                local.set(px - bbox.x0, py - bbox.y0, true);
            }
            if config.fill_holes {
                fill_holes(&mut local);
            }
            let boundary = trace_boundary(&local, (x - bbox.x0, 0));
            blobs.push(measure(blobs.len(), bbox, local, boundary));
        }
    }
    blobs
}

/// Sets every `false` pixel of `mask` that is not 4-connected to the mask's border.
fn fill_holes(mask: &mut Image<bool>) {
    let (w, h) = (mask.width(), mask.height());
    let mut outside = Image::filled(w, h, false);
    let mut stack: Vec<(usize, usize)> = Vec::new();
    for x in 0..w {
        stack.push((x, 0));
        stack.push((x, h - 1));
    }
    for y in 0..h {
        stack.push((0, y));
        stack.push((w - 1, y));
    }
    while let Some((x, y)) = stack.pop() {
        if *mask.get(x, y) || *outside.get(x, y) {
            continue;
        }
        outside.set(x, y, true);
        if x > 0 {
            stack.push((x - 1, y));
        }
        if x + 1 < w {
            stack.push((x + 1, y));
        }
        if y > 0 {
            stack.push((x, y - 1));
        }
        if y + 1 < h {
            stack.push((x, y + 1));
        }
    }
    for (m, o) in mask.as_mut_slice().iter_mut().zip(outside.as_slice()) {
        *m = !*o;
    }
}

/// Traces the outer boundary of the component of `mask` that contains `start`, which must be
/// its topmost-leftmost pixel. Clockwise on screen, 8-connected, Jacob's stopping criterion.
pub fn trace_boundary(mask: &Image<bool>, start: (usize, usize)) -> Vec<[u32; 2]> {
    let at = |x: isize, y: isize| matches!(mask.try_get(x, y), Some(true));
    let s = (start.0 as isize, start.1 as isize);
    let mut boundary = vec![[start.0 as u32, start.1 as u32]];
    // Pretend we arrived moving East: West, North-West, North and North-East are background.
    let next = |p: (isize, isize), dir: usize| -> Option<(usize, (isize, isize))> {
        let first = if dir.is_multiple_of(2) { (dir + 7) % 8 } else { (dir + 6) % 8 };
        (0..8).map(|k| (first + k) % 8).find_map(|d| {
            let q = (p.0 + DIRS[d].0, p.1 + DIRS[d].1);
            at(q.0, q.1).then_some((d, q))
        })
    };
    let Some((first_dir, mut p)) = next(s, 0) else {
        return boundary; // an isolated pixel
    };
    let mut dir = first_dir;
    // Generous cap: a boundary visits each pixel at most 4 times.
    let cap = 4 * mask.width() * mask.height() + 8;
    while boundary.len() < cap {
        let Some((d, q)) = next(p, dir) else { break };
        if p == s && d == first_dir {
            break;
        }
        boundary.push([p.0 as u32, p.1 as u32]);
        p = q;
        dir = d;
    }
    boundary
}

fn measure(index: usize, bbox: BBox, mask: Image<bool>, local_boundary: Vec<[u32; 2]>) -> Blob {
    let (mut area, mut sx, mut sy) = (0usize, 0f64, 0f64);
    for y in 0..mask.height() {
        for (x, &m) in mask.row(y).iter().enumerate() {
            if m {
                area += 1;
                sx += x as f64;
                sy += y as f64;
            }
        }
    }
    let area_f = area.max(1) as f64;
    let boundary: Vec<[u32; 2]> =
        local_boundary.iter().map(|p| [p[0] + bbox.x0 as u32, p[1] + bbox.y0 as u32]).collect();
    let mut distinct: Vec<[u32; 2]> = boundary.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let n = boundary.len();
    let perimeter_length_px = if n < 2 {
        0.0
    } else {
        (0..n)
            .map(|i| {
                let (a, b) = (boundary[i], boundary[(i + 1) % n]);
                if a[0] != b[0] && a[1] != b[1] { std::f64::consts::SQRT_2 } else { 1.0 }
            })
            .sum()
    };
    Blob {
        index,
        area_px: area,
        centroid_px: [bbox.x0 as f64 + sx / area_f, bbox.y0 as f64 + sy / area_f],
        bbox,
        boundary,
        perimeter_px: distinct.len(),
        perimeter_length_px,
        mask,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth;

    fn config() -> SegmentConfig {
        SegmentConfig { min_area_px: 1, drop_border_touching: false, ..SegmentConfig::default() }
    }

    #[test]
    fn otsu_splits_a_bimodal_histogram() {
        let mut hist = [0u64; 256];
        hist[40] = 1000;
        hist[200] = 500;
        let t = otsu_threshold(&hist);
        assert!((40..200).contains(&t), "t = {t}");
    }

    #[test]
    fn square_metrics() {
        // A 10x10 square at (20..30, 5..15).
        let img = GrayImage::from_fn(50, 40, |x, y| if (20..30).contains(&x) && (5..15).contains(&y) { 220 } else { 30 });
        let blobs = segment_objects(&img, &config()).expect("segments");
        assert_eq!(blobs.len(), 1);
        let b = &blobs[0];
        assert_eq!(b.area_px, 100);
        assert_eq!(b.bbox, BBox { x0: 20, y0: 5, x1: 29, y1: 14 });
        assert!((b.centroid_px[0] - 24.5).abs() < 1e-12 && (b.centroid_px[1] - 9.5).abs() < 1e-12);
        assert_eq!(b.perimeter_px, 36);
        assert_eq!(b.boundary.len(), 36);
        assert!((b.perimeter_length_px - 36.0).abs() < 1e-12);
        // Clockwise on screen: first move is East along the top edge, positive shoelace sum
        // with y down.
        assert_eq!(b.boundary[0], [20, 5]);
        assert_eq!(b.boundary[1], [21, 5]);
        assert!(shoelace(&b.boundary) > 0.0);
    }

    fn shoelace(p: &[[u32; 2]]) -> f64 {
        let n = p.len();
        (0..n)
            .map(|i| {
                let (a, b) = (p[i], p[(i + 1) % n]);
                f64::from(a[0]) * f64::from(b[1]) - f64::from(b[0]) * f64::from(a[1])
            })
            .sum::<f64>()
    }

    #[test]
    fn boundary_is_8_connected_and_clockwise_on_a_star() {
        let img = synth::polygon_image(200, 200, &synth::star(100.0, 100.0, 80.0, 32.0, 5, 0.0), 200, 20);
        let blobs = segment_objects(&img, &config()).expect("segments");
        assert_eq!(blobs.len(), 1);
        let b = &blobs[0].boundary;
        for i in 0..b.len() {
            let (p, q) = (b[i], b[(i + 1) % b.len()]);
            let (dx, dy) = ((p[0] as i64 - q[0] as i64).abs(), (p[1] as i64 - q[1] as i64).abs());
            assert!(dx <= 1 && dy <= 1 && dx + dy > 0, "step {i}: {p:?} -> {q:?}");
        }
        assert!(shoelace(b) > 0.0);
    }

    #[test]
    fn objects_come_top_to_bottom_then_left_to_right() {
        // Three squares: B's top is highest although it is to the right; A and C share a top
        // row, so the one further left (A) comes before C.
        let squares = [(60usize, 10usize, 'B'), (10, 30, 'A'), (100, 30, 'C')];
        let img = GrayImage::from_fn(160, 80, |x, y| {
            if squares.iter().any(|&(sx, sy, _)| (sx..sx + 12).contains(&x) && (sy..sy + 12).contains(&y)) { 250 } else { 10 }
        });
        let blobs = segment_objects(&img, &config()).expect("segments");
        let xs: Vec<usize> = blobs.iter().map(|b| b.bbox.x0).collect();
        assert_eq!(xs, vec![60, 10, 100]);
        assert_eq!(blobs.iter().map(|b| b.index).collect::<Vec<_>>(), vec![0, 1, 2]);
    }

    #[test]
    fn one_pixel_neck_is_walked_both_ways() {
        // Two 3x3 squares joined by a one-pixel-wide horizontal neck.
        let on = |x: usize, y: usize| (1..4).contains(&x) && (1..4).contains(&y) || (7..10).contains(&x) && (1..4).contains(&y) || (4..7).contains(&x) && y == 2;
        let mask = Image::from_fn(11, 5, on);
        let roi = BBox { x0: 0, y0: 0, x1: 10, y1: 4 };
        let blobs = blobs_from_mask(&mask, roi, &config());
        assert_eq!(blobs.len(), 1);
        let b = &blobs[0];
        assert_eq!(b.area_px, 21);
        // The squares' rings (8 pixels each) less the two pixels where the neck joins, which
        // are not 4-adjacent to the background, plus 3 neck pixels walked twice.
        assert_eq!(b.perimeter_px, 7 + 7 + 3);
        assert_eq!(b.boundary.len(), 7 + 7 + 2 * 3);
        assert!(!b.boundary.contains(&[3, 2]) && b.boundary.iter().filter(|p| **p == [5, 2]).count() == 2);
    }

    #[test]
    fn dark_objects_auto_polarity_and_holes() {
        // A dark ring on a bright table: auto polarity finds it, hole filling makes a disc.
        let img = GrayImage::from_fn(80, 80, |x, y| {
            let r = ((x as f64 - 40.0).powi(2) + (y as f64 - 40.0).powi(2)).sqrt();
            if (10.0..25.0).contains(&r) { 20 } else { 230 }
        });
        let blobs = segment_objects(&img, &config()).expect("segments");
        assert_eq!(blobs.len(), 1);
        let disc = std::f64::consts::PI * 25.0 * 25.0;
        assert!((blobs[0].area_px as f64 - disc).abs() / disc < 0.05, "area {}", blobs[0].area_px);
        let no_fill = SegmentConfig { fill_holes: false, ..config() };
        let ring = segment_objects(&img, &no_fill).expect("segments");
        let ring_area = std::f64::consts::PI * (25.0f64.powi(2) - 10.0f64.powi(2));
        assert!((ring[0].area_px as f64 - ring_area).abs() / ring_area < 0.06, "area {}", ring[0].area_px);
    }

    #[test]
    fn border_objects_small_noise_and_bad_roi() {
        let img = GrayImage::from_fn(60, 60, |x, y| if x < 10 || (30..32).contains(&x) && (30..32).contains(&y) { 255 } else { 0 });
        let cfg = SegmentConfig { min_area_px: 10, ..SegmentConfig::default() };
        assert!(segment_objects(&img, &cfg).expect("segments").is_empty());
        let bad = SegmentConfig { roi: Some(BBox { x0: 10, y0: 0, x1: 70, y1: 5 }), ..cfg };
        assert!(matches!(segment_objects(&img, &bad), Err(VisionError::Config { .. })));
        let empty = GrayImage::from_vec(0, 0, vec![]).expect("empty");
        assert!(matches!(segment_objects(&empty, &cfg), Err(VisionError::EmptyImage { .. })));
    }
}
