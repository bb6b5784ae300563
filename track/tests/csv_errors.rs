//! Reading track files and every error of points and curves, with the line
//! (and column) each names.

use std::f64::consts::TAU;
use std::fmt::Write;

use vdm_track::{parse_csv, At, Track, TrackError};

/// A circle of radius `r` as file rows (with a header), `n` points.
fn circle_csv(n: usize, r: f64, left: f64) -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    for i in 0..n {
        let a = TAU * i as f64 / n as f64;
        let _ = writeln!(s, "{:.6},{:.6},4.0,{left}", r * a.cos(), r * a.sin());
    }
    s
}

fn err(text: &str, closed: bool, margin: f64) -> TrackError {
    Track::from_csv(text, closed, 0.1, margin).unwrap_err()
}

fn line_of(e: &TrackError) -> Option<usize> {
    e.at().and_then(|a| a.line)
}

#[test]
fn a_good_file_reads() {
    let c = parse_csv(&circle_csv(30, 40.0, 5.0)).unwrap();
    assert_eq!(c.points.len(), 30);
    assert_eq!(c.lines[0], 2);
    let t = Track::from_csv(&circle_csv(30, 40.0, 5.0), true, 0.1, 1.0).unwrap();
    assert!((t.length() - TAU * 40.0).abs() < 0.02 * TAU * 40.0);
}

#[test]
fn malformed_rows() {
    let e = err("# header\n1,2,3,4\n1,2,3\n", true, 0.0);
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 3,
                column: 6,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "line 3, column 6: expected 4 fields (x_m, y_m, w_tr_right_m, w_tr_left_m), found 3"
    );
    let e = err("1,2,3,4\n1, 2 ,abc,4\n", true, 0.0);
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 2,
                column: 7,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e
        .to_string()
        .contains("expected a number for `w_tr_right_m`, found `abc`"));
    let e = err("x_m,y_m,w_tr_right_m,w_tr_left_m\n", true, 0.0);
    assert!(
        e.to_string().contains("comment lines start with `#`"),
        "{e}"
    );
    for row in ["1\t2\t3\t4\n", "1;2;3;4\n", "1 2 3 4\n"] {
        let e = err(row, true, 0.0);
        assert!(
            e.to_string()
                .contains("(the fields are separated by commas)"),
            "{e}"
        );
    }
    let e = err("1,2,,4\n", true, 0.0);
    assert!(e.to_string().contains("found nothing"), "{e}");
}

#[test]
fn non_finite_and_non_positive() {
    let e = err("1,2,3,4\n1,NaN,3,4\n", true, 0.0);
    assert_eq!(
        e,
        TrackError::NonFinite {
            at: At {
                point: 1,
                line: Some(2),
                column: Some(3)
            },
            field: "y_m"
        }
    );
    let e = err("1,2,3,4\n\n5,2,0,4\n", true, 0.0);
    assert!(
        matches!(e, TrackError::NonPositiveWidth { field: "w_tr_right_m", value, .. } if value == 0.0)
    );
    assert_eq!(
        e.to_string(),
        "line 3, column 5: the width `w_tr_right_m` must be positive, found 0"
    );
}

#[test]
fn coordinates_and_widths_beyond_the_earth() {
    // 1e308 is finite, but the spline's squares of it are not.
    let e = err("0,0,3,3\n1e308,0,3,3\n10,10,3,3\n0,10,3,3\n", true, 0.0);
    assert_eq!(
        e,
        TrackError::OutOfRange {
            at: At {
                point: 1,
                line: Some(2),
                column: Some(1)
            },
            field: "x_m",
            value: 1e308
        }
    );
    assert_eq!(
        e.to_string(),
        "line 2, column 1: `x_m` = 1e308 m is beyond 1e8 m in size (a track's coordinates and widths are metres on the ground)"
    );
    let e = err("0,0,3,3\n10,0,3,-2e9\n10,10,3,3\n0,10,3,3\n", true, 0.0);
    assert!(
        matches!(
            e,
            TrackError::OutOfRange {
                field: "w_tr_left_m",
                ..
            }
        ),
        "{e:?}"
    );
    // UTM-sized coordinates are a track like any other.
    let utm: String = circle_csv(30, 40.0, 5.0)
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            format!("{},{},{},{}\n", f[0] + 4.6e5, f[1] + 5.3e6, f[2], f[3])
        })
        .collect();
    let t = Track::from_csv(&utm, true, 0.1, 1.0).unwrap();
    assert!((t.length() - TAU * 40.0).abs() < 0.02 * TAU * 40.0);
}

#[test]
fn repeated_points() {
    let mut text = circle_csv(20, 30.0, 5.0);
    let third = text.lines().nth(3).unwrap().to_string();
    text = text.replacen(&format!("{third}\n"), &format!("{third}\n{third}\n"), 1);
    let e = err(&text, true, 0.0);
    assert!(matches!(e, TrackError::RepeatedPoint { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(5));
    assert_eq!(e.related().and_then(|r| r.0.line), Some(4));
    // A closing repeat of the first point is dropped; two are an error
    // (the second-last point repeats the first, last to first).
    let first = circle_csv(20, 30.0, 5.0)
        .lines()
        .nth(1)
        .unwrap()
        .to_string();
    let once = format!("{}{first}\n", circle_csv(20, 30.0, 5.0));
    assert!(Track::from_csv(&once, true, 0.1, 0.0).is_ok());
    let twice = format!("{once}{first}\n");
    let e = err(&twice, true, 0.0);
    assert!(matches!(e, TrackError::RepeatedPoint { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(2));
    assert_eq!(e.related().and_then(|r| r.0.line), Some(22));
}

#[test]
fn too_few_points() {
    let e = err("# three\n0,0,1,1\n10,0,1,1\n10,10,1,1\n", true, 0.0);
    assert_eq!(
        e,
        TrackError::TooFewPoints {
            found: 3,
            minimum: 4
        }
    );
    assert_eq!(
        e.to_string(),
        "a centre line needs at least 4 points, found 3"
    );
    // Four with a closing repeat are three.
    let e = err("0,0,1,1\n10,0,1,1\n10,10,1,1\n0,0,1,1\n", true, 0.0);
    assert!(matches!(e, TrackError::TooFewPoints { found: 3, .. }));
    assert!(Track::from_csv("0,0,1,1\n10,0,1,1\n20,1,1,1\n30,3,1,1\n", false, 0.0, 0.0).is_ok());
}

#[test]
fn self_crossing() {
    // A figure eight.
    let mut s = String::new();
    for i in 0..48 {
        let t = TAU * i as f64 / 48.0;
        let _ = writeln!(
            s,
            "{:.6},{:.6},2,2",
            100.0 * t.sin(),
            60.0 * t.sin() * t.cos()
        );
    }
    let e = err(&s, true, 0.0);
    let TrackError::SelfCrossing {
        first,
        second,
        point,
    } = e
    else {
        panic!("{e:?}");
    };
    assert!(point[0].abs() < 1.0 && point[1].abs() < 1.0, "{point:?}");
    assert!(first.line.is_some() && second.line.is_some());
    assert!(first.line < second.line);
}

#[test]
fn margin_and_folds() {
    let e = err(&circle_csv(40, 50.0, 5.0), true, 4.5);
    assert!(matches!(e, TrackError::NoRoad { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(2));
    assert!(
        e.to_string()
            .starts_with("line 2: the margin 4.5 m leaves no road of width 9 m"),
        "{e}"
    );
    // Narrow in one place only.
    let mut text = circle_csv(40, 50.0, 5.0);
    let row = text.lines().nth(11).unwrap().to_string();
    let narrow = row.replace(",4.0,5", ",0.5,0.4");
    text = text.replace(&row, &narrow);
    let e = err(&text, true, 0.5);
    assert!(matches!(e, TrackError::NoRoad { .. }), "{e:?}");
    assert_eq!(line_of(&e), Some(12), "{e}"); // the narrow point
                                              // A circle of radius 10 m with 12 m of road on its inside (left).
    let e = err(&circle_csv(40, 10.0, 12.0), true, 0.0);
    assert!(matches!(e, TrackError::Folds { .. }), "{e:?}");
    // Options.
    assert!(matches!(
        Track::from_csv(&circle_csv(40, 50.0, 5.0), true, -1.0, 0.0),
        Err(TrackError::BadSmoothing { .. })
    ));
    assert!(matches!(
        Track::from_csv(&circle_csv(40, 50.0, 5.0), true, 0.1, f64::NAN),
        Err(TrackError::BadMargin { .. })
    ));
}
