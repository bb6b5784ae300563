//! Where the nodes of a spatial problem's mesh lie along a track: the
//! measure that the intervals share, and its equidistribution along a
//! centre line from a CSV file.
//!
//! An interval's measure is its length plus a turning length `L` times the
//! angle the centre line turns through over it (`ds + L |dpsi|`). Equal
//! measures give a bend of radius `R` intervals `1 + L / R` times shorter
//! than a straight's: the car's state changes fastest where the track
//! turns (the yaw rate and the lateral speed build up at turn-in, the
//! pedals switch at the braking points around it), and a grid of equal
//! lengths spends most of its nodes on straights. This module computes
//! positions only; which rule a problem uses is its `mesh` statement
//! (docs/language.md).

use crate::Track;

/// The turning length of a problem on a track from a CSV file that states
/// no `mesh` (m): 50 m, so that a hairpin of 10 m radius gets intervals six
/// times shorter than a straight's, a 100 m bend 1.5 times (docs/models.md,
/// "The mesh along the track").
pub const DEFAULT_TURNING_LENGTH: f64 = 50.0;

/// The spacing of the samples of the heading that the measure integrates
/// (m), at most: fine against the 2-5 m between the points of a circuit's file.
const SAMPLE_SPACING: f64 = 0.25;

/// The most samples of the heading one mesh integrates.
const MAX_SAMPLES: usize = 4_000_000;

impl Track {
    /// The angle (rad) the centre line turns through between `s0` and
    /// `s1`, the absolute turning summed: the integral of `|kappa|`
    /// (sampled every 0.25 m or finer on a curve; exact on
    /// pieces, whose curvature keeps its sign).
    pub fn turning_between(&self, s0: f64, s1: f64) -> f64 {
        if self.points().is_none() {
            return (self.heading(s1) - self.heading(s0)).abs();
        }
        self.turns(s0, s1, samples(s1 - s0, 1)).iter().sum()
    }

    /// `|dpsi|` over each of `m` equal steps from `s0` to `s1`.
    fn turns(&self, s0: f64, s1: f64, m: usize) -> Vec<f64> {
        let ds = (s1 - s0) / m as f64;
        let mut prev = self.heading(s0);
        (1..=m)
            .map(|i| {
                let psi = self.heading(s0 + ds * i as f64);
                let turn = (psi - prev).abs();
                prev = psi;
                turn
            })
            .collect()
    }

    /// The `n + 1` nodes (normalised: `0` at `s0`, `1` at `s1`) of `n`
    /// intervals of equal measure `ds + length * |dpsi|` on `[s0, s1]`
    /// (`length = 0`: equal lengths).
    pub fn equidistributed_mesh(&self, s0: f64, s1: f64, n: usize, length: f64) -> Vec<f64> {
        let n = n.max(1);
        let len = s1 - s0;
        let m = samples(len, n);
        let ds = len / m as f64;
        let mut cum = Vec::with_capacity(m + 1);
        cum.push(0.0);
        for turn in self.turns(s0, s1, m) {
            let last = cum[cum.len() - 1];
            cum.push(last + ds + length * turn);
        }
        let total = cum[m];
        let mut out = Vec::with_capacity(n + 1);
        out.push(0.0);
        let mut j = 0;
        for k in 1..n {
            let target = total * k as f64 / n as f64;
            while j + 1 < m && cum[j + 1] < target {
                j += 1;
            }
            // The measure grows by at least ds a sample: never a zero step.
            let f = ((target - cum[j]) / (cum[j + 1] - cum[j])).clamp(0.0, 1.0);
            out.push((j as f64 + f) / m as f64);
        }
        out.push(1.0);
        out
    }
}

/// Samples of the heading over a stretch of `len` metres meshed with `n`
/// intervals: every [`SAMPLE_SPACING`] and at least 20 an interval, at most
/// [`MAX_SAMPLES`].
fn samples(len: f64, n: usize) -> usize {
    let by_spacing = (len / SAMPLE_SPACING).ceil();
    let by_spacing = if by_spacing.is_finite() {
        by_spacing as usize
    } else {
        1
    };
    by_spacing.max(20 * n).clamp(1, MAX_SAMPLES)
}

#[cfg(test)]
mod tests {
    use crate::{Piece, PointsDef, Track, TrackDef, TrackPoint};
    use std::f64::consts::PI;

    /// A stadium of points every metre: two straights of 100 m, two half
    /// circles of radius 20 m.
    fn stadium() -> Track {
        let (r, l) = (20.0, 100.0);
        let mut pts = Vec::new();
        let n_arc = (PI * r) as usize;
        let mut at = |x: f64, y: f64| pts.push(TrackPoint::from([x, y, 5.0, 5.0]));
        for i in 0..100 {
            at(i as f64 * l / 100.0, -r);
        }
        for i in 0..n_arc {
            let a = -PI / 2.0 + PI * i as f64 / n_arc as f64;
            at(l + r * a.cos(), r * a.sin());
        }
        for i in 0..100 {
            at(l - i as f64 * l / 100.0, r);
        }
        for i in 0..n_arc {
            let a = PI / 2.0 + PI * i as f64 / n_arc as f64;
            at(r * a.cos(), r * a.sin());
        }
        let def = PointsDef {
            points: pts,
            closed: true,
            smoothing: 0.0,
            margin: 0.75,
            crossings: 0,
            lines: Vec::new(),
        };
        Track::from_points(def).expect("stadium")
    }

    #[test]
    fn a_stadium_turns_once_round_and_its_bends_get_the_shorter_intervals() {
        let t = stadium();
        let len = t.length();
        let turning = t.turning_between(0.0, len);
        // The spline through the points wiggles a little where a straight meets
        // a bend (its curvature is continuous, the stadium's jumps).
        assert!((turning - 2.0 * PI).abs() < 0.05, "turning {turning}");
        let n = 60;
        let m = t.equidistributed_mesh(0.0, len, n, 20.0);
        assert_eq!(m.len(), n + 1);
        assert!(m.windows(2).all(|w| w[0] < w[1]));
        assert_eq!((m[0], m[n]), (0.0, 1.0));
        // Equal measures: (len + 20 m * 2 pi) / n each; on a straight that
        // is all length, on a bend of radius 20 m half of it.
        let each = (len + 20.0 * turning) / n as f64;
        let h: Vec<f64> = m.windows(2).map(|w| (w[1] - w[0]) * len).collect();
        let on_straight = h[n / 10 - 2];
        let (lo, hi) = h
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!((hi - each).abs() < 0.05 * each, "straight {hi} vs {each}");
        assert!(
            (lo - each / 2.0).abs() < 0.05 * each,
            "bend {lo} vs {}",
            each / 2.0
        );
        assert!(on_straight > 0.9 * each);
        // Length 0: equal intervals.
        let u = t.equidistributed_mesh(0.0, len, n, 0.0);
        for (k, x) in u.iter().enumerate() {
            assert!((x - k as f64 / n as f64).abs() < 1e-12);
        }
    }

    #[test]
    fn on_pieces_the_turning_is_the_arcs_angle() {
        let t = Track::new(TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![
                Piece::Straight { length: 50.0 },
                Piece::Arc {
                    radius: 20.0,
                    angle: -PI / 2.0,
                },
            ],
            width: 10.0,
            margin: 0.75,
        })
        .expect("track");
        assert!(t.turning_between(0.0, 50.0).abs() < 1e-12);
        let arc = t.turning_between(50.0, t.length());
        assert!((arc - PI / 2.0).abs() < 1e-9, "arc {arc}");
    }
}
