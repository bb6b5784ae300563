//! `intervals every L after L1, L2;`: the grids of a spatial problem from
//! the longest interval along the horizon (`ceil(horizon / L)` intervals),
//! and `guess from` a problem on another track (a warning). Counts on a
//! track of known length and on the reference circuits; each bad input's
//! rendered diagnostic is snapshotted.

use std::path::PathBuf;

/// A car in the spatial formulation on `track` with the problem's `extra`
/// statements (the horizon is the whole track unless `extra` says).
fn program(track: &str, extra: &str) -> String {
    // A parameter the model uses, for a horizon that depends on one.
    let (parameter, accel) = if extra.contains("s_end") {
        ("parameter s_end: m = 100;", "a * s_end / s_end")
    } else {
        ("", "a")
    };
    format!(
        r#"
{parameter}
model car {{
    state X: m;
    state Y: m;
    state psi: 1;
    state u: m/s (min = 1, start = 10);
    control a: m/s^2;
    equation der(X) = u * cos(psi);
    equation der(Y) = u * sin(psi);
    equation der(psi) = 0;
    equation der(u) = {accel};
}}
{track}
problem lap {{
    model car;
    track t on (X, Y);
    independent s;
    minimize final_time;
{extra}
}}
"#
    )
}

/// Straight 100 m: the horizon is 100 m.
const STRAIGHT: &str = "track t {\n    width 8 m;\n    straight 100 m;\n}";

fn grids(src: &str) -> (usize, Vec<usize>) {
    let c = vdm_dsl::check_source("t.vdm", src, &[]);
    assert!(c.diagnostics.is_empty(), "{}", c.render());
    let p = c.program.expect("checks");
    (
        p.problems[0].intervals,
        p.problems[0].intervals_after.clone(),
    )
}

#[test]
fn each_grid_gets_the_fewest_intervals_no_longer_than_its_length() {
    // 100 m in intervals of at most 7 m: 15 (14 would be 7.14 m); a whole
    // multiple gets that many, not one more.
    let src = program(STRAIGHT, "    intervals every 7 m;");
    assert_eq!(grids(&src), (15, vec![]));
    let src = program(STRAIGHT, "    intervals every 2.5 m after 20 m, 10 m;");
    assert_eq!(grids(&src), (40, vec![5, 10]));
    // The horizon, not the track: from s = 10 m to s = 60 m.
    let src = program(
        STRAIGHT,
        "    initial s = 10 m;\n    final s = 60 m;\n    intervals every 5 m;",
    );
    assert_eq!(grids(&src), (10, vec![]));
    // Lengths are constant expressions; the statement prints and parses again.
    let src = program(STRAIGHT, "    intervals every 5 m after 2 * 10 m;");
    assert_eq!(grids(&src), (20, vec![5]));
    let m = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), &src).expect("parses");
    let printed = vdm_dsl::pretty::module(&m);
    assert!(
        printed.contains("intervals every 5 [m] after 2 * (10 [m]);"),
        "{printed}"
    );
    let again = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), &printed).expect("parses");
    assert_eq!(vdm_dsl::pretty::module(&again), printed);
}

/// A file beside the repository's models (so that its imports resolve).
fn check_beside_models(name: &str, text: &str) -> vdm_dsl::Checked {
    let dir = std::env::temp_dir().join(format!("vdm-interval-lengths-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let models = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/laps.vdm");
    let path = dir.join(name);
    let import = format!("import \"{}\";\n", models.display());
    std::fs::write(&path, import + text).unwrap();
    let c = vdm_dsl::check_files(std::slice::from_ref(&path));
    std::fs::remove_file(path).unwrap();
    c
}

#[test]
fn the_reference_laps_grids_are_those_of_20_10_and_5_m() {
    let c = check_beside_models(
        "every.vdm",
        "problem cat extends catalunya_lsd { intervals every 5 m after 20 m, 10 m; }\n\
         problem suz extends suzuka_lsd { intervals every 5 m after 10 m; }\n",
    );
    assert!(c.diagnostics.is_empty(), "{}", c.render());
    let p = c.program.expect("checks");
    let get = |n: &str| p.problems.iter().find(|q| q.name == n).expect(n);
    let cat = get("cat");
    assert_eq!(
        (cat.intervals, cat.intervals_after.clone()),
        (930, vec![233, 465])
    );
    // Catalunya's reference chain: 233, 465, 930.
    assert_eq!(get("catalunya_st").intervals_after, [233, 465]);
    assert_eq!(get("catalunya_lsd").intervals, 930);
    // Suzuka, 5800.018 m: 1161 and 581.
    let suz = get("suz");
    assert_eq!(
        (suz.intervals, suz.intervals_after.clone()),
        (1161, vec![581])
    );
}

#[test]
fn a_guess_solved_on_another_track_warns_at_check_time() {
    let c = check_beside_models(
        "other_track.vdm",
        "problem my_lap extends catalunya_lsd { track suzuka; }\n",
    );
    let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code()).collect();
    assert_eq!(codes, ["guess-track"], "{}", c.render());
    let text = c.render();
    let text = text.replace(&std::env::temp_dir().display().to_string(), "TMP");
    let text = text.replace(
        &format!("vdm-interval-lengths-{}", std::process::id()),
        "DIR",
    );
    insta::assert_snapshot!("guess_on_another_track", text);
    // On the same track, or with the chain on the problem's track, no warning.
    let c = check_beside_models(
        "same_track.vdm",
        "problem a extends catalunya_st_relaxed { track suzuka; }\n\
         problem b extends catalunya_lsd { track suzuka; guess from a; }\n",
    );
    assert!(c.diagnostics.is_empty(), "{}", c.render());
}

macro_rules! bad {
    ($name:ident, $extra:expr) => {
        bad!($name, "bad-value", $extra);
    };
    ($name:ident, $code:expr, $extra:expr) => {
        #[test]
        fn $name() {
            let c = vdm_dsl::check_source("t.vdm", &program(STRAIGHT, $extra), &[]);
            let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code()).collect();
            assert_eq!(codes, [$code], "{}", c.render());
            insta::assert_snapshot!(stringify!($name), c.render());
        }
    };
}

bad!(every_finer_grid_first, "    intervals every 5 m after 2 m;");
bad!(
    every_not_a_length,
    "unit-expected",
    "    intervals every 5 s;"
);
bad!(every_zero, "    intervals every 0 m;");
bad!(
    every_two_grids_of_one_count,
    "    intervals every 5 m after 5.1 m;"
);
bad!(
    every_on_a_horizon_from_a_parameter,
    "    final s = s_end;\n    intervals every 5 m;"
);

#[test]
fn every_in_time_is_an_error() {
    let src = program(STRAIGHT, "    intervals every 5 m;").replace("    independent s;\n", "");
    let c = vdm_dsl::check_source("t.vdm", &src, &[]);
    let codes: Vec<&str> = c.diagnostics.iter().map(|d| d.code()).collect();
    assert!(codes.contains(&"bad-value"), "{}", c.render());
    insta::assert_snapshot!("every_in_time", c.render());
}
