//! `vdm solve` end to end on the reference problems that need no homotopy
//! beyond what their blocks declare: the result files, their stable keys,
//! and physics the thesis reports (PROBLEMS.md section 3).

use std::path::PathBuf;
use std::process::Command;

fn solve(file: &str, problem: &str, extra: &[&str]) -> (serde_json::Value, std::process::Output) {
    // A folder per call: tests run in parallel and may solve the same problem.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir =
        std::env::temp_dir().join(format!("vdm-solve-{}-{call}-{problem}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join(format!("{problem}.json"));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            root.join("models").join(file).to_str().unwrap(),
            "--problem",
            problem,
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&out)
        .unwrap_or_else(|_| panic!("no result: {}", String::from_utf8_lossy(&o.stderr)));
    assert!(out.with_extension("csv").exists());
    (serde_json::from_str(&text).unwrap(), o)
}

fn series(j: &serde_json::Value, name: &str) -> Vec<f64> {
    j["trajectories"][name]
        .as_array()
        .unwrap_or_else(|| panic!("no trajectory {name}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

fn at(j: &serde_json::Value, name: &str, t: f64) -> f64 {
    let time = series(j, "time");
    let v = series(j, name);
    let k = time.iter().position(|x| *x >= t).unwrap();
    v[k]
}

#[test]
fn result_files_have_the_stable_keys() {
    let (j, o) = solve("stepsteer.vdm", "stepsteer_mf", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in [
        "problem",
        "model",
        "status",
        "final_time",
        "objective",
        "iterations",
        "solve_seconds",
        "nodes",
        "scheme",
        "trajectories",
    ] {
        assert!(j.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(j["status"], "solved");
    assert_eq!(j["problem"], "stepsteer_mf");
    assert_eq!(j["model"], "single_track_mf");
    assert_eq!(j["final_time"].as_f64().unwrap(), 1.0);
    // The linear algebra's work: at least one factorisation and one solve per
    // iteration, and the time they took.
    let st = &j["statistics"];
    let count = |k: &str| {
        st[k]
            .as_u64()
            .unwrap_or_else(|| panic!("statistics.{k}: {st}"))
    };
    let iterations = j["iterations"].as_u64().unwrap();
    assert!(count("factorizations") >= iterations, "{st}");
    assert!(count("kkt_solves") >= iterations, "{st}");
    let _ = count("refinement_products");
    for k in [
        "factorization_seconds",
        "kkt_solve_seconds",
        "function_seconds",
    ] {
        assert!(
            st[k].as_f64().is_some_and(|v| v > 0.0),
            "statistics.{k}: {st}"
        );
    }
    // The symbolic analysis is timed apart (zero where a step reuses the
    // previous step's, never absent).
    assert!(
        st["analysis_seconds"].as_f64().is_some_and(|v| v >= 0.0),
        "statistics.analysis_seconds: {st}"
    );
    for v in [
        "time", "X", "Y", "psi", "u", "v", "r", "dv", "omega2", "Y1_out", "Y2_out",
    ] {
        assert_eq!(series(&j, v).len(), series(&j, "time").len(), "{v}");
    }
}

#[test]
fn step_steer_transient_tyres_lag_then_agree() {
    let (mf, o1) = solve("stepsteer.vdm", "stepsteer_mf", &[]);
    let (tr, o2) = solve("stepsteer.vdm", "stepsteer_transient", &[]);
    assert!(o1.status.success() && o2.status.success());
    // The held steering steps at 0.1 s.
    assert_eq!(at(&mf, "dv", 0.05), 0.0);
    assert!((at(&mf, "dv", 0.5) - 0.04).abs() < 1e-12);
    // Shortly after the step the transient tyre builds its force later...
    let (y_mf, y_tr) = (at(&mf, "Y1_out", 0.105), at(&tr, "Y1_out", 0.105));
    assert!(
        y_tr < 0.7 * y_mf,
        "Y1 at 0.105 s: steady {y_mf}, transient {y_tr}"
    );
    let (r_mf, r_tr) = (at(&mf, "r", 0.11).abs(), at(&tr, "r", 0.11).abs());
    assert!(
        r_tr < 0.7 * r_mf,
        "r at 0.11 s: steady {r_mf}, transient {r_tr}"
    );
    // ...and after the first ~0.2 s the two agree.
    let (r_mf, r_tr) = (at(&mf, "r", 1.0), at(&tr, "r", 1.0));
    assert!(
        (r_mf - r_tr).abs() < 0.05 * r_mf.abs(),
        "r at 1 s: steady {r_mf}, transient {r_tr}"
    );
}

#[test]
fn half_circle_linear_40_is_driven_inside_the_track() {
    let (j, o) = solve("halfcircle.vdm", "halfcircle_linear_40", &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    assert_eq!(j["status"], "solved");
    let w = series(&j, "w");
    assert!(w.iter().all(|x| x.abs() <= 3.0 + 1e-6));
    // The rear wheel turns at 40 rad/s: u stays near omega2 R = 9.2 m/s, so T lies between
    // the inner edge (radius 37 m) and the outer edge (43 m) at that speed.
    let t = j["final_time"].as_f64().unwrap();
    let u = 40.0 * 0.23;
    assert!(
        t > 0.9 * 37.0 * std::f64::consts::PI / u && t < 43.0 * std::f64::consts::PI / u,
        "T = {t}"
    );
    let s = series(&j, "s");
    assert!((s[s.len() - 1] - 40.0 * std::f64::consts::PI).abs() < 1e-6);
}

#[test]
fn a_misspelt_parameter_file_key_is_an_error() {
    let dir = std::env::temp_dir().join(format!("vdm-params-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("bad.toml");
    std::fs::write(&f, "[chassis]\nmass = 300\n").unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            root.join("models/stepsteer.vdm").to_str().unwrap(),
            "--problem",
            "stepsteer_mf",
            "--out",
        ])
        .arg(dir.join("r.json"))
        .arg("--params")
        .arg(&f)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("chassis.mass"), "{err}");
}

#[test]
fn compare_reports_where_two_solutions_differ() {
    let dir = std::env::temp_dir().join(format!("vdm-compare-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    for p in ["stepsteer_mf", "stepsteer_transient"] {
        let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
            .args([
                "solve",
                root.join("models/stepsteer.vdm").to_str().unwrap(),
                "--problem",
                p,
                "--quiet",
                "--out",
            ])
            .arg(dir.join(format!("{p}.json")))
            .output()
            .unwrap();
        assert!(o.status.success());
    }
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("compare")
        .arg(dir.join("stepsteer_mf.json"))
        .arg(dir.join("stepsteer_transient.json"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("final time: B - A = +0.000000 s"), "{text}");
    // The lateral forces differ most, right after the step (t/T near 0.1).
    let line = text
        .lines()
        .find(|l| l.starts_with("Y1_out"))
        .unwrap_or_else(|| panic!("{text}"));
    let at: f64 = line.split_whitespace().nth(2).unwrap().parse().unwrap();
    assert!((0.1..0.2).contains(&at), "{line}");
}

#[test]
fn a_finer_grid_is_reached_from_the_problems_own_in_steps_of_at_most_4x() {
    let (j, o) = solve(
        "halfcircle.vdm",
        "halfcircle_linear_40",
        &["--nodes", "900"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        (j["status"].as_str(), j["nodes"].as_u64()),
        (Some("solved"), Some(901))
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    let starts: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with('[') && l.contains(" intervals, "))
        .collect();
    assert_eq!(starts.len(), 3, "{stdout}");
    for (line, (n, from)) in starts.iter().zip([
        (200, "from the default guess"),
        (800, "from the previous solution and its multipliers"),
        (900, "from the previous solution and its multipliers"),
    ]) {
        assert!(
            line.contains(&format!(" {n} intervals, ")) && line.ends_with(from),
            "{line}"
        );
    }
}

/// The lines announcing a second attempt at a step, of a solve that did
/// not converge (exit code 2).
fn retries(o: &std::process::Output) -> Vec<String> {
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter(|l| l.contains("again from"))
        .map(str::to_string)
        .collect()
}

#[test]
fn a_failed_step_from_a_previous_solution_is_tried_again_from_a_larger_barrier_parameter() {
    // Four iterations are too few for either step: the first starts from the
    // default guess (nothing to try again), the second from the first's
    // solution, and is solved a second time from mu_init = 1e-4.
    let (j, o) = solve("halfcircle.vdm", "halfcircle_mf_40", &["--max-iter", "4"]);
    assert_eq!(j["status"].as_str(), Some("max_iterations"));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        retries(&o),
        ["[2/2] halfcircle_mf_40: max_iterations after 4 iterations from mu_init = 1e-5; again from the same start with mu_init = 1e-4"],
        "{stdout}"
    );
    // Both attempts are on the step's record: the retry line, then the result.
    let results: Vec<&str> = stdout
        .lines()
        .filter(|l| {
            l.starts_with("[2/2] halfcircle_mf_40: max_iterations after 4 iterations, T = ")
        })
        .collect();
    assert_eq!(results.len(), 1, "{stdout}");
    // A barrier parameter the user chose is kept: no second attempt.
    let (_, o) = solve(
        "halfcircle.vdm",
        "halfcircle_mf_40",
        &["--max-iter", "4", "--mu-init", "1e-3"],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("again from"), "{stdout}");
}

#[test]
fn a_failed_one_step_problem_from_its_own_guess_is_tried_again_from_a_smaller_barrier_parameter() {
    // Four iterations are too few: the one step starts from the problem's
    // own guess at mu_init = 0.1, and is solved a second time from 1e-2.
    let (j, o) = solve(
        "../tests/fixtures/ring.vdm",
        "ring_lap",
        &["--max-iter", "4"],
    );
    assert_eq!(
        retries(&o),
        ["[1/1] ring_lap: max_iterations after 4 iterations from mu_init = 1e-1; again from the same start with mu_init = 1e-2"],
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    // The result file records both attempts.
    let step = &j["chain"][0];
    assert_eq!(step["mu_init"].as_f64(), Some(1e-2), "{step}");
    assert_eq!(
        step["failed_attempt"],
        serde_json::json!([0.1, "max_iterations", 4])
    );
    // A barrier parameter the user chose is kept: no second attempt.
    let (_, o) = solve(
        "../tests/fixtures/ring.vdm",
        "ring_lap",
        &["--max-iter", "4", "--mu-init", "0.1"],
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("again from"), "{stdout}");
}

#[test]
fn a_solution_that_rings_from_node_to_node_says_so() {
    // A lag of 1 ms on intervals of 50 ms: the trapezoidal rule's nodes
    // alternate about zero; the Radau scheme's do not.
    let file = "../tests/fixtures/stiff.vdm";
    let warnings = |j: &serde_json::Value| -> Vec<String> {
        j["chain"][0]["warnings"]
            .as_array()
            .map(|w| w.iter().map(|v| v.as_str().unwrap().to_string()).collect())
            .unwrap_or_default()
    };
    let (j, _) = solve(file, "release", &[]);
    assert_eq!(j["status"].as_str(), Some("solved"));
    assert_eq!(
        warnings(&j),
        ["the solution rings: `x` alternates from node to node, a stiff mode that the trapezoidal scheme does not damp on intervals this long (the radau3 scheme, L-stable, damps it; shorter intervals resolve it)"]
    );
    let (j, _) = solve(file, "release", &["--scheme", "radau3"]);
    assert_eq!(j["status"].as_str(), Some("solved"));
    assert!(warnings(&j).is_empty(), "{:?}", warnings(&j));
}

#[test]
fn usage_errors_exit_64_for_every_subcommand_and_never_2() {
    // 2 means "not converged"; a command line that cannot be parsed is
    // EX_USAGE (64), whichever the subcommand.
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let ring = root.join("tests/fixtures/ring.vdm");
    let ring = ring.to_str().unwrap();
    let out = std::env::temp_dir().join(format!("vdm-usage-{}.json", std::process::id()));
    let out = out.to_str().unwrap();
    let cases: &[&[&str]] = &[
        &[],
        &["nonesuch"],
        &["check"],
        &["check", "--bench", "many", ring],
        &["dump"],
        &["compile", "--bogus", ring],
        &["solve", ring, "--problem", "ring_lap"],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--bogus",
        ],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--max-iter",
            "many",
        ],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--scheme",
            "euler",
        ],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--mu",
            "fast",
        ],
        &["compare", "a.json"],
        &["plot"],
        &["plot", "a.json", "--format", "gif"],
        &["bench", "--runs", "x"],
        &["bench", "--runs", "0"],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--mu-init",
            "nan",
        ],
        &[
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--mu-init=0",
        ],
    ];
    for args in cases {
        let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
            .args(*args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(64), "vdm {}: {err}", args.join(" "));
        assert!(err.contains("error:") || err.contains("Usage:"), "{err}");
    }
    assert!(!std::path::Path::new(out).exists());
    // The unknown scheme is named with the known ones.
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            ring,
            "--problem",
            "ring_lap",
            "--out",
            out,
            "--scheme",
            "euler",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("euler") && err.contains("hermite_simpson"),
        "{err}"
    );
    // Help and version are not errors.
    for args in [&["--help"][..], &["--version"], &["solve", "--help"]] {
        let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
            .args(args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "vdm {}", args.join(" "));
        assert!(!o.stdout.is_empty());
    }
}

#[test]
fn a_failed_solve_names_the_rows_violated_most_at_its_last_iterate() {
    let (j, o) = solve(
        "corner90.vdm",
        "corner90_kinematic",
        &["--max-iter", "3", "--mu-init", "0.1"],
    );
    assert_eq!(j["status"], "max_iterations");
    let text = String::from_utf8_lossy(&o.stdout);
    let at = text
        .find("The rows violated most at the last iterate:")
        .unwrap_or_else(|| panic!("{text}"));
    let rows: Vec<&str> = text[at..].lines().skip(1).take(5).collect();
    assert!(
        rows.iter().all(|l| l.starts_with("  ")
            && l.contains(" at time = ")
            && l.contains(": off by ")
            && (l.contains("equation `") || l.contains("collocation relation of `"))),
        "{rows:?}"
    );
    // None exceeds the largest violation the solver reports.
    let reported = j["statistics"]["constraint_violation"].as_f64().unwrap();
    for l in &rows {
        let amount: f64 = l
            .split("off by ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        assert!(
            amount > 0.0 && amount <= reported * (1.0 + 1e-3),
            "{l} against {reported}"
        );
    }
}

#[test]
fn an_objective_that_falls_without_bound_is_said_to_be_unbounded() {
    // Maximising the final position with a control that nothing bounds:
    // 3,000 iterations, `max_iterations` at an objective of -5.5e16, and
    // nothing said of why.
    let dir = std::env::temp_dir().join(format!("vdm-unbounded-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("unb.vdm");
    std::fs::write(
        &file,
        "model dint {\n    state x: m;\n    state v: m/s;\n    control u: m/s^2;\n    equation der(x) = v;\n    equation der(v) = u;\n}\n\
         problem unb {\n    model dint;\n    initial x = 0 m;\n    initial v = 0 m/s;\n    minimize -terminal(x);\n    time = 1 s;\n    intervals 20;\n}\n",
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(&file)
        .args(["--problem", "unb", "--max-iter", "200", "--out"])
        .arg(dir.join("unb.json"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(2), "{text}");
    assert!(
        text.contains("nothing may bound what it asks for"),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
