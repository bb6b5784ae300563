//! A solution as JSON (written and read back) and as CSV, and the link a
//! result JSON records of the CSV written with it.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{Map, Value};

use super::{
    fnv1a64_hex, write_atomic, Column, OcpSolution, SolutionError, SolveStatus, Statistics,
};
use crate::collocation::Scheme;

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
            warnings: Vec::new(),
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
    use crate::solution::check_pair;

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
            warnings: Vec::new(),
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
}
