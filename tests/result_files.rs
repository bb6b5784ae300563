//! `vdm solve`'s result files are never lost (issue 20): an `--out` that
//! would overwrite an input (or whose CSV would overwrite its JSON) and an
//! unwritable folder are refused before any solve; the JSON and the CSV of a
//! run are written atomically as a pair, also by concurrent runs to the same
//! `--out`; SIGINT / SIGTERM write the last iterate with status
//! `interrupted`; and the result file of every status reads back into vdm.

use std::ffi::OsStr;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};
use vdm::runtime::collocation::Scheme;
use vdm::SolveStatus;

use vdm_runtime::solution::{check_pair, CsvLink, OcpSolution};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn vdm<S: AsRef<OsStr>>(args: &[S]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .output()
        .unwrap()
}

/// A fresh folder for one test.
fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-files-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The file names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn text(o: &Output) -> String {
    format!(
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `vdm solve FILE --problem P --quiet --out OUT EXTRA...`.
fn solve(file: &Path, problem: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&OsStr> = vec![
        OsStr::new("solve"),
        file.as_os_str(),
        OsStr::new("--problem"),
        OsStr::new(problem),
        OsStr::new("--quiet"),
        OsStr::new("--out"),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(OsStr::new));
    vdm(&args)
}

/// A copy of the ring fixture in `dir` (a file the test may lose).
fn ring_in(dir: &Path) -> PathBuf {
    let p = dir.join("ring.vdm");
    std::fs::copy(root().join("tests/fixtures/ring.vdm"), &p).unwrap();
    p
}

/// A refusal: exit code 1, a message naming every one of `named`, no solve
/// started, and the files of `kept` as they were.
fn assert_refused(o: &Output, named: &[&Path], kept: &[(&Path, &[u8])]) {
    let all = text(o);
    assert_eq!(o.status.code(), Some(1), "{all}");
    let err = String::from_utf8_lossy(&o.stderr);
    for p in named {
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(err.contains(&*name), "{} not named: {all}", p.display());
    }
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!out.contains("[1/"), "a solve started: {all}");
    for (p, bytes) in kept {
        assert_eq!(
            std::fs::read(p).unwrap(),
            *bytes,
            "{} was changed",
            p.display()
        );
    }
}

#[test]
fn an_out_that_is_an_input_is_refused_before_solving() {
    let d = fresh("inputs");
    let ring = ring_in(&d);
    let ring_text = std::fs::read(&ring).unwrap();
    // The model file itself, by its name, through `.` and `..`, and through
    // a symbolic link.
    std::fs::create_dir_all(d.join("sub")).unwrap();
    let dotted = d.join("sub").join("..").join(".").join("ring.vdm");
    for out in [ring.clone(), dotted] {
        let o = solve(&ring, "ring_lap", &out, &[]);
        assert_refused(&o, &[&out, &ring], &[(&ring, &ring_text)]);
        assert!(String::from_utf8_lossy(&o.stderr).contains("is the model file"));
    }
    #[cfg(unix)]
    {
        let link = d.join("link.json");
        std::os::unix::fs::symlink(&ring, &link).unwrap();
        let o = solve(&ring, "ring_lap", &link, &[]);
        assert_refused(&o, &[&link, &ring], &[(&ring, &ring_text)]);
        std::fs::remove_file(&link).unwrap();
    }
    // A file the model file imports.
    let main = d.join("main.vdm");
    std::fs::write(&main, "import \"ring.vdm\";\n").unwrap();
    let o = solve(&main, "ring_lap", &ring, &[]);
    assert_refused(&o, &[&ring], &[(&ring, &ring_text)]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is the imported file"));
    // The --params file.
    let params = d.join("p.toml");
    std::fs::write(&params, "").unwrap();
    let o = solve(
        &ring,
        "ring_lap",
        &params,
        &["--params", params.to_str().unwrap()],
    );
    assert_refused(&o, &[&params], &[(&params, b"")]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is the --params file"));
    // The --guess file: a solution, refined in place, would be lost.
    let guess = d.join("g.json");
    let o = solve(&ring, "ring_lap", &guess, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let guess_text = std::fs::read(&guess).unwrap();
    let o = solve(
        &ring,
        "ring_lap",
        &guess,
        &["--guess", guess.to_str().unwrap(), "--nodes", "120"],
    );
    assert_refused(&o, &[&guess], &[(&guess, &guess_text)]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is the --guess file"));
    // Nothing else was written.
    assert_eq!(
        names(&d),
        ["g.csv", "g.json", "main.vdm", "p.toml", "ring.vdm", "sub"]
    );
    let _ = std::fs::remove_dir_all(&d);
}

/// A closed circle of radius 50 m as a track CSV (TUM's columns).
fn circle_csv() -> String {
    let mut s = String::from("# x_m,y_m,w_tr_right_m,w_tr_left_m\n");
    for k in 0..90 {
        let a = k as f64 * std::f64::consts::TAU / 90.0;
        s.push_str(&format!(
            "{},{},3.0,3.0\n",
            50.0 * a.sin(),
            50.0 - 50.0 * a.cos()
        ));
    }
    s
}

#[test]
fn an_out_whose_csv_would_overwrite_the_json_or_an_input_is_refused() {
    let d = fresh("csv");
    let ring = ring_in(&d);
    // --out res.csv: the JSON would be overwritten by the CSV.
    let out = d.join("res.csv");
    let o = solve(&ring, "ring_lap", &out, &[]);
    assert_refused(&o, &[&out], &[]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("would overwrite the JSON"),
        "{}",
        text(&o)
    );
    // --out circle.json, whose CSV circle.csv is the track's file.
    let csv = d.join("circle.csv");
    let csv_text = circle_csv();
    std::fs::write(&csv, &csv_text).unwrap();
    let ring_text = std::fs::read_to_string(&ring).unwrap();
    let (_, rest) = ring_text.split_at(ring_text.find("model point").unwrap());
    let model = &rest[..rest.find("/// The fastest").unwrap()];
    let file = d.join("circle.vdm");
    std::fs::write(
        &file,
        format!(
            "track circle {{\n    csv \"circle.csv\";\n    margin 0.5 m;\n}}\n\n{model}\
             problem circle_lap {{\n    model point;\n    track circle;\n    independent s;\n    periodic;\n    minimize final_time;\n    intervals 40;\n    guess centerline (speed = 20 m/s);\n}}\n"
        ),
    )
    .unwrap();
    let out = d.join("circle.json");
    let o = solve(&file, "circle_lap", &out, &[]);
    assert_refused(&o, &[&out, &csv], &[(&csv, csv_text.as_bytes())]);
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("is the track file"),
        "{}",
        text(&o)
    );
    assert!(!out.exists());
    // Elsewhere the same problem solves (the fixture is sound).
    let o = solve(&file, "circle_lap", &d.join("lap.json"), &[]);
    assert!(d.join("lap.json").exists(), "{}", text(&o));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_missing_or_unwritable_folder_is_refused_before_solving() {
    let d = fresh("folder");
    let ring = ring_in(&d);
    let out = d.join("missing").join("r.json");
    let o = solve(&ring, "ring_lap", &out, &[]);
    assert_refused(&o, &[&out], &[]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("does not exist"));
    // A folder nobody may create files in: /proc's root (even for root).
    let out = Path::new("/proc/vdm-result.json");
    if Path::new("/proc").is_dir() {
        let o = solve(&ring, "ring_lap", out, &[]);
        assert_refused(&o, &[out], &[]);
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("cannot write into the folder"),
            "{}",
            text(&o)
        );
    }
    // A read-only folder, where permissions apply (not to root).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let ro = d.join("ro");
        std::fs::create_dir_all(&ro).unwrap();
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        let enforced = std::fs::write(ro.join("x"), "").is_err();
        if enforced {
            let out = ro.join("r.json");
            let o = solve(&ring, "ring_lap", &out, &[]);
            assert_refused(&o, &[&out], &[]);
        }
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    // --out a folder.
    let o = solve(&ring, "ring_lap", &d, &[]);
    assert_refused(&o, &[&d], &[]);
    let _ = std::fs::remove_dir_all(&d);
}

/// The JSON at `json` and the CSV beside it belong together: the JSON's
/// link matches the CSV's bytes, and the CSV's columns are the JSON's
/// trajectories, value for value.
fn assert_pair(json: &Path) -> OcpSolution {
    let link = check_pair(json).unwrap_or_else(|e| panic!("{e}"));
    let link: CsvLink = link.unwrap_or_else(|| panic!("{} names no CSV", json.display()));
    let sol = OcpSolution::read_json(json).unwrap();
    let csv = std::fs::read_to_string(json.with_file_name(&link.file)).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), sol.nodes, "{}", json.display());
    assert_eq!(header.len(), sol.trajectories.len(), "{}", json.display());
    for (j, h) in header.iter().enumerate() {
        let name = h.split(" [").next().unwrap();
        let values = sol
            .trajectory(name)
            .unwrap_or_else(|| panic!("{}: no trajectory {name}", json.display()));
        for (k, row) in rows.iter().enumerate() {
            let (a, b) = (row[j], values[k]);
            assert!(
                a == b || (a.is_nan() && b.is_nan()),
                "{}: {name}[{k}] is {a} in the CSV, {b} in the JSON",
                json.display()
            );
        }
    }
    sol
}

#[test]
fn a_closed_standard_output_loses_no_result() {
    // `vdm solve ... | head -1`: the reader goes away, the solve goes on
    // and writes its files.
    let d = fresh("pipe");
    let ring = ring_in(&d);
    let out = d.join("r.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(&ring)
        .args(["--problem", "ring_lap", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(assert_pair(&out).status, SolveStatus::Solved);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn concurrent_solves_to_one_out_leave_one_runs_pair() {
    let d = fresh("concurrent");
    let ring = ring_in(&d);
    let out = d.join("r.json");
    // Two schemes on one grid: about the same solve time (0.2 s), different
    // files. The second run starts 0, 10, ... 110 ms after the first, so
    // that over the rounds their writes meet.
    for round in 0..12u64 {
        let spawn = |scheme: &str| {
            Command::new(env!("CARGO_BIN_EXE_vdm"))
                .arg("solve")
                .arg(&ring)
                .args(["--problem", "ring_lap", "--quiet", "--nodes", "400"])
                .args(["--scheme", scheme, "--out"])
                .arg(&out)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let a = spawn("midpoint");
        std::thread::sleep(Duration::from_millis(10 * round));
        let b = spawn("trapezoidal");
        for c in [a, b] {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "round {round}: {}", text(&o));
        }
        // The JSON's record of its CSV matches the CSV's bytes, and the
        // CSV holds the JSON's trajectories.
        let sol = assert_pair(&out);
        assert!(
            [Scheme::Midpoint, Scheme::Trapezoidal].contains(&sol.scheme),
            "round {round}: {}",
            sol.scheme
        );
        assert_eq!(names(&d), ["r.csv", "r.json", "ring.vdm"], "round {round}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Starts a long solve, sends `sig` once it has iterated for `after`, and
/// returns its output with the result's path.
#[cfg(unix)]
fn interrupted_solve(d: &Path, sig: libc::c_int, after: Duration) -> (Output, PathBuf) {
    let out = d.join("lap.json");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(root().join("models/laps.vdm"))
        .args(["--problem", "catalunya_lsd", "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first iteration lines of the first step (the check of
    // the file and the track come before), then a little longer.
    let stdout = child.stdout.take().unwrap();
    let (tx, rx) = std::sync::mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut seen = String::new();
        let mut sent = false;
        for line in BufReader::new(stdout).lines() {
            let line = line.unwrap_or_default();
            if !sent && line.starts_with("[1/") {
                let _ = tx.send(());
                sent = true;
            }
            seen.push_str(&line);
            seen.push('\n');
        }
        seen
    });
    rx.recv_timeout(Duration::from_secs(60))
        .expect("the solve did not start");
    std::thread::sleep(after);
    let t0 = Instant::now();
    // SAFETY: a signal to our own child.
    assert_eq!(unsafe { libc::kill(child.id() as libc::pid_t, sig) }, 0);
    let status = child.wait().unwrap();
    let waited = t0.elapsed();
    let stdout = reader.join().unwrap();
    let mut stderr = String::new();
    use std::io::Read;
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    // It stops at the next iteration, not at the end of the chain (~15 s).
    assert!(waited < Duration::from_secs(5), "took {waited:?} to stop");
    (
        Output {
            status,
            stdout: stdout.into_bytes(),
            stderr: stderr.into_bytes(),
        },
        out,
    )
}

#[cfg(unix)]
#[test]
fn an_interrupted_solve_writes_its_last_iterate_as_interrupted() {
    for (sig, code, name) in [
        (libc::SIGINT, 130, "SIGINT"),
        (libc::SIGTERM, 143, "SIGTERM"),
    ] {
        let d = fresh(&format!("interrupt-{name}"));
        let (o, out) = interrupted_solve(&d, sig, Duration::from_millis(1500));
        let all = text(&o);
        assert_eq!(o.status.code(), Some(code), "{all}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(&format!("interrupted by {name}")),
            "{all}"
        );
        // The pair, whole, and nothing else (no temporary file).
        assert_eq!(names(&d), ["lap.csv", "lap.json"], "{all}");
        let sol = assert_pair(&out);
        assert_eq!(sol.status, SolveStatus::Interrupted, "{all}");
        assert!(sol.problem.starts_with("catalunya_"), "{all}");
        assert!(sol.iterations > 0, "{all}");
        // It reads back into vdm: compare, and a guess for another solve.
        let c = vdm(&[OsStr::new("compare"), out.as_os_str(), out.as_os_str()]);
        assert!(c.status.success(), "{}", text(&c));
        if sig == libc::SIGINT {
            let again = d.join("again.json");
            let o = solve(
                &root().join("models/laps.vdm"),
                "catalunya_st_relaxed",
                &again,
                &["--guess", out.to_str().unwrap(), "--max-iter", "1"],
            );
            assert_eq!(o.status.code(), Some(2), "{}", text(&o));
            assert_pair(&again);
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The ring fixture in a folder of its own, edited by `edit`.
fn edited_ring(d: &Path, name: &str, edit: &[(&str, &str)]) -> PathBuf {
    let dir = d.join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let ring = ring_in(&dir);
    let mut t = std::fs::read_to_string(&ring).unwrap();
    for (from, to) in edit {
        assert!(t.contains(from), "{from}");
        t = t.replace(from, to);
    }
    std::fs::write(&ring, t).unwrap();
    ring
}

#[test]
fn an_evaluation_error_names_the_let_its_line_the_operation_and_the_point() {
    let d = fresh("evaluation");
    let f = d.join("cart.vdm");
    std::fs::write(
        &f,
        "model cart {\n    state x: m (start = 0);\n    state v: m/s (start = 1);\n    \
         control a: m/s^2 (min = -1, max = 1);\n    let drag = sqrt((v - 2 m/s) * 1 [m/s]);\n    \
         equation der(x) = v;\n    equation der(v) = a - drag * 0.1 [1/s];\n}\n\
         problem go {\n    model cart;\n    time free;\n    initial x = 0 m;\n    \
         initial v = 1 m/s;\n    final x = 10 m;\n    final v = 0 m/s;\n    \
         minimize final_time;\n    intervals 20;\n}\n",
    )
    .unwrap();
    let out = d.join("go.json");
    let o = solve(&f, "go", &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let sol = assert_pair(&out);
    assert_eq!(sol.status.name(), "evaluation_error");
    let expected = "cart.vdm:5:9: `let drag`: the square root of a negative number in \
                    `sqrt(-1.025)`, at collocation point 0 (t = 0.025000 s); there (SI) x = \
                    0.250000, v = 0.975000, a = 0.000000";
    assert!(
        sol.chain[0].warnings.iter().any(|w| w.ends_with(expected)),
        "{:?}",
        sol.chain[0].warnings
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_result_file_of_every_status_reads_back_into_vdm() {
    let d = fresh("statuses");
    let ring = ring_in(&d);
    // A point that must go at least 30 m/s round the ring, where the grip
    // allows at most sqrt(12 * 53.5) = 25.3 m/s: no feasible lap.
    let infeasible = edited_ring(
        &d,
        "infeasible",
        &[
            (
                "(min = 1, start = 15, nominal = 20)",
                "(min = 30, start = 30, nominal = 30)",
            ),
            ("initial u = 10 m/s", "initial u = 30 m/s"),
        ],
    );
    // A square root of a negative number at every point: the solver stops
    // at its start with no value for its errors (NaN, written as null).
    let nan = edited_ring(
        &d,
        "nan",
        &[(
            "equation der(psi) = u * c;",
            "equation der(psi) = u * c * sqrt(1 - u / (1 m/s));",
        )],
    );
    let cases: [(&Path, &str, &[&str], &str); 4] = [
        (&ring, "solved", &[], "solved"),
        (&ring, "max_iter", &["--max-iter", "3"], "max_iterations"),
        (&infeasible, "infeasible", &[], "infeasible"),
        (&nan, "nan", &[], "evaluation_error"),
    ];
    for (file, name, extra, status) in cases {
        let out = d.join(format!("{name}.json"));
        let o = solve(file, "ring_lap", &out, extra);
        let code = if status == "solved" { 0 } else { 2 };
        assert_eq!(o.status.code(), Some(code), "{name}: {}", text(&o));
        let sol = assert_pair(&out);
        assert_eq!(sol.status.name(), status, "{name}");
        if name == "nan" {
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
            assert!(v["statistics"]["constraint_violation"].is_null(), "{v}");
            assert!(sol.statistics.constraint_violation.is_nan());
            // The log and the chain's record say where, in the source's terms.
            let said = &sol.chain[0].warnings;
            assert!(
                said.iter().any(|w| w.contains(":21:5: equation `eq3`: the square root of a negative number in `sqrt(-19)`, at collocation point 0 (s = ")),
                "{said:?}"
            );
            assert!(text(&o).contains("equation `eq3`"), "{}", text(&o));
        }
        // Read back by vdm itself: compare, plot, and a guess.
        let c = vdm(&[OsStr::new("compare"), out.as_os_str(), out.as_os_str()]);
        assert!(c.status.success(), "{name}: {}", text(&c));
        let figures = d.join(format!("{name}-figures"));
        let p = vdm(&[
            OsStr::new("plot"),
            out.as_os_str(),
            OsStr::new("--format"),
            OsStr::new("svg"),
            OsStr::new("--out"),
            figures.as_os_str(),
        ]);
        assert!(p.status.success(), "{name}: {}", text(&p));
        let again = d.join(format!("{name}-again.json"));
        let o = solve(
            &ring,
            "ring_lap",
            &again,
            &["--guess", out.to_str().unwrap()],
        );
        assert!(o.status.success(), "{name}: {}", text(&o));
    }
    let _ = std::fs::remove_dir_all(&d);
}
