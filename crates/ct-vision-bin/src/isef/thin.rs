//! Thinning of an edge set to one-pixel, 8-connected lines.
//!
//! A pixel is removed when it is a *simple point* (its removal changes neither the
//! 8-connectivity of the edges nor the 4-connectivity of the background around it: the
//! Yokoi 8-connectivity number is 1) and it sits in a right angle of two of its
//! 4-neighbours (N and E, E and S, S and W, or W and N), which its diagonal neighbourship
//! already joins. A line end (one neighbour, or the end of a diagonal line) never sits in
//! such an angle, so lines are not shortened. Pixels are visited in raster order and
//! removed at once; passes repeat until nothing changes. So staircase corners and the
//! extra layer of doubled lines go, and closed contours stay closed.

use std::sync::OnceLock;

/// Neighbour bit order: E, NE, N, NW, W, SW, S, SE (bit 0 = E).
const RING: [(isize, isize); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Whether a pixel with neighbour mask `m` may be removed.
fn removable_table() -> &'static [bool; 256] {
    static T: OnceLock<[bool; 256]> = OnceLock::new();
    T.get_or_init(|| {
        let mut t = [false; 256];
        for (m, entry) in t.iter_mut().enumerate() {
            let x = |k: usize| (m >> (k % 8)) & 1;
            let nx = |k: usize| 1 - x(k);
            // Yokoi's 8-connectivity number.
            let n8: usize = [0, 2, 4, 6]
                .iter()
                .map(|&k| nx(k) - nx(k) * nx(k + 1) * nx(k + 2))
                .sum();
            // A right angle of 4-neighbours: N&E, E&S, S&W, W&N (bits 2&0, 0&6, 6&4, 4&2).
            let corner = [(2, 0), (0, 6), (6, 4), (4, 2)]
                .iter()
                .any(|&(a, b)| x(a) == 1 && x(b) == 1);
            *entry = n8 == 1 && corner;
        }
        t
    })
}

/// The 8-neighbour mask of pixel `(x, y)` of `edge` (`w × h`).
#[inline]
pub(crate) fn mask(edge: &[bool], w: usize, h: usize, x: usize, y: usize) -> usize {
    let mut m = 0;
    for (k, (dx, dy)) in RING.iter().enumerate() {
        let (xx, yy) = (x as isize + dx, y as isize + dy);
        if xx >= 0
            && yy >= 0
            && (xx as usize) < w
            && (yy as usize) < h
            && edge[yy as usize * w + xx as usize]
        {
            m |= 1 << k;
        }
    }
    m
}

/// Thins `edge` in place; `pixels` lists its edge pixels in raster order (and is left
/// listing those that remain).
pub(crate) fn thin(edge: &mut [bool], pixels: &mut Vec<u32>, w: usize, h: usize) {
    let table = removable_table();
    loop {
        let mut changed = false;
        for &i in pixels.iter() {
            let i = i as usize;
            if edge[i] && table[mask(edge, w, h, i % w, i / w)] {
                edge[i] = false;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        pixels.retain(|&i| edge[i as usize]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(rows: &[&str]) -> (Vec<bool>, usize, usize) {
        (
            rows.iter()
                .flat_map(|r| r.bytes().map(|c| c == b'#'))
                .collect(),
            rows[0].len(),
            rows.len(),
        )
    }

    fn show(e: &[bool], w: usize) -> Vec<String> {
        e.chunks(w)
            .map(|r| r.iter().map(|&b| if b { '#' } else { '.' }).collect())
            .collect()
    }

    #[test]
    fn removes_staircase_corners_and_keeps_line_ends_and_crossings() {
        let (mut e, w, h) = parse(&[
            "#.......", "##......", ".##.....", "..##....", "...#####", "...#....", "...#....",
        ]);
        let mut pixels = (0..e.len() as u32).filter(|&i| e[i as usize]).collect();
        thin(&mut e, &mut pixels, w, h);
        // The junction pixel goes too: its three neighbours stay joined diagonally.
        assert_eq!(
            show(&e, w),
            [
                "#.......", ".#......", "..#.....", "...#....", "....####", "...#....", "...#...."
            ]
            .map(String::from)
            .to_vec()
        );
    }

    #[test]
    fn a_thick_closed_contour_stays_closed_and_becomes_thin() {
        let (mut e, w, h) = parse(&[
            "..........",
            ".########.",
            ".########.",
            ".##....##.",
            ".##....##.",
            ".########.",
            ".########.",
            "..........",
        ]);
        let mut pixels = (0..e.len() as u32).filter(|&i| e[i as usize]).collect();
        thin(&mut e, &mut pixels, w, h);
        // No pixel is left that thinning could remove, none has a 2×2 block, and the
        // inside is still cut off from the outside.
        for y in 0..h - 1 {
            for x in 0..w - 1 {
                assert!(
                    !(e[y * w + x]
                        && e[y * w + x + 1]
                        && e[(y + 1) * w + x]
                        && e[(y + 1) * w + x + 1]),
                    "{:?}",
                    show(&e, w)
                );
            }
        }
        for y in 0..h {
            for x in 0..w {
                assert!(!(e[y * w + x] && removable_table()[mask(&e, w, h, x, y)]));
            }
        }
        assert!(e.iter().filter(|&&b| b).count() >= 18, "{:?}", show(&e, w));
        let mut seen = vec![false; w * h];
        let mut stack = vec![0usize];
        seen[0] = true;
        while let Some(p) = stack.pop() {
            let (x, y) = (p % w, p / w);
            for (dx, dy) in [(1i32, 0i32), (-1, 0), (0, 1), (0, -1)] {
                let (xx, yy) = (x as i32 + dx, y as i32 + dy);
                if xx >= 0 && yy >= 0 && (xx as usize) < w && (yy as usize) < h {
                    let q = yy as usize * w + xx as usize;
                    if !seen[q] && !e[q] {
                        seen[q] = true;
                        stack.push(q);
                    }
                }
            }
        }
        assert!(
            !seen[4 * w + 5],
            "inside reached from outside: {:?}",
            show(&e, w)
        );
    }
}
