//! Checks of a centre line given as a polyline of samples: does it cross
//! itself? Segments are sorted into levels by length (level `L` holds the
//! segments of length in `(c 2^(L-1), c 2^L]`, `c` the median length), each
//! level a uniform grid of cells `c 2^L` wide in which a segment covers at
//! most 2 x 2 cells. Segments sharing a cell of their level are tested
//! against each other, and every segment against the segments of each
//! longer level in the (at most 2 x 2) cells of that level it covers. So one
//! long segment among many short ones costs a few cells, not a grid of huge
//! cells: O(n) for a curve without dense clusters, whatever its spacing,
//! and every pair of segments whose boxes overlap is tested (the answer,
//! every crossing in order, does not depend on the order of the tests).

use std::collections::{HashMap, HashSet};

/// Levels below and above the median's kept apart (segments beyond share
/// the last level; zero-length ones the lowest).
const LEVELS: i32 = 64;

/// Every crossing of the polyline `pts` with itself: the pairs `(a, b)`,
/// `a < b`, of non-adjacent segments that intersect, with the intersection
/// point, in order of `a`, then `b`. Segment `k` joins `pts[k]` and
/// `pts[k + 1]`; when `closed`, a last segment joins the last point to the
/// first, and it is adjacent to the first segment. A crossing through a
/// point of the polyline, which the two segments on each side of it meet,
/// is one crossing (its first pair).
pub(crate) fn crossings(pts: &[[f64; 2]], closed: bool) -> Vec<(usize, usize, [f64; 2])> {
    let mut all = pairs(pts, closed);
    all.sort_by_key(|c| (c.0, c.1));
    merge_at_points(pts, all)
}

/// The pairs of [`crossings`], each once or more, unmerged.
fn pairs(pts: &[[f64; 2]], closed: bool) -> Vec<(usize, usize, [f64; 2])> {
    let n = pts.len();
    let nseg = if closed { n } else { n.saturating_sub(1) };
    if nseg < 3 {
        return Vec::new();
    }
    let seg = |k: usize| (pts[k], pts[(k + 1) % n]);
    let len = |k: usize| {
        let (a, b) = seg(k);
        (b[0] - a[0]).hypot(b[1] - a[1])
    };
    let mut lengths: Vec<f64> = (0..nseg).map(len).filter(|l| *l > 0.0).collect();
    if lengths.is_empty() || lengths.iter().any(|l| !l.is_finite()) {
        return Vec::new();
    }
    let mid = lengths.len() / 2;
    let (_, median, _) = lengths.select_nth_unstable_by(mid, f64::total_cmp);
    let base = *median;
    // The level of each segment: the smallest L with length <= base 2^L.
    let level = |k: usize| -> i32 {
        let l = len(k);
        if l <= 0.0 {
            return -LEVELS;
        }
        let mut lv = (l / base)
            .log2()
            .ceil()
            .clamp(-(LEVELS as f64), LEVELS as f64) as i32;
        // Make sure of the bound despite the rounding of log2.
        while lv < LEVELS && l > cell_of(base, lv) {
            lv += 1;
        }
        while lv > -LEVELS && l <= cell_of(base, lv - 1) {
            lv -= 1;
        }
        lv
    };
    let levels: Vec<i32> = (0..nseg).map(level).collect();
    let mut present: Vec<i32> = levels.clone();
    present.sort_unstable();
    present.dedup();
    // The cells of segment `k`'s bounding box in the grid of cell size `cell`.
    let cells = |k: usize, cell: f64| {
        let (a, b) = seg(k);
        let key = |v: f64| (v / cell).floor() as i64;
        let (x0, x1) = (key(a[0].min(b[0])), key(a[0].max(b[0])));
        let (y0, y1) = (key(a[1].min(b[1])), key(a[1].max(b[1])));
        (x0..=x1).flat_map(move |cx| (y0..=y1).map(move |cy| (cx, cy)))
    };
    let mut grids: HashMap<i32, HashMap<(i64, i64), Vec<usize>>> = HashMap::new();
    for (k, &lv) in levels.iter().enumerate() {
        let grid = grids.entry(lv).or_default();
        for c in cells(k, cell_of(base, lv)) {
            grid.entry(c).or_default().push(k);
        }
    }
    let adjacent = |a: usize, b: usize| b - a <= 1 || (closed && a == 0 && b == nseg - 1);
    let mut found = Vec::new();
    let mut test = |a: usize, b: usize| {
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        if a == b || adjacent(a, b) {
            return;
        }
        let (p, q) = seg(a);
        let (r, s) = seg(b);
        if let Some(x) = intersection(p, q, r, s) {
            found.push((a, b, x));
        }
    };
    // Pairs within a level.
    for grid in grids.values() {
        for list in grid.values() {
            for (i, &a) in list.iter().enumerate() {
                for &b in &list[i + 1..] {
                    test(a, b);
                }
            }
        }
    }
    // Each segment against the longer levels.
    for (k, &own) in levels.iter().enumerate() {
        for &lv in present.iter().filter(|&&lv| lv > own) {
            let Some(grid) = grids.get(&lv) else { continue };
            for c in cells(k, cell_of(base, lv)) {
                if let Some(list) = grid.get(&c) {
                    for &b in list {
                        test(k, b);
                    }
                }
            }
        }
    }
    found
}

/// The sorted pairs with the pairs of one crossing (the same pair tested
/// twice, or the segments on both sides of a point of the polyline) kept
/// once. Each pair is keyed by where the crossing is on each
/// of its two segments: at one of its two points (to rounding), or inside
/// it; the segments on both sides of a point give it the same key.
fn merge_at_points(
    pts: &[[f64; 2]],
    sorted: Vec<(usize, usize, [f64; 2])>,
) -> Vec<(usize, usize, [f64; 2])> {
    let n = pts.len();
    let place = |k: usize, x: [f64; 2]| {
        let at = |p: [f64; 2]| {
            let scale = 1.0 + p[0].abs().max(p[1].abs());
            (x[0] - p[0]).hypot(x[1] - p[1]) <= 1e-9 * scale
        };
        if at(pts[k]) {
            2 * k
        } else if at(pts[(k + 1) % n]) {
            2 * ((k + 1) % n)
        } else {
            2 * k + 1
        }
    };
    let mut seen = HashSet::new();
    sorted
        .into_iter()
        .filter(|&(a, b, x)| {
            let (pa, pb) = (place(a, x), place(b, x));
            seen.insert((pa.min(pb), pa.max(pb)))
        })
        .collect()
}

/// The cell size of level `lv`: `base 2^lv`.
fn cell_of(base: f64, lv: i32) -> f64 {
    base * 2f64.powi(lv)
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// The intersection of segments `pq` and `rs`, touching included.
fn intersection(p: [f64; 2], q: [f64; 2], r: [f64; 2], s: [f64; 2]) -> Option<[f64; 2]> {
    let d1 = cross(r, s, p);
    let d2 = cross(r, s, q);
    let d3 = cross(p, q, r);
    let d4 = cross(p, q, s);
    let straddle = |a: f64, b: f64| (a <= 0.0 && b >= 0.0) || (a >= 0.0 && b <= 0.0);
    if !(straddle(d1, d2) && straddle(d3, d4)) {
        return None;
    }
    if d1 == d2 {
        // Collinear: overlapping if the projections overlap.
        let within = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            c[0] >= a[0].min(b[0])
                && c[0] <= a[0].max(b[0])
                && c[1] >= a[1].min(b[1])
                && c[1] <= a[1].max(b[1])
        };
        return [r, s, p, q]
            .into_iter()
            .zip([(p, q), (p, q), (r, s), (r, s)])
            .find(|(c, (a, b))| within(*a, *b, *c))
            .map(|(c, _)| c);
    }
    let t = d1 / (d1 - d2);
    Some([p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_figure_eight_and_accepts_a_square() {
        let square = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        assert_eq!(first_crossing(&square, true), None);
        let bow = [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(crossings(&bow, true).len(), 1);
        let (a, b, x) = first_crossing(&bow, true).unwrap();
        assert_eq!((a, b), (0, 2));
        assert!((x[0] - 0.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12);
        // Open: the ends may come close without touching.
        let hook = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.1, 1.0], [0.1, -0.5]];
        assert_eq!(
            first_crossing(&hook, false).map(|c| (c.0, c.1)),
            Some((0, 3))
        );
    }

    fn first_crossing(pts: &[[f64; 2]], closed: bool) -> Option<(usize, usize, [f64; 2])> {
        crossings(pts, closed).first().copied()
    }

    #[test]
    fn a_crossing_through_a_point_of_the_line_is_one_crossing() {
        // Two diagonals of a square meeting at a point of each (a figure eight
        // whose crossing is at the points 1 and 4).
        let eight = [
            [-1.0, -1.0],
            [0.0, 0.0],
            [1.0, 1.0],
            [1.0, -1.0],
            [0.0, 0.0],
            [-1.0, 1.0],
        ];
        let c = crossings(&eight, true);
        assert_eq!(c.len(), 1, "{c:?}");
        assert_eq!(c[0].2, [0.0, 0.0]);
        // Three separate crossings.
        let twice = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 1.0],
            [1.0, -1.0],
            [3.0, -1.0],
            [0.5, 2.0],
        ];
        assert_eq!(crossings(&twice, false).len(), 3);
    }

    /// Every pair, for comparison.
    fn brute(pts: &[[f64; 2]], closed: bool) -> Vec<(usize, usize, [f64; 2])> {
        let n = pts.len();
        let nseg = if closed { n } else { n - 1 };
        let mut all = Vec::new();
        for a in 0..nseg {
            for b in a + 2..nseg {
                if closed && a == 0 && b == nseg - 1 {
                    continue;
                }
                let (p, q) = (pts[a], pts[(a + 1) % n]);
                let (r, s) = (pts[b], pts[(b + 1) % n]);
                if let Some(x) = intersection(p, q, r, s) {
                    all.push((a, b, x));
                }
            }
        }
        merge_at_points(pts, all)
    }

    #[test]
    fn a_long_segment_among_many_short_ones_is_found_crossed() {
        // A long segment along y = 0, a long one back above it, then a
        // circle of 50 000 short segments through it (with cells the size of
        // the longest segment every pair of the circle shared one cell).
        let mut pts = vec![[-1e4, 0.0], [1e4, 0.0], [1e4, 1.0], [0.0, 1.5]];
        let m = 50_000;
        for k in 1..m {
            let t = std::f64::consts::TAU * k as f64 / m as f64;
            pts.push([t.sin(), 0.5 + t.cos()]);
        }
        let (a, b, x) = first_crossing(&pts, false).expect("crosses");
        // The first circle segment to reach y = 0 is at t = 2π/3.
        let k = (m as f64 / 3.0).ceil() as usize;
        assert_eq!((a, b), (0, 3 + k - 1));
        assert!((x[0] - 0.75f64.sqrt()).abs() < 1e-3 && x[1] == 0.0, "{x:?}");
        // Closed, the last segment (back to the start) crosses the circle
        // too, but later; the first pair is the same.
        assert_eq!(first_crossing(&pts, true).map(|c| (c.0, c.1)), Some((a, b)));
    }

    #[test]
    fn the_same_answers_as_every_pair() {
        // Random walks of short steps with a few long jumps.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut crossed = 0;
        for case in 0..200 {
            let n = 4 + case % 16;
            let mut p = [0.0, 0.0];
            let mut pts = Vec::new();
            for _ in 0..n {
                let step = if rnd() < 0.1 { 50.0 } else { 1.0 };
                p = [p[0] + step * (rnd() - 0.5), p[1] + step * (rnd() - 0.5)];
                pts.push(p);
            }
            for closed in [false, true] {
                let expected = brute(&pts, closed);
                crossed += usize::from(!expected.is_empty());
                assert_eq!(
                    crossings(&pts, closed),
                    expected,
                    "case {case} closed {closed}"
                );
            }
        }
        assert!((50..350).contains(&crossed), "{crossed}");
    }
}
