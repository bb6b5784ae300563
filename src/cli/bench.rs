//! `vdm bench`: the reference problems solved side by side in one invocation
//! by vdm compiled and vdm interpreted (the whole chain of steps), vdm and
//! vdm + IPOPT (when built with the `ipopt` feature) on the stated problem
//! from the seed, and CasADi + IPOPT (`bench/casadi/corner90.py`, when
//! python3 and CasADi are available) from the same seed, several runs each;
//! prints a table of median wall time, iterations, final time, the last
//! step's time per iteration split and the ratio against CasADi + IPOPT.
//!
//! Each vdm run is a child process of this binary (`vdm solve`), timed from
//! process start to result written; CasADi's time is its `solver(...)` call
//! alone. The seed is vdm's solution of the first step of the chain (the
//! kinematic model for corner90, the linear tyre for the half circle) on the
//! stated problems' 200 intervals. This module only runs commands and reads
//! their JSON.
//!
//! With `--nodes N1,N2,...` it runs the scaling study of `scaling.rs`
//! instead: the problem at each number of intervals, vdm compiled against
//! CasADi + IPOPT, with peak memory.

mod scaling;

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};
use std::time::Instant;

use clap::Args;
use serde_json::Value;

/// Arguments of `vdm bench`.
#[derive(Args)]
pub struct BenchArgs {
    /// Runs of each variant, 1 to 100 (the table shows medians).
    #[arg(long, default_value_t = 3, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=100))]
    runs: usize,
    /// Problems to run (default: corner90_lsd, corner90_open, halfcircle_mf_82).
    #[arg(long, value_delimiter = ',')]
    problems: Vec<String>,
    /// Folder of the .vdm files and of bench/casadi (default: the current one).
    #[arg(long, default_value = ".")]
    root: PathBuf,
    /// Skip CasADi + IPOPT even when it is available.
    #[arg(long)]
    no_casadi: bool,
    /// Skip the interpreted runs.
    #[arg(long)]
    no_interpreted: bool,
    /// Scaling study instead of the table: the problems (default
    /// corner90_lsd) with the stated step at each of these numbers of
    /// intervals (each 1 to 1000000, as `vdm solve --nodes`), vdm compiled
    /// and CasADi + IPOPT, with peak memory.
    #[arg(long, value_delimiter = ',', value_name = "N,...",
          value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000))]
    nodes: Vec<usize>,
}

/// A reference problem: its file, and the problem whose solution seeds its last step.
struct Case {
    problem: String,
    file: &'static str,
    seed: &'static str,
    /// The grid the seed is solved on: PROBLEMS.md's 200 intervals for the
    /// thesis's problems, the seed problem's own for the laps.
    seed_nodes: Option<&'static str>,
}

/// The benchmark problems (see [`case`]).
const PROBLEMS: &str = "corner90_lsd, corner90_open, halfcircle_mf_82, halfcircle_mf_40, catalunya_lsd, brands_hatch_lsd, spielberg_lsd, monza_lsd, catalunya_st, brands_hatch_st, spielberg_st, monza_st";

fn case(problem: &str) -> Option<Case> {
    let (file, seed, seed_nodes) = match problem {
        "corner90_lsd" | "corner90_open" => {
            ("models/corner90.vdm", "corner90_kinematic", Some("200"))
        }
        "halfcircle_mf_82" => ("models/halfcircle.vdm", "halfcircle_linear_82", Some("200")),
        "halfcircle_mf_40" => ("models/halfcircle.vdm", "halfcircle_linear_40", Some("200")),
        "catalunya_lsd" | "catalunya_st" => ("models/laps.vdm", "catalunya_st_relaxed", None),
        "brands_hatch_lsd" | "brands_hatch_st" => {
            ("models/laps.vdm", "brands_hatch_st_relaxed", None)
        }
        "spielberg_lsd" | "spielberg_st" => ("models/laps.vdm", "spielberg_st_relaxed", None),
        "monza_lsd" | "monza_st" => ("models/laps.vdm", "monza_st_relaxed", None),
        _ => return None,
    };
    Some(Case {
        problem: problem.to_string(),
        file,
        seed,
        seed_nodes,
    })
}

/// One measured run.
struct Run {
    wall: f64,
    iterations: u64,
    final_time: f64,
    status: String,
    eval_ms: f64,
    factor_ms: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Total iterations over a chain: the sum over the result's `chain`
/// records (every attempt of a retried step counted).
fn chain_iterations(j: &Value) -> u64 {
    let Some(steps) = j["chain"].as_array() else {
        return j["iterations"].as_u64().unwrap_or(0);
    };
    steps
        .iter()
        .map(|s| {
            s["iterations"].as_u64().unwrap_or(0) + s["failed_attempt"][2].as_u64().unwrap_or(0)
        })
        .sum()
}

/// Seconds IPOPT spent in CasADi's function evaluations (corner90.py's JSON).
fn casadi_eval_seconds(j: &Value) -> f64 {
    let t = &j["ipopt_timing"];
    ["nlp_f", "nlp_grad_f", "nlp_g", "nlp_jac_g", "nlp_hess_l"]
        .iter()
        .filter_map(|k| t[k].as_f64())
        .sum()
}

/// Runs `vdm solve` as a child process; total iterations over the chain.
fn vdm_run(root: &Path, c: &Case, extra: &[&str], out: &Path) -> Result<Run, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let o = Command::new(exe)
        .arg("solve")
        .arg(root.join(c.file))
        .args(["--problem", &c.problem, "--quiet", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .map_err(|e| e.to_string())?;
    let wall = t0.elapsed().as_secs_f64();
    let text = read_result(
        out,
        &c.problem,
        &o.status,
        &String::from_utf8_lossy(&o.stderr),
    )?;
    let j: Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let iterations = chain_iterations(&j);
    let last_iters = j["iterations"].as_f64().unwrap_or(f64::NAN).max(1.0);
    let st = &j["statistics"];
    Ok(Run {
        wall,
        iterations,
        final_time: j["final_time"].as_f64().unwrap_or(f64::NAN),
        status: j["status"].as_str().unwrap_or("?").to_string(),
        eval_ms: 1e3 * st["function_seconds"].as_f64().unwrap_or(f64::NAN) / last_iters,
        factor_ms: 1e3
            * (st["factorization_seconds"].as_f64().unwrap_or(f64::NAN)
                + st["analysis_seconds"].as_f64().unwrap_or(0.0))
            / last_iters,
    })
}

/// The result `out` of a `vdm solve` run of `what` that ended with
/// `status` and wrote `stderr`: its text, or what the run said when it
/// wrote none.
fn read_result(
    out: &Path,
    what: &str,
    status: &std::process::ExitStatus,
    stderr: &str,
) -> Result<String, String> {
    if !out.exists() {
        let said = stderr.trim();
        let code = status.code().map_or_else(
            || "was killed by a signal".to_string(),
            |c| format!("exited with code {c}"),
        );
        return Err(if said.is_empty() {
            format!("{what}: `vdm solve` {code} and wrote no result")
        } else {
            format!("{what}: `vdm solve` {code} and wrote no result: {said}")
        });
    }
    std::fs::read_to_string(out).map_err(|e| format!("{what}: cannot read {}: {e}", out.display()))
}

/// Runs bench/casadi/corner90.py from `seed` (a vdm solution file).
fn casadi_run(root: &Path, c: &Case, seed: &Path) -> Result<Run, String> {
    let script = root.join("bench/casadi/corner90.py");
    let o = Command::new("python3")
        .arg(&script)
        .args(["--problem", &c.problem, "--expand", "--guess"])
        .arg(seed)
        .output()
        .map_err(|e| format!("python3: {e}"))?;
    let j: Value = serde_json::from_slice(&o.stdout).map_err(|e| {
        format!(
            "{}: {e}: {}",
            script.display(),
            String::from_utf8_lossy(&o.stderr)
        )
    })?;
    let iters = j["iterations"].as_f64().unwrap_or(f64::NAN).max(1.0);
    let eval = casadi_eval_seconds(&j);
    Ok(Run {
        wall: j["solve_seconds"].as_f64().unwrap_or(f64::NAN),
        iterations: j["iterations"].as_u64().unwrap_or(0),
        final_time: j["T"].as_f64().unwrap_or(f64::NAN),
        status: j["status"].as_str().unwrap_or("?").to_string(),
        eval_ms: 1e3 * eval / iters,
        factor_ms: f64::NAN,
    })
}

fn casadi_available(root: &Path) -> bool {
    root.join("bench/casadi/corner90.py").exists()
        && Command::new("python3")
            .args(["-c", "import casadi"])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
}

/// Runs `vdm bench`.
pub fn bench(a: BenchArgs) -> ExitCode {
    let names = if !a.problems.is_empty() {
        a.problems.clone()
    } else if !a.nodes.is_empty() {
        vec!["corner90_lsd".to_string()]
    } else {
        vec![
            "corner90_lsd".to_string(),
            "corner90_open".to_string(),
            "halfcircle_mf_82".to_string(),
        ]
    };
    let mut cases = Vec::new();
    for n in &names {
        match case(n) {
            Some(c) => cases.push(c),
            None => {
                eprintln!("error: `{n}` is not a benchmark problem ({PROBLEMS})");
                return ExitCode::FAILURE;
            }
        }
    }
    // The models under --root, before any run: a wrong root is one clear
    // error, not a failed run per variant.
    if !a.root.is_dir() {
        eprintln!(
            "error: --root {}: no such folder; give the folder of the repository (its models/ holds the .vdm files)",
            a.root.display()
        );
        return ExitCode::FAILURE;
    }
    for c in &cases {
        let file = a.root.join(c.file);
        if !file.is_file() {
            eprintln!(
                "error: --root {}: no {} under it (problem `{}`); give the folder of the repository",
                a.root.display(),
                c.file,
                c.problem
            );
            return ExitCode::FAILURE;
        }
    }
    let dir = std::env::temp_dir().join(format!("vdm-bench-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir_all(&dir) {
        eprintln!("error: {}: {e}", dir.display());
        return ExitCode::FAILURE;
    }
    let casadi = !a.no_casadi && casadi_available(&a.root);
    if !a.no_casadi && !casadi {
        println!("note: CasADi + IPOPT skipped (needs python3 with casadi and bench/casadi/corner90.py under --root)");
    }
    if !a.nodes.is_empty() {
        let ok = scaling::scaling(&a.root, &cases, &a.nodes, a.runs, casadi, &dir);
        let _ = std::fs::remove_dir_all(&dir);
        return if ok {
            ExitCode::SUCCESS
        } else {
            ExitCode::FAILURE
        };
    }
    // (name, arguments, whether it starts from the seed as CasADi does).
    let mut variants: Vec<(&str, Vec<&str>, bool)> = vec![("vdm compiled", vec![], false)];
    if !a.no_interpreted {
        variants.push(("vdm interpreted", vec!["--interpreted"], false));
    }
    // The stated problem alone from the seed CasADi gets: solver against
    // solver from one start (IPOPT from the default guess fails the
    // kinematic step, 3000 iterations).
    variants.push(("vdm from seed", vec![], true));
    if cfg!(feature = "ipopt") {
        variants.push(("vdm+IPOPT from seed", vec!["--solver", "ipopt"], true));
    }
    println!(
        "{:<18} {:<19} {:>6} {:>10} {:>8} {:>12} {:>9} {:>9} {:>8}",
        "problem",
        "variant",
        "runs",
        "wall [s]",
        "iters",
        "T [s]",
        "eval/it",
        "fact/it",
        "vs CasADi"
    );
    let mut failed = false;
    for c in &cases {
        let seed = dir.join(format!("{}_seed.json", c.problem));
        let seed_case = Case {
            problem: c.seed.to_string(),
            file: c.file,
            seed: c.seed,
            seed_nodes: c.seed_nodes,
        };
        let mut rows: Vec<(String, Vec<Run>)> = Vec::new();
        // The seed on the stated problems' grid (PROBLEMS.md: N = 200), as
        // CasADi gets it: corner90_kinematic's own grid is coarser.
        let nodes: Vec<&str> = c.seed_nodes.map(|n| vec!["--nodes", n]).unwrap_or_default();
        let have_seed = match vdm_run(&a.root, &seed_case, &nodes, &seed) {
            Ok(_) => true,
            Err(e) => {
                eprintln!("error: seed {}: {e}", c.seed);
                failed = true;
                false
            }
        };
        let seed_arg = seed.to_string_lossy().to_string();
        for round in 0..a.runs.max(1) {
            for (k, (name, extra, seeded)) in variants.iter().enumerate() {
                if *seeded && !have_seed {
                    continue;
                }
                let mut args = extra.clone();
                if *seeded {
                    args.extend(["--guess", seed_arg.as_str()]);
                }
                let out = dir.join(format!("{}_{k}_{round}.json", c.problem));
                match vdm_run(&a.root, c, &args, &out) {
                    Ok(r) => push(&mut rows, name, r),
                    Err(e) => {
                        eprintln!("error: {e}");
                        failed = true;
                    }
                }
            }
            // bench/casadi states the thesis's problems, not the laps.
            if casadi && have_seed && c.file != "models/laps.vdm" {
                match casadi_run(&a.root, c, &seed) {
                    Ok(r) => push(&mut rows, "CasADi + IPOPT", r),
                    Err(e) => {
                        eprintln!("error: {e}");
                        failed = true;
                    }
                }
            }
        }
        let reference = rows
            .iter()
            .find(|(n, _)| n == "CasADi + IPOPT")
            .map(|(_, r)| median(r.iter().map(|x| x.wall).collect()));
        for (name, runs) in &rows {
            let wall = median(runs.iter().map(|r| r.wall).collect());
            let last = &runs[runs.len() - 1];
            let ratio = reference
                .map(|t| format!("{:.2}x", t / wall))
                .unwrap_or_else(|| "-".into());
            println!(
                "{:<18} {:<19} {:>6} {:>10.3} {:>8} {:>12.6} {:>9} {:>9} {:>8}{}",
                c.problem,
                name,
                runs.len(),
                wall,
                last.iterations,
                last.final_time,
                ms(last.eval_ms),
                ms(last.factor_ms),
                ratio,
                if last.status == "solved" || last.status == "Solve_Succeeded" {
                    String::new()
                } else {
                    format!("  ({})", last.status)
                }
            );
        }
    }
    println!("vdm compiled / interpreted: process start to result (whole chain); from seed: process start to result of the stated problem alone from the seed CasADi gets (the kinematic solution for corner90, the linear-tyre one for the half circle); CasADi: solver call alone, from that seed; eval/fact per iteration of the last step (fact: numeric factorisations and the one symbolic analysis); ratio = CasADi wall / this wall");
    let _ = std::fs::remove_dir_all(&dir);
    if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Milliseconds, or `-` when not measured.
fn ms(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2}ms")
    } else {
        "-".into()
    }
}

fn push(rows: &mut Vec<(String, Vec<Run>)>, name: &str, r: Run) {
    match rows.iter_mut().find(|(n, _)| n == name) {
        Some((_, v)) => v.push(r),
        None => rows.push((name.to_string(), vec![r])),
    }
}
