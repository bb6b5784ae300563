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
use vdm::chain::{BarrierPolicy, NlpSolver, Observer, Options, StepStart};
use vdm::{ChainStep, SolveStatus, Start};
use vdm_dsl::checked::Guess;
use vdm_runtime::collocation::GuessCoverage;
use vdm_runtime::nlp::{MuStrategy, PrintLevel, Settings};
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
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1_000_000))]
    nodes: Option<usize>,
    /// The most memory the solve may need (8G, 512M, ...; default: what the
    /// machine has available): a larger grid is refused before it allocates.
    #[arg(long, value_name = "SIZE", value_parser = super::memory::parse_size)]
    max_memory: Option<u64>,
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
    #[arg(long, value_name = "MU", value_parser = positive_number)]
    mu_init: Option<f64>,
    /// NLP solver: vdm's own, or IPOPT on the same NLP (needs a build with
    /// `--features ipopt`).
    #[arg(long, value_enum, default_value_t = Solver::Vdm)]
    solver: Solver,
    /// After the solve, dJ*/dp of every parameter of the model (from the
    /// KKT point, no re-solve): printed sorted by effect, and in the result
    /// (key `sensitivities`; `vdm sensitivity RESULT.json` prints it again).
    #[arg(long)]
    sensitivities: bool,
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

/// The barrier strategies, as the command line names them.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum Mu {
    /// Fiacco-McCormick (IPOPT's default).
    Monotone,
    /// Mehrotra probing.
    Adaptive,
}

/// Prints the chain's progress as `[k/n] ...` lines and the solver's log
/// to standard output.
struct Printer {
    out: std::io::Stdout,
}

impl Observer for Printer {
    fn step_started(&mut self, k: usize, total: usize, st: &StepStart<'_>) {
        println!(
            "[{}/{}] {}: model {} ({}), {} intervals, {}{}",
            k + 1,
            total,
            st.problem,
            st.model,
            st.source,
            st.spec.intervals,
            st.spec.scheme.name(),
            match st.start {
                Start::SolutionAndMultipliers => ", from the previous solution and its multipliers",
                // The first step starts from a solution only with `--guess`.
                Start::Solution if k == 0 => ", from the given solution",
                Start::Solution => ", from the previous solution",
                Start::DefaultGuess => ", from the default guess",
            }
        );
        if st.solver == NlpSolver::Ipopt {
            println!("[{}/{}] solver: IPOPT", k + 1, total);
        }
    }

    fn warning(&mut self, k: usize, total: usize, message: &str) {
        println!("[{}/{}] warning: {message}", k + 1, total);
    }

    fn guess_coverage(&mut self, c: &GuessCoverage) {
        let n = c.used.len() + c.missing.len() + c.unusable.len();
        let of = if c.from_model == c.model {
            String::new()
        } else {
            format!(" (a solution of model {}, not {})", c.from_model, c.model)
        };
        println!(
            "guess: {} of {n} variables from the given solution{of}",
            c.used.len()
        );
        if let Some(why) = &c.other_track {
            println!("guess: warning: {why}: its values are placed by arc length");
        }
        if !c.missing.is_empty() {
            println!(
                "guess: not in it, from the default guess: {}",
                c.missing.join(", ")
            );
        }
        for (name, why) in &c.unusable {
            println!("guess: `{name}` not used ({why}), from the default guess");
        }
        if !c.ignored.is_empty() {
            println!(
                "guess: ignored, not of this problem: {}",
                c.ignored.join(", ")
            );
        }
    }

    fn retrying(&mut self, k: usize, total: usize, first: &OcpSolution, first_mu: f64, mu: f64) {
        println!(
            "[{}/{}] {}: {} after {} iterations from mu_init = {first_mu:e}; again from the same start with mu_init = {mu:e}",
            k + 1,
            total,
            first.problem,
            first.status,
            first.iterations
        );
    }

    fn step_finished(&mut self, k: usize, total: usize, r: &ChainStep) {
        println!(
            "[{}/{}] {}: {} after {} iterations, T = {:.6} s, objective {:.6}, {:.2} s",
            k + 1,
            total,
            r.problem,
            r.status,
            r.iterations,
            r.final_time,
            r.objective,
            r.seconds
        );
        if !(r.status.is_success() || r.status == SolveStatus::Interrupted) && k + 1 < total {
            eprintln!(
                "warning: step {} of the chain did not converge; continuing from its last iterate",
                k + 1
            );
        }
    }

    fn log(&mut self) -> &mut dyn std::io::Write {
        &mut self.out
    }
}

/// Runs `vdm solve`.
pub fn solve(a: SolveArgs) -> ExitCode {
    let started = Instant::now();
    let stop = interrupt::install();
    if a.solver == Solver::Ipopt && !cfg!(feature = "ipopt") {
        eprintln!("error: {}", vdm::Error::NoIpopt);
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
    // A problem's own `guess "file.json"` is read by the chain.
    let guess: Option<OcpSolution> = match &a.guess {
        Some(g) => match OcpSolution::read_json(g) {
            Ok(s) => Some(s),
            Err(e) => {
                eprintln!("error: {}: {e}", g.display());
                return ExitCode::FAILURE;
            }
        },
        None => None,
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
    let mut settings = Settings {
        max_iter: a.max_iter,
        mu_strategy: match a.mu {
            Mu::Monotone => MuStrategy::Monotone,
            Mu::Adaptive => MuStrategy::Adaptive,
        },
        stop: Some(stop),
        ..Settings::collocation()
    };
    settings.print_level = if a.quiet {
        PrintLevel::Summary
    } else {
        PrintLevel::Iterations
    };
    let opts = Options {
        settings,
        barrier: BarrierPolicy {
            fixed: a.mu_init,
            ..BarrierPolicy::default()
        },
        nodes: a.nodes,
        scheme,
        params: a.params.clone(),
        params_text: None,
        guess,
        interpreted: a.interpreted,
        solver: match a.solver {
            Solver::Vdm => NlpSolver::Vdm,
            Solver::Ipopt => NlpSolver::Ipopt,
        },
        sensitivities: a.sensitivities,
        values: Vec::new(),
        warm: None,
        max_memory: a.max_memory.or_else(super::memory::available),
        kkt: None,
    };
    let base = a.file.parent().unwrap_or(std::path::Path::new("."));
    let mut printer = Printer {
        out: std::io::stdout(),
    };
    let outcome = match vdm::chain::run(
        &program,
        top,
        base,
        &vdm_models::Models,
        &opts,
        &mut printer,
    ) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let total = outcome.planned;
    let stopped = outcome.stopped;
    let signal = stopped.and_then(|_| interrupt::requested());
    let Some(sol) = outcome.solution else {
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
        eprintln!(
            "{}: interrupted by {} at step {}/{total}; writing the last iterate (problem `{}`, {} after {} iterations)",
            a.problem,
            interrupt::name(sig),
            k + 1,
            sol.problem,
            sol.statistics.solver_status,
            sol.iterations
        );
    }
    let model = &program.models[program.problems[top].model];
    if !sol.sensitivities.is_empty() {
        let at = if sol.status == SolveStatus::Acceptable {
            "at the acceptable point (only the acceptable tolerances held)"
        } else {
            "at the optimum"
        };
        println!(
            "{}: dJ*/dp and dT*/dp {at} ({:.3} s, {:.1} % of the solve's {:.3} s; valid while the active set holds):",
            a.problem,
            outcome.sensitivity_seconds,
            100.0 * outcome.sensitivity_seconds / outcome.solve_seconds,
            outcome.solve_seconds
        );
        print!("{}", super::sensitivity::table(&sol.sensitivities, None));
    } else if a.sensitivities && !sol.status.is_success() {
        eprintln!(
            "warning: no sensitivities: the solve ended {}, not at an optimum (dJ*/dp and dT*/dp \
             come from the KKT conditions, which hold only at a solved or acceptable point)",
            sol.status
        );
    } else if a.sensitivities && model.params.is_empty() {
        println!(
            "{}: no sensitivities: model `{}` has no parameters",
            a.problem, model.name
        );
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
    if sol.status == SolveStatus::Acceptable {
        eprintln!(
            "warning: only the acceptable tolerances were met (constraint violation {:.1e}, \
             dual infeasibility {:.1e}), not the stated ones: check the result, or solve it \
             again from it (--guess) or on another grid",
            sol.statistics.constraint_violation, sol.statistics.dual_infeasibility
        );
    }
    if sol.is_solved() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}

/// A finite number above zero (the initial barrier parameter).
fn positive_number(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite number above 0")),
        Err(e) => Err(format!("not a number: {e}")),
    }
}
