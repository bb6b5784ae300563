//! Why a track cannot be built: [`TrackError`], with the place ([`At`]) of
//! every error that comes from one point or one line of a file.

use std::fmt;

use crate::csv::MAX_METRES;

/// Where an error that comes from the input points is: the point and, when
/// the points were read from a file, its line and column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct At {
    /// Index of the point (0-based, in the order given).
    pub point: usize,
    /// 1-based line in the file, when the points came from one.
    pub line: Option<usize>,
    /// 1-based column (in characters) of the field at fault, when one is.
    pub column: Option<usize>,
}

impl At {
    /// The place of point `point` read from `line` (if known), no column.
    pub fn point(point: usize, line: Option<usize>) -> At {
        At {
            point,
            line,
            column: None,
        }
    }
}

impl fmt::Display for At {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (self.line, self.column) {
            (Some(l), Some(c)) => write!(f, "line {l}, column {c}"),
            (Some(l), None) => write!(f, "line {l}"),
            (None, _) => write!(f, "point {}", self.point + 1),
        }
    }
}

/// Why a [`TrackDef`](crate::TrackDef) or a set of points is not a valid track.
#[derive(Clone, Debug, PartialEq)]
pub enum TrackError {
    /// The track has no pieces.
    NoPieces,
    /// A piece's length is not positive or beyond [`MAX_METRES`], an arc's
    /// radius is outside `1 / MAX_METRES ..= MAX_METRES`, or its angle is
    /// zero or not finite.
    BadPiece {
        /// Index of the piece.
        index: usize,
    },
    /// The start point is not finite or beyond [`MAX_METRES`] from the
    /// origin, or the heading is not finite.
    BadStart,
    /// The width is beyond [`MAX_METRES`] or not finite, the margin is not
    /// finite, or they leave no room (`width/2 - margin <= 0`).
    BadWidth {
        /// Width (m).
        width: f64,
        /// Margin (m).
        margin: f64,
    },
    /// A line of a track file is not a row of four numbers.
    Syntax {
        /// 1-based line.
        line: usize,
        /// 1-based column (characters) of the offending field or character.
        column: usize,
        /// What was expected and what was found.
        message: String,
    },
    /// A coordinate or width is infinite or NaN.
    NonFinite {
        /// The point (and field).
        at: At,
        /// The field's name (`x_m`, `y_m`, `w_tr_right_m`, `w_tr_left_m`).
        field: &'static str,
    },
    /// A coordinate or width is finite but beyond [`crate::csv::MAX_METRES`]
    /// (lengths, sums and squares of the curve would overflow).
    OutOfRange {
        /// The point (and field).
        at: At,
        /// The field's name (`x_m`, `y_m`, `w_tr_right_m`, `w_tr_left_m`).
        field: &'static str,
        /// The value (m).
        value: f64,
    },
    /// A width is zero or negative.
    NonPositiveWidth {
        /// The point (and field).
        at: At,
        /// The field's name (`w_tr_right_m` or `w_tr_left_m`).
        field: &'static str,
        /// The value (m).
        value: f64,
    },
    /// A point is at the same place as the one before it (closer than
    /// [`REPEAT_DISTANCE`](crate::REPEAT_DISTANCE)); for a closed track, also
    /// the first point after the last.
    RepeatedPoint {
        /// The repeated point.
        at: At,
        /// The point it repeats.
        previous: At,
    },
    /// Too few points for a curve.
    TooFewPoints {
        /// Points given (after dropping a closing repeat of the first).
        found: usize,
        /// Points needed.
        minimum: usize,
    },
    /// The smoothing tolerance is negative or not finite.
    BadSmoothing {
        /// The value given (m).
        value: f64,
    },
    /// The margin is negative or not finite.
    BadMargin {
        /// The value given (m).
        value: f64,
    },
    /// The smoothed centre line stops (zero speed along its parameter): the
    /// smoothing is far too strong for the spacing of the points.
    Cusp {
        /// The point nearest to the place.
        at: At,
    },
    /// The smoothed centre line crosses itself more often than declared
    /// (`crossings`, 0 by default); the place is the first crossing.
    SelfCrossing {
        /// The point before the first of the two crossing stretches.
        first: At,
        /// The point before the second stretch.
        second: At,
        /// Where they cross (m).
        point: [f64; 2],
        /// How many times the centre line crosses itself.
        found: usize,
        /// How many times the track says it does.
        declared: usize,
    },
    /// The smoothed centre line crosses itself less often than declared.
    FewerCrossings {
        /// How many times it crosses itself.
        found: usize,
        /// How many times the track says it does.
        declared: usize,
    },
    /// The margin leaves no road: `2 margin >= left + right` somewhere.
    NoRoad {
        /// The point at (or just before) the place.
        at: At,
        /// Full width there (m).
        width: f64,
        /// The margin (m).
        margin: f64,
    },
    /// On the inside of a turn the usable road is wider than the turn's
    /// radius: the lateral offset `w` would pass the centre of curvature,
    /// where the coordinates along the centre line are singular.
    Folds {
        /// The point at (or just before) the place.
        at: At,
        /// Radius of curvature of the centre line there (m).
        radius: f64,
        /// Usable width on the inside of the turn (half-width minus margin, m).
        half_width: f64,
    },
    /// The spline systems could not be solved (points so irregular that
    /// the arithmetic fails); the message says which.
    Degenerate {
        /// What failed.
        message: String,
    },
    /// The curve failed (a cusp, a fold, no road, a crossing or degenerate
    /// arithmetic) on points that span less centre line than any circuit
    /// has ([`MIN_PLAUSIBLE_SPAN`](crate::MIN_PLAUSIBLE_SPAN)): the file's
    /// values are probably not metres (degrees of latitude and longitude,
    /// as a GPS logger writes them, or kilometres).
    TooSmall {
        /// Where the curve failed, else the first point.
        at: At,
        /// The length of the polyline through the points (m).
        length: f64,
        /// What the curve's own error said.
        cause: String,
    },
}

impl TrackError {
    /// The place the error comes from, when it comes from one point or line.
    pub fn at(&self) -> Option<At> {
        match self {
            TrackError::Syntax { line, column, .. } => Some(At {
                point: 0,
                line: Some(*line),
                column: Some(*column),
            }),
            TrackError::NonFinite { at, .. }
            | TrackError::OutOfRange { at, .. }
            | TrackError::NonPositiveWidth { at, .. }
            | TrackError::RepeatedPoint { at, .. }
            | TrackError::Cusp { at }
            | TrackError::NoRoad { at, .. }
            | TrackError::Folds { at, .. }
            | TrackError::TooSmall { at, .. } => Some(*at),
            TrackError::SelfCrossing { first, .. } => Some(*first),
            _ => None,
        }
    }

    /// A second place the error involves, with what it is.
    pub fn related(&self) -> Option<(At, &'static str)> {
        match self {
            TrackError::RepeatedPoint { previous, .. } => Some((*previous, "the same point")),
            TrackError::SelfCrossing { second, .. } => Some((*second, "crosses this stretch")),
            _ => None,
        }
    }

    /// The message without the place (for diagnostics that show the place).
    pub fn message(&self) -> String {
        match self {
            TrackError::NoPieces => "the track has no pieces".into(),
            TrackError::BadPiece { index } => format!(
                "track piece {index} needs a positive length of at most {MAX_METRES:e} m (an arc: a radius from {:e} to {MAX_METRES:e} m and a non-zero finite angle)",
                1.0 / MAX_METRES
            ),
            TrackError::BadStart => format!(
                "the track start point must be finite and within {MAX_METRES:e} m of the origin, and its heading finite"
            ),
            TrackError::BadWidth { width, margin } => format!(
                "track width {width} with margin {margin} leaves no room (need width/2 - margin > 0, a width of at most {MAX_METRES:e} m)"
            ),
            TrackError::Syntax { message, .. } => message.clone(),
            TrackError::NonFinite { field, .. } => format!("`{field}` must be a finite number"),
            TrackError::OutOfRange { field, value, .. } => format!(
                "`{field}` = {value:e} m is beyond {MAX_METRES:e} m in size (a track's coordinates and widths are metres on the ground)"
            ),
            TrackError::NonPositiveWidth { field, value, .. } => {
                format!("the width `{field}` must be positive, found {value}")
            }
            TrackError::RepeatedPoint { previous, .. } => format!(
                "this point repeats the point of {previous} (a centre line needs distinct consecutive points)"
            ),
            TrackError::TooFewPoints { found, minimum } => format!(
                "a centre line needs at least {minimum} points, found {found}"
            ),
            TrackError::BadSmoothing { value } => format!(
                "the smoothing tolerance must be a finite length >= 0 m, found {value}"
            ),
            TrackError::BadMargin { value } => {
                format!("the margin must be a finite length >= 0 m, found {value}")
            }
            TrackError::Cusp { .. } => {
                "the smoothed centre line stops here: the smoothing is too strong for the spacing of the points".into()
            }
            TrackError::SelfCrossing {
                second,
                point,
                found,
                declared,
                ..
            } => {
                let place = format!(
                    "the stretch after this point crosses the stretch after {second}, at ({}, {}) m",
                    fixed(point[0]),
                    fixed(point[1])
                );
                match (*declared, *found) {
                    (0, 1) => format!(
                        "the centre line crosses itself: {place} (a circuit that crosses itself on a bridge, as Suzuka does, says so with `crossings 1;` in its track)"
                    ),
                    (0, _) => format!(
                        "the centre line crosses itself {}; the first: {place} (are the points in the order of travel? A circuit that crosses itself on bridges says how often with `crossings N;` in its track)",
                        times(*found)
                    ),
                    _ => format!(
                        "the centre line crosses itself {}, and the track declares `crossings {declared};`; the first: {place}",
                        times(*found)
                    ),
                }
            }
            TrackError::FewerCrossings { found, declared } => format!(
                "the track declares `crossings {declared};`, but the smoothed centre line crosses itself {}",
                times(*found)
            ),
            TrackError::NoRoad { width, margin, .. } => format!(
                "the margin {margin} m leaves no road of width {width} m (need 2 margin < left + right)"
            ),
            TrackError::Folds {
                radius, half_width, ..
            } => format!(
                "the usable road inside this turn ({half_width:.3} m) is wider than its radius ({radius:.3} m): the track's coordinates fold over"
            ),
            TrackError::Degenerate { message } => message.clone(),
            TrackError::TooSmall { length, cause, .. } => format!(
                "{cause}; the points span only {} m of centre line, less than any circuit ({:.0} m): the file's values are read as metres; are the coordinates degrees of latitude and longitude, or kilometres? (project them to metres, e.g. east and north of a point of the circuit)",
                fixed(*length),
                crate::MIN_PLAUSIBLE_SPAN
            ),
        }
    }
}

/// `once`, `twice` or `N times`.
fn times(n: usize) -> String {
    match n {
        1 => "once".into(),
        2 => "twice".into(),
        _ => format!("{n} times"),
    }
}

/// `v` with 3 decimals, without a minus sign on zero.
fn fixed(v: f64) -> String {
    let s = format!("{v:.3}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

impl fmt::Display for TrackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at() {
            Some(at) => write!(f, "{at}: {}", self.message()),
            None => write!(f, "{}", self.message()),
        }
    }
}

impl std::error::Error for TrackError {}

/// What looks wrong in a track that could be built: it is usable, but
/// probably not what its file meant ([`Track::warnings`](crate::Track::warnings)).
#[derive(Clone, Debug, PartialEq)]
pub enum TrackWarning {
    /// Between two consecutive points the smoothed centre line strays from
    /// the straight line joining them (the chord, length `h`) by more than
    /// twice the sagitta `h^2 kappa / 8` of an arc through the points
    /// around (`kappa` the largest curvature of the circles through three
    /// consecutive points, from the point before the chord to the one after
    /// it) plus the larger distance of the chord's two points from the curve
    /// (the smoothing's), by more than 0.1 m. A spline
    /// through points whose spacing changes abruptly (a sparse stretch next
    /// to a dense one) rings: it bends far from the sparse stretch's
    /// chord; so does one through evenly spaced points that turn sharply
    /// for their spacing (a square corner every 20 m). Surveyed circuits
    /// sampled evenly every few metres do not.
    Strays {
        /// The point at the start of the worst stretch.
        first: At,
        /// The point at its end.
        second: At,
        /// The largest distance from the curve to the chord (m).
        distance: f64,
        /// The distance the points' curvature and the smoothing account for (m).
        expected: f64,
        /// The length of the chord (m).
        chord: f64,
        /// The spacing next to the chord least like its own (m), if any.
        neighbour: Option<f64>,
        /// How many other stretches stray too.
        others: usize,
    },
    /// The file's values look like another unit than metres: the road
    /// wider, or the points farther apart, than any circuit's
    /// ([`MAX_PLAUSIBLE_WIDTH`](crate::MAX_PLAUSIBLE_WIDTH),
    /// [`MAX_PLAUSIBLE_SPACING`](crate::MAX_PLAUSIBLE_SPACING)), as
    /// millimetres or centimetres read as metres give.
    Scale {
        /// The first point.
        first: At,
        /// The median width of the road (m), when above the plausible one.
        width: Option<f64>,
        /// The median distance between consecutive points (m), when above
        /// the plausible one.
        spacing: Option<f64>,
    },
}

impl TrackWarning {
    /// The place it comes from.
    pub fn at(&self) -> Option<At> {
        match self {
            TrackWarning::Strays { first, .. } | TrackWarning::Scale { first, .. } => Some(*first),
        }
    }

    /// A second place it involves, with what it is.
    pub fn related(&self) -> Option<(At, &'static str)> {
        match self {
            TrackWarning::Strays { second, .. } => Some((*second, "the next point")),
            TrackWarning::Scale { .. } => None,
        }
    }

    /// The message without the place.
    pub fn message(&self) -> String {
        match self {
            TrackWarning::Strays {
                second,
                distance,
                expected,
                chord,
                neighbour,
                others,
                ..
            } => {
                let spacing = match neighbour {
                    Some(k) if k / chord > 2.0 || chord / k > 2.0 => format!(
                        ": the points are {} m apart here and {} m next to it, and a spline through unevenly spaced points rings",
                        fixed(*chord),
                        fixed(*k)
                    ),
                    _ => format!(" ({} m apart)", fixed(*chord)),
                };
                let more = match others {
                    0 => String::new(),
                    1 => " (and 1 more stretch)".into(),
                    k => format!(" (and {k} more stretches)"),
                };
                format!(
                    "the smoothed centre line strays {} m from the straight line between this point and the point of {second}, where the curvature of the points accounts for {} m{spacing}{more}; resample the centre line evenly and densely enough for its turns (e.g. every 5 m, as the TUM racetrack-database does)",
                    fixed(*distance),
                    fixed(*expected)
                )
            }
            TrackWarning::Scale { width, spacing, .. } => {
                let what = match (width, spacing) {
                    (Some(w), Some(h)) => format!(
                        "the road is {} m wide and its points {} m apart (medians)",
                        fixed(*w),
                        fixed(*h)
                    ),
                    (Some(w), None) => format!("the road is {} m wide (median)", fixed(*w)),
                    (None, Some(h)) => format!("the points are {} m apart (median)", fixed(*h)),
                    (None, None) => "the file's sizes are implausible".into(),
                };
                format!(
                    "{what}, more than any circuit's (roads of at most {:.0} m, points at most {:.0} m apart): the file's values are read as metres; are they millimetres or centimetres?",
                    crate::MAX_PLAUSIBLE_WIDTH,
                    crate::MAX_PLAUSIBLE_SPACING
                )
            }
        }
    }
}

impl fmt::Display for TrackWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.at() {
            Some(at) => write!(f, "{at}: {}", self.message()),
            None => write!(f, "{}", self.message()),
        }
    }
}
