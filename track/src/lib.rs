//! Track centre lines of vdm and the geometry the track path constraint of
//! the collocation needs. Pure geometry: nothing of models or solvers.
//!
//! A [`Track`] is built either
//!
//! - from a [`TrackDef`] ([`Track::new`]): a start point, a start heading and
//!   a sequence of [`Piece`]s (straights of a given length, arcs of a given
//!   radius through a signed angle, left turns positive), plus the width and
//!   the margin the centre of gravity keeps from each edge. Before the start
//!   and after the end the centre line is continued straight;
//! - or from points ([`Track::from_points`], [`Track::from_csv`]): a
//!   [`PointsDef`] of surveyed centre-line points with the distances to the
//!   right and left edges, as the TUM racetrack-database gives them
//!   ([`csv`]), for a closed circuit or an open piece.
//!
//! [`Track::frame`] gives the point `p_s(s)`, the unit tangent, the left unit
//! normal `n(s)`, the heading `psi_s(s)` and their first and second
//! derivatives with respect to the arc length `s`, which the path constraint
//! `(X, Y) - p_s(s) - w n(s) = 0` differentiates exactly; the heading is
//! continuous (unwrapped), the curvature `kappa = d psi_s/ds`.
//!
//! # The curve through points
//!
//! The centre line through points is a C2 cubic **smoothing spline**:
//! `x(σ)` and `y(σ)` over the chord-length parameter σ, periodic for a
//! closed circuit, natural (zero curvature at the ends) for an open piece,
//! minimising `sum_i |p_i - P(σ_i)|^2 + alpha * integral |P''(σ)|^2 dσ`.
//! The weight `alpha` is chosen so that
//!
//! > the root-mean-square distance between the given points `p_i` and the
//! > curve's points `P(σ_i)` equals the **smoothing tolerance**
//! > ([`PointsDef::smoothing`], metres, default [`DEFAULT_SMOOTHING`] = 0.1 m;
//! > 0 interpolates the points)
//!
//! (Reinsch's criterion). The banded systems (pentadiagonal, cyclic for a
//! closed circuit) are solved in O(n) by a band Cholesky factorisation, with
//! the last unknowns as a border for the corners of the cyclic case. The curve is then parametrised by its true arc
//! length: `S(σ)` is integrated per spline piece by 8-point Gauss-Legendre
//! quadrature, and every evaluation at `s` inverts it by Newton's method, so
//! `s` is the arc length and the tangent unit to rounding. The half-widths
//! (left and right) are **cubic interpolating splines in `s`** (periodic or
//! natural) through the points' widths at their arc lengths.
//!
//! A closed circuit does not repeat its first point; if the last point
//! equals the first (closer than [`REPEAT_DISTANCE`]) it is dropped
//! silently. [`Track::frame`] of a closed circuit is periodic in `s` (the
//! heading gains [`Track::total_turning`], `±2π`, per lap; its sign tells the
//! direction); an open piece is continued straight beyond its ends.
//!
//! Checked, each a [`TrackError`] naming the point's line when the points
//! came from a file: rows of four finite numbers with positive widths
//! ([`csv`]), no repeated consecutive point (also last to first when
//! closed), at least [`MIN_POINTS`] points, no cusp in the smoothed curve,
//! some road left by the margin everywhere (`2 margin < left + right`), the
//! usable road inside every turn narrower than the turn's radius, and no
//! self-crossing of the smoothed centre line (sampled 8 times per piece,
//! tested on grids by segment length); those errors of the curve on points
//! spanning less than [`MIN_PLAUSIBLE_SPAN`] ask whether the file is in
//! degrees or kilometres ([`TrackError::TooSmall`]). Not errors but
//! [`TrackWarning`]s ([`Track::warnings`]): a road or a spacing of the
//! points wider than any circuit's (a file in millimetres), and a curve
//! that strays from the straight line between two consecutive points by
//! far more than the points' curvature and the smoothing explain (the
//! ringing of a spline through unevenly spaced points).
#![warn(missing_docs)]

mod banded;
mod centerline;
pub mod csv;
mod error;
mod mesh;
mod segments;
mod spline;
mod track;
mod validate;

pub use centerline::{
    PointsDef, DEFAULT_SMOOTHING, MAX_PLAUSIBLE_SPACING, MAX_PLAUSIBLE_WIDTH, MIN_PLAUSIBLE_SPAN,
    MIN_POINTS, REPEAT_DISTANCE,
};
pub use csv::{parse_csv, parse_csv_with, CsvPoints, TrackPoint};
pub use error::{At, TrackError, TrackWarning};
pub use mesh::DEFAULT_TURNING_LENGTH;
pub use segments::{Piece, TrackDef};
pub use track::{Track, TrackDifference};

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
