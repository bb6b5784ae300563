//! Sensitivities of a solved problem's optimum to every parameter of its
//! model, from the last step's KKT point and no re-solve: dJ*/dp is the
//! parameter gradient of the Lagrangian. Through the model it is exact
//! (`Model::param_jacobian`, weighted by the multipliers:
//! `Transcription::parameter_gradient`); through the problem's bounds and
//! boundary conditions that are expressions of parameters (e.g. `initial
//! omega11 = 20 m/s / R`) it is the multipliers times the bounds' change,
//! by central differences of those expressions (affine in most problems,
//! where the difference is exact). A parameter that the problem `set`s is
//! not free: its entry says so and is zero.
//!
//! dT*/dp, the derivative of the optimal final time, is the first-order
//! change of the solution (sIPOPT's): one adjoint solve with the KKT
//! matrix at the solution, done by the last step's solve
//! (`collocation::solve_with_sensitivities`, which gives the model's part:
//! `KktSensitivity`), plus here the part through the bounds that move with
//! a parameter (`KktSensitivity::bound_final_time`, with the same central
//! differences of the bounds as dJ*/dp). Where J = T (no regularisation
//! terms) the two agree.
//!
//! Valid where the active set does not change with the parameter; the same
//! KKT matrix says where a 1 % step would change it (through the model):
//! `Sensitivity::active_set_changes`.
//!
//! Only at an optimum: the formulas are the KKT conditions', and at the
//! last iterate of a solve that did not end `solved` or `acceptable` (an
//! iteration limit, an infeasible problem, a failed restoration) they give
//! numbers that are derivatives of nothing (tests/fixtures/cart_reg.vdm
//! after two iterations: dJ/d(amax) = -1.08e-2, against -1.094 at the
//! optimum).
//! There none are computed: [`sensitivities`] returns none, and the
//! result has no `sensitivities` key (`vdm solve` says why).

use vdm_dsl::checked::{Objective, Program, Ref};
use vdm_runtime::collocation::{KktSensitivity, OcpSpec, Transcription};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::Solution;
use vdm_runtime::solution::Sensitivity;

use crate::Error;

/// The parameters (indices into the model's) that the problem's bounds,
/// conditions, fixed controls and `set`s refer to.
fn spec_params(program: &Program, problem: usize) -> Vec<usize> {
    let pr = &program.problems[problem];
    let mut exprs: Vec<&vdm_dsl::checked::CExpr> = Vec::new();
    exprs.extend(pr.set.iter().map(|(_, e)| e));
    exprs.extend(pr.fixed.iter().map(|(_, e)| e));
    for b in pr.initial.iter().chain(&pr.final_).chain(&pr.bounds) {
        exprs.push(&b.lower);
        exprs.push(&b.upper);
    }
    let mut out: Vec<usize> = Vec::new();
    for e in exprs {
        for r in e.refs() {
            if let Ref::Param(i) = r {
                if !out.contains(&i) {
                    out.push(i);
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// `q` per `unit`: `s/kg`, `s/(N*m)`, or `s` for a unit of one.
pub fn per_unit(q: &str, unit: &str) -> String {
    match unit {
        "" | "1" => q.to_string(),
        u if u.contains(['*', '/', ' ']) => format!("{q}/({u})"),
        u => format!("{q}/{u}"),
    }
}

/// The sensitivities of problem `problem` at the raw result `raw` of
/// `spec` on `model`, with parameter values `file_params` (before the
/// problem's `set`); `kkt`: what the KKT matrix at `raw` gave (dT*/dp and
/// the active-set test; `None`: no dT*/dp). None when `raw` is not a
/// solved or acceptable point (see the module's documentation).
pub fn sensitivities(
    program: &Program,
    problem: usize,
    model: &dyn Model,
    spec: &OcpSpec,
    raw: &Solution,
    kkt: Option<&KktSensitivity>,
    file_params: &[f64],
) -> Result<Vec<Sensitivity>, Error> {
    if !raw.status.is_success() {
        return Ok(Vec::new());
    }
    let pr = &program.problems[problem];
    let m = &program.models[pr.model];
    let spec_err = |message: String| Error::Spec {
        problem: pr.name.clone(),
        message,
    };
    let tr = Transcription::for_sensitivities(model, spec).map_err(|source| Error::Solve {
        problem: pr.name.clone(),
        source,
    })?;
    // With respect to the values the model saw (after the problem's `set`);
    // the KKT part computed it already when there is one.
    let model_grad = match kkt {
        Some(k) => k.model_gradient.clone(),
        None => tr.parameter_gradient(raw).map_err(|source| Error::Solve {
            problem: pr.name.clone(),
            source,
        })?,
    };
    let mut grad = model_grad.clone();
    // dT*/dp and the active-set test through the model, per model parameter.
    let model_dt: Option<Vec<f64>> = kkt.map(|k| k.d_final_time.clone());
    let mut dt = model_dt.clone();
    let mut active: Vec<usize> = kkt
        .map(|k| k.active_set_changes.clone())
        .unwrap_or_else(|| vec![0; grad.len()]);
    // A parameter the problem's expressions use: central differences of
    // the values after `set` and of the NLP's bounds.
    for i in spec_params(program, problem) {
        let h = 1e-6 * file_params[i].abs().max(1.0);
        let mut values = Vec::new();
        let mut bounds = Vec::new();
        for sign in [1.0, -1.0] {
            let mut p = file_params.to_vec();
            p[i] += sign * h;
            let v = crate::problem::set_values(program, pr, p).map_err(spec_err)?;
            let s =
                crate::problem::ocp_spec(program, pr, &v, Some(spec.intervals), Some(spec.scheme))
                    .map_err(spec_err)?;
            let b = Transcription::nlp_bounds_of(model, &s).map_err(|source| Error::Solve {
                problem: pr.name.clone(),
                source,
            })?;
            bounds.push(b);
            values.push(v);
        }
        let d = |a: &[f64], b: &[f64]| -> Vec<f64> {
            a.iter()
                .zip(b)
                .map(|(x, y)| {
                    let v = (x - y) / (2.0 * h);
                    if v.is_finite() {
                        v
                    } else {
                        0.0
                    }
                })
                .collect()
        };
        let dv = d(&values[0], &values[1]);
        let (p, q) = (&bounds[0], &bounds[1]);
        let (dxl, dxu) = (d(&p.x_lower, &q.x_lower), d(&p.x_upper, &q.x_upper));
        let (dgl, dgu) = (d(&p.g_lower, &q.g_lower), d(&p.g_upper, &q.g_upper));
        if let (Some(dt), Some(model_dt), Some(k)) = (dt.as_mut(), &model_dt, kkt) {
            dt[i] = model_dt.iter().zip(&dv).map(|(g, dv)| g * dv).sum::<f64>()
                + k.bound_final_time((&dxl, &dxu), (&dgl, &dgu));
            active[i] = (0..dv.len())
                .filter(|&j| dv[j] != 0.0)
                .map(|j| k.active_set_changes[j])
                .max()
                .unwrap_or(0);
        }
        grad[i] = model_grad
            .iter()
            .zip(&dv)
            .map(|(g, dv)| g * dv)
            .sum::<f64>()
            + tr.bound_gradient(raw, (&dxl, &dxu), (&dgl, &dgu));
    }
    let set: Vec<usize> = pr.set.iter().map(|(i, _)| *i).collect();
    // The objective's unit: seconds when it has the final time (the other
    // terms' weights carry the units that make the sum one quantity).
    let j_unit = if pr
        .objective
        .iter()
        .any(|o| matches!(o, Objective::FinalTime(_)))
    {
        "s"
    } else {
        "J"
    };
    Ok(m.params
        .iter()
        .enumerate()
        .map(|(i, q)| {
            let set_by_problem = set.contains(&i);
            let optimized = pr.optimize.iter().any(|b| b.name == q.name);
            let d = if set_by_problem { 0.0 } else { grad[i] };
            let unit = q.unit_text.clone();
            let d_unit = per_unit(j_unit, &unit);
            let free = !set_by_problem && !optimized;
            let d_t = dt.as_ref().map(|dt| if free { dt[i] } else { 0.0 });
            Sensitivity {
                key: q.key.clone(),
                unit,
                d_unit,
                value: file_params[i],
                d_objective: d,
                per_percent: 0.01 * file_params[i] * d,
                set_by_problem,
                optimized,
                d_final_time: d_t,
                final_time_per_percent: d_t.map(|d| 0.01 * file_params[i] * d),
                active_set_changes: if free { active[i] } else { 0 },
            }
        })
        .collect())
}
