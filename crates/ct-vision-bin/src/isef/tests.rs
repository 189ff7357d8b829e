//! Unit tests of [`super`] (isef).

use super::*;
use crate::synth_image::{Polygon, blur, noisy, polygons};

/// A square, a triangle and a concave arrow on a darker ground, blurred and noisy; the
/// true contour pixels (the pixels the polygon boundaries pass within half a pixel of).
fn scene(noise: f64, seed: u64) -> (GrayImage, Vec<[f64; 2]>) {
    let polys = vec![
        Polygon {
            vertices: vec![[30.0, 30.0], [110.0, 36.0], [104.0, 116.0], [24.0, 110.0]],
            grey: 170.0,
        },
        Polygon {
            vertices: vec![[150.0, 40.0], [230.0, 60.0], [170.0, 130.0]],
            grey: 130.0,
        },
        Polygon {
            vertices: vec![
                [60.0, 150.0],
                [140.0, 150.0],
                [140.0, 130.0],
                [190.0, 170.0],
                [140.0, 210.0],
                [140.0, 190.0],
                [60.0, 190.0],
            ],
            grey: 200.0,
        },
    ];
    let img = noisy(&blur(&polygons(260, 230, 80.0, &polys), 1.0), noise, seed);
    // Sample the boundaries densely.
    let mut contour = Vec::new();
    for p in &polys {
        let n = p.vertices.len();
        for i in 0..n {
            let (a, b) = (p.vertices[i], p.vertices[(i + 1) % n]);
            let steps = ((b[0] - a[0]).hypot(b[1] - a[1]) * 2.0) as usize;
            for s in 0..steps {
                let t = s as f64 / steps as f64;
                contour.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
    }
    (img, contour)
}

fn edge_pixels(e: &EdgeMap) -> Vec<[f64; 2]> {
    let w = e.edges.width();
    e.edges
        .as_slice()
        .iter()
        .enumerate()
        .filter(|(_, b)| **b)
        .map(|(i, _)| [(i % w) as f64, (i / w) as f64])
        .collect()
}

fn nearest(p: [f64; 2], set: &[[f64; 2]]) -> f64 {
    set.iter()
        .map(|q| (p[0] - q[0]).hypot(p[1] - q[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Sizes of the 8-connected edge segments.
fn segments(e: &EdgeMap) -> Vec<usize> {
    let (w, h) = (e.edges.width(), e.edges.height());
    let mut seen = vec![false; w * h];
    let mut sizes = Vec::new();
    for start in 0..w * h {
        if !e.edges.as_slice()[start] || seen[start] {
            continue;
        }
        seen[start] = true;
        let mut stack = vec![start];
        let mut n = 0;
        while let Some(p) = stack.pop() {
            n += 1;
            let (x, y) = ((p % w) as isize, (p / w) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if let Some(&true) = e.edges.try_get(x + dx, y + dy) {
                        let q = (y + dy) as usize * w + (x + dx) as usize;
                        if !seen[q] {
                            seen[q] = true;
                            stack.push(q);
                        }
                    }
                }
            }
        }
        sizes.push(n);
    }
    sizes
}

struct Quality {
    recall: f64,
    false_px: usize,
    edge_px: usize,
    short: usize,
    short_px: usize,
    segments: usize,
}

fn quality(img: &GrayImage, contour: &[[f64; 2]], cfg: &IsefConfig) -> (Quality, IsefResult) {
    let r = isef_detect(img, cfg).expect("edges");
    let e = edge_pixels(&r.edges);
    let recall =
        contour.iter().filter(|&&c| nearest(c, &e) <= 1.5).count() as f64 / contour.len() as f64;
    let false_px = e.iter().filter(|&&p| nearest(p, contour) > 2.0).count();
    let seg = segments(&r.edges);
    let short = seg.iter().filter(|&&n| n < 10).count();
    let short_px = seg.iter().filter(|&&n| n < 10).sum();
    (
        Quality {
            recall,
            false_px,
            edge_px: e.len(),
            short,
            short_px,
            segments: seg.len(),
        },
        r,
    )
}

#[test]
fn automatic_thresholds_keep_the_outlines_and_few_short_segments() {
    for (noise, seed) in [(2.0, 3), (4.0, 1)] {
        let (img, contour) = scene(noise, seed);
        let (q, r) = quality(&img, &contour, &IsefConfig::default());
        println!(
            "ISEF noise σ = {noise}: thresholds {:?}, recall {:.3}, {} edge px ({} beyond 2 px of a contour), {} segments ({} shorter than 10 px)",
            r.thresholds, q.recall, q.edge_px, q.false_px, q.segments, q.short
        );
        assert!(q.recall > 0.98, "recall {}", q.recall);
        assert!(
            q.false_px * 50 < q.edge_px,
            "{} false of {}",
            q.false_px,
            q.edge_px
        );
        assert!(q.short <= 4, "{} short segments", q.short);
        // The scheme sits just above the noise: lower thresholds let it in as short
        // segments.
        let (lo, hi) = r.thresholds.expect("thresholds");
        let fixed = |f: f64| IsefConfig {
            thresholds: IsefThresholds::Fixed {
                low: lo * f,
                high: hi * f,
            },
            ..IsefConfig::default()
        };
        let (low, _) = quality(&img, &contour, &fixed(0.6));
        println!("  thresholds × 0.6: {} short segments", low.short);
        assert!(
            low.short >= 4 * q.short.max(3),
            "{} short segments at lower thresholds",
            low.short
        );
    }
    // Heavy noise (σ = 8 on a contrast of 50): reported; asserted only that most of the
    // outline is found and that short segments hold at most what the scheme allows (1 %
    // of the edge pixels before thinning; 2 % after it).
    let (img, contour) = scene(8.0, 2);
    let (q, r) = quality(&img, &contour, &IsefConfig::default());
    println!(
        "ISEF noise σ = 8: thresholds {:?}, recall {:.3}, {} short segments of {} ({} of {} px)",
        r.thresholds, q.recall, q.short, q.segments, q.short_px, q.edge_px
    );
    assert!(q.recall > 0.5 && q.short_px * 50 <= q.edge_px);
}

#[test]
fn edges_are_thin() {
    let (img, _) = scene(4.0, 1);
    let e = isef_edges(&img, &IsefConfig::default()).expect("edges");
    let (w, h) = (e.edges.width(), e.edges.height());
    let at = |x: usize, y: usize| *e.edges.get(x, y);
    for y in 0..h - 1 {
        for x in 0..w - 1 {
            assert!(
                !(at(x, y) && at(x + 1, y) && at(x, y + 1) && at(x + 1, y + 1)),
                "2×2 block at ({x}, {y})"
            );
            // No staircase corner: a pixel with a right angle of 4-neighbours whose
            // removal would keep the line connected.
            if at(x, y) && x > 0 && y > 0 {
                let m = thin::mask(e.edges.as_slice(), w, h, x, y);
                let n = m & 1 != 0 && m & 4 != 0 && m & 2 == 0 && (m as u32).count_ones() == 2;
                assert!(!n, "staircase corner at ({x}, {y})");
            }
        }
    }
}

#[test]
fn same_edges_on_one_and_two_threads() {
    let img = crate::synth_image::peer_like_image(320, 240, 4);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        pool.install(|| isef_detect(&img, &IsefConfig::default()).expect("edges"))
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_input_is_an_error() {
    let img = GrayImage::filled(10, 10, 5);
    for scale in [0.0, 1.0, f64::NAN, -0.2] {
        assert!(matches!(
            isef_edges(
                &img,
                &IsefConfig {
                    scale,
                    ..IsefConfig::default()
                }
            ),
            Err(BinVisionError::Config { field: "scale", .. })
        ));
    }
    let bad = IsefConfig {
        thresholds: IsefThresholds::Fixed {
            low: 5.0,
            high: 1.0,
        },
        ..IsefConfig::default()
    };
    assert!(matches!(
        isef_edges(&img, &bad),
        Err(BinVisionError::Config {
            field: "thresholds.high",
            ..
        })
    ));
    assert!(matches!(
        isef_edges(&GrayImage::filled(0, 7, 0), &IsefConfig::default()),
        Err(BinVisionError::EmptyImage { .. })
    ));
    // A flat image has no edges, a tiny one neither.
    assert!(
        !isef_edges(&img, &IsefConfig::default())
            .expect("flat")
            .edges
            .as_slice()
            .contains(&true)
    );
    assert!(
        !isef_edges(&GrayImage::filled(2, 2, 9), &IsefConfig::default())
            .expect("tiny")
            .edges
            .as_slice()
            .contains(&true)
    );
}
