//! `vdm bench --nodes N1,N2,...`: a problem solved at growing numbers of
//! intervals by vdm compiled and by CasADi + IPOPT, side by side, several
//! runs each; prints one row per N and solver (median wall time, iterations,
//! T, the last step's time per iteration and its split, the growth of the
//! time per iteration per doubling of N, peak resident memory), then the
//! growth per doubling of each part of the split.
//!
//! vdm runs `vdm solve --nodes N`, the whole chain (the earlier steps at the
//! problem file's own grids, the stated problem at N), timed from process
//! start to result written; its split is the solver's own summary of the last
//! step. CasADi + IPOPT runs `bench/casadi/corner90.py --N N` from the seed
//! problem's vdm solution (as `vdm bench` does; interpolated onto N by vdm's
//! `guess_from` rule) and is timed by its `solver(...)` call alone. Peak
//! memory is each process's maximum resident set: stdout and stderr go to
//! files (so neither pipe can fill while we wait), and the child is reaped
//! with `wait4`, whose `rusage` holds that child's own peak (unlike
//! `getrusage(RUSAGE_CHILDREN)`, the largest of all children so far).

use std::fs::File;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Instant;

use serde_json::Value;

use super::{casadi_eval_seconds, chain_iterations, median, Case};

/// A finished child process.
struct Finished {
    /// Everything it wrote to stdout.
    pub stdout: String,
    /// Everything it wrote to stderr.
    pub stderr: String,
    /// Wall time from spawn to exit, in seconds.
    pub wall: f64,
    /// Peak resident memory in MB (10^6 bytes); NaN where not measurable.
    pub peak_mb: f64,
    /// How it ended.
    pub status: std::process::ExitStatus,
}

/// Runs `cmd` to completion; `stem` names its output files in `dir`.
fn run(cmd: &mut Command, dir: &Path, stem: &str) -> Result<Finished, String> {
    let out_path = dir.join(format!("{stem}.stdout"));
    let err_path = dir.join(format!("{stem}.stderr"));
    let file = |p: &Path| File::create(p).map_err(|e| format!("{}: {e}", p.display()));
    cmd.stdin(Stdio::null())
        .stdout(file(&out_path)?)
        .stderr(file(&err_path)?);
    let t0 = Instant::now();
    let child = cmd
        .spawn()
        .map_err(|e| format!("{:?}: {e}", cmd.get_program()))?;
    let (status, peak_mb) = wait(child)?;
    let wall = t0.elapsed().as_secs_f64();
    let read = |p: &Path| {
        std::fs::read(p)
            .map(|b| String::from_utf8_lossy(&b).into_owned())
            .map_err(|e| format!("{}: {e}", p.display()))
    };
    Ok(Finished {
        stdout: read(&out_path)?,
        stderr: read(&err_path)?,
        wall,
        peak_mb,
        status,
    })
}

/// Waits for `child`; how it ended and its peak resident memory in MB.
#[cfg(unix)]
fn wait(child: Child) -> Result<(std::process::ExitStatus, f64), String> {
    use std::os::unix::process::ExitStatusExt;
    let pid = child.id() as libc::pid_t;
    let mut status: libc::c_int = 0;
    // SAFETY: rusage is plain old data; all zeros is a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        // SAFETY: pid is our own unreaped child; both pointers are valid for
        // the duration of the call.
        let r = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
        if r == pid {
            break;
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(format!("wait4: {e}"));
        }
    }
    // ru_maxrss is in kilobytes on Linux and the BSDs, in bytes on macOS.
    let bytes_per_unit = if cfg!(target_os = "macos") {
        1.0
    } else {
        1024.0
    };
    Ok((
        std::process::ExitStatus::from_raw(status),
        usage.ru_maxrss as f64 * bytes_per_unit / 1e6,
    ))
}

/// Waits for `child`; peak memory is not measured on this platform.
#[cfg(not(unix))]
fn wait(mut child: Child) -> Result<(std::process::ExitStatus, f64), String> {
    let status = child.wait().map_err(|e| e.to_string())?;
    Ok((status, f64::NAN))
}

/// The measurements of one run at one N.
#[derive(Clone)]
struct Point {
    wall: f64,
    chain_iterations: u64,
    iterations: u64,
    final_time: f64,
    status: String,
    /// Per iteration of the last step, in ms: total, total without the
    /// symbolic analysis, evaluation, the analysis, numeric factorisation,
    /// solves, rest.
    split: [f64; 7],
    /// ms per numeric KKT factorisation and per triangular-solve pair (each
    /// solve and each refinement product has one) of the last step.
    per_op: [f64; 2],
    peak_mb: f64,
}

/// Names of the parts of [`Point::split`].
const SPLIT: [&str; 7] = ["it", "it*", "eval", "anl", "fact", "solve", "rest"];

/// The result JSON `path` of a run of `what` (see [`super::read_result`]).
fn read_json(path: &Path, what: &str, f: &Finished) -> Result<Value, String> {
    let text = super::read_result(path, what, &f.status, &f.stderr)?;
    serde_json::from_str(&text).map_err(|e| format!("{what}: {}: {e}", path.display()))
}

/// Runs `vdm solve` of `problem` (at `nodes` intervals if given) into `out`.
fn vdm_point(
    root: &Path,
    file: &str,
    problem: &str,
    nodes: Option<usize>,
    out: &Path,
    dir: &Path,
) -> Result<Point, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let mut cmd = Command::new(exe);
    cmd.arg("solve")
        .arg(root.join(file))
        .args(["--problem", problem, "--quiet", "--out"])
        .arg(out);
    if let Some(n) = nodes {
        cmd.args(["--nodes", &n.to_string()]);
    }
    let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("vdm");
    let f = run(&mut cmd, dir, stem)?;
    let what = match nodes {
        Some(n) => format!("{problem} at N = {n}"),
        None => format!("{problem} on its own grid"),
    };
    let j = read_json(out, &what, &f)?;
    let chain_iterations = chain_iterations(&j);
    let iterations = j["iterations"].as_u64().unwrap_or(0);
    let per_it = |s: f64| 1e3 * s / iterations.max(1) as f64;
    // The last step's times and counts, from the result's statistics.
    let stat = |k: &str| j["statistics"][k].as_f64().unwrap_or(f64::NAN);
    let total = j["solve_seconds"].as_f64().unwrap_or(f64::NAN);
    let solve_pairs = stat("kkt_solves") + stat("refinement_products");
    let per_op = [
        1e3 * stat("factorization_seconds") / stat("factorizations"),
        1e3 * stat("kkt_solve_seconds") / solve_pairs,
    ];
    Ok(Point {
        wall: f.wall,
        chain_iterations,
        iterations,
        final_time: j["final_time"].as_f64().unwrap_or(f64::NAN),
        status: j["status"].as_str().unwrap_or("?").to_string(),
        split: [
            per_it(total),
            per_it(total - stat("analysis_seconds")),
            per_it(stat("function_seconds")),
            per_it(stat("analysis_seconds")),
            per_it(stat("factorization_seconds")),
            per_it(stat("kkt_solve_seconds")),
            per_it(stat("kkt_assembly_seconds") + stat("other_seconds")),
        ],
        per_op,
        peak_mb: f.peak_mb,
    })
}

/// Runs bench/casadi/corner90.py at `nodes` intervals from `seed`.
fn casadi_point(
    root: &Path,
    c: &Case,
    nodes: usize,
    seed: &Path,
    dir: &Path,
    stem: &str,
) -> Result<Point, String> {
    let script = root.join("bench/casadi/corner90.py");
    let mut cmd = Command::new("python3");
    cmd.arg(&script)
        .args([
            "--problem",
            &c.problem,
            "--expand",
            "--N",
            &nodes.to_string(),
            "--guess",
        ])
        .arg(seed);
    let f = run(&mut cmd, dir, stem)?;
    let j: Value = serde_json::from_str(&f.stdout)
        .map_err(|e| format!("{}: {e}: {}", script.display(), f.stderr))?;
    let iterations = j["iterations"].as_u64().unwrap_or(0);
    let per_it = |s: f64| 1e3 * s / iterations.max(1) as f64;
    let eval = casadi_eval_seconds(&j);
    let wall = j["solve_seconds"].as_f64().unwrap_or(f64::NAN);
    Ok(Point {
        wall,
        chain_iterations: iterations,
        iterations,
        final_time: j["T"].as_f64().unwrap_or(f64::NAN),
        status: if j["success"].as_bool() == Some(true) {
            "solved".into()
        } else {
            j["status"].as_str().unwrap_or("?").to_string()
        },
        split: [
            per_it(wall),
            per_it(wall),
            per_it(eval),
            f64::NAN,
            f64::NAN,
            f64::NAN,
            per_it(wall - eval),
        ],
        per_op: [f64::NAN; 2],
        peak_mb: f.peak_mb,
    })
}

/// Per-field medians of several runs (the last run's counts and status).
fn median_point(runs: &[Point]) -> Point {
    let med = |f: &dyn Fn(&Point) -> f64| median(runs.iter().map(f).collect());
    let mut p = runs[runs.len() - 1].clone();
    p.wall = med(&|r| r.wall);
    p.peak_mb = med(&|r| r.peak_mb);
    for k in 0..SPLIT.len() {
        p.split[k] = med(&|r| r.split[k]);
    }
    for k in 0..2 {
        p.per_op[k] = med(&|r| r.per_op[k]);
    }
    p
}

/// Growth of `b` over `a` per doubling from `na` to `nb` intervals.
fn per_doubling(a: f64, b: f64, na: usize, nb: usize) -> f64 {
    (b / a).powf(1.0 / (nb as f64 / na as f64).log2())
}

/// A number with `prec` decimals, or `-` when not measured.
fn num(v: f64, prec: usize) -> String {
    if v.is_finite() {
        format!("{v:.prec$}")
    } else {
        "-".into()
    }
}

/// Runs the scaling study of every case; returns false if a run failed.
pub(super) fn scaling(
    root: &Path,
    cases: &[Case],
    nodes: &[usize],
    runs: usize,
    casadi: bool,
    dir: &Path,
) -> bool {
    let mut ok = true;
    println!(
        "{:<16} {:>5} {:<16} {:>4} {:>9} {:>6} {:>6} {:>10} {:>8} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>8}",
        "problem",
        "N",
        "variant",
        "runs",
        "wall [s]",
        "chain",
        "iters",
        "T [s]",
        "it [ms]",
        "it* [ms]",
        "eval",
        "anl",
        "fact",
        "solve",
        "rest",
        "x/dbl",
        "x/dbl*",
        "ms/fact",
        "ms/sol",
        "peak[MB]"
    );
    let mut growth: Vec<String> = Vec::new();
    for c in cases {
        let seed = dir.join(format!("{}_seed.json", c.problem));
        if casadi {
            if let Err(e) = vdm_point(root, c.file, c.seed, Some(200), &seed, dir) {
                eprintln!("error: seed {}: {e}", c.seed);
                ok = false;
                continue;
            }
        }
        // Rounds outermost: each round runs every N once, so that a slow
        // phase of a shared machine falls on all N alike, not on one.
        let mut vdm_runs: Vec<Vec<Point>> = vec![Vec::new(); nodes.len()];
        let mut casadi_runs: Vec<Vec<Point>> = vec![Vec::new(); nodes.len()];
        for round in 0..runs.max(1) {
            for (i, &n) in nodes.iter().enumerate() {
                let out = dir.join(format!("{}_{n}_{round}.json", c.problem));
                match vdm_point(root, c.file, &c.problem, Some(n), &out, dir) {
                    Ok(p) => vdm_runs[i].push(p),
                    Err(e) => {
                        eprintln!("error: {e}");
                        ok = false;
                    }
                }
                if casadi {
                    let stem = format!("{}_{n}_{round}_casadi", c.problem);
                    match casadi_point(root, c, n, &seed, dir, &stem) {
                        Ok(p) => casadi_runs[i].push(p),
                        Err(e) => {
                            eprintln!("error: {e}");
                            ok = false;
                        }
                    }
                }
            }
        }
        // (variant, N, median point) in the order of N.
        let mut table: Vec<(&str, usize, Point)> = Vec::new();
        for (i, &n) in nodes.iter().enumerate() {
            for (name, rs) in [
                ("vdm compiled", &vdm_runs[i]),
                ("CasADi + IPOPT", &casadi_runs[i]),
            ] {
                if rs.is_empty() {
                    continue;
                }
                let p = median_point(rs);
                let prev = table.iter().rev().find(|(v, _, _)| *v == name);
                let dbl = |k: usize| {
                    prev.map(|(_, na, q)| per_doubling(q.split[k], p.split[k], *na, n))
                        .unwrap_or(f64::NAN)
                };
                println!(
                    "{:<16} {:>5} {:<16} {:>4} {:>9.3} {:>6} {:>6} {:>10.6} {:>8} {:>8} {:>7} {:>7} {:>7} {:>7} {:>7} {:>6} {:>6} {:>7} {:>7} {:>8}{}",
                    c.problem,
                    n,
                    name,
                    rs.len(),
                    p.wall,
                    p.chain_iterations,
                    p.iterations,
                    p.final_time,
                    num(p.split[0], 2),
                    num(p.split[1], 2),
                    num(p.split[2], 2),
                    num(p.split[3], 2),
                    num(p.split[4], 2),
                    num(p.split[5], 2),
                    num(p.split[6], 2),
                    num(dbl(0), 2),
                    num(dbl(1), 2),
                    num(p.per_op[0], 3),
                    num(p.per_op[1], 3),
                    num(p.peak_mb, 0),
                    if p.status == "solved" {
                        String::new()
                    } else {
                        format!("  ({})", p.status)
                    }
                );
                table.push((name, n, p));
            }
        }
        for name in ["vdm compiled", "CasADi + IPOPT"] {
            let pts: Vec<&(&str, usize, Point)> =
                table.iter().filter(|(v, _, _)| *v == name).collect();
            for w in pts.windows(2) {
                let (na, a) = (w[0].1, &w[0].2);
                let (nb, b) = (w[1].1, &w[1].2);
                let mut line = format!("{:<16} {:>5} {:<16}", c.problem, nb, name);
                for k in 0..SPLIT.len() {
                    line += &format!(
                        " {:>7}",
                        num(per_doubling(a.split[k], b.split[k], na, nb), 2)
                    );
                }
                for k in 0..2 {
                    line += &format!(
                        " {:>7}",
                        num(per_doubling(a.per_op[k], b.per_op[k], na, nb), 2)
                    );
                }
                line += &format!(" {:>7}", num(per_doubling(a.peak_mb, b.peak_mb, na, nb), 2));
                growth.push(line);
            }
        }
    }
    if !growth.is_empty() {
        println!();
        println!(
            "growth per doubling of N (from the previous N)\n{:<16} {:>5} {:<16} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}",
            "problem", "N", "variant", "it", "it*", "eval", "anl", "fact", "solve", "rest", "ms/fact", "ms/sol", "peak"
        );
        for l in &growth {
            println!("{l}");
        }
    }
    println!("vdm: `vdm solve --nodes N`, process start to result (whole chain; earlier steps on their own grids); CasADi: solver call alone at N, from vdm's seed; chain = iterations of all steps, iters = of the last step; it [ms] = time per iteration of the last step = eval + anl + fact + solve + rest (CasADi: rest = IPOPT + MUMPS, its analysis included); it* = it - anl, without the one symbolic analysis of the KKT matrix (anl = 0 where the last step reuses the previous step's, as the stated step after the relaxed one on the same grid does); x/dbl, x/dbl* = growth of it, it* per doubling of N; ms/fact = per numeric KKT factorisation, ms/sol = per triangular-solve pair (one per solve and per refinement product), of the last step; peak = maximum resident memory of the process");
    ok
}
