//! [`Track`]: a centre line of either kind (pieces, or a smoothed curve
//! through points) behind one API, with its serialized form.

use serde::{Deserialize, Serialize};

use crate::centerline::{Curve, PointsDef};
use crate::csv::parse_csv;
use crate::error::{At, TrackError, TrackWarning};
use crate::segments::{Segments, TrackDef};
use crate::Frame;

/// How two tracks differ ([`Track::difference`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrackDifference {
    /// In length (m): this track's, the other's.
    Length(f64, f64),
    /// As long (`length`, m), but the centre lines or widths are up to
    /// `apart` m apart.
    Shape {
        /// The length of both (m).
        length: f64,
        /// The largest distance between the centre lines or the widths (m).
        apart: f64,
    },
}

/// A centre line with its widths, ready for evaluation at any `s`.
///
/// Serialized as its description: a [`TrackDef`] for a track of pieces (the
/// form result files have always had), a [`PointsDef`] for a track through
/// points; deserializing validates and rebuilds it identically.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Repr", into = "Repr")]
pub struct Track {
    /// The pieces' description, or a summary for a curve (see [`Track::def`]).
    def: TrackDef,
    shape: Shape,
}

#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Segments(Segments),
    Curve(Box<Curve>),
}

/// The serialized form: either description.
#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Segments(TrackDef),
    Points(PointsDef),
}

impl TryFrom<Repr> for Track {
    type Error = TrackError;
    fn try_from(r: Repr) -> Result<Self, TrackError> {
        match r {
            Repr::Segments(def) => Track::new(def),
            Repr::Points(def) => Track::from_points(def),
        }
    }
}

impl From<Track> for Repr {
    fn from(t: Track) -> Repr {
        match t.shape {
            Shape::Segments(_) => Repr::Segments(t.def),
            Shape::Curve(c) => Repr::Points(c.def),
        }
    }
}

impl Track {
    /// Validates `def` and places its pieces.
    pub fn new(def: TrackDef) -> Result<Track, TrackError> {
        let segments = Segments::new(&def)?;
        Ok(Track {
            def,
            shape: Shape::Segments(segments),
        })
    }

    /// Builds the smoothed centre line through points and checks it (see the
    /// crate documentation for the construction and the checks).
    pub fn from_points(def: PointsDef) -> Result<Track, TrackError> {
        let span = crate::centerline::polyline_length(&def.points, def.closed);
        let first = At::point(0, def.lines.first().copied());
        let curve = Curve::new(def).map_err(|e| too_small(e, span, first))?;
        let start = curve.frame(0.0);
        let summary = TrackDef {
            start: start.p,
            heading: curve.start_heading(),
            pieces: Vec::new(),
            width: curve.width_range.0,
            margin: curve.def.margin,
        };
        Ok(Track {
            def: summary,
            shape: Shape::Curve(Box::new(curve)),
        })
    }

    /// Reads a track file (TUM format, see [`crate::csv`]) and builds the
    /// track through its points (a centre line that does not cross itself:
    /// [`PointsDef::crossings`] 0); errors name the file's lines.
    pub fn from_csv(
        text: &str,
        closed: bool,
        smoothing: f64,
        margin: f64,
    ) -> Result<Track, TrackError> {
        let c = parse_csv(text)?;
        Track::from_points(PointsDef {
            points: c.points,
            closed,
            smoothing,
            margin,
            crossings: 0,
            lines: c.lines,
        })
    }

    /// The description of a track of pieces. For a track through points, a
    /// summary in the same shape: `start` and `heading` of the curve at
    /// `s = 0`, no pieces, `width` the narrowest full width, and the margin
    /// (see [`Track::points`] for the full description).
    pub fn def(&self) -> &TrackDef {
        &self.def
    }

    /// The description of a track through points (`None` for pieces).
    pub fn points(&self) -> Option<&PointsDef> {
        match &self.shape {
            Shape::Segments(_) => None,
            Shape::Curve(c) => Some(&c.def),
        }
    }

    /// Length of the centre line (m): from the start to the end of the last
    /// piece, or one lap of a closed curve.
    pub fn length(&self) -> f64 {
        match &self.shape {
            Shape::Segments(s) => s.length,
            Shape::Curve(c) => c.length(),
        }
    }

    /// A closed circuit: `frame(s)` is periodic with period [`Track::length`]
    /// (the heading gains [`Track::total_turning`] per lap). Tracks of pieces
    /// are open, even when their pieces happen to close.
    pub fn closed(&self) -> bool {
        match &self.shape {
            Shape::Segments(_) => false,
            Shape::Curve(c) => c.def.closed,
        }
    }

    /// A circuit a lap can be driven on: a closed curve, or pieces whose
    /// end meets their start (to 1e-6 of the length) with the heading
    /// turned by a non-zero number of whole turns.
    pub fn is_circuit(&self) -> bool {
        if self.closed() {
            return true;
        }
        let len = self.length();
        let (a, b) = (self.frame(0.0), self.frame(len));
        let gap = ((b.p[0] - a.p[0]).powi(2) + (b.p[1] - a.p[1]).powi(2)).sqrt();
        let turns = self.total_turning() / std::f64::consts::TAU;
        gap <= 1e-6 * len.max(1.0) && (turns - turns.round()).abs() < 1e-9 && turns.round() != 0.0
    }

    /// Heading at the end of one lap (or of the track) minus heading at the
    /// start (rad): `±2π` for a simple closed circuit, positive when it is
    /// driven counter-clockwise.
    pub fn total_turning(&self) -> f64 {
        match &self.shape {
            Shape::Segments(s) => s.total_turning(),
            Shape::Curve(c) => c.turning,
        }
    }

    /// Constant bounds of the lateral offset `w` valid along the whole track:
    /// `±(width/2 - margin)` for pieces; for a curve the narrowest of
    /// [`Track::offset_bounds`] over the track (sampled, 8 per spline piece).
    pub fn w_bounds(&self) -> (f64, f64) {
        match &self.shape {
            Shape::Segments(_) => {
                let room = self.def.width / 2.0 - self.def.margin;
                (-room, room)
            }
            Shape::Curve(c) => c.w_bounds,
        }
    }

    /// Distances from the centre line to the left and right edges at `s`
    /// (m, before the margin): `width/2` each for pieces.
    pub fn half_widths(&self, s: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Segments(_) => (self.def.width / 2.0, self.def.width / 2.0),
            Shape::Curve(c) => c.half_widths(s).0,
        }
    }

    /// Derivatives of [`Track::half_widths`] with respect to `s` (m/m):
    /// `(d left/ds, d right/ds)`, zero for pieces.
    pub fn half_width_slopes(&self, s: f64) -> (f64, f64) {
        match &self.shape {
            Shape::Segments(_) => (0.0, 0.0),
            Shape::Curve(c) => c.half_widths(s).1,
        }
    }

    /// Bounds `(lo, hi)` of the lateral offset `w` (positive left) at `s`:
    /// `(-(right(s) - margin), left(s) - margin)`.
    pub fn offset_bounds(&self, s: f64) -> (f64, f64) {
        let (l, r) = self.half_widths(s);
        (-(r - self.def.margin), l - self.def.margin)
    }

    /// Arc lengths strictly inside `(0, length)` where the curvature jumps:
    /// the joins of pieces of different curvature; empty for a curve (its
    /// curvature is continuous).
    pub fn breakpoints(&self) -> Vec<f64> {
        match &self.shape {
            Shape::Segments(s) => s.breakpoints(),
            Shape::Curve(_) => Vec::new(),
        }
    }

    /// The breakpoints strictly inside the horizon `(s0, s1)` (to 1e-9 of
    /// its length): where a spatial mesh puts a node, so that each of the
    /// `len() + 1` pieces of the horizon has an interval of its own.
    pub fn breakpoints_between(&self, s0: f64, s1: f64) -> Vec<f64> {
        let tol = 1e-9 * (s1 - s0);
        self.breakpoints()
            .into_iter()
            .filter(|&b| b > s0 + tol && b < s1 - tol)
            .collect()
    }

    /// Whether the horizon `[s0, s1]` lies on the track (to 1e-9 of its
    /// length): a closed curve repeats beyond its ends, pieces and open
    /// curves continue as straight lines there, which is no track.
    pub fn covers(&self, s0: f64, s1: f64) -> bool {
        let l = self.length();
        self.closed() || (s0 >= -1e-9 * l && s1 <= l * (1.0 + 1e-9))
    }

    /// How `other` differs from this track, if it does beyond 1 mm: in
    /// length, or, as long, in its centre line or widths (sampled at 257
    /// places along it). A margin of its own is not another track.
    pub fn difference(&self, other: &Track) -> Option<TrackDifference> {
        if self == other {
            return None;
        }
        let (la, lb) = (self.length(), other.length());
        if (la - lb).abs() > 1e-3 + 1e-9 * la.max(lb) {
            return Some(TrackDifference::Length(la, lb));
        }
        let n = 256;
        let mut worst = 0.0f64;
        for k in 0..=n {
            let s = la.min(lb) * k as f64 / n as f64;
            let (pa, pb) = (self.position(s), other.position(s));
            let (wa, wb) = (self.half_widths(s), other.half_widths(s));
            worst = worst
                .max((pa[0] - pb[0]).hypot(pa[1] - pb[1]))
                .max((wa.0 - wb.0).abs())
                .max((wa.1 - wb.1).abs());
        }
        (worst > 1e-3).then_some(TrackDifference::Shape {
            length: la,
            apart: worst,
        })
    }

    /// Smallest and largest curvature (1/m, left turns positive): of the
    /// pieces, or of a curve sampled 8 times per spline piece.
    pub fn curvature_range(&self) -> (f64, f64) {
        match &self.shape {
            Shape::Segments(s) => s.curvature_range(),
            Shape::Curve(c) => c.kappa_range,
        }
    }

    /// Smallest and largest full width `left + right` (m, before the margin):
    /// `(width, width)` for pieces; for a curve sampled 8 times per spline piece.
    pub fn width_range(&self) -> (f64, f64) {
        match &self.shape {
            Shape::Segments(_) => (self.def.width, self.def.width),
            Shape::Curve(c) => c.width_range,
        }
    }

    /// For a curve, the RMS distance between the given points and the
    /// smoothed curve at the same parameter (m): the smoothing tolerance
    /// when it was reachable. 0 for pieces.
    pub fn rms_deviation(&self) -> f64 {
        match &self.shape {
            Shape::Segments(_) => 0.0,
            Shape::Curve(c) => c.rms,
        }
    }

    /// What looks wrong in a track that could be built (empty for pieces):
    /// sizes that look like another unit than metres
    /// ([`TrackWarning::Scale`]), and a curve that strays from the polyline
    /// of its points between two of them ([`TrackWarning::Strays`], the
    /// worst stretch).
    pub fn warnings(&self) -> Vec<TrackWarning> {
        match &self.shape {
            Shape::Segments(_) => Vec::new(),
            Shape::Curve(c) => c.scale.iter().chain(&c.stray).cloned().collect(),
        }
    }

    /// Centre-line point, normal, heading and their derivatives at arc length `s`.
    pub fn frame(&self, s: f64) -> Frame {
        match &self.shape {
            Shape::Segments(seg) => seg.frame(s),
            Shape::Curve(c) => c.frame(s),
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

/// The curve's error `e` on points whose polyline is `span` long, with the
/// hint of [`TrackError::TooSmall`] when that is less than any circuit's
/// and `e` is about the curve's shape (what points of another unit give).
fn too_small(e: TrackError, span: f64, first: At) -> TrackError {
    let shape = matches!(
        e,
        TrackError::Cusp { .. }
            | TrackError::Folds { .. }
            | TrackError::NoRoad { .. }
            | TrackError::SelfCrossing { .. }
            | TrackError::Degenerate { .. }
    );
    if shape && span < crate::MIN_PLAUSIBLE_SPAN {
        TrackError::TooSmall {
            at: e.at().unwrap_or(first),
            length: span,
            cause: e.message(),
        }
    } else {
        e
    }
}
