//! The smoothed centre line through points: a circle of known radius given
//! as points (closed and open), exact derivatives, C2 across the periodic
//! seam, periodicity, the JSON form.

use std::f64::consts::{PI, TAU};

use vdm_track::{PointsDef, Track, TrackPoint};

const R: f64 = 50.0;

/// `n` points on the circle of radius `R` about the origin, counter-clockwise
/// from angle 0 through `sweep` (the last at `sweep (n - 1)/n` for a full turn).
fn circle(n: usize, sweep: f64, closed: bool) -> Vec<TrackPoint> {
    let steps = if closed { n } else { n - 1 };
    (0..n)
        .map(|i| {
            let a = sweep * i as f64 / steps as f64;
            TrackPoint {
                x: R * a.cos(),
                y: R * a.sin(),
                right: 4.0 + 0.5 * (2.0 * a).sin(),
                left: 5.0,
            }
        })
        .collect()
}

fn track(points: Vec<TrackPoint>, closed: bool, smoothing: f64) -> Track {
    Track::from_points(PointsDef {
        points,
        closed,
        smoothing,
        margin: 0.5,
        crossings: 0,
        lines: Vec::new(),
    })
    .inspect(|t| {
        // Evenly spaced points: the curve keeps to their polyline.
        assert_eq!(t.warnings(), []);
    })
    .unwrap()
}

#[test]
fn closed_circle_length_and_curvature() {
    let t = track(circle(64, TAU, true), true, 0.01);
    let l = t.length();
    assert!((l / (TAU * R) - 1.0).abs() < 1e-3, "length {l}");
    assert!(t.closed());
    assert!((t.total_turning() - TAU).abs() < 1e-12);
    assert!((t.rms_deviation() - 0.01).abs() < 1e-6);
    let (k0, k1) = t.curvature_range();
    assert!((k0 - 1.0 / R).abs() < 1e-3 && (k1 - 1.0 / R).abs() < 1e-3);
    for k in 0..1000 {
        let s = l * k as f64 / 1000.0;
        let f = t.frame(s);
        assert!((f.kappa - 1.0 / R).abs() < 1e-3, "s = {s}: {}", f.kappa);
        assert!((f.dp[0].hypot(f.dp[1]) - 1.0).abs() < 1e-12);
        // On the circle, radius R - 0.01 or so, and the heading is the angle + pi/2.
        let r = f.p[0].hypot(f.p[1]);
        assert!((r - R).abs() < 0.05, "radius {r}");
        let angle = f.p[1].atan2(f.p[0]);
        let d = (f.psi - angle - PI / 2.0).rem_euclid(TAU);
        assert!(d.min(TAU - d) < 1e-3, "s = {s}");
    }
    // Interpolation (no smoothing) passes through the points.
    let t0 = track(circle(64, TAU, true), true, 0.0);
    assert!(t0.rms_deviation() == 0.0);
    assert!((t0.position(0.0)[0] - R).abs() < 1e-9);
    assert!((t0.length() / (TAU * R) - 1.0).abs() < 1e-5);
}

#[test]
fn open_arc_has_the_circle_inside_and_straight_ends() {
    // A half circle as an open piece: natural ends, so the curvature
    // relaxes to 0 at the two ends and matches 1/R a few points inside.
    let pts = circle(33, PI, false);
    let t = track(pts, false, 0.0);
    let l = t.length();
    assert!(!t.closed());
    assert!((l / (PI * R) - 1.0).abs() < 1e-3, "length {l}");
    let h = PI * R / 32.0;
    for k in 0..=200 {
        let s = l * k as f64 / 200.0;
        let f = t.frame(s);
        if s > 4.0 * h && s < l - 4.0 * h {
            assert!((f.kappa - 1.0 / R).abs() < 1e-3, "s = {s}: {}", f.kappa);
        }
    }
    assert!(t.frame(0.0).kappa.abs() < 1e-9);
    // Beyond the ends: straight along the end tangents.
    let f0 = t.frame(0.0);
    let f = t.frame(-10.0);
    assert!((f.p[0] - (f0.p[0] - 10.0 * f0.dp[0])).abs() < 1e-12);
    assert_eq!(f.kappa, 0.0);
    let fe = t.frame(l);
    let f = t.frame(l + 5.0);
    assert!((f.p[1] - (fe.p[1] + 5.0 * fe.dp[1])).abs() < 1e-12);
    // Natural ends: the end heading is off by a few hundredths of a radian.
    assert!((fe.psi - 3.0 * PI / 2.0).abs() < 5e-2, "{}", fe.psi);
}

/// Central differences of the frame match its derivatives.
#[test]
fn derivatives_are_exact() {
    let t = track(circle(40, TAU, true), true, 0.2);
    let e = 1e-5;
    for k in 0..50 {
        let s = t.length() * (k as f64 + 0.37) / 50.0;
        let f = t.frame(s);
        let (a, b) = (t.frame(s + e), t.frame(s - e));
        let fd = |x: f64, y: f64| (x - y) / (2.0 * e);
        for i in 0..2 {
            assert!((fd(a.p[i], b.p[i]) - f.dp[i]).abs() < 1e-8);
            assert!((fd(a.dp[i], b.dp[i]) - f.ddp[i]).abs() < 1e-8);
            assert!((fd(a.n[i], b.n[i]) - f.dn[i]).abs() < 1e-8);
            assert!((fd(a.dn[i], b.dn[i]) - f.ddn[i]).abs() < 1e-7);
        }
        assert!((fd(a.psi, b.psi) - f.kappa).abs() < 1e-8);
        let (wa, wb) = (t.half_widths(s + e), t.half_widths(s - e));
        let slope = t.half_width_slopes(s);
        assert!((fd(wa.1, wb.1) - slope.1).abs() < 1e-7);
        assert!(slope.0.abs() < 1e-12);
    }
}

#[test]
fn c2_across_the_periodic_seam() {
    // An irregular closed curve (an ellipse with uneven spacing).
    let n = 50;
    let pts: Vec<TrackPoint> = (0..n)
        .map(|i| {
            let a = TAU * (i as f64 + 0.3 * (i as f64 * 1.7).sin()) / n as f64;
            TrackPoint {
                x: 80.0 * a.cos(),
                y: 45.0 * a.sin(),
                right: 6.0,
                left: 6.0,
            }
        })
        .collect();
    let t = track(pts, true, 0.1);
    let l = t.length();
    for d in [1e-3, 1e-5, 1e-7] {
        let (a, b) = (t.frame(l - d), t.frame(d));
        for i in 0..2 {
            assert!((a.p[i] - b.p[i]).abs() < 3.0 * d);
            assert!((a.dp[i] - b.dp[i]).abs() < 3.0 * d * 0.1);
            assert!((a.ddp[i] - b.ddp[i]).abs() < 1e3 * d * 0.1, "{d}");
        }
        assert!((b.psi + TAU - a.psi).abs() < 1e-2 * d.sqrt());
    }
    // Exactly periodic: s and s - L and s + 2L give the same point.
    for s in [0.0, 1.0, l / 3.0, l - 1e-9] {
        let f = t.frame(s);
        for g in [t.frame(s - l), t.frame(s + 2.0 * l)] {
            assert!((f.p[0] - g.p[0]).abs() < 1e-9 && (f.kappa - g.kappa).abs() < 1e-9);
        }
        assert!((t.frame(s + l).psi - f.psi - TAU).abs() < 1e-9);
    }
    // Curvature continuous at the seam and at every knot (spot check).
    let (a, b) = (t.frame(l - 1e-9), t.frame(1e-9));
    assert!((a.kappa - b.kappa).abs() < 1e-6);
}

#[test]
fn widths_and_offset_bounds() {
    let t = track(circle(64, TAU, true), true, 0.0);
    let (l, r) = t.half_widths(0.0);
    assert!((l - 5.0).abs() < 1e-12 && (r - 4.0).abs() < 1e-12);
    assert_eq!(t.offset_bounds(0.0), (-(r - 0.5), l - 0.5));
    let (w0, w1) = t.width_range();
    assert!(
        (w0 - 8.5).abs() < 1e-2 && (w1 - 9.5).abs() < 1e-2,
        "{w0} {w1}"
    );
    let (lo, hi) = t.w_bounds();
    assert!(
        (lo + 3.0).abs() < 1e-2 && (hi - 4.5).abs() < 1e-12,
        "{lo} {hi}"
    );
    assert!(t.breakpoints().is_empty());
    // The summary description.
    assert!(t.def().pieces.is_empty());
    assert!((t.def().start[0] - R).abs() < 1e-9);
    assert!((t.def().heading - PI / 2.0).abs() < 1e-6);
}

#[test]
fn closing_repeat_is_dropped_and_json_rebuilds_identically() {
    let mut pts = circle(64, TAU, true);
    let t = track(pts.clone(), true, 0.05);
    pts.push(pts[0]);
    let t2 = track(pts, true, 0.05);
    assert_eq!(t.length(), t2.length());
    assert_eq!(t.frame(17.0), t2.frame(17.0));
    let text = serde_json::to_string(&t2).unwrap();
    assert!(text.starts_with("{\"points\":[["), "{}", &text[..40]);
    let back: Track = serde_json::from_str(&text).unwrap();
    assert_eq!(back, t2);
    // Pieces keep their form.
    let seg = Track::new(vdm_track::TrackDef {
        start: [0.0, 0.0],
        heading: 0.0,
        pieces: vec![vdm_track::Piece::Straight { length: 10.0 }],
        width: 4.0,
        margin: 0.0,
    })
    .unwrap();
    let text = serde_json::to_string(&seg).unwrap();
    assert_eq!(
        text,
        r#"{"start":[0.0,0.0],"heading":0.0,"pieces":[{"straight":{"length":10.0}}],"width":4.0,"margin":0.0}"#
    );
    assert_eq!(serde_json::from_str::<Track>(&text).unwrap(), seg);
}
