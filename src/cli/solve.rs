//! `vdm solve`: a problem of a `.vdm` file solved end to end: the chain of
//! problems and grids its `guess from` and `intervals ... after` ask for,
//! each step started from the previous solution, with the compiled model when
//! the build has one that matches the file and the interpreter otherwise.
//! The result (every step's last iterate, even on failure) is written as JSON
//! and CSV: where is checked before the first solve, and how is atomic, the
//! two files as one run's pair (`output`). SIGINT or SIGTERM stops the solve
//! at its next iteration; the last iterate is then written with status
//! `interrupted` (`interrupt`).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use vdm_dsl::checked::{Guess, Program};
use vdm_runtime::collocation;
use vdm_runtime::nlp::{KktReuse, MuStrategy, PrintLevel, Settings};
use vdm_runtime::solution::OcpSolution;

use super::{interrupt, output};

/// `println!` that ignores a failed write: with standard output closed
/// (`vdm solve ... | head`), std's would panic and lose the result, which
/// is the point of the run; the solve goes on and writes its files.
macro_rules! println {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Arguments of `vdm solve`.
#[derive(Args)]
pub struct SolveArgs {
    /// The `.vdm` file holding the problem.
    file: PathBuf,
    /// The problem to solve.
    #[arg(long)]
    problem: String,
    /// Number of intervals of the final grid (default: the problem's; a finer
    /// one is reached from the problem's own grid in steps of at most 4x).
    #[arg(long, value_name = "N")]
    nodes: Option<usize>,
    /// Collocation scheme: midpoint, trapezoidal, hermite_simpson, radau3 (default: the problem's).
    #[arg(long, value_name = "S", value_parser = scheme_name)]
    scheme: Option<String>,
    /// A TOML parameter file (dotted keys, e.g. ../shared/reference/fsae.toml).
    #[arg(long, value_name = "FILE.toml")]
    params: Option<PathBuf>,
    /// Start from a previous solution instead of the problem's guess.
    #[arg(long, value_name = "FILE.json")]
    guess: Option<PathBuf>,
    /// Where to write the result (JSON; a CSV is written beside it, as
    /// RESULT.csv). Checked before solving: it may not be an input, nor end
    /// in .csv, and its folder must be writable.
    #[arg(long, value_name = "RESULT.json")]
    out: PathBuf,
    /// Use the interpreter even when a compiled model exists.
    #[arg(long)]
    interpreted: bool,
    /// Iteration limit of each solve.
    #[arg(long, default_value_t = 3000)]
    max_iter: usize,
    /// Print only the summary of each solve, not every iteration.
    #[arg(long)]
    quiet: bool,
    /// Barrier parameter strategy of the interior-point solver.
    #[arg(long, value_enum, default_value_t = Mu::Monotone)]
    mu: Mu,
    /// Initial barrier parameter [default: 0.1 from the problem's own guess,
    /// 1e-5 from a solution of another model (a chain step or --guess),
    /// 1e-7 from the previous step's solution and multipliers (same model:
    /// a homotopy step, or the same problem on a coarser grid); a step from a
    /// previous solution that fails is solved once more from 1e-4, unless
    /// this is given]
    #[arg(long, value_name = "MU")]
    mu_init: Option<f64>,
    /// NLP solver: vdm's own, or IPOPT on the same NLP (needs a build with
    /// `--features ipopt`).
    #[arg(long, value_enum, default_value_t = Solver::Vdm)]
    solver: Solver,
}

/// `--scheme`: a scheme's name, checked by the command line's parser (an
/// unknown one is a usage error, exit code 64, as any other).
fn scheme_name(s: &str) -> Result<String, String> {
    vdm::problem::scheme(s)
        .map(|_| s.to_string())
        .ok_or_else(|| "known: midpoint, trapezoidal, hermite_simpson, radau3".to_string())
}

/// Exit code of a solve stopped by signal `sig` (the shell's 128 + number).
fn interrupted_code(sig: i32) -> ExitCode {
    ExitCode::from(u8::try_from(128 + sig).unwrap_or(130))
}

/// The NLP solvers, as the command line names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Solver {
    /// vdm's interior-point solver.
    Vdm,
    /// The system IPOPT library (cargo feature `ipopt`).
    Ipopt,
}

/// Solves one step with IPOPT: the same transcription, start and result as
/// `collocation::solve`, only the NLP solver differs.
#[cfg(feature = "ipopt")]
fn solve_ipopt(
    model: &dyn vdm_runtime::model::Model,
    spec: &collocation::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&collocation::WarmPoint>,
    log: &mut dyn std::io::Write,
) -> Result<(OcpSolution, collocation::WarmPoint), collocation::OcpError> {
    let mut tr = collocation::Transcription::new(model, spec)?;
    if let Some(g) = guess {
        let x = tr.guess_from(g);
        tr.set_initial_point(x)?;
    }
    let warm = warm.and_then(|w| tr.warm_start(w));
    let raw = vdm_runtime::nlp::ipopt::solve_with(&mut tr, settings, warm.as_ref(), log)?;
    let sol = tr.solution(&raw)?;
    Ok((sol, tr.warm_point(raw)))
}

/// The barrier strategies, as the command line names them.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Mu {
    /// Fiacco-McCormick (IPOPT's default).
    Monotone,
    /// Mehrotra probing.
    Adaptive,
}

/// One solve of the chain.
struct Step {
    problem: usize,
    intervals: usize,
}

/// Smallest delta_c of the KKT factorisation on collocation problems: 1e-6
/// took corner90_kinematic + corner90_open from 1962 (failed) + 3000
/// (failed) iterations to 210 + 163 (see `Settings::static_delta_c`).
const OCP_STATIC_DELTA_C: f64 = 1e-6;

/// After an iteration that needed delta_w > 0, the next factorisation starts
/// at delta_w_last / 3 while that is at least this, skipping IPOPT's
/// delta_w = 0 trial, which fails there most of the time. Measured over the
/// robustness sweep (corner90_kinematic at N = 40 ... 400 and the corner90
/// and half-circle chains): corner90_lsd's chain 126 + 99 + 37 -> 126 + 74 +
/// 33 iterations and 540 -> 375 factorisations; 1e-6 and 1e-5 each failed
/// or slowed one kinematic grid, 1e-3 did as well as 1e-4.
const OCP_PERTURB_SKIP_ZERO_ABOVE: f64 = 1e-4;

/// GMRES products allowed per KKT solve on collocation problems (the
/// library default is 10). With flexible GMRES the products are effective to
/// the last: corner90_lsd's stated step from one relaxed solution took 63
/// instead of 138 iterations at N = 1600 and 81 instead of 207 at N = 3200
/// (inaccurate solves 29 -> 1 of 234 -> 85); the main job 148 + 82 + 32 ->
/// 129 + 85 + 32; 21 of 31 kinematic grids from the default guess solve
/// against 22 with 10 (30: 18).
const OCP_MAX_REFINEMENT_STEPS: usize = 20;

/// Pivots replaced in the KKT factorisation of collocation problems (see
/// `Settings::pivot_tol`); with 0 corner90_kinematic fails again.
const OCP_PIVOT_TOL: f64 = 1e-12;

/// Value of a replaced pivot on collocation problems.
const OCP_PIVOT_DELTA: f64 = 1e-7;

/// Initial barrier parameter of a solve that starts from a previous solution
/// of another problem (a homotopy step of the chain, or `--guess`): the guess
/// is already near a solution, and a large mu would first push it away from
/// its active bounds. Measured (docs/performance.md, session 5): the stated
/// steps of corner90_lsd and corner90_open from the same relaxed solutions at
/// N = 200 ... 1200 (22 solves) took 1227 iterations with 1e-4, 869 with
/// 1e-5, 712 with 3e-6; the relaxed steps from kinematic solutions at N =
/// 200 ... 600 (8 solves) 579, 540, 474; but with 3e-6 corner90_open from the
/// kinematic solution hit the iteration limit (1e-4: 87, 1e-5: 48).
const WARM_MU_INIT: f64 = 1e-5;

/// Initial barrier parameter of a step that starts from the previous step's
/// multipliers as well (the same model: a homotopy step on the same grid, or
/// the same problem refined onto a finer one; `Transcription::warm_start`):
/// that start is near a solution in primal and dual, so the barrier starts
/// small. Measured (docs/performance.md, session 6), with multipliers: the
/// corner90_kinematic refinements from the default guess on 31 grids took
/// 690 / 627 / 499 / 466 / 445 iterations with 1e-4 / 1e-5 / 1e-6 / 1e-7 /
/// 1e-8 (all solve); the corner90_lsd and corner90_open chains at N = 200,
/// 400, 800, 1600 1,779 / 1,522 / 1,362 / 1,365 / 1,659 (1e-8: the open
/// relaxed step 124 iterations instead of 45-58).
const MULTIPLIER_MU_INIT: f64 = 1e-7;

/// Initial barrier parameter of the second attempt at a step that started
/// from a previous solution and failed. The cross-model step of corner90_lsd
/// converges from every one of 13 initial barrier parameters with this
/// build's arithmetic, but a perturbation of the linear algebra's rounding
/// (GMRES stopped at 0.01 or 1 times its tolerance instead of 0.1) made two
/// of the 13 fail (the iteration limit, a failed restoration) while 1e-4
/// solved it in 41-61 iterations in each variant (55 as built;
/// docs/performance.md, session 8):
/// a larger barrier parameter first moves the guess away from its active
/// bounds, a slower but surer start.
const RETRY_MU_INIT: f64 = 1e-4;

/// Whether a step that ended with `status` is attempted again with
/// [`RETRY_MU_INIT`]: it started from a previous solution (`warm`), the
/// user did not choose the barrier parameter, and it failed in a way a
/// different start can change (not `acceptable`, nor the wall-time limit,
/// nor a step too small to make progress, which ends next to a solution).
fn retry_mu(status: &str, warm: bool, user_mu: Option<f64>, mu: f64) -> Option<f64> {
    let failed = !matches!(
        status,
        "solved" | "acceptable" | "max_time" | "step_too_small"
    );
    (failed && warm && user_mu.is_none() && mu != RETRY_MU_INIT).then_some(RETRY_MU_INIT)
}

/// Refinement per step of `--nodes` above a problem's own grid. corner90_lsd
/// from its 200 intervals (docs/performance.md, session 6): at N = 3200 the
/// last step took 25 iterations with 144 GMRES products in one step of 16x,
/// 18 with 54 through 800 (factor 4), 26 with 118 through 400, 800, 1600
/// (factor 2); the whole solve 6.5 s against 4.7 s with factor 4; N = 1600
/// 2.2-2.3 s either way.
const REFINE_FACTOR: usize = 4;

/// The steps that `guess from` and `intervals ... after` ask for, the requested problem last.
fn plan(
    p: &Program,
    problem: usize,
    guess_file: bool,
    nodes: Option<usize>,
    top: bool,
    out: &mut Vec<Step>,
    depth: usize,
) {
    let pr = &p.problems[problem];
    if let (Guess::From(q), false, true) = (&pr.guess, guess_file && top, depth < 16) {
        if let Some(qi) = p.problems.iter().position(|x| &x.name == q) {
            plan(p, qi, false, None, false, out, depth + 1);
        }
    }
    let last = if top {
        nodes.unwrap_or(pr.intervals)
    } else {
        pr.intervals
    };
    // A finer grid than the file's is solved on the file's grid first, then
    // on grids REFINE_FACTOR times finer: each step starts from the coarser
    // solution and its multipliers.
    let mut finer = Vec::new();
    if last > pr.intervals {
        let mut g = pr.intervals;
        while g < last {
            finer.push(g);
            g = g.saturating_mul(REFINE_FACTOR);
        }
    }
    for n in pr.intervals_after.iter().copied().chain(finer) {
        if n < last {
            out.push(Step {
                problem,
                intervals: n,
            });
        }
    }
    out.push(Step {
        problem,
        intervals: last,
    });
}

/// Runs `vdm solve`.
pub fn solve(a: SolveArgs) -> ExitCode {
    let started = Instant::now();
    let stop = interrupt::install();
    if a.solver == Solver::Ipopt && !cfg!(feature = "ipopt") {
        eprintln!("error: vdm was built without the `ipopt` feature; rebuild with `cargo build --release --features ipopt`");
        return ExitCode::FAILURE;
    }
    let checked = vdm_dsl::check_files(std::slice::from_ref(&a.file));
    eprint!("{}", checked.render());
    let Some(program) = checked.program else {
        return ExitCode::FAILURE;
    };
    let Some(top) = program.problems.iter().position(|p| p.name == a.problem) else {
        let names: Vec<&str> = program.problems.iter().map(|p| p.name.as_str()).collect();
        eprintln!(
            "error: no problem `{}` in {} (problems: {})",
            a.problem,
            a.file.display(),
            names.join(", ")
        );
        return ExitCode::FAILURE;
    };
    let scheme = match &a.scheme {
        Some(s) => match vdm::problem::scheme(s) {
            Some(x) => Some(x),
            None => {
                eprintln!("error: unknown scheme `{s}` (known: midpoint, trapezoidal, hermite_simpson, radau3)");
                return ExitCode::FAILURE;
            }
        },
        None => None,
    };
    let mut guess: Option<OcpSolution> = match &a.guess {
        Some(g) => match OcpSolution::read_json(g) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("error: {}: {e}", g.display());
                return ExitCode::FAILURE;
            }
        },
        None => {
            if let Guess::File(f) = &program.problems[top].guess {
                let path = a.file.parent().unwrap_or(std::path::Path::new(".")).join(f);
                match OcpSolution::read_json(&path) {
                    Ok(s) => Some(s),
                    Err(e) => {
                        eprintln!(
                            "error: the guess file {} of problem `{}`: {e}",
                            path.display(),
                            a.problem
                        );
                        return ExitCode::FAILURE;
                    }
                }
            } else {
                None
            }
        }
    };
    // The result files: checked against every input, and their folder shown
    // to be writable, before any solve.
    let mut inputs: Vec<(String, PathBuf)> = program
        .tracks
        .iter()
        .filter_map(|t| t.csv.as_ref())
        .map(|c| ("track file".to_string(), PathBuf::from(&c.file)))
        .collect();
    for (i, f) in checked.sources.files().iter().enumerate() {
        let Some(p) = &f.path else { continue };
        if i == 0 {
            inputs.push(("model file".into(), p.clone()));
        } else if !inputs.iter().any(|(_, q)| q == p) {
            inputs.push(("imported file".into(), p.clone()));
        }
    }
    if let Some(p) = &a.params {
        inputs.push(("--params file".into(), p.clone()));
    }
    if let Some(g) = &a.guess {
        inputs.push(("--guess file".into(), g.clone()));
    } else if let Guess::File(f) = &program.problems[top].guess {
        let path = a.file.parent().unwrap_or(std::path::Path::new(".")).join(f);
        inputs.push(("guess file".into(), path));
    }
    let paths = match output::plan(&a.out, &inputs) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let mut steps = Vec::new();
    plan(&program, top, guess.is_some(), a.nodes, true, &mut steps, 0);
    let mu_strategy = match a.mu {
        Mu::Monotone => MuStrategy::Monotone,
        Mu::Adaptive => MuStrategy::Adaptive,
    };
    let mut settings = Settings {
        max_iter: a.max_iter,
        mu_strategy,
        static_delta_c: OCP_STATIC_DELTA_C,
        max_refinement_steps: OCP_MAX_REFINEMENT_STEPS,
        pivot_tol: OCP_PIVOT_TOL,
        pivot_delta: OCP_PIVOT_DELTA,
        perturb_skip_zero_above: OCP_PERTURB_SKIP_ZERO_ABOVE,
        stop: Some(stop),
        ..Settings::default()
    };
    settings.print_level = if a.quiet {
        PrintLevel::Summary
    } else {
        PrintLevel::Iterations
    };
    let mut last: Option<OcpSolution> = None;
    // The raw result of the previous step: a step of the same model starts
    // from its multipliers as well (collocation::Transcription::warm_start).
    let mut last_raw: Option<collocation::WarmPoint> = None;
    // The KKT system of the last step, for a step of the same pattern (the
    // stated problem after the relaxed one on the same grid).
    let mut kkt_reuse = KktReuse::new();
    let total = steps.len();
    // The step a signal stopped (its index), if one did.
    let mut stopped: Option<usize> = None;
    for (k, step) in steps.iter().enumerate() {
        if interrupt::requested().is_some() {
            stopped = Some(k);
            break;
        }
        let pr = &program.problems[step.problem];
        let is_last = k + 1 == total;
        let params = match vdm::problem::parameter_values(&program, pr, a.params.as_deref()) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let spec = match vdm::problem::ocp_spec(
            &program,
            pr,
            &params,
            Some(step.intervals),
            if is_last { scheme } else { None },
        ) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: problem `{}`: {e}", pr.name);
                return ExitCode::FAILURE;
            }
        };
        let (model, how) = match vdm::load::model_for(&program, step.problem, a.interpreted) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let warm = last_raw
            .as_ref()
            .filter(|w| w.seeds(model.info().name.as_ref(), spec.scheme, spec.intervals));
        println!(
            "[{}/{}] {}: model {} ({how}), {} intervals, {}{}",
            k + 1,
            total,
            pr.name,
            program.models[pr.model].name,
            spec.intervals,
            spec.scheme.name(),
            match (&guess, warm) {
                (_, Some(_)) => ", from the previous solution and its multipliers",
                (Some(_), None) => ", from the previous solution",
                (None, _) => ", from the default guess",
            }
        );
        if a.solver == Solver::Ipopt {
            println!("[{}/{}] solver: IPOPT", k + 1, total);
        }
        let mut log = std::io::stdout();
        let first_mu = a.mu_init.unwrap_or(match (&guess, warm.is_some()) {
            (None, _) => settings.mu_init,
            (Some(_), true) => MULTIPLIER_MU_INIT,
            (Some(_), false) => WARM_MU_INIT,
        });
        let mut attempt = |mu_init: f64, log: &mut dyn std::io::Write| {
            let step_settings = Settings {
                mu_init,
                ..settings.clone()
            };
            match a.solver {
                Solver::Vdm => collocation::solve_from_reusing(
                    model.as_ref(),
                    &spec,
                    &step_settings,
                    guess.as_ref(),
                    warm,
                    &mut kkt_reuse,
                    log,
                ),
                #[cfg(feature = "ipopt")]
                Solver::Ipopt => solve_ipopt(
                    model.as_ref(),
                    &spec,
                    &step_settings,
                    guess.as_ref(),
                    warm,
                    log,
                ),
                #[cfg(not(feature = "ipopt"))]
                Solver::Ipopt => unreachable!("rejected above"),
            }
        };
        let mut result = attempt(first_mu, &mut log);
        if let (Ok((s, _)), None) = (&result, interrupt::requested()) {
            if let Some(mu) = retry_mu(&s.status, guess.is_some(), a.mu_init, first_mu) {
                println!(
                    "[{}/{}] {}: {} after {} iterations from mu_init = {first_mu:e}; again from the same start with mu_init = {mu:e}",
                    k + 1,
                    total,
                    pr.name,
                    s.status,
                    s.iterations
                );
                // The chain goes on from the second attempt (the step's
                // line below is its result; the line above, the first's).
                let second = attempt(mu, &mut log);
                if second.is_ok() {
                    result = second;
                }
            }
        }
        let sol = match result {
            Ok((s, raw)) => {
                last_raw = Some(raw);
                s
            }
            Err(e) => {
                eprintln!("error: problem `{}`: {e}", pr.name);
                return ExitCode::FAILURE;
            }
        };
        println!(
            "[{}/{}] {}: {} after {} iterations, T = {:.6} s, objective {:.6}, {:.2} s",
            k + 1,
            total,
            pr.name,
            sol.status,
            sol.iterations,
            sol.final_time,
            sol.objective,
            sol.solve_seconds
        );
        if sol.status == "interrupted" {
            // Stopped before its first iteration: the step before, if
            // there is one, says more than this step's starting point.
            if sol.iterations > 0 || last.is_none() {
                last = Some(sol);
            }
            stopped = Some(k);
            break;
        }
        if !is_last && interrupt::requested().is_some() {
            last = Some(sol);
            stopped = Some(k + 1);
            break;
        }
        if !sol.is_solved() && !is_last {
            eprintln!(
                "warning: step {} of the chain did not converge; continuing from its last iterate",
                k + 1
            );
        }
        guess = Some(sol.clone());
        last = Some(sol);
    }
    let signal = stopped.and_then(|_| interrupt::requested());
    let Some(mut sol) = last else {
        if let Some(sig) = signal {
            eprintln!(
                "{}: interrupted by {} before the first step finished; nothing written",
                a.problem,
                interrupt::name(sig)
            );
            return interrupted_code(sig);
        }
        return ExitCode::FAILURE;
    };
    if let (Some(k), Some(sig)) = (stopped, signal) {
        // The chain did not finish: the last iterate (of the step that was
        // stopped, or the last step that finished), marked as interrupted;
        // `statistics.solver_status` keeps how that solve itself ended.
        eprintln!(
            "{}: interrupted by {} at step {}/{total}; writing the last iterate (problem `{}`, {} after {} iterations)",
            a.problem,
            interrupt::name(sig),
            k + 1,
            sol.problem,
            sol.statistics.solver_status,
            sol.iterations
        );
        sol.status = "interrupted".into();
    }
    let written = {
        let _writing = interrupt::Writing::start();
        output::write_pair(&sol, &paths)
    };
    if let Err(e) = written {
        eprintln!("error: {e}");
        return ExitCode::FAILURE;
    }
    println!(
        "{}: {}; T = {:.6} s; wrote {} and {} ({:.2} s in all)",
        a.problem,
        sol.status,
        sol.final_time,
        paths.json.display(),
        paths.csv.display(),
        started.elapsed().as_secs_f64()
    );
    if let (Some(_), Some(sig)) = (stopped, signal) {
        return interrupted_code(sig);
    }
    if sol.is_solved() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}

#[cfg(test)]
mod tests {
    use super::{retry_mu, RETRY_MU_INIT};

    #[test]
    fn only_failed_warm_steps_without_a_chosen_barrier_parameter_are_tried_again() {
        for status in [
            "max_iterations",
            "restoration_failed",
            "infeasible",
            "diverging",
            "numerical_error",
            "evaluation_error",
        ] {
            assert_eq!(
                retry_mu(status, true, None, 1e-5),
                Some(RETRY_MU_INIT),
                "{status}"
            );
            // From the default guess, or with the user's mu_init: never.
            assert_eq!(retry_mu(status, false, None, 1e-5), None, "{status}");
            assert_eq!(retry_mu(status, true, Some(1e-5), 1e-5), None, "{status}");
            // A first attempt that already used the retry's value: no repeat.
            assert_eq!(
                retry_mu(status, true, None, RETRY_MU_INIT),
                None,
                "{status}"
            );
        }
        for status in ["solved", "acceptable", "max_time", "step_too_small"] {
            assert_eq!(retry_mu(status, true, None, 1e-5), None, "{status}");
        }
    }
}
