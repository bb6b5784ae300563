//! Solutions of optimal-control problems: trajectories on the grid, final time,
//! objective, status, statistics and multipliers, written as JSON (stable
//! top-level keys) and CSV, and read back from JSON (to seed guesses).
//!
//! JSON layout: `problem`, `model`, `status` (`"solved"` or `"acceptable"` on
//! success, else the
//! status name in snake case), `final_time`, `objective`, `iterations`,
//! `solve_seconds`, `nodes`, `scheme`, `trajectories` (name -> array over the
//! grid, `"time"` among them), `units` (name -> unit), `multipliers` (row name
//! -> array over the collocation points, with their `"time"`), `points`
//! (algebraic unknowns, derivatives, controls and outputs at the collocation
//! points, with their `"time"`: what a warm start reads), `statistics`,
//! `track` (when solved on one) and `chain` (one record per solve of the
//! chain that produced it, [`ChainStep`]; when produced by one).
//! Non-finite numbers are written as `null` and read back as NaN (in
//! `statistics` too, so that the file of a failed solve reads back).
//! A JSON written with its CSV ([`OcpSolution::to_json_string_linked`]) also
//! has `csv`: `{"file", "fnv1a64", "run"}`, the CSV's file name, the FNV-1a
//! hash of its bytes and the id of the run that wrote both, so that a reader
//! can tell whether the CSV beside a JSON is the one written with it
//! ([`check_pair`]).
//!
//! Files are written atomically: to a temporary file in the same folder
//! ([`write_temp`]), then renamed over the target ([`write_atomic`]), so
//! that a reader (or a crash) never sees half a file.
//! This module knows nothing of models or of the solver.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::collocation::{ControlInterpolation, Scheme};
pub use crate::records::{ChainStep, Sensitivity, SolveStatus, Start};

mod files;
mod json;

pub use files::{check_pair, fnv1a64_hex, temp_prefix, write_atomic, write_temp};
pub use json::CsvLink;

/// Linear interpolation of `(times, values)` at `t`, constant beyond the ends;
/// NaN when the table is empty or its lengths differ.
pub fn interpolate(times: &[f64], values: &[f64], t: f64) -> f64 {
    if times.is_empty() || times.len() != values.len() {
        return f64::NAN;
    }
    let n = times.len();
    if t <= times[0] || n == 1 {
        return values[0];
    }
    if t >= times[n - 1] {
        return values[n - 1];
    }
    let j = times.partition_point(|&s| s <= t).clamp(1, n - 1);
    let (t0, t1) = (times[j - 1], times[j]);
    if t1 <= t0 {
        return values[j];
    }
    values[j - 1] + (values[j] - values[j - 1]) * (t - t0) / (t1 - t0)
}

/// One named series of values.
#[derive(Clone, Debug, PartialEq)]
pub struct Column {
    /// Variable name (`time`, a state, `der(x)`, an algebraic, a control, an output, `s`, `w`).
    pub name: String,
    /// Unit (empty when dimensionless).
    pub unit: String,
    /// Values over the grid.
    pub values: Vec<f64>,
}

/// A number that may be `null` (how serde_json writes a non-finite one):
/// NaN. For `#[serde(deserialize_with = ...)]`.
pub fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Numbers that may be `null`, as [`f64_or_nan`].
pub fn f64s_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v = Vec::<Option<f64>>::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

/// Solver statistics of a solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Statistics {
    /// The solver's own status in snake case (`solved`, `acceptable`, `max_iterations`, ...).
    pub solver_status: String,
    /// Number of intervals `N`.
    pub intervals: usize,
    /// Interpolation of the free controls (`piecewise_constant` or `piecewise_linear`).
    pub controls: ControlInterpolation,
    /// Number of NLP variables.
    pub variables: usize,
    /// Number of NLP constraints.
    pub constraints: usize,
    /// Nonzeros of the constraint Jacobian.
    pub jacobian_nonzeros: usize,
    /// Nonzeros of the lower triangle of the Hessian of the Lagrangian.
    pub hessian_nonzeros: usize,
    /// Largest violation of constraints and bounds at the returned point.
    #[serde(deserialize_with = "f64_or_nan")]
    pub constraint_violation: f64,
    /// Dual infeasibility at the returned point.
    #[serde(deserialize_with = "f64_or_nan")]
    pub dual_infeasibility: f64,
    /// Complementarity at the returned point.
    #[serde(deserialize_with = "f64_or_nan")]
    pub complementarity: f64,
    /// Scaled optimality error.
    #[serde(deserialize_with = "f64_or_nan")]
    pub optimality_error: f64,
    /// Objective evaluations.
    pub objective_evaluations: usize,
    /// Constraint evaluations.
    pub constraint_evaluations: usize,
    /// Seconds in function evaluations.
    #[serde(deserialize_with = "f64_or_nan")]
    pub function_seconds: f64,
    /// Seconds in the symbolic analysis of the KKT matrix (zero when reused).
    #[serde(deserialize_with = "f64_or_nan")]
    pub analysis_seconds: f64,
    /// Seconds in numeric factorisations.
    #[serde(deserialize_with = "f64_or_nan")]
    pub factorization_seconds: f64,
    /// Seconds in KKT solves (their iterative refinement included).
    #[serde(deserialize_with = "f64_or_nan")]
    pub kkt_solve_seconds: f64,
    /// Seconds assembling KKT matrices.
    #[serde(deserialize_with = "f64_or_nan")]
    pub kkt_assembly_seconds: f64,
    /// Seconds of the solve outside evaluations and the KKT systems (line
    /// search, barrier updates, bookkeeping).
    #[serde(deserialize_with = "f64_or_nan")]
    pub other_seconds: f64,
    /// Numeric factorisations of the KKT matrix (inertia-correction trials included).
    pub factorizations: usize,
    /// Solves with the KKT factor.
    pub kkt_solves: usize,
    /// Preconditioned products of the iterative refinement of those solves.
    pub refinement_products: usize,
}

/// The solution of an optimal-control problem (also of a failed solve: the last iterate).
#[derive(Clone, Debug, PartialEq)]
pub struct OcpSolution {
    /// Name of the problem.
    pub problem: String,
    /// Name of the model.
    pub model: String,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Final time `T` (s).
    pub final_time: f64,
    /// Objective value.
    pub objective: f64,
    /// Solver iterations.
    pub iterations: usize,
    /// Wall time of the solve (s).
    pub solve_seconds: f64,
    /// Number of grid nodes of the trajectories (`N + 1`).
    pub nodes: usize,
    /// Collocation scheme.
    pub scheme: Scheme,
    /// Trajectories on the grid nodes, `time` first.
    pub trajectories: Vec<Column>,
    /// Multipliers of the model rows at the collocation points, `time` first.
    pub multipliers: Vec<Column>,
    /// Every algebraic unknown, state derivative, control and output at the
    /// collocation points, `time` first: the values the NLP holds, which
    /// `trajectories` interpolates onto the nodes. A warm start reads the
    /// derivatives, algebraics and controls from here, so that a midpoint
    /// solution seeds its own grid exactly (empty in files written before
    /// they were added).
    pub points: Vec<Column>,
    /// Solver statistics.
    pub statistics: Statistics,
    /// The track the problem was solved on, if any (the key `track`: a
    /// track of pieces or a CSV centre line with its points), so that a
    /// result draws on its circuit without the `.vdm` file.
    pub track: Option<crate::track::Track>,
    /// How the solution was reached: one record per solve of the chain
    /// that produced it, this one last (the key `chain`; empty when the
    /// solution was not produced by a chain, and in older files).
    pub chain: Vec<ChainStep>,
    /// dJ*/dp of every parameter of the model at this solution (the key
    /// `sensitivities`; empty when not asked for).
    pub sensitivities: Vec<Sensitivity>,
    /// What the transcription found doubtful about the problem itself
    /// (equality rows dependent at every point,
    /// [`crate::collocation::DependentRows`]). Not written to the file as
    /// such: a chain moves it into its step's record (`chain`, `warnings`).
    pub warnings: Vec<String>,
}

/// Why a solution could not be read or written.
#[derive(Debug)]
pub enum SolutionError {
    /// Reading or writing the file failed.
    Io(std::io::Error),
    /// The text is not JSON.
    Json(serde_json::Error),
    /// The JSON lacks a key or has a value of the wrong type.
    Format(String),
}

impl fmt::Display for SolutionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SolutionError::Io(e) => write!(f, "{e}"),
            SolutionError::Json(e) => write!(f, "not JSON: {e}"),
            SolutionError::Format(m) => write!(f, "not a solution: {m}"),
        }
    }
}

impl std::error::Error for SolutionError {}

impl OcpSolution {
    /// Whether the problem was solved in the arc length s (`independent s`)
    /// rather than in time: its collocation points hold `s` and no `time`
    /// (in files without points: it has an `s` trajectory and the time's
    /// derivative `der(time)`, which only the spatial form has).
    pub fn solved_in_s(&self) -> bool {
        if self.trajectory("s").is_none() {
            return false;
        }
        let has = |n: &str| self.points.iter().any(|c| c.name == n);
        if has("s") || has("time") {
            return has("s") && !has("time");
        }
        self.trajectory("der(time)").is_some()
    }

    /// The values of trajectory `name`, if present.
    pub fn trajectory(&self, name: &str) -> Option<&[f64]> {
        self.trajectories
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }

    /// The values of `name` at the collocation points, if present.
    pub fn at_points(&self, name: &str) -> Option<&[f64]> {
        self.points
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.values.as_slice())
    }

    /// The unit of trajectory `name`, if present.
    pub fn unit(&self, name: &str) -> Option<&str> {
        self.trajectories
            .iter()
            .find(|c| c.name == name)
            .map(|c| c.unit.as_str())
    }

    /// Whether the solver reported success (`solved` or `acceptable`).
    pub fn is_solved(&self) -> bool {
        self.status.is_success()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_is_linear_and_held_outside() {
        let t = [0.0, 1.0, 3.0];
        let v = [0.0, 2.0, 0.0];
        assert_eq!(interpolate(&t, &v, 0.5), 1.0);
        assert_eq!(interpolate(&t, &v, 2.0), 1.0);
        assert_eq!(interpolate(&t, &v, -1.0), 0.0);
        assert_eq!(interpolate(&t, &v, 9.0), 0.0);
        assert!(interpolate(&t, &v[..2], 0.5).is_nan());
    }
}
