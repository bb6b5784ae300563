//! What `vdm plot` draws from: a solution file read and checked, its track,
//! and the quantities the solution does not hold but its model defines as
//! `let`s (slips and tyre forces of the four-wheel models are `let`s, not
//! outputs), recomputed from the model of a `.vdm` file at every grid node.
//!
//! The track comes from the solution's `track` key when it has one (a
//! [`Track`] as JSON: the [`TrackDef`] of a track of pieces or the
//! `PointsDef` of a track through points), else from the problem of `--file`
//! that the solution's `problem` names. The recomputation lowers a copy of the
//! problem's model whose outputs are the wanted `let`s, evaluates it with the
//! interpreter ([`Tape`]) at the solution's `der(x)`, `x`, `z`, `u` of each
//! node, with the parameter values of the problem (defaults, `--params`,
//! `set`), and keeps the model's parameter values for the friction limits.
//!
//! A result of the spatial formulation (`independent s`: its grid is the arc
//! length `s`, see [`OcpSolution::solved_in_s`]) holds the model `NAME_spatial`, whose
//! derivatives are with respect to `s`: the time-domain model's `let`s are
//! evaluated at `der(x) = x' sdot` and at `der(X)`, `der(Y)`, `der(psi)` =
//! `Xdot`, `Ydot`, `psidot`, the algebraic unknowns the spatial form adds.

use std::collections::BTreeMap;
use std::path::Path;

use vdm_codegen::{lower, tape::Tape};
use vdm_dsl::checked::{CExpr, Independent, Named, Program, Ref};
use vdm_runtime::model::Model;
use vdm_runtime::solution::{Column, OcpSolution};
use vdm_runtime::track::Track;
#[cfg(doc)]
use vdm_runtime::track::TrackDef;

/// One solution ready to draw.
pub struct Run {
    /// Short name in legends and titles (the problem, or the file stem).
    pub tag: String,
    /// Name of the model.
    pub model: String,
    /// The trajectories, `time` first, then the recomputed `let`s.
    pub columns: Vec<Column>,
    /// A result of the spatial formulation: the grid is `s`, `time` a state.
    pub spatial: bool,
    /// Names of the columns recomputed from the model (not in the file).
    pub recomputed: Vec<String>,
    /// The track, when the file or `--file` gives one.
    pub track: Option<Track>,
    /// Names of the position states on the track (`X`, `Y` unless the problem says otherwise).
    pub position: (String, String),
    /// The model's parameter values by name (empty without `--file`).
    pub params: BTreeMap<String, f64>,
    /// The result's sensitivities (`vdm solve --sensitivities`), if any.
    pub sensitivities: Vec<vdm_runtime::solution::Sensitivity>,
    /// How the solve of the result ended.
    pub status: vdm_runtime::solution::SolveStatus,
    /// The values at the collocation points (the file's `points`: every
    /// quantity but the states), where the model's equations hold.
    pub points: Vec<Column>,
    /// Whether the result is of the midpoint scheme: one point in the middle
    /// of each interval, its states the means of the interval's two nodes.
    pub midpoint: bool,
}

impl Run {
    /// The column `name` when it has one finite value at least and the grid's length.
    pub fn get(&self, name: &str) -> Option<&Column> {
        let n = self.len();
        self.columns
            .iter()
            .find(|c| c.name == name)
            .filter(|c| c.values.len() == n && c.values.iter().any(|v| v.is_finite()))
    }

    /// Number of grid nodes.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.values.len())
    }

    /// Names of the usable columns, in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.columns
            .iter()
            .filter(|c| self.get(&c.name).is_some())
            .map(|c| c.name.as_str())
    }

    /// The columns [`Run::get`] leaves out, each with why: a length other
    /// than the grid's, or no finite value.
    pub fn unusable(&self) -> Vec<String> {
        let n = self.len();
        self.columns
            .iter()
            .filter_map(|c| {
                if c.values.len() != n {
                    Some(format!(
                        "{} ({} values on a grid of {n})",
                        c.name,
                        c.values.len()
                    ))
                } else if !c.values.iter().any(|v| v.is_finite()) {
                    Some(format!("{} (no finite value)", c.name))
                } else {
                    None
                }
            })
            .collect()
    }
}

/// The `.vdm` program and parameter file `--file` and `--params` name.
pub struct Source<'a> {
    /// The checked program.
    pub program: &'a Program,
    /// The parameter file of the solve, if any.
    pub params_file: Option<&'a Path>,
}

/// Reads a solution file; an error for anything that is not a usable solution.
pub fn read(path: &Path) -> Result<(OcpSolution, Option<Track>), String> {
    let shown = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {shown}: {e}"))?;
    let sol = OcpSolution::from_json_str(&text).map_err(|e| format!("{shown}: {e}"))?;
    let n = sol.trajectory("time").map_or(0, <[f64]>::len);
    if sol.trajectories.is_empty() || n == 0 {
        return Err(format!("{shown}: the solution has no trajectories"));
    }
    if n < 2 {
        return Err(format!(
            "{shown}: the trajectories have {n} grid node; at least 2 are needed to draw"
        ));
    }
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{shown}: {e}"))?;
    let track = match value.get("track") {
        None | Some(serde_json::Value::Null) => None,
        Some(t) => Some(
            serde_json::from_value::<Track>(t.clone())
                .map_err(|e| format!("{shown}: the `track` key is not a track: {e}"))?,
        ),
    };
    Ok((sol, track))
}

/// Builds the run of a solution; `wanted` says which model `let`s to
/// recompute when the solution lacks them. Notes go to `notes`.
pub fn run(
    sol: OcpSolution,
    track: Option<Track>,
    source: Option<&Source>,
    wanted: &dyn Fn(&str, &[&str]) -> bool,
    notes: &mut Vec<String>,
) -> Result<Run, String> {
    let mut r = Run {
        tag: sol.problem.clone(),
        model: sol.model.clone(),
        columns: sol.trajectories.clone(),
        spatial: sol.solved_in_s(),
        recomputed: Vec::new(),
        track,
        position: ("X".into(), "Y".into()),
        params: BTreeMap::new(),
        sensitivities: sol.sensitivities.clone(),
        status: sol.status,
        points: sol.points.clone(),
        midpoint: sol.scheme == vdm_runtime::collocation::Scheme::Midpoint,
    };
    let Some(src) = source else {
        return Ok(r);
    };
    let p = src.program;
    let Some(pr) = p.problems.iter().find(|q| q.name == sol.problem) else {
        notes.push(format!(
            "the .vdm file has no problem `{}`: no track or model quantities for it",
            sol.problem
        ));
        return Ok(r);
    };
    let values = vdm::problem::parameter_values(p, pr, src.params_file)?;
    let m = &p.models[pr.model];
    let spatial = pr.independent == Independent::Space;
    let name = if spatial {
        vdm_codegen::spatial::spatial_name(&m.name)
    } else {
        m.name.clone()
    };
    if name != sol.model {
        notes.push(format!(
            "problem `{}` of the .vdm file uses model `{}`, the solution `{}`: not recomputing from it",
            pr.name, name, sol.model
        ));
        return Ok(r);
    }
    r.params = m
        .params
        .iter()
        .zip(&values)
        .map(|(q, v)| (q.name.clone(), *v))
        .collect();
    if pr.track.is_some() {
        match vdm::problem::ocp_spec(p, pr, &values, None, None) {
            Ok(spec) => {
                if let Some((_, x, y)) = &pr.track {
                    r.position = (x.clone(), y.clone());
                }
                let track = spec
                    .track
                    .map(|t| t.track)
                    .or(spec.spatial.map(|t| t.track));
                if r.track.is_none() {
                    r.track = track;
                }
            }
            Err(e) => notes.push(format!("problem `{}`: no track: {e}", pr.name)),
        }
    }
    let have: Vec<&str> = r.names().collect();
    let mut model = m.clone();
    model.outputs = m
        .lets
        .iter()
        .enumerate()
        .filter(|(_, l)| !have.contains(&l.name.as_str()) && wanted(&l.name, &have))
        .map(|(k, l)| Named {
            name: l.name.clone(),
            unit: l.unit,
            value: CExpr::Ref(Ref::Let(k)),
            doc: None,
            span: l.span,
        })
        .collect();
    if model.outputs.is_empty() {
        return Ok(r);
    }
    match recompute(p, &model, pr, &values, &r) {
        Ok(cols) => {
            r.recomputed = cols.iter().map(|c| c.name.clone()).collect();
            r.columns.extend(cols);
        }
        Err(e) => notes.push(format!(
            "cannot recompute the model's quantities for `{}`: {e}",
            sol.problem
        )),
    }
    Ok(r)
}

/// Evaluates the outputs of `model` at every grid node of `r`.
fn recompute(
    p: &Program,
    model: &vdm_dsl::checked::Model,
    pr: &vdm_dsl::checked::Problem,
    params: &[f64],
    r: &Run,
) -> Result<Vec<Column>, String> {
    let ir = lower::lower(p, model, Some(pr)).map_err(|e| e.to_string())?;
    let tape = Tape::from_ir(&ir).map_err(|e| e.to_string())?;
    let info = tape.info();
    let column = |name: &str| {
        r.columns
            .iter()
            .find(|c| c.name == name && c.values.len() == r.len())
            .map(|c| c.values.clone())
            .ok_or_else(|| format!("the solution has no trajectory `{name}`"))
    };
    let pose = vdm_codegen::build::pose(pr);
    let inputs = info
        .vars
        .iter()
        .map(|v| {
            let state = v
                .name
                .strip_prefix("der(")
                .and_then(|n| n.strip_suffix(')'));
            match state {
                // The spatial form's derivatives are d/ds: d/dt = sdot d/ds,
                // and the pose's time derivatives are its algebraic unknowns.
                Some(x) if r.spatial => {
                    if x == pose.x {
                        column("Xdot")
                    } else if x == pose.y {
                        column("Ydot")
                    } else if x == pose.heading {
                        column("psidot")
                    } else {
                        let sdot = column("sdot")?;
                        Ok(column(&v.name)?
                            .iter()
                            .zip(&sdot)
                            .map(|(d, sd)| d * sd)
                            .collect())
                    }
                }
                _ => column(&v.name),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    let n_out = info.n_out();
    let mut cols: Vec<Column> = info
        .outputs
        .iter()
        .map(|o| Column {
            name: o.name.to_string(),
            unit: o.unit.to_string(),
            values: Vec::with_capacity(r.len()),
        })
        .collect();
    let mut v = vec![0.0; info.n_v()];
    let mut out = vec![0.0; n_out];
    for k in 0..r.len() {
        for (vi, col) in v.iter_mut().zip(&inputs) {
            *vi = col[k];
        }
        if tape.outputs(&v, params, &mut out).is_err() {
            out.iter_mut().for_each(|o| *o = f64::NAN);
        }
        for (c, o) in cols.iter_mut().zip(&out) {
            c.values.push(*o);
        }
    }
    Ok(cols)
}
