//! `vdm plot` end to end: figures of real solutions (single-track simulation,
//! single-track on a track, four-wheel car on the 90-degree corner, two
//! solutions compared, a coarse lap of Catalunya in the spatial formulation),
//! as PNG and SVG files with the right signatures; figures a model cannot
//! give are skipped with a note; bad input is a clear error, never a panic;
//! two solutions that cannot share an axis are not overlaid, a variable in
//! other units is drawn for the first only, and a trajectory that cannot be
//! drawn is named. A result whose solve did not converge says so in the
//! title of every figure (per result with `--compare`) and in a warning.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vdm-plot-{}-{name}", std::process::id()));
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
/// `dir/OUT.json` (a result file is written even when the iteration limit
/// stops the solve).
fn solve(dir: &Path, file: &str, problem: &str, out: &str, extra: &[&str]) -> PathBuf {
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
    assert!(path.exists(), "no result: {}", text(&o));
    path
}

/// A copy of result file `result` without its `track` key (as a file of
/// another tool, or of an older vdm, may be): `vdm solve` writes the track.
fn without_track(result: &Path) -> PathBuf {
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(result).unwrap()).unwrap();
    assert!(j.get("track").is_some(), "vdm solve wrote no track");
    j.as_object_mut().unwrap().remove("track");
    let out = result.with_file_name("without_track.json");
    std::fs::write(&out, j.to_string()).unwrap();
    out
}

fn plot(result: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "plot",
        result.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let o = vdm(&args);
    assert!(o.status.success(), "vdm plot failed: {}", text(&o));
    o
}

/// Asserts `dir/NAME.png` is a PNG and `dir/NAME.svg` an SVG, both non-empty.
fn assert_figure(dir: &Path, name: &str) {
    let png =
        std::fs::read(dir.join(format!("{name}.png"))).unwrap_or_else(|_| panic!("no {name}.png"));
    assert!(png.len() > 1000, "{name}.png is {} bytes", png.len());
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png is not a PNG");
    let svg = std::fs::read_to_string(dir.join(format!("{name}.svg")))
        .unwrap_or_else(|_| panic!("no {name}.svg"));
    assert!(
        svg.trim_start().starts_with("<svg"),
        "{name}.svg has no <svg> root"
    );
    assert!(
        svg.trim_end().ends_with("</svg>"),
        "{name}.svg is not closed"
    );
    assert!(svg.contains("<polyline") || svg.contains("<path") || svg.contains("<line"));
}

#[test]
fn single_track_simulation_draws_its_figures_and_skips_the_four_wheel_ones() {
    let dir = scratch("stepsteer");
    let result = solve(
        &dir,
        "models/stepsteer.vdm",
        "stepsteer_mf",
        "step",
        &["--nodes", "50"],
    );
    let figs = dir.join("figs");
    let o = plot(&result, &figs, &[]);
    let out = text(&o);
    for name in [
        "trajectory",
        "steering",
        "vertical_loads",
        "wheel_speeds",
        "speeds",
    ] {
        assert_figure(&figs, name);
        assert!(
            out.contains(&format!("{name}.png")),
            "not listed: {name}\n{out}"
        );
    }
    for name in ["pedals", "friction_circles", "tyre_forces", "drive_torques"] {
        assert!(!figs.join(format!("{name}.png")).exists(), "{name} drawn");
        assert!(
            out.contains(&format!("skipped {name}")),
            "no note for {name}:\n{out}"
        );
    }
    // No `--file`: the slips of the model's lets are not in the solution.
    assert!(out.contains("skipped slips"), "{out}");
    // Time is the abscissa of a problem without a track.
    let svg = std::fs::read_to_string(figs.join("speeds.svg")).unwrap();
    assert!(svg.contains("time [s]") && svg.contains("yaw rate r [rad/s]"));
}

#[test]
fn track_problem_gets_its_edges_and_slips_from_the_vdm_file() {
    let dir = scratch("halfcircle");
    let result = solve(
        &dir,
        "models/halfcircle.vdm",
        "halfcircle_linear_40",
        "hc",
        &["--nodes", "40"],
    );
    // The result carries its track: the edges without the .vdm file.
    let own = plot(&result, &dir.join("own"), &["--format", "png"]);
    assert!(
        !text(&own).contains("without the track edges"),
        "{}",
        text(&own)
    );
    let bare = plot(
        &without_track(&result),
        &dir.join("bare"),
        &["--format", "png"],
    );
    assert!(
        text(&bare).contains("without the track edges"),
        "{}",
        text(&bare)
    );
    assert!(
        !dir.join("bare/trajectory.svg").exists(),
        "--format png wrote SVG"
    );
    // A `track` key (a TrackDef, as the solution writer may add) gives the edges too.
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    j["track"] = serde_json::json!({
        "start": [0.0, 0.0], "heading": 0.0, "width": 6.0, "margin": 0.0,
        "pieces": [{"arc": {"radius": 40.0, "angle": std::f64::consts::PI}}]
    });
    let keyed = dir.join("keyed.json");
    std::fs::write(&keyed, j.to_string()).unwrap();
    let o = plot(&keyed, &dir.join("keyed"), &["--format", "svg"]);
    assert!(
        !text(&o).contains("without the track edges"),
        "{}",
        text(&o)
    );
    let svg = std::fs::read_to_string(dir.join("keyed/trajectory.svg")).unwrap();
    assert!(svg.contains("track edges"));
    let figs = dir.join("figs");
    let file = root().join("models/halfcircle.vdm");
    let o = plot(&result, &figs, &["--file", file.to_str().unwrap()]);
    let out = text(&o);
    assert!(
        out.contains("recomputed from the model: sy1, sx2, sy2"),
        "{out}"
    );
    assert!(!out.contains("without the track edges"), "{out}");
    assert_figure(&figs, "trajectory");
    assert_figure(&figs, "slips");
    let svg = std::fs::read_to_string(figs.join("trajectory.svg")).unwrap();
    assert!(svg.contains("track edges") && svg.contains("centre line"));
    let slips = std::fs::read_to_string(figs.join("slips.svg")).unwrap();
    assert!(slips.contains("s [m]") && slips.contains("front axle"));
}

#[test]
fn four_wheel_solutions_get_friction_circles_and_overlay() {
    let dir = scratch("corner90");
    let kin = solve(
        &dir,
        "models/corner90.vdm",
        "corner90_kinematic",
        "kin",
        &["--nodes", "20", "--max-iter", "40"],
    );
    let g = kin.to_str().unwrap().to_string();
    let common = ["--nodes", "20", "--max-iter", "15", "--guess", g.as_str()];
    let open = solve(
        &dir,
        "models/corner90.vdm",
        "corner90_open",
        "open",
        &common,
    );
    let lsd = solve(&dir, "models/corner90.vdm", "corner90_lsd", "lsd", &common);
    let file = root().join("models/corner90.vdm");
    let figs = dir.join("figs");
    let o = plot(
        &open,
        &figs,
        &[
            "--file",
            file.to_str().unwrap(),
            "--compare",
            lsd.to_str().unwrap(),
        ],
    );
    let out = text(&o);
    assert!(!out.contains("skipped"), "{out}");
    for name in [
        "trajectory",
        "pedals",
        "steering",
        "slips",
        "tyre_forces",
        "vertical_loads",
        "wheel_speeds",
        "drive_torques",
        "speeds",
        "friction_circles",
    ] {
        assert_figure(&figs, name);
    }
    let fc = std::fs::read_to_string(figs.join("friction_circles.svg")).unwrap();
    for s in [
        "front left",
        "rear right",
        "unit circle = friction limit",
        "corner90_open",
        "corner90_lsd",
    ] {
        assert!(fc.contains(s), "friction_circles.svg lacks {s}");
    }
    // The kinematic model's front tyres roll freely (no Fx): two circles.
    let kfigs = dir.join("kin");
    let o = plot(&kin, &kfigs, &["--file", file.to_str().unwrap()]);
    let out = text(&o);
    // Its implied throttle and brake (outputs `a`, `b`) are plotted as pedals.
    assert!(!out.contains("skipped pedals"), "{out}");
    assert_figure(&kfigs, "pedals");
    let fc = std::fs::read_to_string(kfigs.join("friction_circles.svg")).unwrap();
    assert!(fc.contains("rear left") && !fc.contains("front left"));
}

/// The bytes of `dir/NAME.png`, after checking the figure in both formats.
fn png_size(dir: &Path, name: &str) -> usize {
    assert_figure(dir, name);
    std::fs::read(dir.join(format!("{name}.png")))
        .unwrap()
        .len()
}

#[test]
fn a_lap_gets_the_race_engineers_figures() {
    let dir = scratch("lap");
    let result = solve(&dir, "models/laps.vdm", "catalunya_st_relaxed", "lap", &[]);
    let file = root().join("models/laps.vdm");
    let figs = dir.join("figs");
    let o = plot(&result, &figs, &["--file", file.to_str().unwrap()]);
    let out = text(&o);
    assert!(!out.contains("without the track edges"), "{out}");
    assert!(
        out.contains("recomputed from the model: sx1, sy1, sx2, sy2"),
        "{out}"
    );
    // The circuit maps are large pictures (a 4.6 km lap in colour), the
    // traces against s wide ones.
    for (name, bytes) in [
        ("map_speed", 60_000),
        ("map_pedals", 60_000),
        ("speed", 20_000),
        ("gg", 20_000),
        ("offset", 20_000),
        ("slips", 20_000),
        ("vertical_loads", 20_000),
        ("pedals", 10_000),
    ] {
        let n = png_size(&figs, name);
        assert!(n > bytes, "{name}.png is only {n} bytes");
    }
    // The lap's maps replace the corner's trajectory figure.
    assert!(!figs.join("trajectory.png").exists());
    let svg = |n: &str| std::fs::read_to_string(figs.join(format!("{n}.svg"))).unwrap();
    let map = svg("map_speed");
    for s in [
        "track edges",
        "centre line",
        "speed u [m/s]",
        "start, s = 0 m",
        "every 500 m of s",
        "2500",
    ] {
        assert!(map.contains(s), "map_speed.svg lacks {s}");
    }
    assert!(svg("map_pedals").contains("throttle a (green)"));
    let gg = svg("gg");
    for s in [
        "lateral acceleration ay [m/s²]",
        "longitudinal acceleration ax [m/s²]",
        "1 g",
    ] {
        assert!(gg.contains(s), "gg.svg lacks {s}");
    }
    // One dot per collocation point of the midpoint lap (233 intervals),
    // coloured: where the model holds, not the nodes.
    assert!(gg.contains("one dot per collocation point"), "gg.svg title");
    assert!(
        gg.matches("<circle").count() >= 233,
        "gg.svg has too few dots"
    );
    let offset = svg("offset");
    assert!(offset.contains("lateral offset w [m] (left +)") && offset.contains("track edges"));
    assert!(offset.contains("edges - margin (0.75 m)"));
    let speed = svg("speed");
    assert!(speed.contains("s [m]") && speed.contains("speed u [m/s]"));

    // The result carries its track: the edges without the .vdm file.
    let own = plot(&result, &dir.join("own"), &["--format", "svg"]);
    assert!(
        !text(&own).contains("without the track edges"),
        "{}",
        text(&own)
    );
    // Without a track (in the file or from the .vdm) the maps draw the
    // solution's centre line and say that the edges need it.
    let bare = plot(
        &without_track(&result),
        &dir.join("bare"),
        &["--format", "svg"],
    );
    let out = text(&bare);
    assert!(
        out.contains("map_speed: drawn without the track edges"),
        "{out}"
    );
    assert!(
        out.contains("offset: drawn without the track edges"),
        "{out}"
    );
    let map = std::fs::read_to_string(dir.join("bare/map_speed.svg")).unwrap();
    assert!(map.contains("centre line") && !map.contains("track edges"));

    // A `track` key holding the CSV track (a Track serialized through its
    // PointsDef) gives the edges, varying along s, without the .vdm file.
    let csv = std::fs::read_to_string(root().join("models/tracks/Catalunya.csv")).unwrap();
    let track = vdm_runtime::track::Track::from_csv(&csv, true, 0.1, 0.75).unwrap();
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&result).unwrap()).unwrap();
    j["track"] = serde_json::to_value(&track).unwrap();
    assert!(
        j["track"]["points"].is_array(),
        "not a PointsDef: {}",
        j["track"]
    );
    let keyed = dir.join("keyed.json");
    std::fs::write(&keyed, j.to_string()).unwrap();
    let o = plot(&keyed, &dir.join("keyed"), &["--format", "svg"]);
    assert!(
        !text(&o).contains("without the track edges"),
        "{}",
        text(&o)
    );
    let offset = std::fs::read_to_string(dir.join("keyed/offset.svg")).unwrap();
    assert!(offset.contains("track edges"));
}

#[test]
fn two_laps_get_the_time_difference_along_s() {
    let dir = scratch("laps2");
    let light = solve(
        &dir,
        "models/laps.vdm",
        "catalunya_st_relaxed",
        "light",
        &[],
    );
    let toml = dir.join("heavy.toml");
    std::fs::write(&toml, "[chassis]\nm = 300.0\n").unwrap();
    let heavy = solve(
        &dir,
        "models/laps.vdm",
        "catalunya_st_relaxed",
        "heavy",
        &["--params", toml.to_str().unwrap()],
    );
    let figs = dir.join("figs");
    let o = plot(
        &light,
        &figs,
        &["--compare", heavy.to_str().unwrap(), "--format", "svg"],
    );
    let out = text(&o);
    assert!(out.contains("delta_time.svg"), "{out}");
    let svg = std::fs::read_to_string(figs.join("delta_time.svg")).unwrap();
    for s in [
        "time difference t_B - t_A [s]",
        "heavy (B) - light (A)",
        "speed u [m/s]",
    ] {
        assert!(svg.contains(s), "delta_time.svg lacks {s}");
    }
    // One map per lap.
    let map = std::fs::read_to_string(figs.join("map_speed.svg")).unwrap();
    assert!(
        map.contains(">light<") || map.contains("light\n"),
        "no panel title light"
    );
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = scratch("bad");
    let cases: [(&str, Option<&str>, &str); 4] = [
        ("missing.json", None, "cannot read"),
        ("text.json", Some("this is no JSON"), "not JSON"),
        (
            "other.json",
            Some("{\"a\": 1}"),
            "not a solution: missing key `trajectories`",
        ),
        (
            "empty.json",
            Some(
                r#"{"problem": "p", "model": "m", "status": "solved", "final_time": 1,
                "objective": 0, "iterations": 0, "solve_seconds": 0, "nodes": 0,
                "scheme": "midpoint", "trajectories": {}}"#,
            ),
            "the solution has no trajectories",
        ),
    ];
    for (name, body, expected) in cases {
        let path = dir.join(name);
        if let Some(b) = body {
            std::fs::write(&path, b).unwrap();
        }
        let o = vdm(&[
            "plot",
            path.to_str().unwrap(),
            "--out",
            dir.join("f").to_str().unwrap(),
        ]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{name}: {err}");
        assert!(
            err.contains("error: ") && err.contains(expected),
            "{name}: {err}"
        );
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    assert!(!dir.join("f").exists(), "a failed plot made its folder");
}

#[test]
fn a_result_with_sensitivities_draws_their_tornado_chart() {
    let dir = scratch("sensitivity");
    let with = solve(
        &dir,
        "models/corner90.vdm",
        "corner90_kinematic",
        "with",
        &["--sensitivities"],
    );
    let out = dir.join("with_figures");
    let o = plot(&with, &out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert_figure(&out, "sensitivity");
    // Without sensitivities there is no such figure.
    let without = solve(
        &dir,
        "models/corner90.vdm",
        "corner90_kinematic",
        "without",
        &[],
    );
    let out = dir.join("without_figures");
    let o = plot(&without, &out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(!out.join("sensitivity.png").exists());
}

/// The cart of `tests/fixtures/sweep.vdm` solved into `dir/cart.json`, and
/// a copy of it as `dir/NAME` changed by `edit`.
fn cart_and(dir: &Path, name: &str, edit: impl Fn(&mut serde_json::Value)) -> (PathBuf, PathBuf) {
    let path = dir.join("cart.json");
    let model = root().join("tests/fixtures/sweep.vdm");
    let o = vdm(&[
        "solve",
        model.to_str().unwrap(),
        "--problem",
        "cart_time",
        "--quiet",
        "--out",
        path.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "solve failed: {}", text(&o));
    let mut j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(&mut j);
    let other = dir.join(name);
    std::fs::write(&other, j.to_string()).unwrap();
    (path, other)
}

#[test]
fn an_overlay_needs_one_abscissa_and_draws_a_variable_only_where_the_units_agree() {
    let dir = scratch("overlay");
    // One with an arc length `s`, one without: against s or against time?
    let (cart, with_s) = cart_and(&dir, "with_s.json", |j| {
        let p = j["trajectories"]["p"].clone();
        j["trajectories"]["s"] = p;
        j["units"]["s"] = "m".into();
    });
    let figs = dir.join("figs_s");
    let o = vdm(&[
        "plot",
        with_s.to_str().unwrap(),
        "--compare",
        cart.to_str().unwrap(),
        "--out",
        figs.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(
        err.contains(&format!(
            "{} has an arc length `s` and {} has not",
            with_s.display(),
            cart.display()
        )) && err.contains("cannot be overlaid"),
        "{err}"
    );
    assert!(!figs.exists(), "a refused plot made its folder");
    // The same name in another unit (a car's speed `u` against the cart's
    // control `u`): drawn for the first only, and said so.
    let (cart, speed) = cart_and(&dir, "speed.json", |j| {
        j["units"]["u"] = "m/s".into();
    });
    let figs = dir.join("figs_units");
    let o = plot(&cart, &figs, &["--compare", speed.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains(&format!(
            "note: not overlaid, the units differ (drawn for {} only): u ([-] in {}, [m/s] in {})",
            cart.display(),
            cart.display(),
            speed.display()
        )),
        "{out}"
    );
    assert_figure(&figs, "speeds");
}

#[test]
fn trajectories_of_another_length_or_without_a_finite_value_are_named() {
    let dir = scratch("unusable");
    let (_, bad) = cart_and(&dir, "bad.json", |j| {
        let t = &mut j["trajectories"];
        let n = t["v"].as_array().unwrap().len();
        let u: Vec<serde_json::Value> = t["u"].as_array().unwrap()[..5].to_vec();
        t["u"] = serde_json::Value::Array(u);
        t["v"] = serde_json::Value::Array(vec![serde_json::Value::Null; n]);
    });
    let o = vdm(&[
        "plot",
        bad.to_str().unwrap(),
        "--out",
        dir.join("figs").to_str().unwrap(),
    ]);
    let out = text(&o);
    assert!(
        out.contains(&format!(
            "note: {}: left out of every figure: u (5 values on a grid of 41), v (no finite value)",
            bad.display()
        )),
        "{out}"
    );
}

/// The title of an SVG figure: the text of its first `<text>` element.
fn svg_title(svg: &str) -> String {
    let at = svg.find("<text").expect("an SVG without text");
    let rest = &svg[at..];
    let start = rest.find('>').unwrap() + 1;
    let end = rest.find("</text>").unwrap();
    rest[start..end].trim().to_string()
}

/// The titles of every SVG figure in `dir`, by file name.
fn svg_titles(dir: &Path) -> Vec<(String, String)> {
    let mut out: Vec<(String, String)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "svg"))
        .map(|p| {
            let svg = std::fs::read_to_string(&p).unwrap();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                svg_title(&svg),
            )
        })
        .collect();
    out.sort();
    out
}

#[test]
fn a_result_that_did_not_converge_says_so_in_every_title() {
    let dir = scratch("unconverged");
    let solve_ring =
        |out: &str, extra: &[&str]| solve(&dir, "tests/fixtures/ring.vdm", "ring_lap", out, extra);
    // A lap stopped after 3 iterations: a result file all the same.
    let stopped = solve_ring("stopped", &["--max-iter", "3"]);
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stopped).unwrap()).unwrap();
    assert_eq!(j["status"], "max_iterations");
    let solved = solve_ring("solved", &[]);
    let mark = "[NOT AN OPTIMUM: status max_iterations]";

    let figs = dir.join("stopped_figs");
    let o = plot(&stopped, &figs, &["--format", "svg"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&format!(
            "warning: {}: its solve ended max_iterations, not at an optimum",
            stopped.display()
        )),
        "{err}"
    );
    let titles = svg_titles(&figs);
    // The lap's figures: the map, speed, offset, ...
    for name in ["map_speed.svg", "speed.svg", "offset.svg"] {
        assert!(titles.iter().any(|t| t.0 == name), "no {name}: {titles:?}");
    }
    for (name, title) in &titles {
        assert!(title.contains(mark), "{name}: {title}");
    }

    // The converged lap: nothing of the kind.
    let figs = dir.join("solved_figs");
    let o = plot(&solved, &figs, &["--format", "svg"]);
    assert!(!text(&o).contains("not at an optimum"), "{}", text(&o));
    for (name, title) in svg_titles(&figs) {
        assert!(!title.contains("NOT AN OPTIMUM"), "{name}: {title}");
    }

    // Overlaid: each result's own status, after its own name.
    let figs = dir.join("both_figs");
    plot(
        &solved,
        &figs,
        &["--compare", stopped.to_str().unwrap(), "--format", "svg"],
    );
    let titles = svg_titles(&figs);
    assert!(titles.iter().any(|t| t.0 == "delta_time.svg"), "{titles:?}");
    for (name, title) in &titles {
        assert!(
            title.contains(&format!("stopped {mark}")),
            "{name}: {title}"
        );
        assert!(
            !title.contains(&format!("solved {mark}")),
            "{name}: {title}"
        );
    }
    // The map of each lap is titled with its own name.
    let map = std::fs::read_to_string(figs.join("map_speed.svg")).unwrap();
    assert!(map.contains(&format!("stopped {mark}")), "no panel title");

    // A result in time (the cart) whose file says it stalled.
    let (_, stalled) = cart_and(&dir, "stalled.json", |j| {
        j["status"] = "stalled".into();
    });
    let figs = dir.join("stalled_figs");
    plot(&stalled, &figs, &["--format", "svg"]);
    let titles = svg_titles(&figs);
    assert!(!titles.is_empty());
    for (name, title) in &titles {
        assert!(
            title.contains("[NOT AN OPTIMUM: status stalled]"),
            "{name}: {title}"
        );
    }
}
