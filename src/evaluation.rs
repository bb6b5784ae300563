//! The message of an `evaluation_error` in the source's terms: where the
//! model could not be evaluated (the runtime's
//! [`EvaluationSite`], found at the solver's last iterate) becomes the
//! `let`, equation or constraint with its file, line and column, the
//! operation that failed with its values, and the point along the horizon.
//! This module reads the checked program, the model and the last iterate;
//! it changes nothing.

use std::collections::HashMap;

use vdm_dsl::check::consteval::{eval_checked, EvalError};
use vdm_dsl::checked::{CExpr, Model, Program, Ref};
use vdm_runtime::collocation::{self, EvaluationSite, OcpSpec, WarmPoint};

/// The most entries of the model point that a message lists.
const SHOWN_VALUES: usize = 12;

/// Where a step that ended `evaluation_error` could not evaluate its model
/// (`model`, compiled or interpreted, of `source` in `program`), at the
/// solver's last iterate `raw`, described by [`describe`]; `None` when no
/// collocation point fails there (a track or boundary row).
pub fn message(
    program: &Program,
    source: &Model,
    model: &dyn vdm_runtime::model::Model,
    spec: &OcpSpec,
    raw: &WarmPoint,
) -> Option<String> {
    let tr = collocation::Transcription::new(model, spec).ok()?;
    let site = tr.evaluation_site(&raw.solution().x)?;
    Some(describe(program, source, &site, spec.spatial.is_some()))
}

/// Describes `site` of `model` (a model of `program`) for a user: the first
/// `let` whose value is not a number there, else the row itself, with its
/// source location. `spatial`: the horizon is the arc length, not time.
pub fn describe(program: &Program, model: &Model, site: &EvaluationSite, spatial: bool) -> String {
    let values: HashMap<&str, f64> = site.values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let params: HashMap<&str, f64> = site.params.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let mut lets: Vec<Option<f64>> = vec![None; model.lets.len()];
    let where_ = format!(
        "at collocation point {} ({} = {:.6} {})",
        site.point,
        if spatial { "s" } else { "t" },
        site.at,
        if spatial { "m" } else { "s" }
    );
    let point = point_values(model, &values);
    let at = |span| program.sources.location(span);
    let found = {
        let mut found = None;
        for (i, l) in model.lets.iter().enumerate() {
            match evaluate(&l.value, model, &values, &params, &lets, site, spatial) {
                Ok(v) => lets[i] = Some(v),
                Err(EvalError::Meaningless(m)) => {
                    found = Some(format!("{}: `let {}`: {m}", at(l.span), l.name));
                    break;
                }
                Err(_) => {}
            }
        }
        found
    };
    let found = found.or_else(|| {
        let row = site.row.as_deref()?;
        let eval = |e: &CExpr| evaluate(e, model, &values, &params, &lets, site, spatial);
        if let Some(eq) = model.equations.iter().find(|e| e.name == row) {
            let m = match (eval(&eq.lhs), eval(&eq.rhs)) {
                (Err(EvalError::Meaningless(m)), _) | (_, Err(EvalError::Meaningless(m))) => m,
                _ => site.what(),
            };
            return Some(format!("{}: equation `{row}`: {m}", at(eq.span)));
        }
        let c = model.constraints.iter().find(|c| c.name == row)?;
        let m = match eval(&c.expr) {
            Err(EvalError::Meaningless(m)) => m,
            _ => site.what(),
        };
        Some(format!("{}: constraint `{row}`: {m}", at(c.span)))
    });
    let what = found.unwrap_or_else(|| site.what());
    format!("the model cannot be evaluated: {what}, {where_}; there (SI) {point}")
}

/// The states, algebraic unknowns and controls of the point, as `name =
/// value` (at most [`SHOWN_VALUES`]).
fn point_values(model: &Model, values: &HashMap<&str, f64>) -> String {
    let names = (model.states.iter())
        .chain(&model.algebraics)
        .chain(&model.controls)
        .map(|v| v.name.as_str());
    let shown: Vec<String> = names
        .filter_map(|n| values.get(n).map(|v| format!("{n} = {v:.6}")))
        .collect();
    let more = shown.len().saturating_sub(SHOWN_VALUES);
    let mut s = shown
        .into_iter()
        .take(SHOWN_VALUES)
        .collect::<Vec<_>>()
        .join(", ");
    if more > 0 {
        s += &format!(" and {more} more");
    }
    s
}

/// Evaluates `e` at the point (SI values by name), reporting the first
/// operation that gives no number.
fn evaluate(
    e: &CExpr,
    model: &Model,
    values: &HashMap<&str, f64>,
    params: &HashMap<&str, f64>,
    lets: &[Option<f64>],
    site: &EvaluationSite,
    spatial: bool,
) -> Result<f64, EvalError> {
    let by_name = |n: &str| values.get(n).copied();
    eval_checked(e, &|r| match r {
        Ref::State(i) => by_name(&model.states.get(i)?.name),
        Ref::Der(i) => by_name(&format!("der({})", model.states.get(i)?.name)),
        Ref::Algebraic(i) => by_name(&model.algebraics.get(i)?.name),
        Ref::Control(i) => by_name(&model.controls.get(i)?.name),
        Ref::Param(i) => params.get(model.params.get(i)?.key.as_str()).copied(),
        Ref::Let(i) => lets.get(i).copied().flatten(),
        Ref::Time => (!spatial).then_some(site.at),
        Ref::Arg(_) | Ref::Local(_) => None,
    })
}
