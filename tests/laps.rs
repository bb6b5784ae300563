//! Laps: the spatial formulation (`independent s`) and periodic conditions.
//! A flying lap of a closed ring with a known optimum (from segments, and
//! from CSV points in both directions), the corner solved in
//! time and in s to the same minimum time, a coarse flying lap of a real
//! circuit (a CSV track) from no user guess, an open piece from guessed
//! speeds away from its own, and the statements that the formulation
//! refuses.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Solves `problem` of `file` (relative to the repository) from no guess,
/// with extra arguments; the result file.
fn solve(file: &str, problem: &str, extra: &[&str]) -> serde_json::Value {
    // One file per call: tests of the same problem run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!(
        "vdm-laps-{problem}-{}-{call}.json",
        std::process::id()
    ));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(root().join(file))
        .args(["--problem", problem, "--quiet", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(j["status"], "solved", "{problem}");
    j
}

fn series(j: &serde_json::Value, n: &str) -> Vec<f64> {
    j["trajectories"][n]
        .as_array()
        .unwrap_or_else(|| panic!("no trajectory {n}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The warnings of a result's last step (none when the file has no list).
fn warnings(j: &serde_json::Value) -> Vec<String> {
    let chain = j["chain"].as_array().unwrap();
    chain[chain.len() - 1]["warnings"]
        .as_array()
        .map(|w| w.iter().map(|v| v.as_str().unwrap().to_string()).collect())
        .unwrap_or_default()
}

/// `vdm check` of a source written to a temporary file: exit code, output.
fn check(name: &str, text: &str) -> (i32, String) {
    let dir = std::env::temp_dir().join(format!("vdm-laps-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join(name);
    std::fs::write(&f, text).unwrap();
    std::fs::copy(root().join("tests/fixtures/ring.vdm"), dir.join("ring.vdm")).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("check")
        .arg(Path::new(&f))
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr),
    )
}

#[test]
fn a_flying_lap_of_a_ring_keeps_to_the_inner_edge_at_the_grip_limit() {
    let j = solve("tests/fixtures/ring.vdm", "ring_lap", &[]);
    let exact = 2.0 * std::f64::consts::PI * (47.5f64 / 12.0).sqrt();
    let t = j["final_time"].as_f64().unwrap();
    assert!((t - exact).abs() < 1e-5 * exact, "T = {t}, exact {exact}");
    let (w, u, s) = (series(&j, "w"), series(&j, "u"), series(&j, "s"));
    // The ring turns left: its inner edge is on the left, w = +2.5 m.
    assert!(w.iter().all(|w| (w - 2.5).abs() < 1e-3), "{w:?}");
    let v = (12.0f64 * 47.5).sqrt();
    assert!(u.iter().all(|u| (u - v).abs() < 1e-3 * v), "{u:?}");
    // Periodic: the lap ends as it starts; the grid is the arc length.
    assert!((u[0] - u[u.len() - 1]).abs() < 1e-9);
    assert!((s[s.len() - 1] - 100.0 * std::f64::consts::PI).abs() < 1e-9);
    // The time is a state of the solution, from 0 to T.
    let time = series(&j, "time");
    assert!(time[0].abs() < 1e-9 && (time[time.len() - 1] - t).abs() < 1e-9);
}

#[test]
fn a_mesh_coarser_than_the_track_is_solved_with_a_warning() {
    // The ring on its own 100 intervals turns 3.6 degrees an interval: no
    // warning. On 6 it turns 60 degrees within each: the result says so.
    let j = solve("tests/fixtures/ring.vdm", "ring_lap", &[]);
    assert_eq!(warnings(&j), Vec::<String>::new());
    let j = solve("tests/fixtures/ring.vdm", "ring_lap", &["--nodes", "6"]);
    let w = warnings(&j);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("the mesh is coarse for the track: the centre line turns by 60 degrees within the interval from s = "),
        "{w:?}"
    );
}

#[test]
fn a_ring_from_points_solves_alike_in_both_directions_from_the_centre_line() {
    // A ring of radius 100 m as 60 CSV points, in one step from the
    // centre-line guess (20 m/s, no chain). From a guess with its curvature
    // control at 0 its Newton steps asked for dt/ds below zero (time
    // running backwards) and one direction stalled; now the guess follows
    // the centre line (`consistent.rs`) and no step may make dt/ds negative
    // (`Problem::positive_variables`): both reach the inner edge at the
    // grip limit.
    let exact = 2.0 * std::f64::consts::PI * (95.5f64 / 12.0).sqrt();
    let t: Vec<f64> = ["lap100", "lap100_cw"]
        .iter()
        .map(|p| {
            solve("tests/fixtures/ring100.vdm", p, &[])["final_time"]
                .as_f64()
                .unwrap()
        })
        .collect();
    assert!((t[0] - t[1]).abs() < 1e-6 * exact, "T = {t:?}");
    assert!(
        (t[0] - exact).abs() < 1e-3 * exact,
        "T = {}, exact circle {exact}",
        t[0]
    );
}

#[test]
fn a_figure_eight_solves_alike_both_ways_round_and_turns_through_zero() {
    // A circuit that crosses itself (`crossings 1;`, as Suzuka's bridge):
    // the spatial formulation follows the centre line, so the crossing
    // changes nothing along the lap. The curve is symmetric: the lap takes
    // the same time both ways round. Its heading ends where it started (a
    // figure eight turns through 0, a ring through a whole turn), and the
    // point reaches both edges (the lobes turn either way).
    let laps: Vec<serde_json::Value> = ["lap8", "lap8_reversed"]
        .iter()
        .map(|p| solve("tests/fixtures/figure8.vdm", p, &[]))
        .collect();
    let t: Vec<f64> = laps
        .iter()
        .map(|j| j["final_time"].as_f64().unwrap())
        .collect();
    assert!((t[0] - t[1]).abs() < 1e-6 * t[0], "T = {t:?}");
    for j in &laps {
        assert_eq!(j["status"], "solved");
        let psi = series(j, "psi");
        let turned = psi[psi.len() - 1] - psi[0];
        assert!(turned.abs() < 1e-6, "the heading turned by {turned} rad");
        let w = series(j, "w");
        let (lo, hi) = w
            .iter()
            .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        assert!(lo < -3.4 && hi > 3.4, "w in [{lo}, {hi}]");
    }
    // The centre line driven at the grip limit of its tightest bend
    // (12 m/s^2 at 1 / 0.02730 m) is a feasible lap: the optimum is faster.
    let feasible = 827.330 / (12.0f64 / 0.02730).sqrt();
    assert!(
        t[0] < feasible,
        "T = {}, the centre line at constant speed {feasible}",
        t[0]
    );
}

#[test]
fn the_centre_line_guess_sets_the_controls_that_follow_it() {
    // The guess at iteration 0 (`--max-iter 0`): the point mass's curvature
    // control is the ring's curvature at every point (its start value is
    // 0), so that its equations hold along the guessed lap.
    let out = std::env::temp_dir().join(format!("vdm-laps-guess-{}.json", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(root().join("tests/fixtures/ring.vdm"))
        .args([
            "--problem",
            "ring_lap",
            "--max-iter",
            "0",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(j["status"], "max_iterations");
    let c = series(&j, "c");
    assert!(c.iter().all(|c| (c - 0.02).abs() < 1e-9), "{c:?}");
    assert!(series(&j, "u").iter().all(|u| *u == 20.0));
}

#[test]
fn a_lap_held_on_the_centre_line_by_equal_bounds_is_the_exact_optimum() {
    // `bound w in [0 m, 0 m]` fixes a variable at every node: the solver
    // takes them as constants (not a tiny box whose multipliers could make
    // a poor point pass the convergence test).
    let j = solve("tests/fixtures/ring.vdm", "ring_centre_line", &[]);
    let exact = 2.0 * std::f64::consts::PI * (50.0f64 / 12.0).sqrt();
    let t = j["final_time"].as_f64().unwrap();
    assert!((t - exact).abs() < 1e-5 * exact, "T = {t}, exact {exact}");
    assert!(series(&j, "w").iter().all(|w| *w == 0.0));
    let its = j["iterations"].as_u64().unwrap();
    assert!(its < 60, "{its} iterations");
}

#[test]
fn a_stadium_lap_on_the_centre_line_solves_near_its_continuous_optimum() {
    // With the fixed offsets as a 1e-8 box this ended at the iteration
    // limit, T = 82.9 s.
    let j = solve(
        "tests/fixtures/stadium.vdm",
        "centre_line",
        &["--sensitivities"],
    );
    let t = j["final_time"].as_f64().unwrap();
    assert!((t - 17.775).abs() < 0.03, "T = {t}");
    assert!(series(&j, "w").iter().all(|w| *w == 0.0));
    let its = j["iterations"].as_u64().unwrap();
    assert!(its < 150, "{its} iterations");
    // More grip, less time; the fixed offsets cannot switch a bound (the
    // active-set check skips them), so few bounds are flagged.
    let grip = &j["sensitivities"][0];
    assert_eq!(grip["key"], "grip");
    assert!(grip["d_final_time"].as_f64().unwrap() < 0.0, "{grip}");
    let flagged = grip["active_set_changes"].as_u64().unwrap_or(0);
    assert!(flagged < 20, "{grip}");
}

#[test]
fn the_schemes_with_points_on_the_nodes_see_each_segments_own_curvature() {
    // On the centre line the point's path curvature must equal the track's
    // at every collocation point. A point on a node where a straight meets
    // an arc belongs to one interval, and samples the curvature inside it:
    // sampled at the node itself, the straight's last point saw the arc's,
    // so that the trapezoidal lap cut the corners (17.61 s at 100 intervals,
    // below the continuous 17.775 s) and Hermite-Simpson's was infeasible.
    for scheme in ["trapezoidal", "hermite_simpson"] {
        let j = solve(
            "tests/fixtures/stadium.vdm",
            "centre_line",
            &["--scheme", scheme],
        );
        assert_eq!(j["status"], "solved", "{scheme}");
        let t = j["final_time"].as_f64().unwrap();
        assert!((t - 17.775).abs() < 0.02, "{scheme}: T = {t}");
    }
}

#[test]
fn the_corner_in_time_and_in_s_has_the_same_minimum_time() {
    let t = solve("models/corner90.vdm", "corner90_lsd", &[]);
    let s = solve("models/corner90.vdm", "corner90_lsd_s", &[]);
    let (tt, ts) = (
        t["final_time"].as_f64().unwrap(),
        s["final_time"].as_f64().unwrap(),
    );
    assert!((tt - ts).abs() < 1e-4 * tt, "time {tt}, spatial {ts}");
    // The spatial result reports the pose as the time domain does (outputs
    // are evaluated at the collocation points and carried to the nodes).
    let (x, y) = (series(&s, "X"), series(&s, "Y"));
    assert!(
        (x[0] - 4.25).abs() < 1e-3 && y[0].abs() < 1e-3,
        "{} {}",
        x[0],
        y[0]
    );
    let w = series(&s, "w");
    assert!(w.iter().all(|w| w.abs() <= 4.25 + 1e-6));
}

#[test]
fn a_coarse_flying_lap_of_catalunya_solves_from_no_guess() {
    let j = solve("models/laps.vdm", "catalunya_st_relaxed", &[]);
    let t = j["final_time"].as_f64().unwrap();
    assert!(t > 100.0 && t < 150.0, "T = {t}");
    let (u, w, s) = (series(&j, "u"), series(&j, "w"), series(&j, "s"));
    assert!((u[0] - u[u.len() - 1]).abs() < 1e-6, "not periodic");
    assert!((w[0] - w[w.len() - 1]).abs() < 1e-6, "not periodic");
    assert!(
        (s[s.len() - 1] - 4647.0).abs() < 5.0,
        "length {}",
        s[s.len() - 1]
    );
    // Within the track's widths at every node (less the margin).
    assert!(w.iter().all(|w| w.abs() < 9.0));
    assert!(u.iter().cloned().fold(0.0, f64::max) > 30.0);
    // About 20 m an interval on average, by the default `mesh turning 50 m`:
    // the intervals on the straights are longer, those in the bends shorter,
    // the hairpin's before the last sector and the last chicane's (the
    // tightest) under 8 m, so no interval turns by more than 45 degrees (no
    // warning of a coarse mesh). Its yaw rate still rings from node to
    // node, as the chains' first steps may: they only seed the next.
    let h: Vec<f64> = s.windows(2).map(|p| p[1] - p[0]).collect();
    let longest = h.iter().cloned().fold(0.0, f64::max);
    assert!(longest > 24.0, "the longest interval {longest} m");
    for (&at, &len) in s.iter().zip(&h) {
        if (3490.0..3505.0).contains(&at) || (4140.0..4150.0).contains(&at) {
            assert!(len < 8.0, "an interval of {len} m at s = {at}");
        }
    }
    let w = warnings(&j);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("the solution rings: `r` alternates"),
        "{w:?}"
    );
    // On equal intervals of 20 m the hairpin turns by 68 degrees within one.
    let j = solve(
        "tests/fixtures/laps_uniform.vdm",
        "catalunya_st_relaxed_uniform",
        &[],
    );
    let w = warnings(&j);
    assert!(
        w.iter().any(|w| w.starts_with("the mesh is coarse for the track: the centre line turns by 68 degrees within the interval from s = 3490.3 m to 3510.3 m")),
        "{w:?}"
    );
}

#[test]
fn a_solution_on_another_mesh_of_as_many_intervals_is_interpolated_not_copied() {
    // The default mesh along the turning and equal intervals, both of 233
    // intervals: a step from one to the other reads the first solution
    // along `s` (its nodes sit elsewhere), and ends where the uniform lap
    // solved from its own guess does. Copied node by node (as on one grid)
    // the start had the car's states at the wrong places along the track.
    let direct = solve(
        "tests/fixtures/laps_uniform.vdm",
        "catalunya_st_relaxed_uniform",
        &[],
    );
    let after = solve(
        "tests/fixtures/laps_uniform.vdm",
        "catalunya_st_relaxed_uniform_after",
        &[],
    );
    let (a, b) = (
        direct["final_time"].as_f64().unwrap(),
        after["final_time"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 2e-3 * a, "T = {a} and {b}");
    let chain = after["chain"].as_array().unwrap();
    assert_eq!(chain.len(), 2);
    let its = chain[1]["iterations"].as_u64().unwrap();
    assert!(its < 150, "{its} iterations from the other mesh's solution");
}

#[test]
fn a_kart_track_at_the_scale_of_an_fsae_event_solves_with_both_models() {
    // Misano's kart track: 821 m, bends down to 13.5 m of radius, 7.5-10.9
    // m wide, with the reference laps' chains on about 20, 10 and 5 m per
    // interval along the turning (1.6 s for the four-wheel chain here).
    let st = solve("tests/fixtures/misano_kart.vdm", "kart_st", &[]);
    let lsd = solve("tests/fixtures/misano_kart.vdm", "kart_lsd", &[]);
    let (t_st, t_lsd) = (
        st["final_time"].as_f64().unwrap(),
        lsd["final_time"].as_f64().unwrap(),
    );
    // 36.065 and 36.403 s: the four-wheel car loses grip to its lateral
    // load transfer, as on the circuits.
    assert!((35.5..36.6).contains(&t_st), "single-track T = {t_st}");
    assert!(t_lsd > t_st && t_lsd < t_st + 1.0, "four-wheel T = {t_lsd}");
    for j in [&st, &lsd] {
        assert!(warnings(j).is_empty(), "{:?}", warnings(j));
        let (u, w) = (series(j, "u"), series(j, "w"));
        assert!((u[0] - u[u.len() - 1]).abs() < 1e-6, "not periodic");
        // Within the widths less the margin (at most 10.9 / 2 - 0.75 m).
        assert!(w.iter().all(|w| w.abs() < 4.7), "{w:?}");
        // About 13-14 m/s in the tightest bends, 31-32 on the straight.
        let (lo, hi) = u
            .iter()
            .fold((f64::MAX, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(
            lo > 11.0 && lo < 16.0 && hi > 28.0 && hi < 35.0,
            "u in [{lo}, {hi}]"
        );
    }
}

#[test]
fn an_open_piece_solves_from_guessed_speeds_away_from_its_own() {
    // The own-model hairpin (an open piece from a fixed 20 m/s, solved in
    // one step) guessed at half and at 1.25 times that speed: each first
    // attempt ends in a failed restoration phase, and the retry from a
    // smaller barrier parameter solves it (docs/solver.md, "Cases that do
    // not solve, or only after a retry").
    let text =
        std::fs::read_to_string(root().join("examples/own-model/models/hairpin.vdm")).unwrap();
    assert!(text.contains("guess centerline (speed = 20 m/s);"));
    for v in [10, 25] {
        let file = std::env::temp_dir().join(format!("vdm-hairpin-{v}-{}.vdm", std::process::id()));
        std::fs::write(
            &file,
            text.replace("(speed = 20 m/s)", &format!("(speed = {v} m/s)")),
        )
        .unwrap();
        let j = solve(file.to_str().unwrap(), "hairpin", &[]);
        std::fs::remove_file(&file).unwrap();
        assert_eq!(j["status"].as_str(), Some("solved"), "{v} m/s");
        let t = j["final_time"].as_f64().unwrap();
        assert!((t - 8.14195).abs() < 1e-4, "{v} m/s: T = {t}");
    }
}

#[test]
fn periodic_needs_s_and_a_closed_track() {
    let (code, out) = check(
        "p1.vdm",
        "import \"ring.vdm\";\nproblem p1 extends ring_lap {\n    independent time;\n}\n",
    );
    assert_eq!(code, 1, "{out}");
    assert!(
        out.contains("`periodic` needs the spatial formulation"),
        "{out}"
    );
    let (code, out) = check(
        "p2.vdm",
        "import \"ring.vdm\";\ntrack half { width 6 m; arc left 50 m 180 deg; }\nproblem p2 extends ring_lap {\n    track half;\n}\n",
    );
    assert_eq!(code, 1, "{out}");
    assert!(out.contains("which is not closed"), "{out}");
}

#[test]
fn the_spatial_formulation_refuses_what_it_cannot_honour() {
    let (code, out) = check(
        "p3.vdm",
        "import \"ring.vdm\";\nproblem p3 extends ring_open_piece {\n    initial X = 0 m;\n    bound s in [0 m, 10 m];\n    fix c = if time < 1 s then 0 [1/m] else 0.01 [1/m];\n}\nproblem p4 extends ring_open_piece {\n    independent t;\n}\nproblem p5 extends ring_open_piece {\n    independent time;\n    guess from ring_lap;\n}\n",
    );
    assert_eq!(code, 1, "{out}");
    for m in [
        "the position is (s, w)",
        "`bound s` is not available",
        "cannot depend on `time`",
        "unknown independent variable `t`",
        "`guess from` needs the same independent variable",
    ] {
        assert!(out.contains(m), "missing {m:?} in {out}");
    }
}

#[test]
fn nodes_fewer_than_the_pieces_of_the_track_are_refused_before_solving() {
    // `--nodes 1` on the stadium (four pieces) solved a lap of 388 m in
    // 24 us: its one midpoint lay where the arcs end, and no point saw them.
    let out = std::env::temp_dir().join(format!("vdm-laps-nodes-{}.json", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(root().join("tests/fixtures/stadium.vdm"))
        .args(["--problem", "centre_line", "--nodes", "3", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("a grid of 3 intervals cannot give each of the 4 pieces")
            && err.contains("use at least 4"),
        "{err}"
    );
    assert!(!out.exists(), "no result file");
    let j = solve(
        "tests/fixtures/stadium.vdm",
        "centre_line",
        &["--nodes", "8"],
    );
    // Eight intervals: nine nodes.
    assert_eq!(j["nodes"].as_u64(), Some(9));
}

#[test]
fn the_pose_of_a_spatial_result_agrees_with_its_offset_at_every_node() {
    // The ring's centre is (0, 50 m): a node at offset w lies at 50 m - w
    // from it. Outputs carried from the collocation points put the pose
    // 0.58 m inside the line at 20 intervals (1.71 m off at s = 0); they
    // are now evaluated at the nodes.
    let j = solve("tests/fixtures/ring.vdm", "ring_lap", &["--nodes", "20"]);
    let (x, y, w) = (series(&j, "X"), series(&j, "Y"), series(&j, "w"));
    for k in 0..x.len() {
        let r = x[k].hypot(y[k] - 50.0);
        assert!(
            (r - (50.0 - w[k])).abs() < 1e-9,
            "node {k}: {r} m from the centre, w = {}",
            w[k]
        );
    }
}
