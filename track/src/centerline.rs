//! A smooth centre line through surveyed points, parametrised by its true
//! arc length, with the road's half-widths along it.
//!
//! Construction from a [`PointsDef`]:
//!
//! 1. The points are checked (finite, positive widths, no repeated
//!    consecutive point, at least [`MIN_POINTS`]). For a closed track a last
//!    point equal to the first is dropped.
//! 2. `x(σ)` and `y(σ)` are fitted as cubic smoothing splines over the
//!    chord-length parameter σ (periodic for a closed track, natural for an
//!    open one), sharing one smoothing weight chosen so that the RMS
//!    distance between each point and the curve's point at the same σ is
//!    the smoothing tolerance ([`crate::spline::smooth`]). The curve is C2.
//! 3. The arc length `S(σ)` is integrated piece by piece with 8-point
//!    Gauss-Legendre quadrature (exact to rounding for these smooth
//!    integrands); `s` is then the true arc length: every evaluation at `s`
//!    inverts `S` by Newton's method within its piece, so the tangent is unit
//!    to rounding, and all derivatives with respect to `s` are exact
//!    (chain rule through `σ(s)`).
//! 4. The half-widths at each point's arc length are interpolated by cubic
//!    splines in `s` (periodic or natural), so they are C2 too.
//! 5. The curve is checked at 8 samples per piece: no cusp, road left by
//!    the margin, no fold of the offset coordinates inside a turn, and the
//!    sampled polyline does not cross itself.
//! 6. The curve is compared with the chords between consecutive points
//!    (16 samples per piece): the worst stretch that strays too far is
//!    kept as a [`TrackWarning`] (it changes nothing of the curve).

use serde::{Deserialize, Serialize};

use crate::csv::TrackPoint;
use crate::error::{At, TrackError, TrackWarning};
use crate::spline::{self, Cubic};
use crate::validate;
use crate::Frame;

/// Default smoothing tolerance (m): the RMS distance between the given
/// points and the smoothed centre line's points at the same parameter.
pub const DEFAULT_SMOOTHING: f64 = 0.1;

/// Fewest points a centre line through points needs.
pub const MIN_POINTS: usize = 4;

/// Two consecutive points closer than this (m) are the same point.
pub const REPEAT_DISTANCE: f64 = 1e-6;

/// Samples per spline piece for the checks and the ranges.
const SAMPLES: usize = 8;

/// Samples per spline piece for the distance from the chord.
const STRAY_SAMPLES: usize = 16;

/// How many times the sagitta `h^2 kappa / 8` of a chord of length `h`
/// through points of curvature `kappa` the curve may stray from the chord.
const STRAY_FACTOR: f64 = 2.0;

/// The least excess (m) over the allowed distance that is reported.
const STRAY_SLACK: f64 = 0.1;

/// The description of a track through points: what a CSV file gives plus the
/// options, enough to rebuild the track identically (this is its serialized form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointsDef {
    /// The points, in order of travel.
    pub points: Vec<TrackPoint>,
    /// A closed circuit (the last point joins the first) or an open piece.
    pub closed: bool,
    /// Smoothing tolerance (m): the RMS distance between the points and the
    /// smoothed curve at the same parameter; 0 interpolates. Default
    /// [`DEFAULT_SMOOTHING`].
    pub smoothing: f64,
    /// Distance the centre of gravity keeps from each edge (m).
    pub margin: f64,
    /// How many times the smoothed centre line crosses itself: 0 for a
    /// circuit in the plane, 1 for one with a bridge (Suzuka). Any other
    /// count of crossings is an error.
    #[serde(default)]
    pub crossings: usize,
    /// The 1-based line of each point in its file, for messages (empty if
    /// the points did not come from a file).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub lines: Vec<usize>,
}

/// 8-point Gauss-Legendre nodes and weights on [-1, 1].
const GL: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_26),
];

/// The smoothed centre line with its widths.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Curve {
    /// What it was built from (as given).
    pub def: PointsDef,
    /// Knots in σ (pieces + 1).
    sigma: Vec<f64>,
    /// `x(σ)`, `y(σ)`.
    x: Cubic,
    y: Cubic,
    /// Arc length at each knot.
    s: Vec<f64>,
    /// Unwrapped heading at each knot.
    psi: Vec<f64>,
    /// Half-widths as splines in `s` on the same pieces.
    left: Cubic,
    right: Cubic,
    /// Line of the point at the start of each piece.
    lines: Vec<Option<usize>>,
    /// Heading change over the whole curve (a multiple of 2π when closed).
    pub turning: f64,
    /// RMS distance of the smoothed points from the given ones (m).
    pub rms: f64,
    /// Ranges over the samples.
    pub kappa_range: (f64, f64),
    pub width_range: (f64, f64),
    /// Constant offset bounds valid everywhere (the narrowest).
    pub w_bounds: (f64, f64),
    /// The worst stretch where the curve strays from the points' polyline.
    pub stray: Option<TrackWarning>,
    /// Sizes that look like another unit than metres.
    pub scale: Option<TrackWarning>,
}

/// The widest road a track file is taken to mean in metres (m): circuits'
/// roads are 8-25 m wide, an airfield's autocross course some tens; a
/// file's median above it gets [`TrackWarning::Scale`].
pub const MAX_PLAUSIBLE_WIDTH: f64 = 100.0;

/// The largest median spacing of a track file's points taken to mean
/// metres (m): surveyed circuits are sampled every 1-10 m, and a centre
/// line sampled more sparsely than this cannot follow a circuit's bends.
pub const MAX_PLAUSIBLE_SPACING: f64 = 100.0;

/// The shortest centre line a track file is taken to mean in metres (m):
/// an FSAE skidpad's circle of 9 m radius is 57 m round. A curve that fails
/// on points spanning less gets the hint of [`TrackError::TooSmall`].
pub const MIN_PLAUSIBLE_SPAN: f64 = 20.0;

/// The length of the polyline through `pts` (closed: back to the first).
pub(crate) fn polyline_length(pts: &[TrackPoint], closed: bool) -> f64 {
    let d = |a: &TrackPoint, b: &TrackPoint| (a.x - b.x).hypot(a.y - b.y);
    let open: f64 = pts.windows(2).map(|w| d(&w[0], &w[1])).sum();
    match (closed, pts.first(), pts.last()) {
        (true, Some(a), Some(b)) => open + d(b, a),
        _ => open,
    }
}

/// The median of `v` (not empty).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_unstable_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 0 {
        0.5 * (v[m - 1] + v[m])
    } else {
        v[m]
    }
}

/// [`TrackWarning::Scale`] when the median width of the road or the median
/// spacing of the points (from their cumulative distances `sigma`) is above
/// what a circuit has; `line`: the first point's.
fn scale(pts: &[TrackPoint], sigma: &[f64], line: Option<usize>) -> Option<TrackWarning> {
    let width = median(pts.iter().map(|p| p.left + p.right).collect());
    let spacing = median(sigma.windows(2).map(|w| w[1] - w[0]).collect());
    let width = (width > crate::MAX_PLAUSIBLE_WIDTH).then_some(width);
    let spacing = (spacing > crate::MAX_PLAUSIBLE_SPACING).then_some(spacing);
    (width.is_some() || spacing.is_some()).then(|| TrackWarning::Scale {
        first: At::point(0, line),
        width,
        spacing,
    })
}

/// Value and derivatives of x and y on piece `i` at local `u`.
fn xy(c: &Curve, i: usize, u: f64) -> ([f64; 4], [f64; 4]) {
    (c.x.eval(i, u), c.y.eval(i, u))
}

impl Curve {
    /// Builds and checks the curve.
    pub fn new(def: PointsDef) -> Result<Curve, TrackError> {
        if !(def.smoothing.is_finite() && def.smoothing >= 0.0) {
            return Err(TrackError::BadSmoothing {
                value: def.smoothing,
            });
        }
        if !(def.margin.is_finite() && def.margin >= 0.0) {
            return Err(TrackError::BadMargin { value: def.margin });
        }
        let line = |i: usize| def.lines.get(i).copied();
        for (i, p) in def.points.iter().enumerate() {
            p.check(i, line(i), None)?;
        }
        let mut pts: Vec<TrackPoint> = def.points.clone();
        let dist = |a: &TrackPoint, b: &TrackPoint| (a.x - b.x).hypot(a.y - b.y);
        if def.closed && pts.len() > 1 && dist(&pts[0], &pts[pts.len() - 1]) <= REPEAT_DISTANCE {
            pts.pop();
        }
        let n = pts.len();
        if n < MIN_POINTS {
            return Err(TrackError::TooFewPoints {
                found: n,
                minimum: MIN_POINTS,
            });
        }
        let pieces = if def.closed { n } else { n - 1 };
        let mut sigma = Vec::with_capacity(pieces + 1);
        sigma.push(0.0);
        for j in 0..pieces {
            let (a, b) = (&pts[j], &pts[(j + 1) % n]);
            let d = dist(a, b);
            if d <= REPEAT_DISTANCE {
                let k = (j + 1) % n;
                return Err(TrackError::RepeatedPoint {
                    at: At::point(k, line(k)),
                    previous: At::point(j, line(j)),
                });
            }
            sigma.push(sigma[j] + d);
        }
        let xs: Vec<f64> = pts.iter().map(|p| p.x).collect();
        let ys: Vec<f64> = pts.iter().map(|p| p.y).collect();
        let sm = spline::smooth(&sigma, &[&xs, &ys], def.closed, def.smoothing)
            .map_err(|message| TrackError::Degenerate { message })?;
        let mut splines = sm.splines.into_iter();
        let (Some(x), Some(y)) = (splines.next(), splines.next()) else {
            return Err(TrackError::Degenerate {
                message: "the smoothing produced no curve".into(),
            });
        };
        let lines: Vec<Option<usize>> = (0..n).map(line).collect();
        let scale = scale(&pts, &sigma, lines[0]);
        let mut c = Curve {
            def,
            sigma,
            x,
            y,
            s: Vec::new(),
            psi: Vec::new(),
            left: Cubic { coef: Vec::new() },
            right: Cubic { coef: Vec::new() },
            lines,
            turning: 0.0,
            rms: sm.rms,
            kappa_range: (0.0, 0.0),
            width_range: (0.0, 0.0),
            w_bounds: (0.0, 0.0),
            stray: None,
            scale,
        };
        // Speed (no cusp), arc length and unwrapped heading at the knots.
        let mut s = vec![0.0];
        let mut psi = vec![heading_of(&c, 0, 0.0)];
        for i in 0..pieces {
            let h = c.h(i);
            let mut ps = psi[i];
            for j in 1..=SAMPLES {
                let u = h * j as f64 / SAMPLES as f64;
                if c.speed(i, u) < 1e-3 || c.speed(i, u - h / SAMPLES as f64 / 2.0) < 1e-3 {
                    return Err(TrackError::Cusp {
                        at: At::point(i, c.lines[i]),
                    });
                }
                ps = unwrap_near(heading_of(&c, i, u), ps);
            }
            psi.push(ps);
            s.push(s[i] + c.arc(i, h));
        }
        if c.def.closed {
            let turns = ((psi[pieces] - psi[0]) / std::f64::consts::TAU).round();
            c.turning = turns * std::f64::consts::TAU;
            psi[pieces] = psi[0] + c.turning;
        } else {
            c.turning = psi[pieces] - psi[0];
        }
        c.s = s;
        c.psi = psi;
        let lv: Vec<f64> = pts.iter().map(|p| p.left).collect();
        let rv: Vec<f64> = pts.iter().map(|p| p.right).collect();
        c.left = spline::interpolate(&c.s, &lv, c.def.closed)
            .map_err(|message| TrackError::Degenerate { message })?;
        c.right = spline::interpolate(&c.s, &rv, c.def.closed)
            .map_err(|message| TrackError::Degenerate { message })?;
        c.check_samples()?;
        c.stray = c.strays(&pts);
        Ok(c)
    }

    /// The worst stretch between consecutive points where the curve strays
    /// from the chord joining them by more than it should (see
    /// [`TrackWarning::Strays`]): the largest distance of the curve on piece
    /// `i` (sampled 16 times) from the chord `p_i p_{i+1}` of length `h`
    /// against [`STRAY_FACTOR`] `h^2 kappa / 8`, `kappa` the larger
    /// curvature of the circles through the chord's end points and their
    /// other neighbours (a chord's sagitta in an arc of that curvature:
    /// what a curve that does not ring departs from its chord), plus the
    /// larger distance of the two points from the curve at their parameter
    /// (the smoothing's doing), plus [`STRAY_SLACK`]. Surveyed circuits
    /// sampled evenly stay within the first two terms (at most 1.03 times
    /// them on the four of `models/tracks`); a stadium sampled every metre
    /// in its turns and every 30 m or more on its straights does not.
    /// Nothing of the curve depends on it.
    fn strays(&self, pts: &[TrackPoint]) -> Option<TrackWarning> {
        let n = pts.len();
        let pieces = self.pieces();
        let closed = self.def.closed;
        let p = |j: usize| [pts[j].x, pts[j].y];
        let menger = |j: usize| -> f64 {
            if !closed && (j == 0 || j + 1 == n) {
                return 0.0;
            }
            let (a, b, c) = (p((j + n - 1) % n), p(j), p((j + 1) % n));
            let d = |u: [f64; 2], v: [f64; 2]| (v[0] - u[0]).hypot(v[1] - u[1]);
            let cr = (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]);
            let den = d(a, b) * d(b, c) * d(a, c);
            if den > 0.0 {
                2.0 * cr.abs() / den
            } else {
                f64::INFINITY
            }
        };
        let kappa: Vec<f64> = (0..n).map(menger).collect();
        // Distance of each point from the curve's point at its parameter.
        let offset: Vec<f64> = (0..n)
            .map(|j| {
                let (i, u) = if j < pieces {
                    (j, 0.0)
                } else {
                    (j - 1, self.h(j - 1))
                };
                let (x, y) = xy(self, i, u);
                (x[0] - pts[j].x).hypot(y[0] - pts[j].y)
            })
            .collect();
        let mut worst: Option<(f64, usize, f64, f64)> = None;
        let mut count = 0;
        for i in 0..pieces {
            let h = self.h(i);
            let (j0, j1) = (i, (i + 1) % n);
            let k = kappa[j0].max(kappa[j1]);
            let expected = STRAY_FACTOR * h * h / 8.0 * k + offset[j0].max(offset[j1]);
            let (a, b) = (p(j0), p(j1));
            let mut dist = 0.0f64;
            for m in 1..STRAY_SAMPLES {
                let (x, y) = xy(self, i, h * m as f64 / STRAY_SAMPLES as f64);
                dist = dist.max(segment_distance([x[0], y[0]], a, b));
            }
            if dist > expected + STRAY_SLACK {
                count += 1;
                if worst.is_none_or(|w| dist - expected > w.0) {
                    worst = Some((dist - expected, i, dist, expected));
                }
            }
        }
        let (_, i, distance, expected) = worst?;
        let (j0, j1) = (i, (i + 1) % n);
        let h = self.h(i);
        // The neighbouring spacing least like this one.
        let neighbour = [i.checked_sub(1).or(closed.then(|| pieces - 1)), Some(i + 1)]
            .into_iter()
            .flatten()
            .filter(|&k| k < pieces && k != i)
            .map(|k| self.h(k))
            .max_by(|a, b| (a / h).ln().abs().total_cmp(&(b / h).ln().abs()));
        Some(TrackWarning::Strays {
            first: At::point(j0, self.lines[j0]),
            second: At::point(j1, self.lines[j1]),
            distance,
            expected,
            chord: h,
            neighbour,
            others: count - 1,
        })
    }

    /// Number of pieces.
    fn pieces(&self) -> usize {
        self.sigma.len() - 1
    }

    /// Parameter length of piece `i`.
    fn h(&self, i: usize) -> f64 {
        self.sigma[i + 1] - self.sigma[i]
    }

    /// `|dP/dσ|` on piece `i` at `u`.
    fn speed(&self, i: usize, u: f64) -> f64 {
        let (a, b) = xy(self, i, u);
        a[1].hypot(b[1])
    }

    /// Arc length of piece `i` from its start to local `u`.
    fn arc(&self, i: usize, u: f64) -> f64 {
        let half = 0.5 * u;
        GL.iter()
            .map(|(x, w)| w * self.speed(i, half * (x + 1.0)))
            .sum::<f64>()
            * half
    }

    /// Length of the centre line.
    pub fn length(&self) -> f64 {
        self.s[self.pieces()]
    }

    /// Heading at the start.
    pub fn start_heading(&self) -> f64 {
        self.psi[0]
    }

    /// The piece holding arc length `s` in `[0, L]`, and the local arc length.
    fn locate(&self, s: f64) -> (usize, f64) {
        let p = self.pieces();
        let i = self
            .s
            .partition_point(|v| *v <= s)
            .saturating_sub(1)
            .min(p - 1);
        (i, s - self.s[i])
    }

    /// Local parameter `u` on piece `i` whose arc length from the piece start is `d`.
    fn invert(&self, i: usize, d: f64) -> f64 {
        let h = self.h(i);
        let total = self.s[i + 1] - self.s[i];
        if d <= 0.0 {
            return 0.0;
        }
        if d >= total {
            return h;
        }
        let (mut a, mut b) = (0.0, h);
        let mut u = (d / total * h).clamp(0.0, h);
        for _ in 0..60 {
            let g = self.arc(i, u) - d;
            if g > 0.0 {
                b = u;
            } else {
                a = u;
            }
            let sp = self.speed(i, u);
            let mut next = u - g / sp;
            if !(sp > 0.0 && next >= a && next <= b) {
                next = 0.5 * (a + b);
            }
            let step = (next - u).abs();
            u = next;
            if step <= 1e-14 * h || g == 0.0 {
                break;
            }
        }
        u
    }

    /// Reduces `s` to one lap (closed) and the number of laps taken off.
    fn wrap(&self, s: f64) -> (f64, f64) {
        let l = self.length();
        if !s.is_finite() {
            return (0.0, 0.0);
        }
        if !self.def.closed {
            return (s, 0.0);
        }
        let k = (s / l).floor();
        let mut r = s - k * l;
        let mut k = k;
        if r >= l {
            r -= l;
            k += 1.0;
        }
        (r.max(0.0), k)
    }

    /// The frame at arc length `s` (periodic when closed, straight
    /// continuations beyond the ends when open).
    pub fn frame(&self, s: f64) -> Frame {
        let (sl, laps) = self.wrap(s);
        let l = self.length();
        if !self.def.closed && (sl < 0.0 || sl > l) {
            let end = if sl < 0.0 { 0.0 } else { l };
            let f = self.frame(end);
            let d = sl - end;
            let t = f.dp;
            return Frame {
                p: [f.p[0] + d * t[0], f.p[1] + d * t[1]],
                dp: t,
                ddp: [0.0; 2],
                n: f.n,
                dn: [0.0; 2],
                ddn: [0.0; 2],
                psi: f.psi,
                kappa: 0.0,
            };
        }
        let (i, d) = self.locate(sl);
        let u = self.invert(i, d);
        let (x, y) = xy(self, i, u);
        let v2 = x[1] * x[1] + y[1] * y[1];
        let v = v2.sqrt();
        let t = [x[1] / v, y[1] / v];
        let n = [-t[1], t[0]];
        let c2 = x[1] * y[2] - y[1] * x[2];
        let c3 = x[1] * y[3] - y[1] * x[3];
        let dot = x[1] * x[2] + y[1] * y[2];
        let kappa = c2 / (v2 * v);
        let dkappa = (c3 / (v2 * v) - 3.0 * c2 * dot / (v2 * v2 * v)) / v;
        let h = self.h(i);
        let reference = self.psi[i] + (self.psi[i + 1] - self.psi[i]) * u / h;
        let psi = unwrap_near(t[1].atan2(t[0]), reference) + laps * self.turning;
        Frame {
            p: [x[0], y[0]],
            dp: t,
            ddp: [kappa * n[0], kappa * n[1]],
            n,
            dn: [-kappa * t[0], -kappa * t[1]],
            ddn: [
                -dkappa * t[0] - kappa * kappa * n[0],
                -dkappa * t[1] - kappa * kappa * n[1],
            ],
            psi,
            kappa,
        }
    }

    /// Half-widths `(left, right)` and their derivatives in `s`
    /// (constant beyond the ends of an open curve).
    pub fn half_widths(&self, s: f64) -> ((f64, f64), (f64, f64)) {
        let (sl, _) = self.wrap(s);
        let l = self.length();
        let outside = !self.def.closed && (sl < 0.0 || sl > l);
        let (i, d) = self.locate(sl.clamp(0.0, l));
        let (a, b) = (self.left.eval(i, d), self.right.eval(i, d));
        if outside {
            ((a[0], b[0]), (0.0, 0.0))
        } else {
            ((a[0], b[0]), (a[1], b[1]))
        }
    }

    /// Samples the curve: ranges, and the checks of the road and of the shape.
    fn check_samples(&mut self) -> Result<(), TrackError> {
        let margin = self.def.margin;
        let mut kappa = (f64::INFINITY, f64::NEG_INFINITY);
        let mut width = (f64::INFINITY, f64::NEG_INFINITY);
        let mut w = (f64::NEG_INFINITY, f64::INFINITY);
        let mut poly = Vec::with_capacity(self.pieces() * SAMPLES + 1);
        let mut owner = Vec::with_capacity(poly.capacity());
        for i in 0..self.pieces() {
            let h = self.h(i);
            let last = if !self.def.closed && i + 1 == self.pieces() {
                SAMPLES
            } else {
                SAMPLES - 1
            };
            for j in 0..=last {
                let u = h * j as f64 / SAMPLES as f64;
                let d = if j == 0 { 0.0 } else { self.arc(i, u) };
                let (x, y) = xy(self, i, u);
                let v = x[1].hypot(y[1]);
                let k = (x[1] * y[2] - y[1] * x[2]) / (v * v * v);
                let (l, r) = (self.left.eval(i, d)[0], self.right.eval(i, d)[0]);
                let at = At::point(i, self.lines[i]);
                if l + r <= 2.0 * margin {
                    return Err(TrackError::NoRoad {
                        at,
                        width: l + r,
                        margin,
                    });
                }
                let inside = if k > 0.0 { l } else { r } - margin;
                if inside > 0.0 && inside * k.abs() >= 1.0 {
                    return Err(TrackError::Folds {
                        at,
                        radius: 1.0 / k.abs(),
                        half_width: inside,
                    });
                }
                kappa = (kappa.0.min(k), kappa.1.max(k));
                width = (width.0.min(l + r), width.1.max(l + r));
                w = (w.0.max(-(r - margin)), w.1.min(l - margin));
                poly.push([x[0], y[0]]);
                owner.push(i);
            }
        }
        let crossings = validate::crossings(&poly, self.def.closed);
        let declared = self.def.crossings;
        if let Some(&(a, b, point)) = crossings.first().filter(|_| crossings.len() > declared) {
            let (i, j) = (owner[a], owner[b]);
            return Err(TrackError::SelfCrossing {
                first: At::point(i, self.lines[i]),
                second: At::point(j, self.lines[j]),
                point,
                found: crossings.len(),
                declared,
            });
        }
        if crossings.len() < declared {
            return Err(TrackError::FewerCrossings {
                found: crossings.len(),
                declared,
            });
        }
        self.kappa_range = kappa;
        self.width_range = width;
        self.w_bounds = w;
        Ok(())
    }
}

/// The distance from `q` to the segment `ab`.
fn segment_distance(q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((q[0] - a[0]) * dx + (q[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (q[0] - a[0] - t * dx).hypot(q[1] - a[1] - t * dy)
}

/// The heading of the tangent on piece `i` at `u`, in (-π, π].
fn heading_of(c: &Curve, i: usize, u: f64) -> f64 {
    let (x, y) = xy(c, i, u);
    y[1].atan2(x[1])
}

/// `a` plus the multiple of 2π that brings it nearest to `reference`.
fn unwrap_near(a: f64, reference: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    a + tau * ((reference - a) / tau).round()
}
