//! Tracks from CSV files in the checker: the file is read relative to the
//! `.vdm` file, parsed, smoothed and validated; bad input is reported on the
//! file's line with a label on the `csv` statement (rendered diagnostics
//! snapshotted, one bad input per case); good input gives the curve's length
//! as `track_length` and is printed by `vdm dump`.

use std::f64::consts::TAU;
use std::fmt::Write;
use std::path::PathBuf;

/// A circle of radius `r` as a track file, `n` points, widths 4 m and 5 m.
fn circle(n: usize, r: f64) -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    for i in 0..n {
        let a = TAU * i as f64 / n as f64;
        let _ = writeln!(s, "{:.4}, {:.4}, 4.0, 5.0", r * a.cos(), r * a.sin());
    }
    s
}

/// The circle with row `line` (1-based) replaced.
fn with_line(line: usize, row: &str) -> String {
    circle(24, 40.0)
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i + 1 == line {
                row.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

fn check(src: &str, csv: &str) -> (String, Vec<&'static str>) {
    let c = vdm_dsl::check_source("t.vdm", src, &[("ring.csv", csv)]);
    let codes = c.diagnostics.iter().map(|d| d.code()).collect();
    (c.render(), codes)
}

const RING: &str = "track ring {\n    csv \"ring.csv\";\n    margin 0.5 m;\n}\n";

macro_rules! bad {
    ($name:ident, $code:expr, $src:expr, $csv:expr) => {
        #[test]
        fn $name() {
            let (text, codes) = check($src, &$csv);
            assert!(
                codes.contains(&$code),
                "expected `{}`, got {:?}\n{}",
                $code,
                codes,
                text
            );
            insta::assert_snapshot!(stringify!($name), text);
        }
    };
}

bad!(
    csv_malformed_row,
    "track-file",
    RING,
    with_line(5, "12.0, 3.0, 4.0")
);
bad!(
    csv_not_a_number,
    "track-file",
    RING,
    with_line(5, "12.0, 3.0, wide, 5.0")
);
bad!(
    csv_header_in_another_order,
    "track-file",
    RING,
    with_line(1, "x_m,y_m,w_tr_left_m,w_tr_right_m")
);
bad!(
    csv_non_finite,
    "track-file",
    RING,
    with_line(7, "12.0, inf, 4.0, 5.0")
);
bad!(
    csv_non_positive_width,
    "track-file",
    RING,
    with_line(9, "30.0, 20.0, 4.0, -1.5")
);
bad!(
    csv_repeated_point,
    "track-file",
    RING,
    with_line(4, circle(24, 40.0).lines().nth(2).unwrap_or(""))
);
bad!(
    csv_too_few_points,
    "track-file",
    RING,
    "# x_m,y_m,w_tr_right_m,w_tr_left_m\n0,0,4,4\n10,0,4,4\n10,10,4,4\n"
);
/// A closed curve of `n` points as a track file: a comment line `title`,
/// then the row `row(t)` of each point, t from 0 to 2 pi.
fn curve(title: &str, n: usize, row: impl Fn(f64) -> String) -> String {
    let mut s = format!("# {title}\n");
    for i in 0..n {
        let _ = writeln!(s, "{}", row(TAU * i as f64 / n as f64));
    }
    s
}

/// A figure eight (a Lissajous curve) of 40 points, crossing itself once.
fn figure_eight() -> String {
    curve("a figure eight", 40, |t| {
        format!("{:.4},{:.4},3,3", 100.0 * t.sin(), 60.0 * t.sin() * t.cos())
    })
}

/// Three loops in a row (x = 300 sin t, y = 120 sin(3t + 0.5)), 120 points,
/// crossing itself twice.
fn three_loops() -> String {
    curve("three loops", 120, |t| {
        format!(
            "{:.3},{:.3},3,3",
            300.0 * t.sin(),
            120.0 * (3.0 * t + 0.5).sin()
        )
    })
}

/// A track of the file with `crossings n;`.
fn crossing(n: &str) -> String {
    format!("track ring {{\n    csv \"ring.csv\";\n    margin 0.5 m;\n    crossings {n};\n}}\n")
}

bad!(csv_self_crossing, "track-file", RING, figure_eight());
bad!(
    csv_crosses_itself_more_often_than_declared,
    "track-file",
    &crossing("1"),
    three_loops()
);
bad!(
    csv_crosses_itself_less_often_than_declared,
    "track-file",
    &crossing("1"),
    circle(24, 40.0)
);
bad!(
    csv_crossings_not_a_whole_number,
    "bad-value",
    &crossing("1.5"),
    figure_eight()
);
bad!(
    crossings_without_csv,
    "bad-value",
    "track t {\n    width 8 m;\n    straight 10 m;\n    crossings 1;\n}\n",
    circle(24, 40.0)
);

/// A circuit that crosses itself on a bridge (Suzuka) checks when its track
/// says how often, and `vdm dump` says it too.
#[test]
fn a_figure_eight_declared_with_its_crossings_checks() {
    for (n, file, says) in [("1", figure_eight(), "once"), ("2", three_loops(), "twice")] {
        let c = vdm_dsl::check_source("t.vdm", &crossing(n), &[("ring.csv", &file)]);
        assert!(c.diagnostics.is_empty(), "{}", c.render());
        let p = c.program.expect("checked");
        let line = vdm_dsl::dump::track(&p.tracks[0]);
        assert!(line.contains(&format!("crossing itself {says}")), "{line}");
    }
}

bad!(
    csv_margin_leaves_no_road,
    "track-file",
    "track ring {\n    csv \"ring.csv\";\n    margin 4.5 m;\n}\n",
    circle(24, 40.0)
);
bad!(
    csv_missing_file,
    "io",
    "track ring {\n    csv \"nowhere.csv\";\n}\n",
    circle(24, 40.0)
);
bad!(
    csv_mixed_with_straight,
    "conflict",
    "track ring {\n    csv \"ring.csv\";\n    straight 10 m;\n}\n",
    circle(24, 40.0)
);
bad!(
    csv_with_start,
    "conflict",
    "track ring {\n    start (0 m, 0 m) heading 0;\n    csv \"ring.csv\";\n}\n",
    circle(24, 40.0)
);
bad!(
    csv_negative_smoothing,
    "bad-value",
    "track ring {\n    csv \"ring.csv\";\n    smoothing -1 m;\n}\n",
    circle(24, 40.0)
);
bad!(
    smoothing_without_csv,
    "bad-value",
    "track t {\n    width 8 m;\n    straight 10 m;\n    smoothing 0.2 m;\n}\n",
    circle(24, 40.0)
);

/// A problem on a CSV track sees the curve's length as `track_length`.
const PROBLEM: &str = r#"
parameter k: 1/s^2 = 1;
model car {
    state X: m;
    state Y: m;
    state psi: 1;
    state u: m/s;
    control a: m/s^2;
    equation der(X) = u * cos(psi);
    equation der(Y) = u * sin(psi);
    equation der(psi) = 0;
    equation der(u) = a - k * 0 s * u;
}
track ring {
    csv "ring.csv" open;
    smoothing 0.05 m;
    margin 0.5 m;
}
problem lap {
    model car;
    track ring on (X, Y);
    independent s;
    final s = track_length;
    minimize final_time;
    intervals 20;
}
"#;

#[test]
fn problems_see_the_curve_length_and_dump_prints_tracks() {
    let c = vdm_dsl::check_source("t.vdm", PROBLEM, &[("ring.csv", &circle(24, 40.0))]);
    assert!(!c.has_errors(), "{}", c.render());
    let p = c.program.expect("checks");
    let t = &p.tracks[0];
    let csv = t.csv.as_ref().expect("a csv track");
    assert!(!csv.track.closed());
    assert_eq!(csv.path, "ring.csv");
    assert_eq!(t.length(), csv.track.length());
    // An open piece through 24 points of a circle: 23 of 24 chords' worth.
    let l = TAU * 40.0 * 23.0 / 24.0;
    assert!((t.length() - l).abs() < 0.01 * l, "{}", t.length());
    let pr = &p.problems[0];
    let end = pr.final_.iter().find(|b| b.name == "s").expect("final s");
    assert_eq!(end.lower, vdm_dsl::checked::CExpr::Const(t.length()));
    let dump = vdm_dsl::dump::program(&p);
    let line = dump
        .lines()
        .find(|l| l.starts_with("track ring:"))
        .expect("a track line");
    assert!(
        line.contains("open curve from `ring.csv` (24 points, smoothing 0.05 m)"),
        "{line}"
    );
    assert!(line.contains("width [9.000, 9.000] m"), "{line}");
    insta::assert_snapshot!("dump_csv_track", line);
}

#[test]
fn segment_tracks_dump_as_before() {
    let src = "track c {\n    width 10 m;\n    margin 0.75 m;\n    straight 50 m;\n    arc left 20 m 90 deg;\n    straight 50 m;\n}\n";
    let c = vdm_dsl::check_source("t.vdm", src, &[]);
    let p = c.program.expect("checks");
    assert!(p.tracks[0].csv.is_none());
    assert_eq!(p.tracks[0].w_bounds(), (-4.25, 4.25));
    insta::assert_snapshot!("dump_segment_track", vdm_dsl::dump::track(&p.tracks[0]));
}

/// The five circuits of `models/tracks` check from disk, as the language
/// reference's example says.
#[test]
fn the_circuits_example_checks() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/tracks/circuits.vdm");
    let c = vdm_dsl::check_files(&[path]);
    assert!(!c.has_errors(), "{}", c.render());
    assert!(c.diagnostics.is_empty(), "{}", c.render());
    let p = c.program.expect("checks");
    let names: Vec<&str> = p.tracks.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "catalunya",
            "brands_hatch",
            "spielberg",
            "monza",
            "suzuka",
            "monza_open"
        ]
    );
    for (t, km) in p.tracks.iter().zip([4.6, 3.9, 4.3, 5.8, 5.8, 5.8]) {
        let csv = t.csv.as_ref().expect("csv");
        assert_eq!(csv.track.closed(), t.name != "monza_open");
        assert!(
            (t.length() / 1000.0 - km).abs() < 0.1,
            "{}: {}",
            t.name,
            t.length()
        );
        let (k0, k1) = csv.track.curvature_range();
        assert!(k0 > -0.2 && k1 < 0.2);
        println!("{}", vdm_dsl::dump::track(t).trim_end());
    }
    let open = &p.tracks[5];
    assert_eq!(
        open.csv.as_ref().map(|c| c.track.width_range()),
        Some((10.0, 10.0))
    );
}

/// `csv ... open;`, `smoothing` and `crossings` parse, print and parse again.
#[test]
fn csv_statements_parse_and_print() {
    use vdm_dsl::ast::{Item, TrackItemKind};
    let src = "track t {\n    csv \"a b.csv\" open;\n    smoothing 0.2 m;\n    margin 1 m;\n    crossings 1;\n}\n";
    let m = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), src).expect("parses");
    let Some(Item::Track(t)) = m.items.first() else {
        panic!("a track");
    };
    assert!(matches!(
        &t.items[0].kind,
        TrackItemKind::Csv { path, open: true } if path == "a b.csv"
    ));
    assert!(matches!(t.items[1].kind, TrackItemKind::Smoothing(_)));
    assert!(matches!(t.items[3].kind, TrackItemKind::Crossings(_)));
    let printed = vdm_dsl::pretty::module(&m);
    assert!(printed.contains("csv \"a b.csv\" open;"), "{printed}");
    assert!(printed.contains("smoothing 0.2"), "{printed}");
    assert!(printed.contains("crossings 1;"), "{printed}");
    let again = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), &printed).expect("parses");
    assert_eq!(vdm_dsl::pretty::module(&again), printed);
    // `open`, `smoothing` and `crossings` stay ordinary names elsewhere.
    let c = vdm_dsl::check_source(
        "t.vdm",
        "constant open = 2;\nconstant smoothing: m = 0.3;\nconstant crossings = 1;\ntrack t {\n    width 4 m;\n    straight open * smoothing * crossings;\n}\n",
        &[],
    );
    assert!(!c.has_errors(), "{}", c.render());
}

/// A stadium: straights of 1000 m along y = -50 m and y = 50 m with a point
/// every `straight` m, ends of radius 50 m with a point every metre.
fn stadium(straight: f64) -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    let (l, r) = (1000.0, 50.0);
    let m = (l / straight).round() as usize;
    let arc = (std::f64::consts::PI * r).round() as usize;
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

// Points every 50 m on the straights next to points every metre in the
// turns: the spline rings, 1.4 m off the straight (a warning).
bad!(
    csv_strays_between_sparse_points,
    "track-shape",
    RING,
    stadium(50.0)
);

// The ring in millimetres read as metres: a road 9 km wide with points
// 10 km apart (a warning that asks for the unit).
bad!(csv_in_millimetres, "track-shape", RING, {
    let mut s = String::from("# x_mm,y_mm,w_tr_right_mm,w_tr_left_mm\n");
    for i in 0..24 {
        let a = TAU * i as f64 / 24.0;
        let _ = writeln!(s, "{:.1},{:.1},4000,5000", 4e4 * a.cos(), 4e4 * a.sin());
    }
    s
});

// The ring in degrees of latitude and longitude, as a GPS logger writes
// it: 3 mm of centre line with roads of 9 m, an error that asks for the
// unit.
bad!(csv_in_degrees, "track-file", RING, {
    let mut s = String::from("# lon,lat,w_tr_right_m,w_tr_left_m\n");
    for i in 0..24 {
        let a = TAU * i as f64 / 24.0;
        let (x, y) = (40.0 * a.cos(), 40.0 * a.sin());
        let _ = writeln!(s, "{:.8},{:.8},4,5", 2.26 + x / 83e3, 41.57 + y / 111e3);
    }
    s
});

/// The ring's centre line alone (x, y: a GPS trace projected to metres).
fn centre_line_only() -> String {
    circle(24, 40.0)
        .lines()
        .map(|l| match l.strip_prefix('#') {
            Some(_) => "x_m,y_m\n".to_string(),
            None => l.split(',').take(2).collect::<Vec<_>>().join(",") + "\n",
        })
        .collect()
}

// Rows of the centre line alone without the road's width in the block.
bad!(
    csv_centre_line_without_width,
    "track-file",
    RING,
    centre_line_only()
);

#[test]
fn the_centre_line_alone_reads_with_the_blocks_width() {
    let src = "track ring {\n    csv \"ring.csv\";\n    width 9 m;\n    margin 0.5 m;\n}\n";
    let c = vdm_dsl::check_source("t.vdm", src, &[("ring.csv", &centre_line_only())]);
    assert!(c.diagnostics.is_empty(), "{}", c.render());
    let p = c.program.expect("checks");
    let dump = vdm_dsl::dump::program(&p);
    let line = dump
        .lines()
        .find(|l| l.starts_with("track ring:"))
        .expect("a track line");
    assert!(line.contains("(24 points, smoothing 0.1 m)"), "{line}");
    assert!(line.contains("width [9.000, 9.000] m"), "{line}");
}

#[test]
fn evenly_spaced_stadiums_do_not_stray() {
    for straight in [1.0, 5.0, 10.0] {
        let (text, codes) = check(RING, &stadium(straight));
        assert!(codes.is_empty(), "{straight}: {text}");
    }
}

bad!(
    csv_trailing_comment,
    "track-file",
    RING,
    with_line(5, "12.0, 3.0, 4.0, 5.0  # a comment")
);

/// A file with the CR-only line ends of classic Mac OS reads as one line:
/// the error says so at the first CR (shown as ␍ in the snapshot).
#[test]
fn csv_cr_line_ends() {
    let (text, codes) = check(RING, &circle(24, 40.0).replace('\n', "\r"));
    assert_eq!(codes, ["track-file"], "{text}");
    assert!(
        text.starts_with("ring.csv:1:35: error: a carriage return"),
        "{text}"
    );
    insta::assert_snapshot!("csv_cr_line_ends", text.replace('\r', "␍"));
}

/// A zero acceleration in a speed-profile guess is the one error: the
/// three keys are all there.
#[test]
fn a_bad_value_in_a_speed_profile_guess_is_its_only_error() {
    let src = PROBLEM.replace(
        "    intervals 20;\n",
        "    intervals 20;\n    guess centerline (speed = 20 m/s, lateral = 0 m/s^2, accel = 4 m/s^2, brake = 10 m/s^2);\n",
    );
    let (text, codes) = check(&src, &circle(24, 40.0));
    assert_eq!(codes, ["bad-value"], "{text}");
    insta::assert_snapshot!("guess_profile_zero_value", text);
    // A key that is missing is still reported, once.
    let src = PROBLEM.replace(
        "    intervals 20;\n",
        "    intervals 20;\n    guess centerline (speed = 20 m/s, lateral = 0 m/s^2, brake = 10 m/s^2);\n",
    );
    let (text, codes) = check(&src, &circle(24, 40.0));
    assert_eq!(codes, ["bad-value", "bad-value"], "{text}");
    assert!(
        text.contains("needs all of `lateral`, `accel` and `brake`"),
        "{text}"
    );
}
