//! One step of a chain: its model and spec prepared before the first solve,
//! the checks of the plan's input (parameter values, memory, the given
//! guess), and one attempt at the step with the chosen NLP solver.

use std::io::Write;
use std::path::Path;

use vdm_dsl::checked::Program;
use vdm_model::Registry;
use vdm_runtime::collocation::{self, GuessCoverage, OcpSpec, WarmPoint};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::{KktReuse, Settings};
use vdm_runtime::solution::OcpSolution;

use super::{NlpSolver, Options, Step};
use crate::load::{model_for, ModelSource};
use crate::Error;

/// The DAE's rank at the start values of `model` with `spec`'s parameters
/// ([`collocation::dae_rank`]), as warnings.
pub(super) fn dae_warnings(model: &dyn Model, spec: &OcpSpec) -> Result<Vec<String>, Error> {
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
pub(super) struct Prepared {
    pub(super) model: Box<dyn Model>,
    pub(super) source: ModelSource,
    pub(super) spec: OcpSpec,
    pub(super) file_params: Vec<f64>,
}

/// The model and spec of `step`: parameter values from the defaults, the
/// parameter file and `opts.values`, then the problem's `set`.
pub(super) fn prepare(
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
pub(super) fn check_memory(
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
                at: program
                    .sources
                    .location(program.problems[step.problem].span),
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
pub(super) fn check_guess(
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
pub(super) fn check_values(
    program: &Program,
    top: usize,
    values: &[(String, f64)],
) -> Result<(), Error> {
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
pub(super) fn solve_step(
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
    let mut sol = tr.solution(&raw)?;
    sol.warnings = tr
        .dependent_rows()
        .map(|d| d.to_string())
        .into_iter()
        .collect();
    Ok((sol, tr.warm_point(raw)))
}

/// Without the `ipopt` feature there is no IPOPT: [`run`](super::run) refuses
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
