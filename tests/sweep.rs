//! Setup studies (`vdm::sweep`, `vdm sweep`): the points get the study's
//! values (checked against the analytic optimum of a cart), warm starts
//! cost fewer iterations than the chain, the results do not depend on the
//! threads or the shards, an interrupted study resumes, and bad studies are
//! refused before any solve with file, line and column.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use vdm::sweep::{self, PointStart, Row, Store, SweepOptions};
use vdm::{OcpSolution, SolveStatus};

/// The cart of tests/fixtures/sweep.vdm over 4 x 2 points, in segments of 3.
const STUDY: &str = r#"
file = "fixtures/sweep.vdm"
problem = "cart_time"
sensitivities = true
segment = 3

[[parameter]]
key = "amax"
range = ["1 m/s^2", "4 m/s^2"]
steps = 4

[[parameter]]
key = "dist"
values = ["1 m", 2.0]
"#;

fn tests_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests")
}

/// The results in memory; after `stop_after` saves it sets the stop flag.
#[derive(Default)]
struct Memory {
    points: Mutex<BTreeMap<usize, (Row, Option<OcpSolution>)>>,
    stop_after: Option<(usize, Arc<AtomicBool>)>,
}

impl Store for Memory {
    fn done(&self, point: usize) -> Option<Row> {
        self.points.lock().unwrap().get(&point).map(|p| p.0.clone())
    }
    fn solution(&self, point: usize) -> Option<OcpSolution> {
        self.points
            .lock()
            .unwrap()
            .get(&point)
            .and_then(|p| p.1.clone())
    }
    fn save(&self, row: &Row, solution: Option<&OcpSolution>) -> Result<(), String> {
        let mut p = self.points.lock().unwrap();
        p.insert(row.point, (row.clone(), solution.cloned()));
        if let Some((n, flag)) = &self.stop_after {
            if p.len() >= *n {
                flag.store(true, Ordering::SeqCst);
            }
        }
        Ok(())
    }
}

fn study() -> (sweep::Study, vdm::load::Loaded) {
    sweep::study::parse(&tests_dir().join("study.toml"), STUDY).unwrap()
}

fn run(threads: usize, store: &Memory, stop: Option<Arc<AtomicBool>>) -> sweep::Report {
    let (study, loaded) = study();
    let mut chain = vdm::Options::default();
    chain.settings.stop = stop;
    let opts = SweepOptions {
        chain,
        threads,
        shard: None,
    };
    sweep::run(
        &study,
        &loaded.program,
        &vdm::NoModels,
        &opts,
        store,
        &|_| {},
    )
    .unwrap()
}

/// A row without its wall-clock time, for comparisons.
fn timeless(r: &Row) -> Row {
    Row {
        seconds: 0.0,
        ..r.clone()
    }
}

#[test]
fn every_point_has_the_analytic_optimum_of_its_values() {
    let store = Memory::default();
    let report = run(2, &store, None);
    assert_eq!(report.rows.len(), 8);
    assert_eq!(report.keys, ["amax", "dist"]);
    let mut seen = Vec::new();
    for r in &report.rows {
        assert_eq!(r.status, SolveStatus::Solved, "{r:?}");
        let (a, d) = (r.values[0], r.values[1]);
        seen.push((a, d));
        // T = 2 sqrt(d / a); dT/da = -sqrt(d) a^-1.5; dT/dd = 1 / sqrt(a d).
        let t = 2.0 * (d / a).sqrt();
        assert!((r.final_time - t).abs() < 1e-6 * t, "{r:?}");
        let (ga, gd) = (-d.sqrt() * a.powf(-1.5), 1.0 / (a * d).sqrt());
        assert!((r.sensitivities[0] - ga).abs() < 1e-5 * ga.abs(), "{r:?}");
        assert!((r.sensitivities[1] - gd).abs() < 1e-5 * gd, "{r:?}");
        // J = T here: dT*/dp from the KKT adjoint is the same derivative.
        assert!(
            (r.final_time_sensitivities[0] - ga).abs() < 1e-5 * ga.abs(),
            "{r:?}"
        );
        assert!(
            (r.final_time_sensitivities[1] - gd).abs() < 1e-5 * gd,
            "{r:?}"
        );
    }
    seen.sort_by(|x, y| x.partial_cmp(y).unwrap());
    let mut want = Vec::new();
    for a in [1.0, 2.0, 3.0, 4.0] {
        for d in [1.0, 2.0] {
            want.push((a, d));
        }
    }
    assert_eq!(seen, want, "every combination once");
    // The root, point 2 (the lowest of the points nearest the centre),
    // from the problem with its own values (solved through the chain); the
    // head of each segment of 3 from the root, the rest from the nearest
    // solved point, one step away.
    for r in &report.rows {
        let want = match r.point {
            2 => (PointStart::Nominal, None),
            0 | 1 | 3 | 5 | 6 => (PointStart::Neighbour, Some(2)),
            p => (PointStart::Neighbour, Some(p - 1)),
        };
        assert_eq!((r.start, r.from), want, "point {}", r.point);
    }
    let mean = |chain: bool| {
        let v: Vec<f64> = report
            .rows
            .iter()
            .filter(|r| (r.start != PointStart::Neighbour) == chain)
            .map(|r| r.iterations as f64)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    assert!(
        mean(false) * 2.0 < mean(true),
        "warm starts {} against the chain's {} iterations",
        mean(false),
        mean(true)
    );
}

#[test]
fn without_warm_starts_every_point_is_solved_through_the_chain() {
    let text = STUDY.replace("segment = 3", "segment = 3\nwarm_start = false");
    let (study, loaded) = sweep::study::parse(&tests_dir().join("study.toml"), &text).unwrap();
    let opts = SweepOptions {
        chain: vdm::Options::default(),
        threads: 2,
        shard: None,
    };
    let cold = sweep::run(
        &study,
        &loaded.program,
        &vdm::NoModels,
        &opts,
        &Memory::default(),
        &|_| {},
    )
    .unwrap();
    let warm = run(2, &Memory::default(), None);
    assert_ne!(study.fingerprint, self::study().0.fingerprint);
    for (c, w) in cold.rows.iter().zip(&warm.rows) {
        assert_eq!((c.start, c.from), (PointStart::Chain, None));
        assert_eq!(c.status, SolveStatus::Solved);
        assert!((c.final_time - w.final_time).abs() < 1e-7, "{c:?} {w:?}");
    }
}

#[test]
fn the_results_do_not_depend_on_the_threads() {
    let one = run(1, &Memory::default(), None);
    let two = run(2, &Memory::default(), None);
    let a: Vec<Row> = one.rows.iter().map(timeless).collect();
    let b: Vec<Row> = two.rows.iter().map(timeless).collect();
    assert_eq!(a, b);
}

#[test]
fn an_interrupted_study_resumes_without_solving_a_point_twice() {
    let flag = Arc::new(AtomicBool::new(false));
    let store = Memory {
        stop_after: Some((3, flag.clone())),
        ..Memory::default()
    };
    let first = run(1, &store, Some(flag.clone()));
    assert!(first.interrupted);
    assert_eq!(first.rows.len(), 3);
    flag.store(false, Ordering::SeqCst);
    let store = Memory {
        points: Mutex::new(std::mem::take(&mut *store.points.lock().unwrap())),
        stop_after: None,
    };
    let second = run(1, &store, Some(flag));
    assert!(!second.interrupted);
    assert_eq!(second.reused, 3);
    assert_eq!(second.rows.len(), 8);
    for (r, old) in second.rows.iter().zip(&first.rows) {
        assert_eq!(timeless(r), timeless(old), "kept as it was");
    }
    let whole = run(1, &Memory::default(), None);
    for (r, w) in second.rows.iter().zip(&whole.rows) {
        assert_eq!(r.status, SolveStatus::Solved);
        assert!((r.final_time - w.final_time).abs() < 1e-7, "{r:?}");
    }
}

#[test]
fn a_stop_before_the_first_point_solves_nothing() {
    let flag = Arc::new(AtomicBool::new(true));
    let report = run(2, &Memory::default(), Some(flag));
    assert!(report.interrupted);
    assert!(report.rows.is_empty());
}

fn vdm() -> Command {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
}

/// A folder of its own for a test, with the study written into it.
fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let fixture = tests_dir().join("fixtures").join("sweep.vdm");
    let text = STUDY.replace("fixtures/sweep.vdm", &fixture.display().to_string());
    std::fs::write(d.join("study.toml"), text).unwrap();
    d
}

/// table.csv without its `seconds` column.
fn table(dir: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == "seconds").unwrap();
    text.lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(k);
            f.join(",")
        })
        .collect()
}

#[test]
fn three_shards_as_three_processes_merge_into_the_whole_study() {
    let d = folder("shards");
    let study = d.join("study.toml");
    let whole = vdm()
        .arg("sweep")
        .arg(&study)
        .args(["--quiet", "--threads", "1", "--out"])
        .arg(d.join("whole"))
        .output()
        .unwrap();
    assert!(whole.status.success(), "{whole:?}");
    let children: Vec<_> = (1..=3)
        .map(|i| {
            vdm()
                .arg("sweep")
                .arg(&study)
                .args(["--quiet", "--threads", "1", "--shard", &format!("{i}/3")])
                .spawn()
                .unwrap()
        })
        .collect();
    for mut c in children {
        assert!(c.wait().unwrap().success());
    }
    let shards: Vec<PathBuf> = (1..=3)
        .map(|i| d.join("study_sweep").join(format!("shard-{i}-of-3")))
        .collect();
    // Each shard holds only its own points: 3 segments (3, 3, 2 points).
    let rows = |dir: &Path| table(dir).len() - 1;
    assert_eq!(
        shards.iter().map(|s| rows(s)).collect::<Vec<_>>(),
        [3, 3, 2]
    );
    // Merged into their default parent, STUDY_sweep, as the Slurm script does.
    let merged = d.join("study_sweep");
    let out = vdm()
        .args(["sweep", "merge"])
        .args(&shards)
        .arg("--out")
        .arg(&merged)
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    assert_eq!(table(&merged), table(&d.join("whole")));
    for f in ["table.parquet", "sweep_final_time.png", "sweep_contour.svg"] {
        assert!(merged.join(f).is_file(), "{f}");
    }
    // Two shards only, or one twice: refused.
    let e = vdm()
        .args(["sweep", "merge"])
        .args(&shards[..2])
        .arg("--out")
        .arg(d.join("m2"))
        .output()
        .unwrap();
    assert_eq!(e.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&e.stderr).contains("shards missing: 3/3"));
    let e = vdm()
        .args(["sweep", "merge"])
        .arg(&shards[0])
        .arg(&shards[0])
        .arg(&shards[2])
        .arg("--out")
        .arg(d.join("m3"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&e.stderr).contains("given twice"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_second_run_solves_only_what_is_missing() {
    let d = folder("resume");
    let study = d.join("study.toml");
    let sweep = || {
        vdm()
            .arg("sweep")
            .arg(&study)
            .args(["--threads", "2"])
            .output()
            .unwrap()
    };
    assert!(sweep().status.success());
    let before = table(&d.join("study_sweep"));
    for p in [4, 7] {
        std::fs::remove_file(d.join(format!("study_sweep/points/p{p:06}.row.json"))).unwrap();
    }
    let again = sweep();
    let text = String::from_utf8_lossy(&again.stdout);
    assert!(text.contains("2 points to solve (6 already in"), "{text}");
    assert!(
        text.contains("point 4:") && text.contains("point 7:"),
        "{text}"
    );
    assert!(!text.contains("point 5:"), "{text}");
    let after = table(&d.join("study_sweep"));
    assert_eq!(after.len(), before.len());
    // A study file that changed is another study: its folder is refused.
    let text = std::fs::read_to_string(&study).unwrap();
    std::fs::write(&study, text.replace("steps = 4", "steps = 5")).unwrap();
    let e = sweep();
    assert_eq!(e.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&e.stderr).contains("another study"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_shard_outside_its_count_or_no_threads_is_a_usage_error() {
    let d = folder("usage");
    let shards = ["3/2", "0/2", "1/0", "a/b"].map(|v| ("--shard", v));
    let threads = ["0", "-1", "two"].map(|v| ("--threads", v));
    for (flag, bad) in shards.into_iter().chain(threads) {
        let out = vdm()
            .arg("sweep")
            .arg(d.join("study.toml"))
            .args([flag, bad])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(64), "{flag} {bad}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// One bad study per case, with what `vdm sweep` says of it.
#[test]
fn bad_studies_are_refused_with_their_line_and_column() {
    let head = "file = \"fixtures/sweep.vdm\"\nproblem = \"cart_time\"\n";
    let param = |body: &str| format!("{head}[[parameter]]\n{body}\n");
    let cases: Vec<(&str, String)> = vec![
        ("unknown key", param("key = \"amx\"\nvalues = [1.0]")),
        ("outside the declared range", param("key = \"amax\"\nvalues = [1.0, 200.0]")),
        ("empty values", param("key = \"amax\"\nvalues = []")),
        ("wrong unit", param("key = \"amax\"\nvalues = [\"2 m\"]")),
        ("reversed range", param("key = \"amax\"\nrange = [4.0, 1.0]\nsteps = 3")),
        ("range without steps", param("key = \"amax\"\nrange = [1.0, 4.0]")),
        ("one step of a range", param("key = \"amax\"\nrange = [1.0, 4.0]\nsteps = 1")),
        ("values and range", param("key = \"amax\"\nvalues = [1.0]\nrange = [1.0, 2.0]")),
        ("no values", param("key = \"amax\"")),
        ("twice", format!("{}[[parameter]]\nkey = \"amax\"\nvalues = [2.0]\n", param("key = \"amax\"\nvalues = [1.0]"))),
        ("no parameter", head.to_string()),
        ("unknown problem", "file = \"fixtures/sweep.vdm\"\nproblem = \"cart\"\n".to_string()),
        ("missing file", "file = \"fixtures/none.vdm\"\nproblem = \"cart\"\n".to_string()),
        ("missing parameter file", format!("{head}params = \"fixtures/none.toml\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n")),
        ("set by the problem", "file = \"fixtures/sweep.vdm\"\nproblem = \"cart_set\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n".to_string()),
        ("unknown field", format!("{head}segmnet = 3\n")),
        ("zero segment", format!("{head}segment = 0\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n")),
        ("unknown design", format!("{head}design = \"random\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n")),
        ("hypercube without points", format!("{head}design = \"latin_hypercube\"\n[[parameter]]\nkey = \"amax\"\nrange = [1.0, 2.0]\n")),
        ("hypercube of values", format!("{head}design = \"latin_hypercube\"\npoints = 4\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n")),
        ("points of a grid", format!("{head}points = 4\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n")),
        ("list of unequal lengths", format!("{head}design = \"list\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0, 2.0]\n[[parameter]]\nkey = \"dist\"\nvalues = [1.0]\n")),
        ("not TOML", format!("{head}[[parameter]\n")),
    ];
    let mut report = String::new();
    for (name, text) in &cases {
        let e = sweep::study::parse(&tests_dir().join("study.toml"), text)
            .map(|_| ())
            .expect_err(name);
        let shown = e
            .to_string()
            .replace(&tests_dir().display().to_string(), "tests");
        report.push_str(&format!("## {name}\n{shown}\n\n"));
    }
    insta::assert_snapshot!(report);
}

/// A study of `body` (the cart of tests/fixtures/sweep.vdm) written into
/// the folder `name`, with the parameter files `files` (name, text) beside
/// it; the folder.
fn study_in(name: &str, body: &str, files: &[(&str, &str)]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let fixtures = tests_dir().join("fixtures");
    let text = body.replace("FIXTURES", &fixtures.display().to_string());
    std::fs::write(d.join("study.toml"), text).unwrap();
    for (f, t) in files {
        std::fs::write(d.join(f), t).unwrap();
    }
    d
}

/// The error of reading the study of folder `d`.
fn refused(d: &Path) -> String {
    match sweep::study::read(&d.join("study.toml")) {
        Ok(_) => panic!("{} was accepted", d.display()),
        Err(e) => e.to_string(),
    }
}

#[test]
fn a_bad_parameter_file_is_refused_before_any_solve_with_both_lines() {
    let body = "file = \"FIXTURES/sweep.vdm\"\nproblem = \"cart_time\"\nparams = \"p.toml\"\n\
                [[parameter]]\nkey = \"dist\"\nvalues = [1.0, 2.0]\n";
    for (name, params, says) in [
        (
            "key",
            "dist = 2.0\namaxx = 3.0\n",
            "p.toml:2:1: `amaxx` is not a parameter of model `cart`",
        ),
        (
            "unit",
            "amax = \"3 kg\"\n",
            "p.toml:1:8: `amax` (a parameter of model `cart`): `3 kg` is in `kg`",
        ),
        ("range", "[x]\n\n", ""),
        (
            "outside",
            "\n  amax = 1e300\n",
            "p.toml:2:10: `amax` (a parameter of model `cart`): ",
        ),
        (
            "toml",
            "amax = = 3\n",
            "p.toml:1:8: not a valid parameter file",
        ),
    ] {
        let d = study_in(&format!("params-{name}"), body, &[("p.toml", params)]);
        if says.is_empty() {
            // An empty table is no error.
            sweep::study::read(&d.join("study.toml")).unwrap();
            continue;
        }
        let e = refused(&d);
        assert!(e.contains("study.toml:3:10: in the parameter file "), "{e}");
        assert!(e.contains(says), "{name}: {e}");
        let _ = std::fs::remove_dir_all(&d);
    }
    // A value for a parameter that the study's problem `set`s: refused as
    // `vdm solve --params` refuses it, not at every point.
    let set_body = body.replace("cart_time", "cart_set");
    let d = study_in("params-set", &set_body, &[("p.toml", "amax = 3.0\n")]);
    let e = refused(&d);
    assert!(
        e.contains("study.toml:3:10: in the parameter file ")
            && e.contains("problem `cart_set` sets `amax`"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
    // The study file itself, or the model file, as the parameter file.
    for p in ["study.toml", "FIXTURES/sweep.vdm"] {
        let d = study_in("params-self", &body.replace("p.toml", p), &[]);
        let e = refused(&d);
        assert!(e.contains("study.toml:3:10: in the parameter file "), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
    // Through the command line: bad input (1), no folder of failed rows.
    let d = study_in("params-cli", body, &[("p.toml", "amaxx = 3.0\n")]);
    let o = vdm()
        .arg("sweep")
        .arg(d.join("study.toml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1), "{o:?}");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("(did you mean `amax`?)"),
        "{o:?}"
    );
    assert!(!d.join("study_sweep").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_grid_finer_than_a_solve_may_ask_for_or_than_the_memory_is_refused() {
    let body = "file = \"FIXTURES/sweep.vdm\"\nproblem = \"cart_time\"\nintervals = N\n\
                [[parameter]]\nkey = \"amax\"\nvalues = [1.0, 2.0]\n";
    let d = study_in("intervals", &body.replace("N", "1000000000"), &[]);
    let e = refused(&d);
    assert!(
        e.contains("study.toml:3:13: `intervals` must be at most 1000000"),
        "{e}"
    );
    // The largest allowed grid, and less memory than it needs: refused
    // before the first point, naming the study's `intervals`.
    let d = study_in("memory", &body.replace("N", "1000000"), &[]);
    let (study, loaded) = sweep::study::read(&d.join("study.toml")).unwrap();
    let opts = SweepOptions {
        chain: vdm::Options {
            max_memory: Some(64 << 20),
            ..vdm::Options::default()
        },
        threads: 1,
        shard: None,
    };
    let store = Memory::default();
    let e = sweep::run(
        &study,
        &loaded.program,
        &vdm::NoModels,
        &opts,
        &store,
        &|_| {},
    )
    .map(|_| ())
    .expect_err("too large");
    let e = e.to_string();
    assert!(
        e.contains("study.toml:3:13: `intervals` = 1000000: the final step, problem `cart_time` on 1000000 intervals, needs about"),
        "{e}"
    );
    assert!(e.contains("more than the 64 MB"), "{e}");
    assert!(store.points.lock().unwrap().is_empty(), "nothing solved");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_study_file_that_is_a_folder_is_called_a_folder() {
    let d = study_in(
        "file-dir",
        "file = \"FIXTURES\"\nproblem = \"cart_time\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0]\n",
        &[],
    );
    let e = refused(&d);
    assert!(
        e.contains("study.toml:1:8: ") && e.contains("is a folder"),
        "{e}"
    );
    assert!(!e.contains("no such file"), "{e}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_study_that_would_solve_a_point_twice_is_refused() {
    let head = "file = \"FIXTURES/sweep.vdm\"\nproblem = \"cart_time\"\n";
    for (name, body, says) in [
        (
            "zero-width",
            "[[parameter]]\nkey = \"amax\"\nrange = [2.0, 2.0]\nsteps = 3\n",
            "study.toml:5:9: `range` [2, 2] is a single value, which `steps = 3` would repeat 3 times",
        ),
        (
            "twice",
            "[[parameter]]\nkey = \"amax\"\nvalues = [1.0, 2.0, \"1 m/s^2\"]\n",
            "study.toml:5:21: `amax`: the value 1 is given twice (values 1 and 3)",
        ),
        (
            "list",
            "design = \"list\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0, 2.0, 1.0]\n\
             [[parameter]]\nkey = \"dist\"\nvalues = [1.0, 2.0, 1.0]\n",
            "study.toml:3:10: design = \"list\": points ",
        ),
        (
            "hypercube",
            "design = \"latin_hypercube\"\npoints = 3\n[[parameter]]\nkey = \"amax\"\nrange = [2.0, 2.0]\n",
            "study.toml:7:9: `range` [2, 2] is a single value: a Latin hypercube samples a range with lo < hi",
        ),
    ] {
        let d = study_in(&format!("twice-{name}"), &format!("{head}{body}"), &[]);
        let e = refused(&d);
        assert!(e.contains(says), "{name}: {e}");
        let _ = std::fs::remove_dir_all(&d);
    }
    // One value from a range of one, and a list that repeats one
    // parameter's value, are points solved once each.
    for body in [
        "[[parameter]]\nkey = \"amax\"\nrange = [2.0, 2.0]\nsteps = 1\n",
        "design = \"list\"\n[[parameter]]\nkey = \"amax\"\nvalues = [1.0, 1.0]\n\
         [[parameter]]\nkey = \"dist\"\nvalues = [1.0, 2.0]\n",
    ] {
        let d = study_in("once", &format!("{head}{body}"), &[]);
        sweep::study::read(&d.join("study.toml")).unwrap();
        let _ = std::fs::remove_dir_all(&d);
    }
}

/// The cart over distances whose centre (1e6 m, T = 2000 s against the
/// problem's `time in [0.1 s, 100 s]`) is infeasible: the root starts from
/// the problem's own values, fails, and goes through the chain at its
/// values, which fails too; the other points go through the chain.
const INFEASIBLE_ROOT: &str = "file = \"FIXTURES/sweep.vdm\"\nproblem = \"cart_time\"\n\
    sensitivities = true\n[[parameter]]\nkey = \"dist\"\nvalues = [1.0, 1e6, 2e6]\n";

fn infeasible_root_run(name: &str) -> (PathBuf, String) {
    let d = study_in(name, INFEASIBLE_ROOT, &[]);
    let o = vdm()
        .arg("sweep")
        .arg(d.join("study.toml"))
        .args(["--threads", "1"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
    (d, String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn a_point_that_did_not_solve_has_no_sensitivities() {
    let (d, out) = infeasible_root_run("nosens");
    let text = std::fs::read_to_string(d.join("study_sweep/table.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let head: Vec<&str> = lines[0].split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let mut failed = 0;
    for l in &lines[1..] {
        // No message here holds a comma.
        let f: Vec<&str> = l.split(',').collect();
        let sens = [col("dJ/d(amax)"), col("dJ/d(dist)"), col("dT/d(dist)")];
        if f[col("status")] == "solved" {
            assert!(sens.iter().all(|&k| f[k].parse::<f64>().is_ok()), "{l}");
            continue;
        }
        failed += 1;
        assert!(sens.iter().all(|&k| f[k].is_empty()), "empty cells: {l}");
        assert!(
            f[col("message")].contains("no sensitivities: the solve ended infeasible"),
            "{l}"
        );
        let p: usize = f[0].parse().unwrap();
        let row: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(d.join(format!("study_sweep/points/p{p:06}.row.json")))
                .unwrap(),
        )
        .unwrap();
        assert_eq!(
            row["sensitivities"],
            serde_json::json!([null, null]),
            "{row}"
        );
        assert_eq!(
            row["final_time_sensitivities"],
            serde_json::json!([null, null]),
            "{row}"
        );
        let sol =
            OcpSolution::read_json(&d.join(format!("study_sweep/points/p{p:06}.json"))).unwrap();
        assert!(sol.sensitivities.is_empty(), "no made-up values");
    }
    assert_eq!(failed, 2, "{text}");
    assert!(out.contains("no sensitivities"), "{out}");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_summary_counts_a_root_solved_through_the_chain_as_this_runs() {
    let (d, out) = infeasible_root_run("rootchain");
    assert!(
        out.contains("1 of 3 points solved (0 from an earlier run)"),
        "{out}"
    );
    assert!(out.contains("3 points in "), "{out}");
    assert!(
        out.contains(
            "after its start from the problem's own values failed: 1 point, 0 of them solved"
        ),
        "{out}"
    );
    let text = std::fs::read_to_string(d.join("study_sweep/table.csv")).unwrap();
    let root = text
        .lines()
        .find(|l| l.split(',').nth(1) == Some("1000000"))
        .unwrap();
    assert!(root.contains(",chain_after_nominal,,"), "{root}");
    let _ = std::fs::remove_dir_all(&d);
}
