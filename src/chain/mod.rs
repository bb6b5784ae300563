//! The solve chain: the steps a problem asks for (`guess from` another
//! problem, `intervals ... after` coarser grids, a finer final grid reached
//! in steps), each solved from the previous step's solution (and its
//! multipliers, on the same model), with the barrier and retry policy as
//! values and one typed record per step ([`ChainStep`]). `vdm solve` is
//! this module plus argument parsing, printing and the result files.
//!
//! It reads no file but a problem's own `guess "file.json"`, and writes
//! none; it stops between steps, and the solver at its next iteration, when
//! `Settings::stop` is set.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::time::Instant;

use vdm_dsl::checked::{Guess, Program};
use vdm_model::Registry;
use vdm_runtime::collocation::{GuessCoverage, OcpSpec, Scheme, WarmPoint};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::{KktReuse, Settings};
use vdm_runtime::solution::{ChainStep, OcpSolution, SolveStatus, Start};

use crate::load::ModelSource;
use crate::Error;

mod barrier;
mod mesh;
mod plan;
mod step;

pub use barrier::BarrierPolicy;
pub use plan::{plan, Step};
use step::{check_guess, check_memory, check_values, dae_warnings, prepare, solve_step, Prepared};

/// Refinement per step of a final grid finer than the problem's own.
/// corner90_lsd from its 200 intervals to 3200: the last step took 25
/// iterations with 144 GMRES products in one step of 16x, 18 with 54 through
/// 800 (factor 4), 26 with 118 through 400, 800, 1600 (factor 2); the whole
/// solve 6.5 s against 4.7 s with factor 4.
pub const REFINE_FACTOR: usize = 4;

/// The NLP solvers a step can use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NlpSolver {
    /// vdm's interior-point solver.
    #[default]
    Vdm,
    /// The system IPOPT library (cargo feature `ipopt`), on the same NLP.
    Ipopt,
}

/// How to solve a chain.
#[derive(Clone, Debug)]
pub struct Options {
    /// The solver's settings: [`Settings::collocation`] unless changed.
    pub settings: Settings,
    /// The initial barrier parameters and the retry.
    pub barrier: BarrierPolicy,
    /// Intervals of the final grid (the problem's where `None`).
    pub nodes: Option<usize>,
    /// Scheme of the final step (the problem's where `None`).
    pub scheme: Option<Scheme>,
    /// A TOML parameter file (dotted keys), applied to every step.
    pub params: Option<std::path::PathBuf>,
    /// The text of `params` when the caller has read it already (a study
    /// reads its file once, for its fingerprint and every point); `None`:
    /// [`run`] reads the file, once for all its steps.
    pub params_text: Option<std::sync::Arc<str>>,
    /// A solution to start from instead of the problem's guess.
    pub guess: Option<OcpSolution>,
    /// Use the interpreter even where the registry has the model.
    pub interpreted: bool,
    /// The NLP solver.
    pub solver: NlpSolver,
    /// After the last step, dJ*/dp of every parameter
    /// ([`crate::sensitivity`]), in the solution and the outcome.
    pub sensitivities: bool,
    /// Parameter values by key (`chassis.m`, SI), applied after the
    /// parameter file and before the problem's `set`, in every step whose
    /// model has the key; each must be a parameter of the requested
    /// problem's model.
    pub values: Vec<(String, f64)>,
    /// Start the requested problem on its final grid from this solution and
    /// its multipliers (a solved neighbour of a sweep), instead of its chain.
    pub warm: Option<std::sync::Arc<Warm>>,
    /// Refuse a step whose estimated peak memory
    /// ([`collocation::memory_estimate`](vdm_runtime::collocation::memory_estimate))
    /// is above this many bytes, before it allocates; `None`: no limit.
    pub max_memory: Option<u64>,
    /// The KKT system (its symbolic analysis) kept from one run to the next
    /// of the same pattern: a study's points solved one after another on a
    /// thread analyse it once. `None`: each run keeps its own, between its
    /// steps only.
    pub kkt: Option<KktCache>,
}

/// A [`KktReuse`] shared by the runs that are given it, one at a time (a
/// run holds it while it solves). A reused analysis gives the iterates a
/// new one would, so sharing changes no result.
#[derive(Clone, Default)]
pub struct KktCache(std::sync::Arc<std::sync::Mutex<KktReuse>>);

impl KktCache {
    /// How many solves of the runs given this cache started from its kept
    /// system instead of a new analysis.
    pub fn hits(&self) -> usize {
        self.0
            .lock()
            .map_or_else(|p| p.into_inner().hits(), |r| r.hits())
    }
}

impl std::fmt::Debug for KktCache {
    /// Only that it is there: the kept system is too large to print.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("KktCache")
    }
}

/// A solution with its raw result, to start another solve of the same
/// problem from (primal and dual).
#[derive(Clone, Debug)]
pub struct Warm {
    /// The solution.
    pub solution: OcpSolution,
    /// Its raw result: the multipliers.
    pub point: WarmPoint,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            settings: Settings {
                max_iter: 3000,
                ..Settings::collocation()
            },
            barrier: BarrierPolicy::default(),
            nodes: None,
            scheme: None,
            params: None,
            params_text: None,
            guess: None,
            interpreted: false,
            solver: NlpSolver::Vdm,
            sensitivities: false,
            values: Vec::new(),
            warm: None,
            max_memory: None,
            kkt: None,
        }
    }
}

/// What a step is about to solve, for an [`Observer`].
#[derive(Clone, Copy, Debug)]
pub struct StepStart<'a> {
    /// The problem's name.
    pub problem: &'a str,
    /// The model's name as the file declares it.
    pub model: &'a str,
    /// Compiled or interpreted.
    pub source: ModelSource,
    /// The spec to solve.
    pub spec: &'a OcpSpec,
    /// Where it starts.
    pub start: Start,
    /// The solver.
    pub solver: NlpSolver,
}

/// Sees a chain as it runs; every method has a default that does nothing.
pub trait Observer {
    /// Step `k` of `total` is about to start.
    fn step_started(&mut self, _k: usize, _total: usize, _step: &StepStart<'_>) {}
    /// Step `k`, started from `first_mu`, failed as `first` says and is
    /// attempted again from `mu`.
    fn retrying(
        &mut self,
        _k: usize,
        _total: usize,
        _first: &OcpSolution,
        _first_mu: f64,
        _mu: f64,
    ) {
    }
    /// The first step starts from a given solution (`Options::guess`, a
    /// problem's guess file): what it covers of the step's variables.
    fn guess_coverage(&mut self, _coverage: &GuessCoverage) {}
    /// Step `k` found something doubtful before solving (also in its record).
    fn warning(&mut self, _k: usize, _total: usize, _message: &str) {}
    /// Step `k` finished.
    fn step_finished(&mut self, _k: usize, _total: usize, _record: &ChainStep) {}
    /// Where the solver writes its log (per `Settings::print_level`).
    fn log(&mut self) -> &mut dyn Write;
}

/// An observer that sees nothing and discards the solver's log.
pub struct Silent(std::io::Sink);

impl Default for Silent {
    fn default() -> Self {
        Silent(std::io::sink())
    }
}

impl Observer for Silent {
    fn log(&mut self) -> &mut dyn Write {
        &mut self.0
    }
}

/// How a chain ended.
#[derive(Clone, Debug)]
pub struct Outcome {
    /// The result: the last step's solution (its last iterate if it did
    /// not converge), with the chain's records; status `interrupted` when
    /// the chain was stopped. `None` only when stopped before any step
    /// finished.
    pub solution: Option<OcpSolution>,
    /// One record per step that ran.
    pub steps: Vec<ChainStep>,
    /// The steps planned.
    pub planned: usize,
    /// The index of the step the stop request ended (or the next one, when
    /// it came between steps), if one did.
    pub stopped: Option<usize>,
    /// Seconds spent on the sensitivities, the last step's KKT part
    /// (`collocation::KktSensitivity::seconds`) included (zero when not
    /// asked for).
    pub sensitivity_seconds: f64,
    /// Wall time of the chain, from the check of its input to the last
    /// step's end, the sensitivities excluded (s).
    pub solve_seconds: f64,
    /// The last step's solution and raw result, to start another solve
    /// from; `None` when no step finished.
    pub warm: Option<Warm>,
}

/// The solution `--guess`-like start of problem `top`: `opts.guess`, else
/// its `guess "file.json"` read relative to `base` (the `.vdm` file's folder).
fn first_guess(
    program: &Program,
    top: usize,
    base: &Path,
    opts: &Options,
) -> Result<Option<OcpSolution>, Error> {
    if let Some(w) = &opts.warm {
        return Ok(Some(w.solution.clone()));
    }
    if let Some(g) = &opts.guess {
        return Ok(Some(g.clone()));
    }
    let pr = &program.problems[top];
    match &pr.guess {
        Guess::File(f) => {
            let path = base.join(f);
            OcpSolution::read_json(&path)
                .map(Some)
                .map_err(|source| Error::Guess {
                    problem: pr.name.clone(),
                    path,
                    source,
                })
        }
        _ => Ok(None),
    }
}

/// Solves problem `top` of `program` through its chain, with models from
/// `registry`; `base` is the folder a problem's guess file is relative to.
pub fn run(
    program: &Program,
    top: usize,
    base: &Path,
    registry: &dyn Registry,
    opts: &Options,
    obs: &mut dyn Observer,
) -> Result<Outcome, Error> {
    if opts.solver == NlpSolver::Ipopt && !cfg!(feature = "ipopt") {
        return Err(Error::NoIpopt);
    }
    let started = Instant::now();
    check_values(program, top, &opts.values)?;
    let mut guess = first_guess(program, top, base, opts)?;
    let from = guess.as_ref().map(|g| g.nodes.saturating_sub(1));
    let mut steps = plan(program, top, from, opts.nodes, opts.scheme);
    if opts.warm.is_some() {
        // From a solution of the same problem on its final grid: that step alone.
        steps.drain(..steps.len() - 1);
    }
    let total = steps.len();
    // Every step's model and spec before the first solve: bad input in a
    // later step is an error before minutes of work, and so is a step too
    // large for the memory (from a neighbour's solution, its own grid has
    // been solved in this process already).
    // The parameter file is read once: every step sees the same values,
    // also when the file is a pipe (`--params <(...)`).
    let param_text: Option<std::sync::Arc<str>> = match (opts.params.as_deref(), &opts.params_text)
    {
        (Some(_), Some(text)) => Some(text.clone()),
        (Some(f), None) => Some(
            crate::params::read_file(f)
                .map_err(|e| Error::Params(e.to_string()))?
                .into(),
        ),
        (None, _) => None,
    };
    let param_file = opts.params.as_deref().zip(param_text.as_deref());
    if let Some(file) = param_file {
        crate::problem::check_file_against_set(program, &program.problems[top], file)
            .map_err(Error::Params)?;
    }
    let prepared: Vec<Prepared> = steps
        .iter()
        .map(|s| prepare(program, s, registry, opts, param_file))
        .collect::<Result<_, _>>()?;
    if let (Some(limit), None) = (opts.max_memory, &opts.warm) {
        check_memory(program, &steps, &prepared, limit)?;
    }
    let stop_set = || {
        opts.settings
            .stop
            .as_ref()
            .is_some_and(|f| f.load(Ordering::SeqCst))
    };
    let mut records: Vec<ChainStep> = Vec::new();
    let mut last: Option<OcpSolution> = None;
    // The previous step's raw result: a step of the same model starts from
    // its multipliers as well (`Transcription::warm_start`).
    let mut last_raw: Option<WarmPoint> = None;
    let given = opts.warm.as_ref().map(|w| &w.point);
    // The KKT system of the last step (or of the last run given the same
    // cache), for a step of the same pattern.
    let mut own = KktReuse::new();
    let mut shared = opts
        .kkt
        .as_ref()
        .map(|c| c.0.lock().unwrap_or_else(|poisoned| poisoned.into_inner()));
    let reuse: &mut KktReuse = match shared.as_deref_mut() {
        Some(kept) => kept,
        None => &mut own,
    };
    let mut stopped = None;
    // The last step's model, spec and parameter values before `set`, for
    // the sensitivities.
    let mut last_step: Option<(Box<dyn Model>, OcpSpec, Vec<f64>)> = None;
    for (k, (step, prepared)) in steps.iter().zip(prepared).enumerate() {
        if stop_set() {
            stopped = Some(k);
            break;
        }
        let pr = &program.problems[step.problem];
        let Prepared {
            model,
            source,
            spec,
            file_params,
        } = prepared;
        let warm = last_raw.as_ref().or(given.filter(|_| k == 0)).filter(|w| {
            w.seeds(
                model.info(),
                spec.scheme,
                spec.intervals,
                spec.mesh.as_deref(),
            )
        });
        let start = match (&guess, warm) {
            (_, Some(_)) => Start::SolutionAndMultipliers,
            (Some(_), None) => Start::Solution,
            (None, _) => Start::DefaultGuess,
        };
        if let (0, Some(g), None) = (k, &guess, &opts.warm) {
            let cov = check_guess(program, step.problem, model.as_ref(), &spec, g)?;
            obs.guess_coverage(&cov);
        }
        obs.step_started(
            k,
            total,
            &StepStart {
                problem: &pr.name,
                model: &program.models[pr.model].name,
                source,
                spec: &spec,
                start,
                solver: opts.solver,
            },
        );
        let final_step = k + 1 == total;
        let mut warnings = dae_warnings(model.as_ref(), &spec)?;
        if final_step {
            warnings.extend(mesh::coarse_mesh_warning(&spec));
            if opts.nodes.is_some() {
                warnings.extend(mesh::spacing_warning(&spec));
            }
        }
        for w in &warnings {
            obs.warning(k, total, w);
        }
        let t0 = Instant::now();
        let first_mu = opts.barrier.first(start, opts.settings.mu_init);
        let base = opts.barrier.settings_for(start, &opts.settings);
        let mut attempt = |mu: f64, obs: &mut dyn Observer| {
            let settings = Settings {
                mu_init: mu,
                ..base.clone()
            };
            solve_step(
                model.as_ref(),
                &spec,
                &settings,
                opts.solver,
                guess.as_ref(),
                warm,
                reuse,
                obs.log(),
                // The KKT matrix's sensitivities at the last step's solution.
                opts.sensitivities && k + 1 == total,
            )
        };
        let to_error = |source| Error::Solve {
            problem: pr.name.clone(),
            source,
        };
        let (mut sol, mut raw) = attempt(first_mu, obs).map_err(to_error)?;
        let mut mu_used = first_mu;
        let mut failed_attempt = None;
        if let (Some(mu), false) = (
            opts.barrier.retry(sol.status, start, first_mu, final_step),
            stop_set(),
        ) {
            obs.retrying(k, total, &sol, first_mu, mu);
            // The chain goes on from the second attempt.
            let (s2, r2) = attempt(mu, obs).map_err(to_error)?;
            failed_attempt = Some((first_mu, sol.status, sol.iterations));
            (sol, raw, mu_used) = (s2, r2, mu);
        }
        if final_step {
            sol.warnings
                .extend(mesh::ringing_warning(model.as_ref(), &sol));
        }
        for w in std::mem::take(&mut sol.warnings) {
            if !warnings.contains(&w) {
                obs.warning(k, total, &w);
                warnings.push(w);
            }
        }
        if sol.status == SolveStatus::EvaluationError {
            let model_src = &program.models[pr.model];
            if let Some(m) =
                crate::evaluation::message(program, model_src, model.as_ref(), &spec, &raw)
            {
                obs.warning(k, total, &m);
                warnings.push(m);
            }
        }
        last_raw = Some(raw);
        let record = ChainStep {
            problem: pr.name.clone(),
            model: model.info().name.to_string(),
            compiled: source == ModelSource::Compiled,
            intervals: spec.intervals,
            scheme: spec.scheme,
            start,
            mu_init: mu_used,
            status: sol.status,
            iterations: sol.iterations,
            seconds: t0.elapsed().as_secs_f64(),
            final_time: sol.final_time,
            objective: sol.objective,
            failed_attempt,
            warnings,
        };
        obs.step_finished(k, total, &record);
        records.push(record);
        if sol.status == SolveStatus::Interrupted {
            // Stopped before its first iteration: the step before, if there
            // is one, says more than this step's starting point.
            if sol.iterations > 0 || last.is_none() {
                last = Some(sol);
            }
            stopped = Some(k);
            break;
        }
        if k + 1 < total && stop_set() {
            last = Some(sol);
            stopped = Some(k + 1);
            break;
        }
        guess = Some(sol.clone());
        last = Some(sol);
        last_step = Some((model, spec, file_params));
    }
    let t_sens = Instant::now();
    let kkt_seconds = last_raw
        .as_ref()
        .and_then(|r| r.kkt_sensitivity())
        .map_or(0.0, |k| k.seconds);
    let solve_seconds = started.elapsed().as_secs_f64() - kkt_seconds;
    if let (true, None, Some(sol), Some((model, spec, file_params)), Some(raw)) = (
        opts.sensitivities,
        stopped,
        last.as_mut(),
        &last_step,
        &last_raw,
    ) {
        sol.sensitivities = crate::sensitivity::sensitivities(
            program,
            top,
            model.as_ref(),
            spec,
            raw.solution(),
            raw.kkt_sensitivity(),
            file_params,
        )?;
    }
    // The last step's KKT part of the sensitivities included.
    let sensitivity_seconds = if opts.sensitivities {
        t_sens.elapsed().as_secs_f64() + kkt_seconds
    } else {
        0.0
    };
    if let Some(sol) = &mut last {
        sol.chain = records.clone();
        if stopped.is_some() {
            // `statistics.solver_status` keeps how that solve itself ended.
            sol.status = SolveStatus::Interrupted;
        }
    }
    let warm = match (&last, last_raw) {
        (Some(solution), Some(point)) if stopped.is_none() => Some(Warm {
            solution: solution.clone(),
            point,
        }),
        _ => None,
    };
    Ok(Outcome {
        solution: last,
        steps: records,
        planned: total,
        stopped,
        solve_seconds,
        sensitivity_seconds,
        warm,
    })
}
