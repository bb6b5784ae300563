//! Centre lines made of straight and circular pieces: the description
//! ([`TrackDef`], [`Piece`]) and the pieces placed in the plane.
//!
//! The centre line is defined for every arc length `s`: before the start and
//! after the end it is continued straight along the end headings.

use serde::{Deserialize, Serialize};

use crate::csv::MAX_METRES;
use crate::error::TrackError;
use crate::Frame;

/// One piece of a centre line.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Piece {
    /// A straight of the given length (m, positive).
    Straight {
        /// Length (m).
        length: f64,
    },
    /// A circular arc of the given centre-line radius (m, positive) through a
    /// signed angle (rad, left turn positive, not zero).
    Arc {
        /// Radius (m).
        radius: f64,
        /// Signed turning angle (rad), positive to the left.
        angle: f64,
    },
}

/// The plain description of a track made of pieces (what is read from and
/// written to files). For a track through points (CSV), [`Track::def`]
/// returns a summary of this shape with no pieces; see there.
///
/// [`Track::def`]: crate::Track::def
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackDef {
    /// Start point of the centre line `(X, Y)` (m).
    pub start: [f64; 2],
    /// Heading of the centre line at the start (rad, counter-clockwise from +X).
    pub heading: f64,
    /// The pieces, in order.
    pub pieces: Vec<Piece>,
    /// Full width of the track (m).
    pub width: f64,
    /// Distance the centre of gravity keeps from each edge (m).
    pub margin: f64,
}

/// One piece placed in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Segment {
    /// Arc length at the start of the piece.
    pub s0: f64,
    /// Start point.
    pub p0: [f64; 2],
    /// Start heading.
    pub psi0: f64,
    /// Curvature (0 for a straight).
    pub kappa: f64,
}

/// The pieces of a [`TrackDef`] placed in the plane.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Segments {
    /// The pieces, in order.
    pub segments: Vec<Segment>,
    /// The straight continuation after the end.
    pub end: Segment,
    /// Total length (m).
    pub length: f64,
}

/// The point and heading at local distance `d` along a segment.
fn along(seg: &Segment, d: f64) -> ([f64; 2], f64) {
    let psi = seg.psi0 + seg.kappa * d;
    let (s0, c0) = seg.psi0.sin_cos();
    if seg.kappa == 0.0 {
        ([seg.p0[0] + d * c0, seg.p0[1] + d * s0], psi)
    } else {
        let (s1, c1) = psi.sin_cos();
        let r = 1.0 / seg.kappa;
        ([seg.p0[0] + r * (s1 - s0), seg.p0[1] - r * (c1 - c0)], psi)
    }
}

impl Segments {
    /// Validates `def` and places its pieces.
    pub fn new(def: &TrackDef) -> Result<Segments, TrackError> {
        if def.pieces.is_empty() {
            return Err(TrackError::NoPieces);
        }
        let sized = |v: f64| v.abs() <= MAX_METRES;
        if !(sized(def.start[0]) && sized(def.start[1]) && def.heading.is_finite()) {
            return Err(TrackError::BadStart);
        }
        let room = def.width / 2.0 - def.margin;
        if !(sized(def.width) && def.margin.is_finite() && def.margin >= 0.0 && room > 0.0) {
            return Err(TrackError::BadWidth {
                width: def.width,
                margin: def.margin,
            });
        }
        let mut segments = Vec::with_capacity(def.pieces.len());
        let mut cur = Segment {
            s0: 0.0,
            p0: def.start,
            psi0: def.heading,
            kappa: 0.0,
        };
        for (index, piece) in def.pieces.iter().enumerate() {
            let (len, kappa) = match *piece {
                Piece::Straight { length } => (length, 0.0),
                Piece::Arc { radius, angle } => {
                    let ok = (1.0 / MAX_METRES..=MAX_METRES).contains(&radius)
                        && angle.is_finite()
                        && angle != 0.0;
                    if !ok {
                        return Err(TrackError::BadPiece { index });
                    }
                    (radius * angle.abs(), angle.signum() / radius)
                }
            };
            if !(len > 0.0 && len <= MAX_METRES) {
                return Err(TrackError::BadPiece { index });
            }
            cur.kappa = kappa;
            segments.push(cur);
            let (p, psi) = along(&cur, len);
            cur = Segment {
                s0: cur.s0 + len,
                p0: p,
                psi0: psi,
                kappa: 0.0,
            };
        }
        Ok(Segments {
            segments,
            length: cur.s0,
            end: cur,
        })
    }

    /// The segment that holds arc length `s` (straight extensions beyond the ends).
    fn segment(&self, s: f64) -> Segment {
        let Some(&first) = self.segments.first() else {
            return self.end;
        };
        if s.is_nan() || s < 0.0 {
            return Segment {
                kappa: 0.0,
                ..first
            };
        }
        if s >= self.length {
            return self.end;
        }
        let i = self.segments.partition_point(|seg| seg.s0 <= s);
        self.segments[i.saturating_sub(1)]
    }

    /// Centre-line point, normal, heading and their derivatives at arc length `s`.
    pub fn frame(&self, s: f64) -> Frame {
        let seg = self.segment(s);
        let (p, psi) = along(&seg, s - seg.s0);
        let k = seg.kappa;
        let (sn, cs) = psi.sin_cos();
        let t = [cs, sn];
        let n = [-sn, cs];
        Frame {
            p,
            dp: t,
            ddp: [k * n[0], k * n[1]],
            n,
            dn: [-k * t[0], -k * t[1]],
            ddn: [-k * k * n[0], -k * k * n[1]],
            psi,
            kappa: k,
        }
    }

    /// Arc lengths strictly inside `(0, length)` where the curvature changes.
    pub fn breakpoints(&self) -> Vec<f64> {
        self.segments
            .windows(2)
            .filter(|w| w[0].kappa != w[1].kappa)
            .map(|w| w[1].s0)
            .collect()
    }

    /// Smallest and largest curvature of the pieces (1/m).
    pub fn curvature_range(&self) -> (f64, f64) {
        self.segments
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
                (lo.min(s.kappa), hi.max(s.kappa))
            })
    }

    /// Heading at the end minus heading at the start (rad).
    pub fn total_turning(&self) -> f64 {
        self.end.psi0 - self.segments.first().map_or(self.end.psi0, |s| s.psi0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Track;

    fn ring() -> Track {
        Track::new(TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![Piece::Arc {
                radius: 10.0,
                angle: 2.0 * std::f64::consts::PI,
            }],
            width: 4.0,
            margin: 0.5,
        })
        .unwrap()
    }

    #[test]
    fn full_circle_closes() {
        let t = ring();
        let p = t.position(t.length());
        assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12);
        assert!((t.length() - 20.0 * std::f64::consts::PI).abs() < 1e-12);
        let q = t.position(t.length() / 2.0);
        assert!((q[0]).abs() < 1e-12 && (q[1] - 20.0).abs() < 1e-12);
        assert_eq!(t.w_bounds(), (-1.5, 1.5));
        assert_eq!(t.offset_bounds(3.0), (-1.5, 1.5));
        assert_eq!(t.half_widths(3.0), (2.0, 2.0));
        assert!(!t.closed());
        assert!(t.breakpoints().is_empty());
        assert_eq!(t.curvature_range(), (0.1, 0.1));
        assert_eq!(t.width_range(), (4.0, 4.0));
    }

    #[test]
    fn breakpoints_are_the_joins() {
        let t = Track::new(TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![
                Piece::Straight { length: 10.0 },
                Piece::Straight { length: 5.0 },
                Piece::Arc {
                    radius: 10.0,
                    angle: 1.0,
                },
                Piece::Straight { length: 5.0 },
            ],
            width: 4.0,
            margin: 0.5,
        })
        .unwrap();
        assert_eq!(t.breakpoints(), vec![15.0, 25.0]);
        // A horizon ending on a join does not count it; pieces end at 30 m.
        assert_eq!(t.breakpoints_between(0.0, 25.0), vec![15.0]);
        assert_eq!(t.breakpoints_between(16.0, 30.0), vec![25.0]);
        assert!(t.covers(0.0, 30.0) && t.covers(5.0, 20.0));
        assert!(!t.covers(-1.0, 20.0) && !t.covers(5.0, 31.0));
        assert_eq!(t.curvature_range(), (0.0, 0.1));
    }

    #[test]
    fn bad_definitions_are_errors() {
        let mut d = ring().def().clone();
        d.pieces = vec![Piece::Straight { length: -1.0 }];
        assert_eq!(
            Track::new(d.clone()),
            Err(TrackError::BadPiece { index: 0 })
        );
        d.pieces = vec![];
        assert_eq!(Track::new(d.clone()), Err(TrackError::NoPieces));
        d.pieces = vec![Piece::Arc {
            radius: 1.0,
            angle: 0.0,
        }];
        assert!(Track::new(d.clone()).is_err());
        // Finite sizes whose curve overflows: a straight of 1e300 m put the
        // nodes at s = 6.5e299 m and solved to `diverging`.
        for piece in [
            Piece::Straight { length: 1e300 },
            Piece::Arc {
                radius: 1e-300,
                angle: 1.0,
            },
            Piece::Arc {
                radius: 30.0,
                angle: 1e300,
            },
        ] {
            d.pieces = vec![piece];
            assert_eq!(
                Track::new(d.clone()),
                Err(TrackError::BadPiece { index: 0 })
            );
        }
        d.pieces = vec![Piece::Straight { length: 1.0 }];
        d.start = [1e300, 0.0];
        assert_eq!(Track::new(d.clone()), Err(TrackError::BadStart));
        d.start = [4.6e5, 5.3e6];
        assert!(Track::new(d.clone()).is_ok());
        d.width = 1e300;
        assert!(matches!(
            Track::new(d.clone()),
            Err(TrackError::BadWidth { .. })
        ));
        d.width = 4.0;
        d.margin = 2.0;
        assert!(matches!(Track::new(d), Err(TrackError::BadWidth { .. })));
    }
}
