//! Unit tests of [`super`] (linking).

use super::*;
use ct_types::Image;

fn map(w: usize, h: usize) -> Map {
    Map {
        w,
        h,
        edge: vec![false; w * h],
    }
}

fn edge_map(m: &Map) -> EdgeMap {
    EdgeMap {
        edges: Image::from_vec(m.w, m.h, m.edge.clone()).expect("size"),
    }
}

/// The outline of a polygon drawn with Bresenham lines, with the pixels of `gaps`
/// (index ranges along the outline) left out.
fn outline(w: usize, h: usize, corners: &[(usize, usize)], gaps: &[(usize, usize)]) -> EdgeMap {
    let mut order: Vec<usize> = Vec::new();
    for i in 0..corners.len() {
        let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
        let mut seg = map(w, h);
        seg.line(a.1 * w + a.0, b.1 * w + b.0);
        // Pixels of the segment ordered by distance from its start.
        let mut px: Vec<usize> = (0..w * h).filter(|&p| seg.edge[p]).collect();
        let d = |p: usize| ((p % w) as f64 - a.0 as f64).hypot((p / w) as f64 - a.1 as f64);
        px.sort_by(|&p, &q| d(p).total_cmp(&d(q)));
        order.extend(px.into_iter().skip(usize::from(i > 0)));
    }
    let mut m = map(w, h);
    for &p in &order {
        m.edge[p] = true;
    }
    for &(a, b) in gaps {
        for &p in &order[a..b] {
            m.edge[p] = false;
        }
    }
    edge_map(&m)
}

/// Rows of `#` and `.` for failure messages.
fn show(e: &EdgeMap) -> String {
    e.edges
        .as_slice()
        .chunks(e.edges.width())
        .map(|r| {
            r.iter()
                .map(|&b| if b { '#' } else { '.' })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Whether the 4-connected background region of `inside` avoids the image border.
fn enclosed(e: &EdgeMap, inside: (usize, usize)) -> bool {
    let (w, h) = (e.edges.width(), e.edges.height());
    let mut seen = vec![false; w * h];
    let mut stack = vec![inside.1 * w + inside.0];
    while let Some(p) = stack.pop() {
        if seen[p] || e.edges.as_slice()[p] {
            continue;
        }
        seen[p] = true;
        let (x, y) = (p % w, p / w);
        if x == 0 || y == 0 || x + 1 == w || y + 1 == h {
            return false;
        }
        stack.extend([p - 1, p + 1, p - w, p + w]);
    }
    true
}

fn count(e: &EdgeMap) -> usize {
    e.edges.as_slice().iter().filter(|&&b| b).count()
}

#[test]
fn endpoints_are_line_ends() {
    // Bit order E, NE, N, NW, W, SW, S, SE.
    assert!(is_end(0b0000_0001));
    assert!(is_end(0b0000_0011), "E and NE: one run");
    assert!(!is_end(0b0001_0001), "E and W: a line through");
    assert!(!is_end(0), "isolated pixel: no line");
    assert!(!is_end(0b0000_0111));
}

#[test]
fn closes_a_polygon_outline_with_gaps() {
    let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
    // Gaps of 2 to 4 pixels: the 11 × 11 window reaches 5 px, so at most 4 are missing.
    let broken = outline(
        100,
        90,
        &corners,
        &[(10, 13), (60, 64), (120, 124), (170, 172)],
    );
    assert!(!enclosed(&broken, (45, 45)), "the gaps let the inside out");
    let linked = link_edges(&broken, &LinkConfig::default());
    assert!(
        enclosed(&linked, (45, 45)),
        "outline not closed:\n{}",
        show(&linked)
    );
    // Only the gaps were filled: a few pixels more than the broken outline, not a
    // scribble.
    let added = count(&linked) as i64 - count(&broken) as i64;
    assert!((8..=20).contains(&added), "added {added} px");
}

#[test]
fn a_gap_wider_than_the_window_stays_open_and_the_open_outline_goes() {
    let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
    let broken = outline(100, 90, &corners, &[(30, 42)]);
    let linked = link_edges(&broken, &LinkConfig::default());
    assert_eq!(
        count(&linked),
        0,
        "an open outline is an unconnected segment"
    );
}

#[test]
fn removes_isolated_noise_and_spurs() {
    let corners = [(20, 15), (70, 20), (80, 60), (45, 75), (15, 55)];
    let mut m = map(100, 90);
    for i in 0..corners.len() {
        let (a, b) = (corners[i], corners[(i + 1) % corners.len()]);
        m.line(a.1 * 100 + a.0, b.1 * 100 + b.0);
    }
    let clean = edge_map(&m);
    // Noise: short segments and dots far from the outline, and a spur sticking out of it
    // (pointing away, so that linking has nothing to join it to).
    m.line(84 * 100 + 8, 82 * 100 + 12);
    m.line(5 * 100 + 88, 8 * 100 + 90);
    m.edge[40 * 100 + 45] = true;
    m.edge[80 * 100 + 90] = true;
    m.line(17 * 100 + 45, 10 * 100 + 45);
    let noisy = edge_map(&m);
    let linked = link_edges(&noisy, &LinkConfig::default());
    // What is left is the outline (less a few staircase pixels thinning takes), closed.
    let stray: Vec<usize> = (0..100 * 90)
        .filter(|&p| linked.edges.as_slice()[p] && !clean.edges.as_slice()[p])
        .collect();
    assert!(stray.is_empty(), "left over: {stray:?}\n{}", show(&linked));
    assert!(enclosed(&linked, (45, 45)));
    assert!(
        count(&linked) + 8 >= count(&clean),
        "{} of {} outline pixels left",
        count(&linked),
        count(&clean)
    );
}

#[test]
fn joins_a_line_that_stops_short_of_another_and_never_draws_into_nothing() {
    // A box, and a line from its left side that stops 4 px short of the right side:
    // linked, it splits the box in two. A line ending in the open gets nothing.
    let mut m = map(60, 40);
    m.line(5 * 60 + 5, 5 * 60 + 50);
    m.line(5 * 60 + 50, 35 * 60 + 50);
    m.line(35 * 60 + 50, 35 * 60 + 5);
    m.line(35 * 60 + 5, 5 * 60 + 5);
    m.line(20 * 60 + 6, 20 * 60 + 46);
    let e = edge_map(&m);
    let linked = link_edges(&e, &LinkConfig::default());
    assert!(enclosed(&linked, (25, 10)) && enclosed(&linked, (25, 30)));
    let r =
        crate::regions::closed_regions(&linked, &crate::regions::RegionConfig { min_area_px: 50 });
    assert_eq!(r.regions.iter().filter(|g| !g.touches_border).count(), 2);
    // Every added pixel lies on the 3-px gap.
    for (i, (&a, &b)) in linked
        .edges
        .as_slice()
        .iter()
        .zip(e.edges.as_slice())
        .enumerate()
    {
        if a && !b {
            assert!(
                i / 60 == 20 && (47..50).contains(&(i % 60)),
                "pixel ({}, {}) drawn",
                i % 60,
                i / 60
            );
        }
    }
    // A lone line: nothing is drawn (the line itself is then removed).
    let mut lone = map(60, 40);
    lone.line(20 * 60 + 10, 20 * 60 + 30);
    let out = try_link_edges(
        &edge_map(&lone),
        &LinkConfig {
            border_px: 0,
            ..LinkConfig::default()
        },
    )
    .expect("config");
    assert_eq!(count(&out), 0);
}

#[test]
fn bad_config_is_an_error_and_leaves_the_edges() {
    let mut m = map(20, 20);
    m.line(20 * 5 + 5, 20 * 5 + 12);
    let e = edge_map(&m);
    for cfg in [
        LinkConfig {
            window: 1,
            ..LinkConfig::default()
        },
        LinkConfig {
            k_d: f64::NAN,
            ..LinkConfig::default()
        },
        LinkConfig {
            max_cost: -1.0,
            ..LinkConfig::default()
        },
    ] {
        assert!(matches!(
            try_link_edges(&e, &cfg),
            Err(BinVisionError::Config { .. })
        ));
        assert_eq!(link_edges(&e, &cfg), e);
    }
}
