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
use vdm_runtime::collocation::{self, GuessCoverage, OcpSpec, Scheme, WarmPoint};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::{KktReuse, Settings};
use vdm_runtime::solution::{ChainStep, OcpSolution, SolveStatus, Start};

use crate::load::{model_for, ModelSource};
use crate::Error;

/// Refinement per step of a final grid finer than the problem's own.
/// corner90_lsd from its 200 intervals to 3200: the last step took 25
/// iterations with 144 GMRES products in one step of 16x, 18 with 54 through
/// 800 (factor 4), 26 with 118 through 400, 800, 1600 (factor 2); the whole
/// solve 6.5 s against 4.7 s with factor 4.
pub const REFINE_FACTOR: usize = 4;

/// One solve of the chain: a problem (index into the program) on a grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Step {
    /// The problem.
    pub problem: usize,
    /// Intervals of its grid.
    pub intervals: usize,
    /// The scheme, where it overrides the problem's.
    pub scheme: Option<Scheme>,
}

/// The steps that `guess from` and `intervals ... after` ask for, the
/// requested problem `top` last, on `nodes` intervals (its own where
/// `None`) and `scheme` (its own where `None`). With `from_solution` (the
/// caller starts from a solution of its own, on that many intervals),
/// `top`'s `guess from` is not solved, nor its steps on grids no finer than
/// the solution's: the solution is a start at least as good as theirs.
pub fn plan(
    p: &Program,
    top: usize,
    from_solution: Option<usize>,
    nodes: Option<usize>,
    scheme: Option<Scheme>,
) -> Vec<Step> {
    let mut out = Vec::new();
    plan_into(p, top, from_solution.is_some(), nodes, true, &mut out, 0);
    if let Some(n) = from_solution {
        let last = out.len() - 1;
        let mut k = 0;
        out.retain(|s| {
            k += 1;
            k - 1 == last || s.problem != top || s.intervals > n
        });
    }
    if let Some(last) = out.last_mut() {
        last.scheme = scheme;
    }
    out
}

fn plan_into(
    p: &Program,
    problem: usize,
    from_solution: bool,
    nodes: Option<usize>,
    top: bool,
    out: &mut Vec<Step>,
    depth: usize,
) {
    let pr = &p.problems[problem];
    // The checker refuses cycles of `guess from`; the depth bound is a
    // second guard.
    if let (Guess::From(q), false, true) = (&pr.guess, from_solution && top, depth < 16) {
        if let Some(qi) = p.problems.iter().position(|x| &x.name == q) {
            plan_into(p, qi, false, None, false, out, depth + 1);
        }
    }
    let last = if top {
        nodes.unwrap_or(pr.intervals)
    } else {
        pr.intervals
    };
    // A finer grid than the file's is solved on the file's grid first, then
    // on grids REFINE_FACTOR times finer.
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
                scheme: None,
            });
        }
    }
    out.push(Step {
        problem,
        intervals: last,
        scheme: None,
    });
}

/// The initial barrier parameter of each step, by where it starts, and the
/// retry of a failed step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierPolicy {
    /// The user's value for every step, replacing the rest (no retry).
    pub fixed: Option<f64>,
    /// From the problem's own guess: `Settings::mu_init` (IPOPT's 0.1).
    pub from_guess: Option<f64>,
    /// From a solution of another model (a chain step or a file): the guess
    /// is near a solution, and a large mu would first push it away from its
    /// active bounds. The stated steps of corner90_lsd and corner90_open from
    /// the same relaxed solutions at N = 200 ... 1200 (22 solves) took 1227
    /// iterations with 1e-4, 869 with 1e-5, 712 with 3e-6; but with 3e-6
    /// corner90_open from the kinematic solution hit the iteration limit
    /// (1e-4: 87, 1e-5: 48).
    pub from_solution: f64,
    /// From the previous step's solution and its multipliers (the same
    /// model: a homotopy step on the same grid, or a refinement): near a
    /// solution in primal and dual. The corner90_kinematic refinements from
    /// the default guess on 31 grids took 690 / 627 / 499 / 466 / 445
    /// iterations with 1e-4 / 1e-5 / 1e-6 / 1e-7 / 1e-8; the corner90_lsd and
    /// corner90_open chains at N = 200 ... 1600 1,779 / 1,522 / 1,362 / 1,365
    /// / 1,659.
    pub from_multipliers: f64,
    /// A step from a previous solution that failed is solved once more from
    /// this (when it differs from the first attempt's): a larger barrier
    /// parameter first moves the guess away from its active bounds, a
    /// slower but surer start. With the linear algebra's rounding perturbed
    /// (GMRES stopped at 0.01 or 1 times its tolerance), corner90_lsd's
    /// cross-model step failed from 2 of 13 initial values while 1e-4 solved
    /// it in 41-61 iterations in each variant.
    pub retry: Option<f64>,
}

impl Default for BarrierPolicy {
    fn default() -> Self {
        BarrierPolicy {
            fixed: None,
            from_guess: None,
            from_solution: 1e-5,
            from_multipliers: 1e-7,
            retry: Some(1e-4),
        }
    }
}

impl BarrierPolicy {
    /// The first attempt's initial barrier parameter from `start`
    /// (`default` is the settings' `mu_init`).
    pub fn first(&self, start: Start, default: f64) -> f64 {
        self.fixed.unwrap_or(match start {
            Start::DefaultGuess => self.from_guess.unwrap_or(default),
            Start::Solution => self.from_solution,
            Start::SolutionAndMultipliers => self.from_multipliers,
        })
    }

    /// The barrier parameter of a second attempt at a step that started
    /// from `start` with `first` and ended with `status`: only from a
    /// previous solution, without a fixed value, with a value that changes
    /// something, and after a failure that a different start can change
    /// (not solved or acceptable, the wall-time limit, a step too small to make
    /// progress, which ends next to a solution, nor an interruption).
    pub fn retry(&self, status: SolveStatus, start: Start, first: f64) -> Option<f64> {
        let failed = !matches!(
            status,
            SolveStatus::Solved
                | SolveStatus::Acceptable
                | SolveStatus::MaxTime
                | SolveStatus::StepTooSmall
                | SolveStatus::Interrupted
        );
        let mu = self.retry?;
        (failed && start != Start::DefaultGuess && self.fixed.is_none() && mu != first)
            .then_some(mu)
    }
}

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
    /// ([`collocation::memory_estimate`]) is above this many bytes, before
    /// it allocates; `None`: no limit.
    pub max_memory: Option<u64>,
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
    // The KKT system of the last step, for a step of the same pattern.
    let mut reuse = KktReuse::new();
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
        let warm = last_raw
            .as_ref()
            .or(given.filter(|_| k == 0))
            .filter(|w| w.seeds(model.info(), spec.scheme, spec.intervals));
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
        let mut warnings = dae_warnings(model.as_ref(), &spec)?;
        for w in &warnings {
            obs.warning(k, total, w);
        }
        let t0 = Instant::now();
        let first_mu = opts.barrier.first(start, opts.settings.mu_init);
        let mut attempt = |mu: f64, obs: &mut dyn Observer| {
            let settings = Settings {
                mu_init: mu,
                ..opts.settings.clone()
            };
            solve_step(
                model.as_ref(),
                &spec,
                &settings,
                opts.solver,
                guess.as_ref(),
                warm,
                &mut reuse,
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
        if let (Some(mu), false) = (opts.barrier.retry(sol.status, start, first_mu), stop_set()) {
            obs.retrying(k, total, &sol, first_mu, mu);
            // The chain goes on from the second attempt.
            let (s2, r2) = attempt(mu, obs).map_err(to_error)?;
            failed_attempt = Some((first_mu, sol.status, sol.iterations));
            (sol, raw, mu_used) = (s2, r2, mu);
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

/// The DAE's rank at the start values of `model` with `spec`'s parameters
/// ([`collocation::dae_rank`]), as warnings.
fn dae_warnings(model: &dyn Model, spec: &OcpSpec) -> Result<Vec<String>, Error> {
    let info = model.info();
    let mut p = info.default_params();
    for (k, &v) in &spec.parameters {
        if let Some(i) = info.param_index(k) {
            p[i] = v;
        }
    }
    let found = collocation::dae_rank(model, &p).map_err(|source| Error::Solve {
        problem: spec.name.clone(),
        source,
    })?;
    Ok(found
        .map(|d| format!("model `{}`: {d}", info.name))
        .into_iter()
        .collect())
}

/// A step ready to solve: its model, spec and parameter values before `set`.
struct Prepared {
    model: Box<dyn Model>,
    source: ModelSource,
    spec: OcpSpec,
    file_params: Vec<f64>,
}

/// The model and spec of `step`: parameter values from the defaults, the
/// parameter file and `opts.values`, then the problem's `set`.
fn prepare(
    program: &Program,
    step: &Step,
    registry: &dyn Registry,
    opts: &Options,
    param_file: Option<(&Path, &str)>,
) -> Result<Prepared, Error> {
    let pr = &program.problems[step.problem];
    let mut file_params =
        crate::problem::file_values_of_text(program, pr, param_file).map_err(Error::Params)?;
    let m = &program.models[pr.model];
    for (key, v) in &opts.values {
        if let Some(i) = m.params.iter().position(|p| &p.key == key) {
            file_params[i] = *v;
        }
    }
    let params =
        crate::problem::set_values(program, pr, file_params.clone()).map_err(Error::Params)?;
    let spec = crate::problem::ocp_spec(program, pr, &params, Some(step.intervals), step.scheme)
        .map_err(|message| Error::Spec {
            problem: pr.name.clone(),
            message,
        })?;
    let (model, source) = model_for(program, step.problem, registry, opts.interpreted)?;
    Ok(Prepared {
        model,
        source,
        spec,
        file_params,
    })
}

/// Refuses the plan before its first step when one of its steps would need
/// more than `limit` bytes ([`collocation::memory_estimate`]).
fn check_memory(
    program: &Program,
    steps: &[Step],
    prepared: &[Prepared],
    limit: u64,
) -> Result<(), Error> {
    for (step, p) in steps.iter().zip(prepared) {
        let name = &program.problems[step.problem].name;
        let estimate =
            collocation::memory_estimate(p.model.as_ref(), &p.spec).map_err(|source| {
                Error::Solve {
                    problem: name.clone(),
                    source,
                }
            })?;
        if estimate > limit {
            return Err(Error::TooLarge {
                problem: name.clone(),
                intervals: p.spec.intervals,
                estimate,
                limit,
            });
        }
    }
    Ok(())
}

/// What the given solution `g` covers of the first step; refused when
/// nothing of it can be used. A solution of another model is allowed (a
/// kinematic solution seeds a four-wheel problem by their common
/// variables); the coverage says which variables it gives.
fn check_guess(
    program: &Program,
    problem: usize,
    model: &dyn Model,
    spec: &OcpSpec,
    g: &OcpSolution,
) -> Result<GuessCoverage, Error> {
    let pr = &program.problems[problem];
    let bad = |message: String| Error::BadGuess {
        problem: pr.name.clone(),
        message,
    };
    let cov = collocation::guess_coverage(model.info(), spec, g);
    if let Some(why) = &cov.no_axis {
        return Err(bad(format!("{why}: none of its values can be placed")));
    }
    if cov.used.is_empty() {
        let mut why = Vec::new();
        if g.model != cov.model {
            why.push(format!(
                "it is a solution of model `{}`, the problem's is `{}`",
                g.model, cov.model
            ));
        }
        if !cov.missing.is_empty() {
            why.push(format!("it lacks {}", cov.missing.join(", ")));
        }
        for (n, w) in &cov.unusable {
            why.push(format!("`{n}`: {w}"));
        }
        return Err(bad(format!(
            "none of the problem's variables can be taken from it ({})",
            why.join("; ")
        )));
    }
    Ok(cov)
}

/// Every key of `values` is a parameter of problem `top`'s model, with a
/// finite value.
fn check_values(program: &Program, top: usize, values: &[(String, f64)]) -> Result<(), Error> {
    let pr = &program.problems[top];
    let m = &program.models[pr.model];
    for (key, v) in values {
        if !m.params.iter().any(|p| &p.key == key) {
            return Err(Error::Params(format!(
                "`{key}` is not a parameter of model `{}` (problem `{}`)",
                m.name, pr.name
            )));
        }
        if !v.is_finite() {
            return Err(Error::Params(format!("`{key}`: {v} is not a finite value")));
        }
    }
    Ok(())
}

/// One attempt at a step with the chosen NLP solver.
#[allow(clippy::too_many_arguments)]
fn solve_step(
    model: &dyn Model,
    spec: &OcpSpec,
    settings: &Settings,
    solver: NlpSolver,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    reuse: &mut KktReuse,
    log: &mut dyn Write,
    sensitivities: bool,
) -> Result<(OcpSolution, WarmPoint), collocation::OcpError> {
    match solver {
        NlpSolver::Vdm if sensitivities => {
            collocation::solve_with_sensitivities(model, spec, settings, guess, warm, reuse, log)
        }
        NlpSolver::Vdm => {
            collocation::solve_from_reusing(model, spec, settings, guess, warm, reuse, log)
        }
        NlpSolver::Ipopt => solve_ipopt(model, spec, settings, guess, warm, log),
    }
}

/// One attempt with IPOPT: the same transcription, start and result as
/// `collocation::solve_from`, only the NLP solver differs.
#[cfg(feature = "ipopt")]
fn solve_ipopt(
    model: &dyn Model,
    spec: &OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    log: &mut dyn Write,
) -> Result<(OcpSolution, WarmPoint), collocation::OcpError> {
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

/// Without the `ipopt` feature there is no IPOPT: [`run`] refuses
/// [`NlpSolver::Ipopt`] before any step, and this says why if reached.
#[cfg(not(feature = "ipopt"))]
fn solve_ipopt(
    _model: &dyn Model,
    _spec: &OcpSpec,
    _settings: &Settings,
    _guess: Option<&OcpSolution>,
    _warm: Option<&WarmPoint>,
    _log: &mut dyn Write,
) -> Result<(OcpSolution, WarmPoint), collocation::OcpError> {
    Err(collocation::OcpError::Invalid(Error::NoIpopt.to_string()))
}

#[cfg(test)]
mod tests {
    use super::{plan, BarrierPolicy, SolveStatus as S, Start};

    #[test]
    fn a_solution_as_fine_as_a_refinement_step_replaces_it() {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/laps.vdm");
        let loaded = crate::load::check(&[file]).unwrap();
        let p = &loaded.program;
        let top = p
            .problems
            .iter()
            .position(|q| q.name == "catalunya_lsd")
            .unwrap();
        let steps = |from: Option<usize>| -> Vec<(String, usize)> {
            plan(p, top, from, None, None)
                .iter()
                .map(|s| (p.problems[s.problem].name.clone(), s.intervals))
                .collect()
        };
        let step = |name: &str, n: usize| (name.to_string(), n);
        // From nothing: the relaxed problem's chain, then 465 and 930.
        let all = steps(None);
        assert_eq!(all.len(), 5, "{all:?}");
        assert_eq!(
            all[3..],
            [step("catalunya_lsd", 465), step("catalunya_lsd", 930)]
        );
        // From a solution: no `guess from`; the 465 step only when the
        // solution is coarser.
        assert_eq!(
            steps(Some(233)),
            [step("catalunya_lsd", 465), step("catalunya_lsd", 930)]
        );
        assert_eq!(steps(Some(465)), [step("catalunya_lsd", 930)]);
        assert_eq!(steps(Some(2000)), [step("catalunya_lsd", 930)]);
    }

    #[test]
    fn only_failed_steps_from_a_solution_without_a_fixed_barrier_are_tried_again() {
        let p = BarrierPolicy::default();
        let retry = p.retry.unwrap();
        for status in [
            S::MaxIterations,
            S::Stalled,
            S::RestorationFailed,
            S::Infeasible,
            S::Diverging,
            S::NumericalError,
            S::EvaluationError,
            S::Unbounded,
        ] {
            for start in [Start::Solution, Start::SolutionAndMultipliers] {
                assert_eq!(p.retry(status, start, 1e-5), Some(retry), "{status}");
                // A first attempt that already used the retry's value: no repeat.
                assert_eq!(p.retry(status, start, retry), None, "{status}");
            }
            // From the default guess, or with the user's mu_init: never.
            assert_eq!(p.retry(status, Start::DefaultGuess, 1e-5), None);
            let fixed = BarrierPolicy {
                fixed: Some(1e-5),
                ..p
            };
            assert_eq!(fixed.retry(status, Start::Solution, 1e-5), None);
            let none = BarrierPolicy { retry: None, ..p };
            assert_eq!(none.retry(status, Start::Solution, 1e-5), None);
        }
        for status in [S::Solved, S::MaxTime, S::StepTooSmall, S::Interrupted] {
            assert_eq!(p.retry(status, Start::Solution, 1e-5), None, "{status}");
        }
    }

    #[test]
    fn the_first_barrier_parameter_follows_the_start() {
        let p = BarrierPolicy::default();
        assert_eq!(p.first(Start::DefaultGuess, 0.1), 0.1);
        assert_eq!(p.first(Start::Solution, 0.1), 1e-5);
        assert_eq!(p.first(Start::SolutionAndMultipliers, 0.1), 1e-7);
        let fixed = BarrierPolicy {
            fixed: Some(3e-3),
            ..p
        };
        assert_eq!(fixed.first(Start::SolutionAndMultipliers, 0.1), 3e-3);
    }
}
