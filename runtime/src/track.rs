//! Track centre lines made of straight and circular pieces, and the geometry the
//! track path constraint of the collocation needs.
//!
//! A [`Track`] is built from a [`TrackDef`]: a start point, a start heading and
//! a sequence of [`Piece`]s (straights of a given length, arcs of a given radius
//! through a signed angle, left turns positive), plus the width and the margin
//! the centre of gravity keeps from each edge. The centre line `p_s(s)` is
//! defined for every arc length `s`: before the start and after the end it is
//! continued straight along the end headings. [`Track::frame`] gives the point,
//! the left unit normal `n(s)`, the heading `psi_s(s)` and their first and second
//! derivatives with respect to `s`, which the path constraint
//! `(X, Y) - p_s(s) - w n(s) = 0` differentiates exactly.
//!
//! This module is pure geometry: it knows nothing of models or of the solver.

use serde::{Deserialize, Serialize};
use std::fmt;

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

/// The plain description of a track (what is read from and written to files).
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

/// Why a [`TrackDef`] is not a valid track.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackError {
    /// The track has no pieces.
    NoPieces,
    /// A piece has a non-finite or non-positive length or radius, or a zero or
    /// non-finite angle.
    BadPiece {
        /// Index of the piece.
        index: usize,
    },
    /// The start point or heading is not finite.
    BadStart,
    /// The width or margin is not finite, or leaves no room (`width/2 - margin <= 0`).
    BadWidth {
        /// Width (m).
        width: f64,
        /// Margin (m).
        margin: f64,
    },
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrackError::NoPieces => write!(f, "the track has no pieces"),
            TrackError::BadPiece { index } => write!(
                f,
                "track piece {index} needs a positive finite length or radius and a non-zero finite angle"
            ),
            TrackError::BadStart => write!(f, "the track start point and heading must be finite"),
            TrackError::BadWidth { width, margin } => write!(
                f,
                "track width {width} with margin {margin} leaves no room (need width/2 - margin > 0)"
            ),
        }
    }
}

impl std::error::Error for TrackError {}

/// The centre-line geometry at one arc length `s`, with derivatives w.r.t. `s`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Point `p_s(s)`.
    pub p: [f64; 2],
    /// `dp_s/ds` (the unit tangent).
    pub dp: [f64; 2],
    /// `d^2 p_s/ds^2`.
    pub ddp: [f64; 2],
    /// Left unit normal `n(s)`.
    pub n: [f64; 2],
    /// `dn/ds`.
    pub dn: [f64; 2],
    /// `d^2 n/ds^2`.
    pub ddn: [f64; 2],
    /// Heading `psi_s(s)` (rad, continuous along the track, not wrapped).
    pub psi: f64,
    /// Curvature `d psi_s/ds` (1/m, left positive).
    pub kappa: f64,
}

/// One piece placed in the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    /// Arc length at the start of the piece.
    s0: f64,
    /// Start point.
    p0: [f64; 2],
    /// Start heading.
    psi0: f64,
    /// Curvature (0 for a straight).
    kappa: f64,
}

/// A centre line with its width, ready for evaluation at any `s`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "TrackDef", into = "TrackDef")]
pub struct Track {
    def: TrackDef,
    segments: Vec<Segment>,
    end: Segment,
    length: f64,
}

impl TryFrom<TrackDef> for Track {
    type Error = TrackError;
    fn try_from(def: TrackDef) -> Result<Self, TrackError> {
        Track::new(def)
    }
}

impl From<Track> for TrackDef {
    fn from(t: Track) -> TrackDef {
        t.def
    }
}

/// The point, heading and curvature at local distance `d` along a segment.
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

impl Track {
    /// Validates `def` and places its pieces.
    pub fn new(def: TrackDef) -> Result<Track, TrackError> {
        if def.pieces.is_empty() {
            return Err(TrackError::NoPieces);
        }
        if !(def.start[0].is_finite() && def.start[1].is_finite() && def.heading.is_finite()) {
            return Err(TrackError::BadStart);
        }
        let room = def.width / 2.0 - def.margin;
        if !(def.width.is_finite() && def.margin.is_finite() && def.margin >= 0.0 && room > 0.0) {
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
                    let ok =
                        radius.is_finite() && radius > 0.0 && angle.is_finite() && angle != 0.0;
                    if !ok {
                        return Err(TrackError::BadPiece { index });
                    }
                    (radius * angle.abs(), angle.signum() / radius)
                }
            };
            if !(len.is_finite() && len > 0.0) {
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
        let length = cur.s0;
        Ok(Track {
            def,
            segments,
            end: cur,
            length,
        })
    }

    /// The description the track was built from.
    pub fn def(&self) -> &TrackDef {
        &self.def
    }

    /// Length of the centre line from the start to the end of the last piece (m).
    pub fn length(&self) -> f64 {
        self.length
    }

    /// Bounds of the lateral offset `w`: `±(width/2 - margin)`.
    pub fn w_bounds(&self) -> (f64, f64) {
        let room = self.def.width / 2.0 - self.def.margin;
        (-room, room)
    }

    /// The segment that holds arc length `s` (straight extensions beyond the ends).
    fn segment(&self, s: f64) -> Segment {
        if s.is_nan() || s < 0.0 {
            let first = self.segments[0];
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

    /// Centre-line point `p_s(s)`.
    pub fn position(&self, s: f64) -> [f64; 2] {
        self.frame(s).p
    }

    /// Left unit normal `n(s)`.
    pub fn normal(&self, s: f64) -> [f64; 2] {
        self.frame(s).n
    }

    /// Heading `psi_s(s)` (rad, continuous, not wrapped to `(-pi, pi]`).
    pub fn heading(&self, s: f64) -> f64 {
        self.frame(s).psi
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        d.pieces = vec![Piece::Straight { length: 1.0 }];
        d.margin = 2.0;
        assert!(matches!(Track::new(d), Err(TrackError::BadWidth { .. })));
    }
}
