//! `vdm compare` end to end: the time difference along the track of two laps
//! (a coarse lap of Catalunya against the same lap with a heavier car) and of
//! two corner results solved in time, its end equal to the difference of the
//! final times and its tables summing to it; trajectories missing in one
//! file, too short or not finite are named, not reported as equal; grids
//! that do not overlap are said to; results without a track keep the old
//! report; bad `--sector` and `--min-swing` values are usage errors, and
//! extreme ones are printed in scientific notation. Results on different
//! tracks, or solved in different independent variables, are compared
//! under a warning; a nearly constant trajectory gets no absurd `rel`, and
//! the peaks are taken on the common stretch.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vdm-compare-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn vdm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Solves `problem` of `FILE` (relative to the repository) into
/// `dir/OUT.json`; its final time.
fn solve(dir: &Path, file: &str, problem: &str, out: &str, extra: &[&str]) -> (PathBuf, f64) {
    let path = dir.join(format!("{out}.json"));
    let model = root().join(file);
    let mut args = vec![
        "solve",
        model.to_str().unwrap(),
        "--problem",
        problem,
        "--quiet",
        "--out",
        path.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = vdm(&args);
    assert!(o.status.success(), "solve failed: {}", text(&o));
    let j = json(&path);
    assert_eq!(j["status"], "solved", "{problem}");
    (path, j["final_time"].as_f64().unwrap())
}

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn compare(a: &Path, b: &Path, extra: &[&str]) -> String {
    let mut args = vec!["compare", a.to_str().unwrap(), b.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = vdm(&args);
    assert!(o.status.success(), "vdm compare failed: {}", text(&o));
    text(&o)
}

/// The `B - A` column of the table after the line starting with `title`:
/// its rows, and its total.
fn table(out: &str, title: &str) -> (Vec<f64>, f64) {
    let lines: Vec<&str> = out.lines().collect();
    let start = lines
        .iter()
        .position(|l| l.starts_with(title))
        .unwrap_or_else(|| panic!("no table `{title}`:\n{out}"));
    let mut rows = Vec::new();
    for l in &lines[start + 2..] {
        let t: Vec<&str> = l.split_whitespace().collect();
        let gain: f64 = t[5].parse().unwrap_or_else(|_| panic!("row {l}"));
        if t[0] == "total" {
            return (rows, gain);
        }
        rows.push(gain);
    }
    panic!("table `{title}` has no total:\n{out}")
}

/// The time difference at the end of the common stretch, as printed.
fn end_delta(out: &str) -> f64 {
    let l = out
        .lines()
        .find(|l| l.trim_start().starts_with("at s = ") && l.contains("final times B - A"))
        .unwrap_or_else(|| panic!("no end of the time difference:\n{out}"));
    let v = l
        .split(": ")
        .nth(1)
        .unwrap()
        .split_whitespace()
        .next()
        .unwrap();
    v.parse().unwrap()
}

/// The delta at the end equals the difference of the final times, and both
/// tables sum to it (each row printed to 1e-6 s).
fn check_delta(out: &str, dt: f64) {
    let end = end_delta(out);
    assert!(
        (end - dt).abs() <= 1e-6,
        "delta at the end {end}, T_B - T_A {dt}"
    );
    for title in ["sectors of", "where the gap changes trend"] {
        let (rows, total) = table(out, title);
        assert!(!rows.is_empty());
        assert!(
            (total - dt).abs() <= 1e-6,
            "{title}: total {total}, T_B - T_A {dt}"
        );
        let sum: f64 = rows.iter().sum();
        let tol = 5e-7 * rows.len() as f64 + 1e-9;
        assert!(
            (sum - dt).abs() <= tol,
            "{title}: rows sum to {sum}, T_B - T_A {dt}"
        );
    }
}

#[test]
fn two_laps_time_difference_ends_at_the_lap_time_difference() {
    let dir = scratch("laps");
    let (light, ta) = solve(
        &dir,
        "models/laps.vdm",
        "catalunya_st_relaxed",
        "light",
        &[],
    );
    let toml = dir.join("heavy.toml");
    std::fs::write(&toml, "[chassis]\nm = 300.0\n").unwrap();
    let (heavy, tb) = solve(
        &dir,
        "models/laps.vdm",
        "catalunya_st_relaxed",
        "heavy",
        &["--params", toml.to_str().unwrap()],
    );
    assert!(tb > ta + 0.1, "20 kg more is not slower: {ta} {tb}");
    let figs = dir.join("figs");
    let out = compare(&light, &heavy, &["--plot", figs.to_str().unwrap()]);
    assert!(
        out.contains("time difference along the track t_B(s) - t_A(s)"),
        "{out}"
    );
    check_delta(&out, tb - ta);
    // Sectors of about 200 m over the 4.6 km lap.
    let (rows, _) = table(&out, "sectors of");
    assert_eq!(rows.len(), 23, "{out}");
    // The heavier car is slower in every sector.
    assert!(rows.iter().all(|g| *g > 0.0), "{out}");
    assert!(!out.contains("only in"), "{out}");
    for ext in ["png", "svg"] {
        let f = figs.join(format!("delta_time.{ext}"));
        let n = std::fs::metadata(&f).map(|m| m.len()).unwrap_or(0);
        assert!(n > 10_000, "{} is {n} bytes", f.display());
    }
    // A sector length of the user's.
    let out = compare(&light, &heavy, &["--sector", "1000"]);
    let (rows, _) = table(&out, "sectors of");
    assert_eq!(rows.len(), 5, "{out}");
    check_delta(&out, tb - ta);
}

#[test]
fn two_corners_in_time_get_the_time_difference_along_s() {
    let dir = scratch("corner");
    let (open, ta) = solve(&dir, "models/corner90.vdm", "corner90_open", "open", &[]);
    let (lsd, tb) = solve(&dir, "models/corner90.vdm", "corner90_lsd", "lsd", &[]);
    let out = compare(&open, &lsd, &["--sector", "20"]);
    // The report of before is still there.
    assert!(
        out.contains("largest differences (B - A, on s [m]"),
        "{out}"
    );
    assert!(out.contains("braking (b > 0.05) on s [m]"), "{out}");
    check_delta(&out, tb - ta);
    // The limited-slip car loses a little into the corner and gains out of it.
    let (rows, _) = table(&out, "where the gap changes trend");
    assert!(rows.len() >= 2, "{out}");
    assert!(rows[0] > 0.0 && rows[rows.len() - 1] < 0.0, "{out}");
    // A stretch shorter than 1 km gets five sectors by default.
    let out = compare(&open, &lsd, &[]);
    assert_eq!(table(&out, "sectors of").0.len(), 5, "{out}");
    // The same corner solved in s: the derivatives mean other things.
    let (in_s, ts) = solve(&dir, "models/corner90.vdm", "corner90_lsd_s", "in_s", &[]);
    let out = compare(&lsd, &in_s, &[]);
    assert!(
        out.contains("not compared, d/dt in A (solved in time) and d/ds in B (solved in s): "),
        "{out}"
    );
    // Said as a warning too; the track is the same.
    assert!(
        out.contains(
            "warning: the independent variables differ: B is solved in arc length s \
             (`independent s`), A in time"
        ),
        "{out}"
    );
    assert!(!out.contains("different tracks"), "{out}");
    assert!(
        out.contains("only in B (not compared): Xdot, Ydot"),
        "{out}"
    );
    check_delta(&out, ts - tb);
}

#[test]
fn missing_short_and_disjoint_trajectories_are_said_so() {
    let dir = scratch("missing");
    let (a, _) = solve(&dir, "models/laps.vdm", "catalunya_st_relaxed", "a", &[]);
    let mut j = json(&a);
    let t = j["trajectories"].as_object_mut().unwrap();
    t.remove("dv");
    let u: Vec<serde_json::Value> = t["u"].as_array().unwrap()[..10].to_vec();
    t.insert("u".into(), serde_json::Value::Array(u));
    let b = dir.join("b.json");
    std::fs::write(&b, j.to_string()).unwrap();
    let out = compare(&a, &b, &[]);
    assert!(out.contains("only in A (not compared): dv"), "{out}");
    assert!(
        out.contains(
            "not compared, a length other than the grid's: u (B has 10 values on a grid of 234)"
        ),
        "{out}"
    );
    // Neither is listed among the differences (as a difference of 0).
    let diffs = out
        .split("largest differences")
        .nth(1)
        .unwrap()
        .split("\n\n")
        .next()
        .unwrap();
    for l in diffs.lines() {
        let name = l.split_whitespace().next().unwrap_or("");
        assert!(name != "dv" && name != "u", "{l}");
    }
    // Swapped: only in B.
    let out = compare(&b, &a, &[]);
    assert!(out.contains("only in B (not compared): dv"), "{out}");
    assert!(
        out.contains("u (A has 10 values on a grid of 234)"),
        "{out}"
    );

    // B's track moved 10 km on: nothing overlaps.
    let mut j = json(&a);
    let s: Vec<f64> = j["trajectories"]["s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() + 10_000.0)
        .collect();
    j["trajectories"]["s"] = serde_json::json!(s);
    let far = dir.join("far.json");
    std::fs::write(&far, j.to_string()).unwrap();
    let out = compare(&a, &far, &[]);
    assert!(out.contains("the grids do not overlap"), "{out}");
    assert!(out.contains("no trajectory compared"), "{out}");
    assert!(
        out.contains("not computed: the grids do not overlap"),
        "{out}"
    );

    // Half a lap on: compared on the common stretch only.
    let mut j = json(&a);
    let s: Vec<f64> = j["trajectories"]["s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() + 2000.0)
        .collect();
    j["trajectories"]["s"] = serde_json::json!(s);
    let half = dir.join("half.json");
    std::fs::write(&half, j.to_string()).unwrap();
    let out = compare(&a, &half, &[]);
    assert!(
        out.contains("compared on the common stretch s [m] = 2000.000 .. 4647.101 only"),
        "{out}"
    );
    assert!(
        out.contains("on the common stretch s = 2000.000 .. 4647.101 m"),
        "{out}"
    );
}

#[test]
fn results_without_a_track_keep_the_report_without_a_time_difference() {
    let dir = scratch("time");
    let (a, _) = solve(
        &dir,
        "models/stepsteer.vdm",
        "stepsteer_mf",
        "a",
        &["--nodes", "50"],
    );
    let (b, _) = solve(
        &dir,
        "models/stepsteer.vdm",
        "stepsteer_transient",
        "b",
        &["--nodes", "50"],
    );
    let out = compare(&a, &b, &[]);
    assert!(out.contains("largest differences (B - A, on t/T"), "{out}");
    assert!(!out.contains("time difference along the track"), "{out}");
    // The transient model's extra states are named, not compared as zero.
    assert!(out.contains("only in B (not compared):"), "{out}");
    // --plot needs an arc length.
    let o = vdm(&[
        "compare",
        a.to_str().unwrap(),
        b.to_str().unwrap(),
        "--plot",
        dir.join("figs").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        text(&o).contains("no time difference to draw"),
        "{}",
        text(&o)
    );
}

/// The cart of `tests/fixtures/sweep.vdm` solved into `dir/cart.json`
/// (no track: compared on t/T).
fn cart(dir: &Path) -> PathBuf {
    solve(dir, "tests/fixtures/sweep.vdm", "cart_time", "cart", &[]).0
}

/// A copy of `from` as `dir/NAME`, its JSON changed by `edit`.
fn edited(from: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> PathBuf {
    let mut j = json(from);
    edit(&mut j);
    let path = from.with_file_name(name);
    std::fs::write(&path, j.to_string()).unwrap();
    path
}

/// The rows of the table of largest differences, split into their columns.
fn table_rows(out: &str) -> Vec<Vec<String>> {
    out.split("largest differences")
        .nth(1)
        .unwrap_or("")
        .split("\n\n")
        .next()
        .unwrap()
        .lines()
        .skip(2)
        .map(|l| l.split_whitespace().map(str::to_string).collect())
        .collect()
}

/// The rows of the table of largest differences: their variables.
fn compared(out: &str) -> Vec<String> {
    table_rows(out)
        .into_iter()
        .filter_map(|r| r.into_iter().next())
        .collect()
}

#[test]
fn trajectories_with_values_that_are_not_finite_are_not_compared() {
    let dir = scratch("nonfinite");
    let a = cart(&dir);
    let n = json(&a)["trajectories"]["v"].as_array().unwrap().len();
    // `v` all null (a diverged result writes non-finite values as null),
    // `u` null at one node.
    let b = edited(&a, "b.json", |j| {
        let t = &mut j["trajectories"];
        t["v"] = serde_json::Value::Array(vec![serde_json::Value::Null; n]);
        t["u"][3] = serde_json::Value::Null;
    });
    let out = compare(&a, &b, &["--top", "100"]);
    assert!(
        out.contains(&format!(
            "not compared, values that are not finite: u (B: 1 of {n} values not finite), v (B has no finite value)"
        )),
        "{out}"
    );
    let rows = compared(&out);
    assert!(rows.contains(&"p".to_string()), "{out}");
    assert!(!rows.iter().any(|r| r == "u" || r == "v"), "{out}");
    // Swapped: the same, as A's.
    let out = compare(&b, &a, &[]);
    assert!(out.contains("v (A has no finite value)"), "{out}");
    // A grid with a value that is not finite: nothing can be placed on it.
    let c = edited(&a, "c.json", |j| {
        j["trajectories"]["time"][5] = serde_json::Value::Null;
    });
    let out = compare(&a, &c, &[]);
    assert!(
        out.contains("the `time` of B has values that are not finite: no trajectory compared"),
        "{out}"
    );
    assert!(compared(&out).is_empty(), "{out}");
}

#[test]
fn bad_sector_and_swing_values_are_usage_errors() {
    let dir = scratch("options");
    let a = cart(&dir);
    let (a, b) = (a.to_str().unwrap(), a.to_str().unwrap());
    for (opt, value) in [
        ("--sector", "0"),
        ("--sector", "-5"),
        ("--sector", "nan"),
        ("--sector", "inf"),
        ("--sector", "abc"),
        ("--min-swing", "-0.001"),
        ("--min-swing", "nan"),
        ("--min-swing", "inf"),
    ] {
        let o = vdm(&["compare", a, b, opt, value]);
        let t = text(&o);
        assert_eq!(o.status.code(), Some(64), "{opt} {value}: {t}");
        assert!(
            t.contains(opt) && t.contains("finite"),
            "{opt} {value}: {t}"
        );
    }
    let o = vdm(&["compare", a, b, "--min-swing", "0"]);
    assert!(o.status.success(), "{}", text(&o));
}

#[test]
fn huge_and_tiny_option_values_are_printed_in_scientific_notation() {
    let dir = scratch("numbers");
    let a = cart(&dir);
    // An arc length of the cart's progress: the time difference along `s`.
    let a = edited(&a, "a.json", |j| {
        let p = j["trajectories"]["p"].clone();
        j["trajectories"]["s"] = p;
        j["units"]["s"] = "m".into();
    });
    let out = compare(&a, &a, &["--sector", "1e-300", "--min-swing", "1e300"]);
    assert!(
        out.contains("no sector table: sectors of 1e-300 m make more than 10 000 of them"),
        "{out}"
    );
    assert!(out.contains("swings of at least 1e300 s"), "{out}");
    assert!(!out.contains("000000000000"), "{out}");
}

/// The standard error of `vdm compare A B`, which must succeed.
fn compare_stderr(a: &Path, b: &Path) -> String {
    let o = vdm(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(o.status.success(), "vdm compare failed: {}", text(&o));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn results_on_other_tracks_are_compared_under_a_warning() {
    let dir = scratch("tracks");
    let ring = solve(&dir, "tests/fixtures/ring.vdm", "ring_lap", "ring", &[]).0;
    let centre = solve(
        &dir,
        "tests/fixtures/ring.vdm",
        "ring_centre_line",
        "centre",
        &[],
    )
    .0;
    let stadium = solve(
        &dir,
        "tests/fixtures/stadium.vdm",
        "centre_line",
        "stadium",
        &[],
    )
    .0;
    // The ring (314.159 m) against the stadium (388.496 m).
    let err = compare_stderr(&ring, &stadium);
    assert!(
        err.contains(
            "warning: A (ring_lap) and B (centre_line) are on different tracks \
             (A's is 314.159 m long, B's 388.496 m)"
        ),
        "{err}"
    );
    assert!(!err.contains("independent variables"), "{err}");
    // Two problems on the same track: no warning.
    let err = compare_stderr(&ring, &centre);
    assert!(!err.contains("warning"), "{err}");
    // The same length, another centre line (the ring turned by 90 degrees).
    let turned = edited(&ring, "turned.json", |j| {
        j["track"]["heading"] = serde_json::json!(std::f64::consts::FRAC_PI_2);
    });
    let err = compare_stderr(&ring, &turned);
    assert!(
        err.contains("are on different tracks (both are 314.159 m long, but their centre lines"),
        "{err}"
    );
    // Only one file records its track: it cannot be checked, and it is said.
    let bare = edited(&ring, "bare.json", |j| {
        j.as_object_mut().unwrap().remove("track");
    });
    let err = compare_stderr(&ring, &bare);
    assert!(
        err.contains("warning: only A's file records its track"),
        "{err}"
    );
    // The full tables are still printed.
    let out = compare(&ring, &stadium, &[]);
    assert!(out.contains("largest differences"), "{out}");
    assert!(out.contains("time difference along the track"), "{out}");
}

/// The `rel` column of the table of largest differences, in %, by variable.
fn rel_column(out: &str) -> Vec<(String, f64)> {
    table_rows(out)
        .into_iter()
        .map(|t| {
            let rel = t[3]
                .trim_end_matches('%')
                .parse()
                .unwrap_or_else(|_| panic!("{t:?}"));
            (t[0].clone(), rel)
        })
        .collect()
}

#[test]
fn a_nearly_constant_trajectory_gets_no_absurd_percentage() {
    let dir = scratch("constant");
    let cart = cart(&dir);
    let n = json(&cart)["trajectories"]["v"].as_array().unwrap().len();
    // `k` is 0 all along in A (a pedal never pressed), and pressed at one
    // node in B; `c` is 1 in A and 1 up to the solver's tolerance in B.
    let a = edited(&cart, "a.json", |j| {
        j["trajectories"]["k"] = serde_json::json!(vec![0.0; n]);
        j["trajectories"]["c"] = serde_json::json!(vec![1.0; n]);
    });
    let b = edited(&cart, "b.json", |j| {
        let mut k = vec![0.0; n];
        k[n / 2] = 0.5;
        j["trajectories"]["k"] = serde_json::json!(k);
        let c: Vec<f64> = (0..n).map(|i| 1.0 + 1e-9 * (i % 2) as f64).collect();
        j["trajectories"]["c"] = serde_json::json!(c);
    });
    let out = compare(&a, &b, &["--top", "100"]);
    let rows = rel_column(&out);
    let rel = |name: &str| {
        rows.iter()
            .find(|r| r.0 == name)
            .unwrap_or_else(|| panic!("no row {name}:\n{out}"))
            .1
    };
    // Against B's range (0.5), not A's (0).
    assert_eq!(rel("k"), 100.0, "{out}");
    // Against a tenth of its size: nothing.
    assert!(rel("c") < 0.01, "{out}");
    assert_eq!(rows[0].0, "k", "{out}");
    assert!(rows.iter().all(|r| r.1 <= 2000.0), "{out}");
    assert!(!out.contains("000000000"), "{out}");
}

#[test]
fn peaks_are_taken_on_the_common_stretch() {
    let dir = scratch("peaks");
    let cart = cart(&dir);
    // The cart's progress as an arc length, B half a unit on: they share
    // s = 0.5 .. 1. B's `v` has a spike at its last node, outside of it.
    let a = edited(&cart, "a.json", |j| {
        let p = j["trajectories"]["p"].clone();
        j["trajectories"]["s"] = p;
        j["units"]["s"] = "m".into();
    });
    let b = edited(&a, "b.json", |j| {
        let s: Vec<f64> = j["trajectories"]["s"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap() + 0.5)
            .collect();
        let n = s.len();
        j["trajectories"]["s"] = serde_json::json!(s);
        j["trajectories"]["v"][n - 1] = serde_json::json!(1e6);
    });
    let out = compare(&a, &b, &["--top", "100"]);
    assert!(out.contains("compared on the common stretch"), "{out}");
    let row = out
        .lines()
        .find(|l| l.starts_with("v "))
        .unwrap_or_else(|| panic!("no row v:\n{out}"));
    assert!(!row.contains("1.0000e6"), "{row}");
}
