//! From an NLP iterate back to an [`OcpSolution`]: states at the mesh nodes,
//! point quantities (derivatives, algebraics) interpolated onto the
//! nodes (and kept at the points as well, for warm starts), outputs
//! evaluated at the nodes from those values, control values,
//! track variables, multipliers of the model rows, and the solver's status
//! and statistics. Also the solve entry points.

use std::io::Write;

use crate::nlp::{self, Settings, Status};
use crate::solution::{Column, OcpSolution, SolveStatus, Statistics};

use super::error::OcpError;
use super::spec::ControlInterpolation;
use super::transcribe::Transcription;
use super::warm::WarmPoint;

/// The snake-case name of a solver status (`solved`, `max_iterations`, ...).
pub fn status_name(s: Status) -> String {
    let debug = format!("{s:?}");
    let mut out = String::with_capacity(debug.len() + 4);
    for (i, ch) in debug.chars().enumerate() {
        if ch.is_ascii_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.push(ch.to_ascii_lowercase());
        } else {
            out.push(ch);
        }
    }
    out
}

/// Linear interpolation of point values at `t`, extrapolated linearly beyond the ends.
pub(super) fn to_node(tp: &[f64], vals: &[f64], t: f64) -> f64 {
    let n = tp.len();
    if n == 0 {
        return f64::NAN;
    }
    if n == 1 {
        return vals[0];
    }
    let j = tp.partition_point(|&s| s <= t).clamp(1, n - 1);
    let (t0, t1) = (tp[j - 1], tp[j]);
    if t1 <= t0 {
        return vals[j - 1];
    }
    vals[j - 1] + (vals[j] - vals[j - 1]) * (t - t0) / (t1 - t0)
}

impl Transcription<'_> {
    /// The solution at the NLP point of `sol` (whatever its status).
    pub fn solution(&self, sol: &nlp::Solution) -> Result<OcpSolution, OcpError> {
        let mut out = self.trajectories_at(&sol.x)?;
        let lay = &self.layout;
        let info = self.model.info();
        if sol.lambda.len() == self.g_lower.len() {
            for r in 0..lay.n_mc {
                let row = &info.rows[r];
                let values = (0..lay.n_pt)
                    .map(|p| sol.lambda[lay.point_row(p) + r])
                    .collect();
                out.multipliers.push(Column {
                    name: row.name.to_string(),
                    unit: String::new(),
                    values,
                });
            }
        }
        out.status = SolveStatus::from_nlp(sol.status);
        out.objective = sol.objective;
        out.iterations = sol.iterations;
        out.solve_seconds = sol.timings.total.as_secs_f64();
        out.statistics = Statistics {
            solver_status: status_name(sol.status),
            constraint_violation: sol.constraint_violation,
            dual_infeasibility: sol.dual_infeasibility,
            complementarity: sol.complementarity,
            optimality_error: sol.optimality_error,
            objective_evaluations: sol.objective_evaluations,
            constraint_evaluations: sol.constraint_evaluations,
            function_seconds: sol.timings.function_evaluations.as_secs_f64(),
            analysis_seconds: sol.timings.analysis.as_secs_f64(),
            factorization_seconds: sol.timings.factorization.as_secs_f64(),
            kkt_solve_seconds: sol.timings.solves.as_secs_f64(),
            kkt_assembly_seconds: sol.timings.kkt_assembly.as_secs_f64(),
            other_seconds: sol.timings.other.as_secs_f64(),
            factorizations: sol.timings.factorizations,
            kkt_solves: sol.timings.kkt_solves,
            refinement_products: sol.timings.refinement_products,
            ..out.statistics
        };
        Ok(out)
    }

    /// The trajectories of any NLP point `x` (e.g. a guess, to inspect or plot it):
    /// status `"not_solved"`, objective NaN, no multipliers.
    pub fn trajectories_at(&self, x: &[f64]) -> Result<OcpSolution, OcpError> {
        let info = self.model.info();
        let lay = &self.layout;
        if x.len() != lay.n {
            return Err(OcpError::Invalid(format!(
                "NLP point of length {}, expected {}",
                x.len(),
                lay.n
            )));
        }
        let t = self.final_time_at(x);
        let tn: Vec<f64> = self
            .grid
            .mesh_sn
            .iter()
            .map(|&sn| t * self.grid.sn_tau[sn])
            .collect();
        let tp: Vec<f64> = self.grid.pt_tau.iter().map(|s| s * t).collect();
        // The independent variable's column: time, or the arc length.
        let (grid_name, grid_unit, s0) = match &self.spec.spatial {
            Some(sp) => ("s", "m", sp.s0),
            None => ("time", "s", 0.0),
        };
        let shift = |v: &[f64]| -> Vec<f64> { v.iter().map(|a| a + s0).collect() };
        let n_out = info.n_out();
        let mut pv = vec![0.0; lay.n_pt * lay.n_v];
        let mut po = vec![0.0; lay.n_pt * n_out];
        for p in 0..lay.n_pt {
            self.point_v(p, x, &mut pv[p * lay.n_v..(p + 1) * lay.n_v]);
            self.model.outputs(
                &pv[p * lay.n_v..(p + 1) * lay.n_v],
                &self.params,
                &mut po[p * n_out..(p + 1) * n_out],
            )?;
        }
        let at_points = |src: &[f64], stride: usize, i: usize| -> Vec<f64> {
            (0..lay.n_pt).map(|p| src[p * stride + i]).collect()
        };
        let interp = |src: &[f64], stride: usize, i: usize| -> Vec<f64> {
            let vals = at_points(src, stride, i);
            tn.iter().map(|&tk| to_node(&tp, &vals, tk)).collect()
        };
        let mut cols = vec![Column {
            name: grid_name.into(),
            unit: grid_unit.into(),
            values: shift(&tn),
        }];
        let u0 = 2 * lay.n_x + lay.n_z;
        for (i, var) in info.vars.iter().enumerate() {
            let values = if (lay.n_x..2 * lay.n_x).contains(&i) {
                self.grid
                    .mesh_sn
                    .iter()
                    .map(|&sn| x[lay.x(sn, i - lay.n_x)])
                    .collect()
            } else if i >= u0 {
                let j = i - u0;
                match lay.free_u[j] {
                    Some(f) => (0..=lay.intervals)
                        .map(|k| match self.spec.controls {
                            ControlInterpolation::PiecewiseConstant => {
                                x[lay.u(k.min(lay.intervals - 1), f)]
                            }
                            ControlInterpolation::PiecewiseLinear => x[lay.u(k, f)],
                        })
                        .collect(),
                    None => tn
                        .iter()
                        .map(|&tk| self.held_at(var.name.as_ref(), tk).unwrap_or(f64::NAN))
                        .collect(),
                }
            } else {
                interp(&pv, lay.n_v, i)
            };
            cols.push(Column {
                name: var.name.to_string(),
                unit: var.unit.to_string(),
                values,
            });
        }
        // Outputs at the nodes are evaluated there, from the node's values
        // (its states exact, the rest as carried above), so that they agree
        // with the states of their row: the pose of a spatial result with
        // its offset, an output of states at an end the scheme has no point
        // at. Where the model gives no number there, they are carried from
        // the points like the rest.
        let node_outputs = (n_out > 0)
            .then(|| {
                let mut v = vec![0.0; lay.n_v];
                let mut o = vec![0.0; n_out];
                let mut all = vec![0.0; tn.len() * n_out];
                for k in 0..tn.len() {
                    for (i, vi) in v.iter_mut().enumerate() {
                        *vi = cols[1 + i].values[k];
                    }
                    self.model.outputs(&v, &self.params, &mut o).ok()?;
                    if o.iter().any(|x| !x.is_finite()) {
                        return None;
                    }
                    all[k * n_out..(k + 1) * n_out].copy_from_slice(&o);
                }
                Some(all)
            })
            .flatten();
        for (o, out) in info.outputs.iter().enumerate() {
            let values = match &node_outputs {
                Some(all) => (0..tn.len()).map(|k| all[k * n_out + o]).collect(),
                None => interp(&po, n_out, o),
            };
            cols.push(Column {
                name: out.name.to_string(),
                unit: out.unit.to_string(),
                values,
            });
        }
        if lay.tr_off.is_some() {
            for (name, w) in [("s", false), ("w", true)] {
                let values = self
                    .grid
                    .mesh_sn
                    .iter()
                    .filter_map(|&sn| if w { lay.w(sn) } else { lay.s(sn) })
                    .map(|g| x[g])
                    .collect();
                cols.push(Column {
                    name: name.into(),
                    unit: "m".into(),
                    values,
                });
            }
        }
        let mut points = vec![Column {
            name: grid_name.into(),
            unit: grid_unit.into(),
            values: shift(&tp),
        }];
        for (i, var) in info.vars.iter().enumerate() {
            if !(lay.n_x..2 * lay.n_x).contains(&i) {
                points.push(Column {
                    name: var.name.to_string(),
                    unit: var.unit.to_string(),
                    values: at_points(&pv, lay.n_v, i),
                });
            }
        }
        for (o, out) in info.outputs.iter().enumerate() {
            points.push(Column {
                name: out.name.to_string(),
                unit: out.unit.to_string(),
                values: at_points(&po, n_out, o),
            });
        }
        let statistics = Statistics {
            intervals: lay.intervals,
            controls: self.spec.controls,
            variables: lay.n,
            constraints: self.g_lower.len(),
            jacobian_nonzeros: self.jac_pattern.len(),
            hessian_nonzeros: self.hess_pattern.len(),
            ..Statistics::default()
        };
        let final_time = match &self.spec.spatial {
            Some(sp) => {
                let time = cols.iter().find(|c| c.name == sp.time);
                time.and_then(|c| Some(c.values.last()? - c.values.first()?))
                    .unwrap_or(f64::NAN)
            }
            None => t,
        };
        Ok(OcpSolution {
            problem: self.spec.name.clone(),
            model: info.name.to_string(),
            status: SolveStatus::NotSolved,
            final_time,
            objective: f64::NAN,
            iterations: 0,
            solve_seconds: 0.0,
            nodes: lay.intervals + 1,
            scheme: self.spec.scheme,
            trajectories: cols,
            multipliers: vec![Column {
                name: grid_name.into(),
                unit: grid_unit.into(),
                values: shift(&tp),
            }],
            points,
            statistics,
            track: match (&self.spec.spatial, &self.spec.track) {
                (Some(sp), _) => Some(sp.track.clone()),
                (None, Some(ts)) => Some(ts.track.clone()),
                (None, None) => None,
            },
            chain: Vec::new(),
            sensitivities: Vec::new(),
            warnings: Vec::new(),
        })
    }

    /// Solves from the current initial point; returns the solution and the
    /// solver's raw result (for warm starts).
    pub fn solve(
        &mut self,
        settings: &Settings,
        log: &mut dyn Write,
    ) -> Result<(OcpSolution, nlp::Solution), OcpError> {
        let raw = nlp::solve_with(self, settings, None, log)?;
        let sol = self.solution(&raw)?;
        Ok((sol, raw))
    }
}

/// Transcribes `spec` on `model`, starts from `guess` (a previous solution) or
/// the default guess, solves, and returns the solution (of the last iterate
/// when the solve failed; the status says how it ended).
pub fn solve(
    model: &dyn crate::model::Model,
    spec: &super::spec::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    log: &mut dyn Write,
) -> Result<OcpSolution, OcpError> {
    Ok(solve_from(model, spec, settings, guess, None, log)?.0)
}

/// As [`solve`], and with `warm` (a previous step's result) started from it
/// as [`Transcription::warm_start`] allows: exactly on the same
/// transcription, its multipliers on the interpolated guess for the same
/// model on another midpoint grid, else from `guess` alone. Returns the
/// solver's raw result as well, kept for the next step.
pub fn solve_from(
    model: &dyn crate::model::Model,
    spec: &super::spec::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    log: &mut dyn Write,
) -> Result<(OcpSolution, WarmPoint), OcpError> {
    solve_step(model, spec, settings, guess, warm, None, log, false)
}

/// As [`solve_from`], with the KKT system `reuse` kept from the previous
/// step when its pattern is this step's (a homotopy step on the same grid:
/// [`nlp::solve_reusing`]); keeps this step's system in `reuse`.
pub fn solve_from_reusing(
    model: &dyn crate::model::Model,
    spec: &super::spec::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    reuse: &mut nlp::KktReuse,
    log: &mut dyn Write,
) -> Result<(OcpSolution, WarmPoint), OcpError> {
    solve_step(model, spec, settings, guess, warm, Some(reuse), log, false)
}

/// As [`solve_from_reusing`], and then the sensitivities that need the KKT
/// matrix at the solution ([`Transcription::kkt_sensitivity`]), kept in the
/// returned [`WarmPoint`] (`kkt_sensitivity`); the iterates are the same.
pub fn solve_with_sensitivities(
    model: &dyn crate::model::Model,
    spec: &super::spec::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    reuse: &mut nlp::KktReuse,
    log: &mut dyn Write,
) -> Result<(OcpSolution, WarmPoint), OcpError> {
    solve_step(model, spec, settings, guess, warm, Some(reuse), log, true)
}

/// One step: transcribe, seed, solve (reusing the KKT system if asked),
/// extract; with `sensitivities`, the KKT matrix's sensitivities of a
/// successful solve.
#[allow(clippy::too_many_arguments)]
fn solve_step(
    model: &dyn crate::model::Model,
    spec: &super::spec::OcpSpec,
    settings: &Settings,
    guess: Option<&OcpSolution>,
    warm: Option<&WarmPoint>,
    reuse: Option<&mut nlp::KktReuse>,
    log: &mut dyn Write,
    sensitivities: bool,
) -> Result<(OcpSolution, WarmPoint), OcpError> {
    let mut tr = Transcription::new(model, spec)?;
    if let Some(g) = guess {
        let x = tr.guess_from(g);
        tr.set_initial_point(x)?;
    }
    let warm = warm.and_then(|w| tr.warm_start(w));
    let (raw, sensitivity) = match reuse {
        Some(r) if sensitivities && tr.final_time_functional().is_some() => {
            let (raw, kkt) = nlp::solve_with_kkt(&mut tr, settings, warm.as_ref(), log, r)?;
            let sensitivity = match kkt {
                Some(Ok(mut kkt)) => {
                    let s = tr.kkt_sensitivity_at(&raw, &mut kkt);
                    kkt.give_back(r);
                    s?
                }
                Some(Err(e)) => return Err(super::sensitivity::kkt_error(e)),
                None => None,
            };
            (raw, sensitivity)
        }
        Some(r) => (
            nlp::solve_reusing(&mut tr, settings, warm.as_ref(), log, r)?,
            None,
        ),
        None => {
            let raw = nlp::solve_with(&mut tr, settings, warm.as_ref(), log)?;
            let sensitivity = if sensitivities && raw.status.is_success() {
                tr.kkt_sensitivity(&raw, settings, None)?
            } else {
                None
            };
            (raw, sensitivity)
        }
    };
    if !raw.status.is_success() && settings.print_level != nlp::PrintLevel::None {
        report_violations(&mut tr, &raw, settings, log);
    }
    let mut sol = tr.solution(&raw)?;
    sol.warnings = tr
        .dependent_rows()
        .map(|d| d.to_string())
        .into_iter()
        .collect();
    let mut point = tr.warm_point(raw);
    point.sensitivity = sensitivity;
    Ok((sol, point))
}

/// How many of the rows violated most a failed solve names.
const VIOLATIONS_SHOWN: usize = 5;

/// The rows violated most at the last iterate of a failed solve `raw`, by
/// name and place, to `log`; when every row holds to `constr_viol_tol`,
/// that it is the optimality conditions that did not converge.
fn report_violations(
    tr: &mut Transcription<'_>,
    raw: &nlp::Solution,
    settings: &Settings,
    log: &mut dyn Write,
) {
    let worst = raw.constraint_violation;
    if worst <= settings.constr_viol_tol {
        let _ = writeln!(
            log,
            "Every row holds to {worst:.1e} at the last iterate (the tolerance is {:.0e}): the \
             optimality conditions did not converge (dual infeasibility {:.3e}, \
             complementarity {:.3e}).",
            settings.constr_viol_tol, raw.dual_infeasibility, raw.complementarity
        );
        return;
    }
    let found = tr.largest_violations(&raw.x, VIOLATIONS_SHOWN);
    let _ = writeln!(log, "The rows violated most at the last iterate:");
    for v in found {
        let _ = writeln!(log, "  {v}");
    }
}
