//! Checks of a centre line given as a polyline of samples: does it cross
//! itself? Segments are put in the cells of a uniform grid (cell size the
//! longest segment), and only segments sharing a cell are tested against each
//! other: O(n) for a curve whose samples are about evenly spaced.

use std::collections::HashMap;

/// The first pair `(a, b)` (by `a`, then `b`) of non-adjacent segments of
/// the polyline `pts` that intersect, with the intersection point. Segment
/// `k` joins `pts[k]` and `pts[k + 1]`; when `closed`, a last segment joins
/// the last point to the first, and it is adjacent to the first segment.
pub(crate) fn first_crossing(pts: &[[f64; 2]], closed: bool) -> Option<(usize, usize, [f64; 2])> {
    let n = pts.len();
    let nseg = if closed { n } else { n.saturating_sub(1) };
    if nseg < 3 {
        return None;
    }
    let seg = |k: usize| (pts[k], pts[(k + 1) % n]);
    let mut cell = 0.0f64;
    for k in 0..nseg {
        let (a, b) = seg(k);
        cell = cell.max((b[0] - a[0]).hypot(b[1] - a[1]));
    }
    if !(cell.is_finite() && cell > 0.0) {
        return None;
    }
    let key = |v: f64| (v / cell).floor() as i64;
    let mut grid: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for k in 0..nseg {
        let (a, b) = seg(k);
        let (x0, x1) = (key(a[0].min(b[0])), key(a[0].max(b[0])));
        let (y0, y1) = (key(a[1].min(b[1])), key(a[1].max(b[1])));
        for cx in x0..=x1 {
            for cy in y0..=y1 {
                grid.entry((cx, cy)).or_default().push(k);
            }
        }
    }
    let adjacent = |a: usize, b: usize| b - a <= 1 || (closed && a == 0 && b == nseg - 1);
    let mut best: Option<(usize, usize, [f64; 2])> = None;
    for list in grid.values() {
        for (i, &a) in list.iter().enumerate() {
            for &b in &list[i + 1..] {
                let (a, b) = if a < b { (a, b) } else { (b, a) };
                if adjacent(a, b) {
                    continue;
                }
                if best.is_some_and(|(ba, bb, _)| (ba, bb) <= (a, b)) {
                    continue;
                }
                let (p, q) = seg(a);
                let (r, s) = seg(b);
                if let Some(x) = intersection(p, q, r, s) {
                    best = Some((a, b, x));
                }
            }
        }
    }
    best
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
}
