//! Track geometry on the corner90 centre line of PROBLEMS.md: straight 50 m
//! from (0, 0) heading +Y, left arc of radius 20 m through 90 degrees,
//! straight 50 m; L = 100 + 10 pi; and its JSON form.

use std::f64::consts::{FRAC_PI_2, PI};

use vdm_runtime::track::{Piece, Track, TrackDef};

fn corner90() -> Track {
    Track::new(TrackDef {
        start: [0.0, 0.0],
        heading: FRAC_PI_2,
        pieces: vec![
            Piece::Straight { length: 50.0 },
            Piece::Arc {
                radius: 20.0,
                angle: FRAC_PI_2,
            },
            Piece::Straight { length: 50.0 },
        ],
        width: 10.0,
        margin: 0.75,
    })
    .unwrap()
}

fn close(a: [f64; 2], b: [f64; 2]) -> bool {
    (a[0] - b[0]).abs() < 1e-10 && (a[1] - b[1]).abs() < 1e-10
}

/// The centre line of PROBLEMS.md section 3, written out piece by piece.
fn reference(s: f64) -> ([f64; 2], f64) {
    let arc_end = 50.0 + 10.0 * PI;
    if s <= 50.0 {
        ([0.0, s], FRAC_PI_2)
    } else if s <= arc_end {
        let th = (s - 50.0) / 20.0;
        (
            [-20.0 + 20.0 * th.cos(), 50.0 + 20.0 * th.sin()],
            FRAC_PI_2 + th,
        )
    } else {
        ([-20.0 - (s - arc_end), 70.0], PI)
    }
}

#[test]
fn corner90_length_positions_headings_normals() {
    let t = corner90();
    assert!((t.length() - (100.0 + 10.0 * PI)).abs() < 1e-12);
    assert!((t.length() - 131.416).abs() < 1e-3);
    assert_eq!(t.w_bounds(), (-4.25, 4.25));
    for k in 0..=300 {
        let s = -20.0 + k as f64 * (t.length() + 40.0) / 300.0;
        let f = t.frame(s);
        let (p, psi) = if s < 0.0 {
            ([0.0, s], FRAC_PI_2)
        } else if s > t.length() {
            ([-70.0 - (s - t.length()), 70.0], PI)
        } else {
            reference(s)
        };
        assert!(close(f.p, p), "s = {s}: {:?} vs {p:?}", f.p);
        assert!((f.psi - psi).abs() < 1e-12, "s = {s}");
        assert!(close(f.n, [-psi.sin(), psi.cos()]), "s = {s}");
        assert!(close(f.dp, [psi.cos(), psi.sin()]), "s = {s}");
        assert_eq!(t.position(s), f.p);
        assert_eq!(t.normal(s), f.n);
        assert_eq!(t.heading(s), f.psi);
    }
    // Exact points: end of the first straight, arc middle, end.
    assert!(close(t.position(50.0), [0.0, 50.0]));
    let mid = t.position(50.0 + 5.0 * PI);
    let r = 20.0 * (PI / 4.0).cos();
    assert!(close(mid, [-20.0 + r, 50.0 + r]));
    assert!(close(t.position(t.length()), [-70.0, 70.0]));
    // The outer edge at the start: w = -4.25 gives X = 4.25, Y = 0.
    let f = t.frame(0.0);
    assert!(close(
        [f.p[0] - 4.25 * f.n[0], f.p[1] - 4.25 * f.n[1]],
        [4.25, 0.0]
    ));
}

#[test]
fn derivatives_of_the_frame_are_consistent() {
    let t = corner90();
    for &s in &[10.0, 60.0, 70.0, 120.0] {
        let f = t.frame(s);
        let e = 1e-5;
        let (a, b) = (t.frame(s + e), t.frame(s - e));
        for i in 0..2 {
            assert!(((a.p[i] - b.p[i]) / (2.0 * e) - f.dp[i]).abs() < 1e-8);
            assert!(((a.dp[i] - b.dp[i]) / (2.0 * e) - f.ddp[i]).abs() < 1e-8);
            assert!(((a.n[i] - b.n[i]) / (2.0 * e) - f.dn[i]).abs() < 1e-8);
            assert!(((a.dn[i] - b.dn[i]) / (2.0 * e) - f.ddn[i]).abs() < 1e-8);
        }
        let on_arc = s > 50.0 && s < 50.0 + 10.0 * PI;
        assert_eq!(f.kappa, if on_arc { 1.0 / 20.0 } else { 0.0 });
    }
}

#[test]
fn json_round_trip_and_invalid_track() {
    let t = corner90();
    let text = serde_json::to_string(&t).unwrap();
    let back: Track = serde_json::from_str(&text).unwrap();
    assert_eq!(back, t);
    let bad = text.replace("\"width\":10.0", "\"width\":1.0");
    assert!(serde_json::from_str::<Track>(&bad).is_err());
    let right = Track::new(TrackDef {
        start: [1.0, 2.0],
        heading: 0.0,
        pieces: vec![Piece::Arc {
            radius: 10.0,
            angle: -FRAC_PI_2,
        }],
        width: 4.0,
        margin: 0.0,
    })
    .unwrap();
    assert!(close(right.position(right.length()), [11.0, -8.0]));
    assert!((right.heading(right.length()) + FRAC_PI_2).abs() < 1e-12);
}
