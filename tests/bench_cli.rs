//! `vdm bench`: runs the variants side by side and prints one row each; an
//! unknown problem is a clear error.

use std::path::PathBuf;
use std::process::Command;

fn vdm(args: &[&str]) -> std::process::Output {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .arg("--root")
        .arg(&root)
        .output()
        .unwrap()
}

/// Runs `vdm` with `args`, asserts it succeeded and returns its standard output.
fn vdm_ok(args: &[&str]) -> String {
    let o = vdm(args);
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

#[test]
fn bench_prints_a_row_per_variant() {
    let out = vdm_ok(&[
        "bench",
        "--runs",
        "1",
        "--problems",
        "halfcircle_mf_40",
        "--no-casadi",
    ]);
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("halfcircle_mf_40"))
        .collect();
    assert_eq!(rows.len(), 3, "{out}");
    assert!(rows[0].contains("vdm compiled") && rows[1].contains("vdm interpreted"));
    assert!(rows[2].contains("vdm from seed"), "{out}");
    // Every variant ends at the same final time (the from-seed variant's name
    // is one word longer); the stated step alone takes fewer iterations than
    // the whole chain.
    let field = |r: &str, k: usize| r.split_whitespace().nth(k).unwrap().parse::<f64>().unwrap();
    assert!((field(rows[0], 6) - 12.743331).abs() < 1e-5, "{}", rows[0]);
    assert!((field(rows[0], 6) - field(rows[1], 6)).abs() < 1e-9);
    assert!(
        (field(rows[0], 6) - field(rows[2], 7)).abs() < 1e-9,
        "{out}"
    );
    assert!(field(rows[2], 6) < field(rows[0], 5), "{out}");
}

#[test]
fn bench_rejects_an_unknown_problem() {
    let o = vdm(&["bench", "--problems", "nonesuch", "--no-casadi"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`nonesuch` is not a benchmark problem"),
        "{err}"
    );
}

/// Fields of a `vdm compiled` row of the scaling table (the variant is two
/// words): N, iterations of the last step, T, time per iteration with and
/// without the symbolic analysis, its five parts (evaluation, analysis,
/// factorisation, solves, rest), growth per doubling of both times, time per
/// factorisation and per solve pair, peak memory.
struct ScalingRow {
    n: usize,
    iters: u64,
    t: f64,
    split: [f64; 7],
    per_doubling: Option<f64>,
    per_doubling_star: Option<f64>,
    per_op: [f64; 2],
    peak_mb: f64,
}

fn scaling_row(r: &str) -> ScalingRow {
    let w: Vec<&str> = r.split_whitespace().collect();
    assert_eq!(w.len(), 21, "{r}");
    assert_eq!((w[2], w[3]), ("vdm", "compiled"), "{r}");
    let f = |k: usize| {
        w[k].parse::<f64>()
            .unwrap_or_else(|_| panic!("{r}: {}", w[k]))
    };
    ScalingRow {
        n: w[1].parse().unwrap(),
        iters: w[7].parse().unwrap(),
        t: f(8),
        split: [f(9), f(10), f(11), f(12), f(13), f(14), f(15)],
        per_doubling: w[16].parse().ok(),
        per_doubling_star: w[17].parse().ok(),
        per_op: [f(18), f(19)],
        peak_mb: f(20),
    }
}

#[test]
fn bench_nodes_prints_a_scaling_row_per_n() {
    let out = vdm_ok(&[
        "bench",
        "--runs",
        "1",
        "--problems",
        "halfcircle_mf_40",
        "--no-casadi",
        "--nodes",
        "100,200",
    ]);
    let rows: Vec<ScalingRow> = out
        .lines()
        .filter(|l| l.starts_with("halfcircle_mf_40") && l.contains("vdm compiled"))
        .take(2)
        .map(scaling_row)
        .collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert_eq!((rows[0].n, rows[1].n), (100, 200), "{out}");
    // The stated step really ran at N: at the file's own 200 intervals it
    // ends at the final time of `vdm solve`, at 100 elsewhere.
    assert!((rows[1].t - 12.743331).abs() < 1e-5, "{out}");
    assert!((rows[0].t - rows[1].t).abs() > 1e-4, "{out}");
    for r in &rows {
        assert!(r.iters > 0 && r.peak_mb > 1.0, "{out}");
        let [it, it_star, eval, anl, fact, solve, rest] = r.split;
        assert!(it > 0.0 && eval > 0.0 && fact > 0.0 && solve > 0.0, "{out}");
        assert!(anl >= 0.0, "{out}");
        // The parts add up to the time per iteration (two decimals each),
        // and it* leaves the analysis out.
        assert!(
            (eval + anl + fact + solve + rest - it).abs() < 0.05,
            "{out}"
        );
        assert!((it - anl - it_star).abs() < 0.02, "{out}");
        // At least one factorisation and one solve pair per iteration: each
        // costs at most the iteration's share.
        let [per_fact, per_solve] = r.per_op;
        assert!(per_fact > 0.0 && per_fact <= fact + 0.005, "{out}");
        assert!(per_solve > 0.0 && per_solve <= solve + 0.005, "{out}");
    }
    // The growth column is the ratio of the times per iteration.
    assert_eq!(rows[0].per_doubling, None, "{out}");
    assert_eq!(rows[0].per_doubling_star, None, "{out}");
    for (k, g) in [rows[1].per_doubling, rows[1].per_doubling_star]
        .into_iter()
        .enumerate()
    {
        let g = g.expect("growth at the second N");
        assert!(
            (g - rows[1].split[k] / rows[0].split[k]).abs() < 0.02 * g + 0.01,
            "{out}"
        );
    }
    // The growth table has the second N, with one ratio per part, per
    // operation and of memory (the analysis's is `-` where the first N
    // reused an earlier step's analysis: no time to grow from).
    let growth = out
        .lines()
        .skip_while(|l| !l.starts_with("growth per doubling"))
        .find(|l| l.starts_with("halfcircle_mf_40") && l.contains("vdm compiled"))
        .unwrap_or_else(|| panic!("no growth row: {out}"));
    let w: Vec<&str> = growth.split_whitespace().collect();
    assert_eq!(w.len(), 14, "{growth}");
    assert_eq!(w[1], "200");
    assert!(
        w[4..]
            .iter()
            .enumerate()
            .all(|(k, v)| v.parse::<f64>().is_ok() || (k == 3 && *v == "-")),
        "{growth}"
    );
}

#[test]
fn bench_nodes_outside_one_to_a_million_is_a_usage_error() {
    for nodes in ["0", "100,0", "1000000000", "-1"] {
        let o = vdm(&[
            "bench",
            "--no-casadi",
            "--runs",
            "1",
            "--problems",
            "halfcircle_mf_40",
            &format!("--nodes={nodes}"),
        ]);
        assert_eq!(o.status.code(), Some(64), "--nodes {nodes}: {o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains("--nodes"), "{err}");
        assert!(!err.contains("Some(") && !err.contains("os error"), "{err}");
    }
}

#[test]
fn bench_with_a_root_without_the_models_says_so_before_any_run() {
    let missing = std::env::temp_dir().join(format!("vdm-bench-none-{}", std::process::id()));
    for root in [missing.clone(), std::env::temp_dir()] {
        let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
            .args([
                "bench",
                "--no-casadi",
                "--runs",
                "1",
                "--problems",
                "halfcircle_mf_40",
                "--root",
            ])
            .arg(&root)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{o:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&format!("--root {}", root.display())), "{err}");
        assert!(
            err.contains("no such folder") || err.contains("no models/halfcircle.vdm under it"),
            "{err}"
        );
        assert!(
            !err.contains("no result") && !err.contains("os error"),
            "{err}"
        );
        assert_eq!(err.lines().count(), 1, "one error, not one per run: {err}");
    }
}
