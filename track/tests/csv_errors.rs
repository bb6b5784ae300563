//! Reading track files and every error of points and curves, with the line
//! (and column) each names.

use std::f64::consts::TAU;
use std::fmt::Write;

use vdm_track::{parse_csv, At, PointsDef, Track, TrackError, TrackWarning};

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
    // The columns' names without `#` are a header: a file of it alone has
    // no points; other words in the first row are an error that says what
    // a comment and a header are.
    let e = err("x_m,y_m,w_tr_right_m,w_tr_left_m\n", true, 0.0);
    assert!(e.to_string().contains("found 0"), "{e}");
    let e = err("x,y,right,left\n", true, 0.0);
    assert!(
        e.to_string().contains("comment lines start with `#`"),
        "{e}"
    );
    for (row, by) in [
        ("1\t2\t3\t4\n", "tabs"),
        ("1;2;3;4\n", "semicolons"),
        ("1 2 3 4\n", "spaces"),
        // A spreadsheet's header in a locale whose list separator is `;`.
        ("x_m;y_m;w_tr_right_m;w_tr_left_m\n1;2;3;4\n", "semicolons"),
    ] {
        let e = err(row, true, 0.0);
        assert!(
            e.to_string().contains(&format!(
                "(the fields are separated by commas, and this row's by {by}"
            )),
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
        found,
        declared,
    } = e
    else {
        panic!("{e:?}");
    };
    assert!(point[0].abs() < 1.0 && point[1].abs() < 1.0, "{point:?}");
    assert!(first.line.is_some() && second.line.is_some());
    assert!(first.line < second.line);
    assert_eq!((found, declared), (1, 0));
    // Declared, as a circuit with a bridge declares it, it is a track; the
    // curve is the same whatever the declaration.
    let points = |crossings| {
        let c = parse_csv(&s).unwrap();
        Track::from_points(PointsDef {
            points: c.points,
            closed: true,
            smoothing: 0.0,
            margin: 0.0,
            crossings,
            lines: c.lines,
        })
    };
    let t = points(1).expect("a figure eight with its crossing");
    let c = parse_csv(&s).unwrap().points;
    let polyline: f64 = (0..c.len())
        .map(|i| {
            let (p, q) = (&c[i], &c[(i + 1) % c.len()]);
            (q.x - p.x).hypot(q.y - p.y)
        })
        .sum();
    // Through the points, the curve is a little longer than their polyline.
    let ratio = t.length() / polyline;
    assert!((1.0..1.01).contains(&ratio), "{ratio}");
    let e = points(2).unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::FewerCrossings {
                found: 1,
                declared: 2
            }
        ),
        "{e:?}"
    );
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

#[test]
fn cr_only_line_ends() {
    let text = circle_csv(24, 40.0, 5.0).replace('\n', "\r");
    let e = parse_csv(&text).unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 1,
                column: 35,
                ..
            }
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "line 1, column 35: a carriage return (CR) inside a line: the file's lines seem to end with CR alone (classic Mac OS line ends), so the file reads as one line; save it with LF or CRLF line ends"
    );
    // CRLF, and a CR with nothing after it, still read.
    let c = parse_csv(&circle_csv(24, 40.0, 5.0).replace('\n', "\r\n")).unwrap();
    assert_eq!(c.points.len(), 24);
    assert_eq!(parse_csv("1,2,3,4\r\r\n# a\r\n").unwrap().points.len(), 1);
    // A CR in the middle of a data row.
    let e = parse_csv("1,2,3,4\n5,6\r7,8\n").unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 2,
                column: 4,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn bytes_that_are_not_utf8() {
    assert_eq!(vdm_track::csv::decode(b"1,2,3,4\n").unwrap(), "1,2,3,4\n");
    // A Latin-1 `é` in the header comment.
    let e = vdm_track::csv::decode(b"# caf\xe9 x_m,y_m\n1,2,3,4\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 1, column 6: the file is not UTF-8: byte 0xE9 (at byte 5 of the file) is not valid UTF-8 (the file is likely Latin-1 or Windows-1252): save it as UTF-8"
    );
    // Columns count characters: a UTF-8 `é` before a bad byte on line 3.
    let e = vdm_track::csv::decode(
        "1,2,3,4\n\n# é"
            .bytes()
            .chain([0xff])
            .collect::<Vec<_>>()
            .as_slice(),
    )
    .unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 3,
                column: 4,
                ..
            }
        ),
        "{e:?}"
    );
}

#[test]
fn comments_after_the_numbers() {
    let e = parse_csv("1,2,3,4\n5,6,7,8  # a comment\n").unwrap_err();
    assert_eq!(
        e.to_string(),
        "line 2, column 10: a comment after the numbers of a row: a comment takes a line of its own, starting with `#`"
    );
    let e = parse_csv("1,2 # x, y,3,4\n").unwrap_err();
    assert!(
        matches!(
            e,
            TrackError::Syntax {
                line: 1,
                column: 5,
                ..
            }
        ),
        "{e:?}"
    );
    // Indented comment lines are comments.
    assert_eq!(parse_csv("  # x\n1,2,3,4\n").unwrap().lines, [2]);
}

/// A stadium: straights of 1000 m along y = ±50 m, a point every
/// `straight` m, ends of radius 50 m with a point every `turn` m.
fn stadium(straight: f64, turn: f64) -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    let (l, r) = (1000.0, 50.0);
    let m = (l / straight).round() as usize;
    let arc = (std::f64::consts::PI * r / turn).round() as usize;
    for (x0, dx, y) in [(0.0, 1.0, -r), (l, -1.0, r)] {
        for k in 0..m {
            let _ = writeln!(s, "{:.6},{:.6},5,5", x0 + dx * l * k as f64 / m as f64, y);
        }
        let (cx, a0) = if dx > 0.0 { (l, -0.5) } else { (0.0, 0.5) };
        for k in 0..arc {
            let a = std::f64::consts::PI * (a0 + k as f64 / arc as f64);
            let _ = writeln!(s, "{:.6},{:.6},5,5", cx + r * a.cos(), r * a.sin());
        }
    }
    s
}

#[test]
fn a_curve_that_strays_between_sparse_points_is_warned_of() {
    // Only the ends of the straights, 1000 m apart, next to points every
    // metre: the curve bends 37 m off the straight.
    let t = Track::from_csv(&stadium(1000.0, 1.0), true, 0.1, 0.5).unwrap();
    let w = t.warnings();
    assert_eq!(w.len(), 1, "{w:?}");
    let TrackWarning::Strays {
        first,
        second,
        distance,
        chord,
        neighbour,
        others,
        ..
    } = &w[0]
    else {
        panic!("{w:?}");
    };
    assert_eq!(
        (first.line, second.line),
        (Some(2 + 1 + 157), Some(2 + 1 + 157 + 1))
    );
    assert!((*distance - 37.26).abs() < 0.05, "{distance}");
    assert!((chord - 1000.0).abs() < 1e-9 && (neighbour.unwrap() - 1.0).abs() < 1e-3);
    assert_eq!(*others, 1);
    assert!(
        w[0].to_string().starts_with(
            "line 160: the smoothed centre line strays 37.258 m from the straight line between this point and the point of line 161"
        ),
        "{}",
        w[0]
    );
    // Points every 50 m on the straights: 1.4 m off.
    let t = Track::from_csv(&stadium(50.0, 1.0), true, 0.1, 0.5).unwrap();
    assert!(matches!(t.warnings()[..], [TrackWarning::Strays { distance, .. }] if distance > 1.3));
    // Evenly spaced (and nearly so), smoothed or interpolated: none.
    for (straight, turn) in [(1.0, 1.0), (5.0, 5.0), (5.0, 1.0), (10.0, 5.0), (20.0, 5.0)] {
        for smoothing in [0.0, 0.1] {
            let t = Track::from_csv(&stadium(straight, turn), true, smoothing, 0.5).unwrap();
            assert_eq!(t.warnings(), [], "{straight} {turn} {smoothing}");
        }
    }
    // Nor evenly spaced circles, closed or open.
    for closed in [true, false] {
        let t = Track::from_csv(&circle_csv(30, 40.0, 5.0), closed, 0.1, 1.0).unwrap();
        assert_eq!(t.warnings(), []);
    }
}

#[test]
fn sizes_of_another_unit_than_metres_warn() {
    // A circle of 40 m with widths 4 m and 5 m: no warning.
    let t = Track::from_csv(&circle_csv(30, 40.0, 5.0), true, 0.1, 1.0).unwrap();
    assert!(t.warnings().is_empty(), "{:?}", t.warnings());
    // The same in millimetres: both the road and the spacing too large.
    let mm: String = circle_csv(30, 40.0, 5.0)
        .lines()
        .map(|l| match l.starts_with('#') {
            true => format!("{l}\n"),
            false => {
                let v: Vec<f64> = l
                    .split(',')
                    .map(|f| f.parse::<f64>().unwrap() * 1e3)
                    .collect();
                format!("{},{},{},{}\n", v[0], v[1], v[2], v[3])
            }
        })
        .collect();
    let t = Track::from_csv(&mm, true, 0.1, 1.0).unwrap();
    let w = t.warnings();
    assert!(
        matches!(
            w.as_slice(),
            [TrackWarning::Scale { width: Some(wd), spacing: Some(h), first }]
                if (*wd - 9000.0).abs() < 1e-9 && *h > 8000.0 && first.line == Some(2)
        ),
        "{w:?}"
    );
    // Coordinates in centimetres, widths in metres: the spacing alone.
    let cm = circle_csv(30, 4000.0, 5.0);
    let w = Track::from_csv(&cm, true, 0.1, 1.0).unwrap().warnings();
    assert!(
        matches!(
            w.as_slice(),
            [TrackWarning::Scale {
                width: None,
                spacing: Some(_),
                ..
            }]
        ),
        "{w:?}"
    );
}

#[test]
fn a_curve_that_fails_on_points_spanning_centimetres_asks_for_the_unit() {
    // The circle of 40 m in kilometres: the smoothing (0.1 m) flattens
    // points 8 mm apart into a cusp, and the error says how short the
    // points' line is.
    let km: String = circle_csv(30, 0.04, 0.005);
    let e = err(&km, true, 1.0);
    assert!(
        matches!(&e, TrackError::TooSmall { length, cause, .. }
            if (*length - 0.2509).abs() < 1e-3 && cause.contains("stops here")),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("degrees of latitude and longitude"),
        "{e}"
    );
    // A circle of 20 m round with a 1 m road is a track.
    let small = circle_csv(30, 20.0 / TAU, 0.5);
    assert!(Track::from_csv(&small, true, 0.01, 0.1).is_ok());
    // Errors of the points themselves keep their own message.
    let e = err("# h\n0,0,1,1\n0,0,1,1\n1,1,1,1\n2,0,1,1\n", true, 0.0);
    assert!(matches!(e, TrackError::RepeatedPoint { .. }), "{e:?}");
}
