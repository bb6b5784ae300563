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

use std::collections::BTreeMap;
use std::fmt;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

use crate::collocation::{ControlInterpolation, Scheme};
pub use crate::records::{ChainStep, Sensitivity, SolveStatus, Start};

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

/// What a result JSON records of the CSV written with it (its key `csv`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvLink {
    /// The CSV's file name, in the JSON's folder.
    pub file: String,
    /// FNV-1a (64 bits) of the CSV's bytes, 16 hexadecimal digits.
    pub fnv1a64: String,
    /// The id of the run that wrote both files.
    pub run: String,
}

impl CsvLink {
    /// The link of `csv_text`, to be written as `file` by run `run`.
    pub fn new(file: &str, csv_text: &str, run: &str) -> CsvLink {
        CsvLink {
            file: file.to_string(),
            fnv1a64: fnv1a64_hex(csv_text.as_bytes()),
            run: run.to_string(),
        }
    }

    fn to_json(&self) -> Value {
        let mut o = Map::new();
        o.insert("file".into(), Value::String(self.file.clone()));
        o.insert("fnv1a64".into(), Value::String(self.fnv1a64.clone()));
        o.insert("run".into(), Value::String(self.run.clone()));
        Value::Object(o)
    }

    /// The link a result JSON text records, if any (files written before
    /// links were added have none).
    pub fn from_json_str(text: &str) -> Result<Option<CsvLink>, SolutionError> {
        let v: Value = serde_json::from_str(text).map_err(SolutionError::Json)?;
        let Some(c) = v.get("csv") else {
            return Ok(None);
        };
        let field = |k: &str| {
            c.get(k)
                .and_then(Value::as_str)
                .map(str::to_string)
                .ok_or_else(|| SolutionError::Format(format!("`csv.{k}` is not a string")))
        };
        Ok(Some(CsvLink {
            file: field("file")?,
            fnv1a64: field("fnv1a64")?,
            run: field("run")?,
        }))
    }
}

/// FNV-1a, 64 bits, of `bytes` as 16 hexadecimal digits (a check that two
/// files were written together, not a cryptographic hash).
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Whether the CSV beside the result JSON `json` is the one written with it:
/// `Ok(Some(link))` when the JSON records a link and the CSV's bytes match
/// it, `Ok(None)` when the JSON records none, an error naming the mismatch
/// otherwise.
pub fn check_pair(json: &Path) -> Result<Option<CsvLink>, String> {
    let text = std::fs::read_to_string(json).map_err(|e| format!("{}: {e}", json.display()))?;
    let Some(link) =
        CsvLink::from_json_str(&text).map_err(|e| format!("{}: {e}", json.display()))?
    else {
        return Ok(None);
    };
    let csv = json.parent().unwrap_or(Path::new(".")).join(&link.file);
    let bytes = std::fs::read(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let found = fnv1a64_hex(&bytes);
    if found != link.fnv1a64 {
        return Err(format!(
            "{} is not the CSV written with {} (run {}): FNV-1a {found}, the JSON records {}",
            csv.display(),
            json.display(),
            link.run,
            link.fnv1a64
        ));
    }
    Ok(Some(link))
}

/// Temporary files made by this process (for unique names).
static TEMPS: AtomicUsize = AtomicUsize::new(0);

/// The hidden temporary file names beside `path` start with this.
pub fn temp_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!(".{name}.")
}

/// Writes `bytes` to a new hidden temporary file in `path`'s folder
/// (`.NAME.PID-K.tmp`; the same folder, so that renaming it over `path` is
/// atomic), synced to disk, and returns its path. Removed again on error.
pub fn write_temp(path: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = temp_prefix(path);
    loop {
        let k = TEMPS.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!("{prefix}{}-{k}.tmp", std::process::id()));
        let mut f = match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        let written = f.write_all(bytes).and_then(|()| f.sync_all());
        drop(f);
        return match written {
            Ok(()) => Ok(tmp),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        };
    }
}

/// Writes `bytes` to `path` atomically: [`write_temp`], then a rename over
/// `path` (a reader sees the old file or the new one, never part of one).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = write_temp(path, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}

fn num(v: f64) -> Value {
    serde_json::Number::from_f64(v)
        .map(Value::Number)
        .unwrap_or(Value::Null)
}

fn columns_json(cols: &[Column]) -> Value {
    Value::Object(
        cols.iter()
            .map(|c| {
                (
                    c.name.clone(),
                    Value::Array(c.values.iter().map(|&v| num(v)).collect()),
                )
            })
            .collect(),
    )
}

fn get<'a>(o: &'a Map<String, Value>, key: &str) -> Result<&'a Value, SolutionError> {
    o.get(key)
        .ok_or_else(|| SolutionError::Format(format!("missing key `{key}`")))
}

fn as_f64(v: &Value, key: &str) -> Result<f64, SolutionError> {
    match v {
        Value::Null => Ok(f64::NAN),
        Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| SolutionError::Format(format!("`{key}` is not a number"))),
        _ => Err(SolutionError::Format(format!("`{key}` is not a number"))),
    }
}

fn as_str(v: &Value, key: &str) -> Result<String, SolutionError> {
    v.as_str()
        .map(str::to_string)
        .ok_or_else(|| SolutionError::Format(format!("`{key}` is not a string")))
}

fn as_usize(v: &Value, key: &str) -> Result<usize, SolutionError> {
    v.as_u64()
        .map(|n| n as usize)
        .ok_or_else(|| SolutionError::Format(format!("`{key}` is not a count")))
}

fn read_columns(
    v: &Value,
    key: &str,
    units: &BTreeMap<String, String>,
) -> Result<Vec<Column>, SolutionError> {
    let o = v
        .as_object()
        .ok_or_else(|| SolutionError::Format(format!("`{key}` is not an object")))?;
    let mut cols = Vec::with_capacity(o.len());
    for (name, arr) in o {
        let a = arr
            .as_array()
            .ok_or_else(|| SolutionError::Format(format!("`{key}.{name}` is not an array")))?;
        let values = a
            .iter()
            .map(|x| as_f64(x, name))
            .collect::<Result<Vec<_>, _>>()?;
        cols.push(Column {
            name: name.clone(),
            unit: units.get(name).cloned().unwrap_or_default(),
            values,
        });
    }
    if let Some(i) = cols.iter().position(|c| c.name == "time") {
        let t = cols.remove(i);
        cols.insert(0, t);
    }
    Ok(cols)
}

impl OcpSolution {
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

    /// The solution as a JSON value with the documented keys.
    pub fn to_json(&self) -> Value {
        let mut o = Map::new();
        o.insert("problem".into(), Value::String(self.problem.clone()));
        o.insert("model".into(), Value::String(self.model.clone()));
        o.insert("status".into(), Value::String(self.status.name().into()));
        o.insert("final_time".into(), num(self.final_time));
        o.insert("objective".into(), num(self.objective));
        o.insert("iterations".into(), Value::from(self.iterations as u64));
        o.insert("solve_seconds".into(), num(self.solve_seconds));
        o.insert("nodes".into(), Value::from(self.nodes as u64));
        o.insert("scheme".into(), Value::String(self.scheme.name().into()));
        o.insert("trajectories".into(), columns_json(&self.trajectories));
        let units = self
            .trajectories
            .iter()
            .map(|c| (c.name.clone(), Value::String(c.unit.clone())))
            .collect();
        o.insert("units".into(), Value::Object(units));
        o.insert("multipliers".into(), columns_json(&self.multipliers));
        o.insert("points".into(), columns_json(&self.points));
        let stats = serde_json::to_value(&self.statistics).unwrap_or(Value::Null);
        o.insert("statistics".into(), stats);
        if let Some(t) = &self.track {
            o.insert(
                "track".into(),
                serde_json::to_value(t).unwrap_or(Value::Null),
            );
        }
        if !self.chain.is_empty() {
            let chain = serde_json::to_value(&self.chain).unwrap_or(Value::Null);
            o.insert("chain".into(), chain);
        }
        if !self.sensitivities.is_empty() {
            let sens = serde_json::to_value(&self.sensitivities).unwrap_or(Value::Null);
            o.insert("sensitivities".into(), sens);
        }
        Value::Object(o)
    }

    /// The solution as pretty-printed JSON text.
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(&self.to_json()).unwrap_or_default()
    }

    /// The solution as pretty-printed JSON text with the key `csv`: the
    /// CSV written with it (see [`CsvLink`]).
    pub fn to_json_string_linked(&self, link: &CsvLink) -> String {
        let mut v = self.to_json();
        if let Value::Object(o) = &mut v {
            o.insert("csv".into(), link.to_json());
        }
        serde_json::to_string_pretty(&v).unwrap_or_default()
    }

    /// Reads a solution from JSON text (as written by [`OcpSolution::to_json_string`]).
    pub fn from_json_str(text: &str) -> Result<Self, SolutionError> {
        let v: Value = serde_json::from_str(text).map_err(SolutionError::Json)?;
        let o = v
            .as_object()
            .ok_or_else(|| SolutionError::Format("not a JSON object".into()))?;
        let mut units = BTreeMap::new();
        if let Some(Value::Object(u)) = o.get("units") {
            for (k, val) in u {
                units.insert(k.clone(), val.as_str().unwrap_or("").to_string());
            }
        }
        let trajectories = read_columns(get(o, "trajectories")?, "trajectories", &units)?;
        let multipliers = match o.get("multipliers") {
            Some(m) => read_columns(m, "multipliers", &BTreeMap::new())?,
            None => Vec::new(),
        };
        let points = match o.get("points") {
            Some(m) => read_columns(m, "points", &units)?,
            None => Vec::new(),
        };
        let statistics = match o.get("statistics") {
            Some(s) if !s.is_null() => serde_json::from_value(s.clone())
                .map_err(|e| SolutionError::Format(format!("statistics: {e}")))?,
            _ => Statistics::default(),
        };
        let track = match o.get("track") {
            Some(t) if !t.is_null() => Some(
                serde_json::from_value(t.clone())
                    .map_err(|e| SolutionError::Format(format!("track: {e}")))?,
            ),
            _ => None,
        };
        let chain = match o.get("chain") {
            Some(c) if !c.is_null() => serde_json::from_value(c.clone())
                .map_err(|e| SolutionError::Format(format!("chain: {e}")))?,
            _ => Vec::new(),
        };
        let sensitivities = match o.get("sensitivities") {
            Some(c) if !c.is_null() => serde_json::from_value(c.clone())
                .map_err(|e| SolutionError::Format(format!("sensitivities: {e}")))?,
            _ => Vec::new(),
        };
        Ok(OcpSolution {
            problem: as_str(get(o, "problem")?, "problem")?,
            model: as_str(get(o, "model")?, "model")?,
            status: {
                let name = as_str(get(o, "status")?, "status")?;
                SolveStatus::from_name(&name)
                    .ok_or_else(|| SolutionError::Format(format!("unknown status `{name}`")))?
            },
            final_time: as_f64(get(o, "final_time")?, "final_time")?,
            objective: as_f64(get(o, "objective")?, "objective")?,
            iterations: as_usize(get(o, "iterations")?, "iterations")?,
            solve_seconds: as_f64(get(o, "solve_seconds")?, "solve_seconds")?,
            nodes: as_usize(get(o, "nodes")?, "nodes")?,
            scheme: {
                let name = as_str(get(o, "scheme")?, "scheme")?;
                Scheme::ALL
                    .into_iter()
                    .find(|x| x.name() == name)
                    .ok_or_else(|| SolutionError::Format(format!("unknown scheme `{name}`")))?
            },
            trajectories,
            multipliers,
            points,
            statistics,
            track,
            chain,
            sensitivities,
        })
    }

    /// Writes the JSON to `path` (atomically, [`write_atomic`]).
    pub fn write_json(&self, path: &Path) -> Result<(), SolutionError> {
        write_atomic(path, self.to_json_string().as_bytes()).map_err(SolutionError::Io)
    }

    /// Reads a solution JSON file.
    pub fn read_json(path: &Path) -> Result<Self, SolutionError> {
        let text = std::fs::read_to_string(path).map_err(SolutionError::Io)?;
        Self::from_json_str(&text)
    }

    /// The trajectories as CSV: one column per variable, header `name [unit]`
    /// (`name` alone when dimensionless), one line per grid node.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let head: Vec<String> = self
            .trajectories
            .iter()
            .map(|c| {
                if c.unit.is_empty() {
                    c.name.clone()
                } else {
                    format!("{} [{}]", c.name, c.unit)
                }
            })
            .map(|h| {
                if h.contains(',') || h.contains('"') {
                    format!("\"{}\"", h.replace('"', "\"\""))
                } else {
                    h
                }
            })
            .collect();
        out.push_str(&head.join(","));
        out.push('\n');
        let rows = self
            .trajectories
            .iter()
            .map(|c| c.values.len())
            .max()
            .unwrap_or(0);
        for k in 0..rows {
            let line: Vec<String> = self
                .trajectories
                .iter()
                .map(|c| {
                    c.values
                        .get(k)
                        .map(|v| format!("{v:e}"))
                        .unwrap_or_default()
                })
                .collect();
            out.push_str(&line.join(","));
            out.push('\n');
        }
        out
    }

    /// Writes the CSV to `path` (atomically, [`write_atomic`]).
    pub fn write_csv(&self, path: &Path) -> Result<(), SolutionError> {
        write_atomic(path, self.to_csv().as_bytes()).map_err(SolutionError::Io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> OcpSolution {
        OcpSolution {
            problem: "p".into(),
            model: "m".into(),
            status: SolveStatus::Solved,
            final_time: 2.0,
            objective: 2.5,
            iterations: 7,
            solve_seconds: 0.01,
            nodes: 3,
            scheme: Scheme::Midpoint,
            trajectories: vec![
                Column {
                    name: "time".into(),
                    unit: "s".into(),
                    values: vec![0.0, 1.0, 2.0],
                },
                Column {
                    name: "x".into(),
                    unit: "m".into(),
                    values: vec![0.0, f64::NAN, 1.0],
                },
                Column {
                    name: "der(x)".into(),
                    unit: "m/s".into(),
                    values: vec![0.0, 1.0, 0.0],
                },
            ],
            multipliers: vec![Column {
                name: "time".into(),
                unit: String::new(),
                values: vec![0.5, 1.5],
            }],
            points: vec![
                Column {
                    name: "time".into(),
                    unit: "s".into(),
                    values: vec![0.5, 1.5],
                },
                Column {
                    name: "der(x)".into(),
                    unit: "m/s".into(),
                    values: vec![0.5, 0.5],
                },
            ],
            statistics: Statistics {
                intervals: 2,
                ..Statistics::default()
            },
            track: None,
            chain: Vec::new(),
            sensitivities: Vec::new(),
        }
    }

    #[test]
    fn the_track_round_trips_and_is_optional() {
        let mut s = sample();
        assert!(!s.to_json_string().contains("\"track\""));
        let def = crate::track::TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![crate::track::Piece::Straight { length: 10.0 }],
            width: 4.0,
            margin: 0.5,
        };
        s.track = Some(crate::track::Track::new(def).unwrap());
        let back = OcpSolution::from_json_str(&s.to_json_string()).unwrap();
        assert_eq!(back.track.map(|t| t.length()), Some(10.0));
    }

    #[test]
    fn json_round_trip_keeps_everything() {
        let s = sample();
        let text = s.to_json_string();
        let back = OcpSolution::from_json_str(&text).unwrap();
        assert_eq!(back.trajectory("time"), Some(&[0.0, 1.0, 2.0][..]));
        assert!(back.trajectory("x").unwrap()[1].is_nan());
        assert_eq!(back.unit("der(x)"), Some("m/s"));
        assert_eq!(back.statistics.intervals, 2);
        assert_eq!(back.at_points("der(x)"), Some(&[0.5, 0.5][..]));
        assert_eq!(back.points[0].name, "time");
        assert_eq!((back.final_time, back.iterations, back.nodes), (2.0, 7, 3));
        assert!(OcpSolution::from_json_str("{\"problem\": 1}").is_err());
        assert!(OcpSolution::from_json_str("nonsense").is_err());
    }

    #[test]
    fn every_status_reads_back_and_an_unknown_one_is_an_error() {
        for st in SolveStatus::ALL {
            let mut s = sample();
            s.status = st;
            let back = OcpSolution::from_json_str(&s.to_json_string()).unwrap();
            assert_eq!(back.status, st);
            assert_eq!(serde_json::to_value(st).unwrap(), Value::from(st.name()));
        }
        let text = sample().to_json_string().replace("\"solved\"", "\"done\"");
        let e = OcpSolution::from_json_str(&text).unwrap_err();
        assert!(e.to_string().contains("unknown status `done`"), "{e}");
    }

    #[test]
    fn non_finite_statistics_are_written_as_null_and_read_back_as_nan() {
        // The file of a failed solve: NaN where the solver had no value.
        let mut s = sample();
        s.status = SolveStatus::EvaluationError;
        s.final_time = f64::NAN;
        s.objective = f64::INFINITY;
        s.statistics.constraint_violation = f64::NAN;
        s.statistics.dual_infeasibility = f64::INFINITY;
        s.statistics.optimality_error = f64::NAN;
        let text = s.to_json_string();
        let v: Value = serde_json::from_str(&text).unwrap();
        assert!(v["statistics"]["constraint_violation"].is_null(), "{text}");
        let back = OcpSolution::from_json_str(&text).unwrap();
        assert_eq!(back.status, SolveStatus::EvaluationError);
        assert!(back.final_time.is_nan() && back.objective.is_nan());
        assert!(back.statistics.constraint_violation.is_nan());
        assert!(back.statistics.dual_infeasibility.is_nan());
        assert!(back.statistics.optimality_error.is_nan());
        assert_eq!(back.statistics.complementarity, 0.0);
        // A number where one is expected is still required.
        let bad = text.replace(
            "\"constraint_violation\": null",
            "\"constraint_violation\": \"x\"",
        );
        assert!(OcpSolution::from_json_str(&bad).is_err());
    }

    #[test]
    fn a_linked_json_names_its_csv_and_the_pair_is_checked() {
        let dir = std::env::temp_dir().join(format!("vdm-solution-link-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let s = sample();
        let csv = s.to_csv();
        let link = CsvLink::new("r.csv", &csv, "run-1");
        let json = s.to_json_string_linked(&link);
        assert_eq!(CsvLink::from_json_str(&json).unwrap(), Some(link.clone()));
        assert_eq!(CsvLink::from_json_str(&s.to_json_string()).unwrap(), None);
        // The linked JSON reads as any other.
        assert_eq!(
            OcpSolution::from_json_str(&json).unwrap().to_json_string(),
            s.to_json_string()
        );
        write_atomic(&dir.join("r.json"), json.as_bytes()).unwrap();
        write_atomic(&dir.join("r.csv"), csv.as_bytes()).unwrap();
        assert_eq!(check_pair(&dir.join("r.json")), Ok(Some(link)));
        write_atomic(&dir.join("r.csv"), b"time\n0\n").unwrap();
        let e = check_pair(&dir.join("r.json")).unwrap_err();
        assert!(e.contains("is not the CSV written with"), "{e}");
        // No temporary file is left behind.
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        assert_eq!(names, ["r.csv", "r.json"]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn csv_has_units_in_header() {
        let csv = sample().to_csv();
        let first = csv.lines().next().unwrap();
        assert_eq!(first, "time [s],x [m],der(x) [m/s]");
        assert_eq!(csv.lines().count(), 4);
    }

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
