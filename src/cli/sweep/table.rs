//! The table of a study: one row per point, in point order, as CSV
//! (RFC 4180; an empty field is a missing value) and as Parquet (the
//! columnar file pandas, polars, DuckDB and R's arrow read), with the same
//! columns:
//!
//! | column | what |
//! |---|---|
//! | `point` | the point's index in the study's neighbour order |
//! | one per parameter, named by its key | its value, SI |
//! | `status` | how the solve ended (`solved`, `max_iterations`, ...) |
//! | `final_time` | T, s |
//! | `objective` | J |
//! | `iterations` | every solve of the point, a failed warm start's too |
//! | `seconds` | wall-clock time of the point |
//! | `start` | `chain`, `nominal`, `neighbour`, `neighbour_solution`, `chain_after_neighbour`, `chain_after_nominal` |
//! | `from` | the point it started from |
//! | `message` | why a point could not be solved at all, or why it has no sensitivities |
//! | `dJ/d(KEY)` | the sensitivity of J to each parameter of the model, per its SI unit (empty where the point did not solve) |
//! | `dT/d(KEY)` | the sensitivity of T to each parameter (problems with a free final time; empty as `dJ/d(KEY)`) |
//!
//! The Parquet file's metadata holds the manifest (`vdm.study`, JSON): the
//! parameters' units among the rest.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use parquet::basic::{LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use vdm::sweep::Row;
use vdm_runtime::solution::write_atomic;

use super::store::Manifest;

/// A study's rows with the manifest that says what they are.
pub struct Table {
    /// The study.
    pub manifest: Manifest,
    /// The rows, in point order.
    pub rows: Vec<Row>,
}

/// A number as CSV writes it: shortest exact form, empty when not finite.
fn number(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// A CSV field, quoted when it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The names of the columns.
pub fn header(m: &Manifest) -> Vec<String> {
    let mut h = vec!["point".to_string()];
    h.extend(m.parameters.iter().map(|p| p.key.clone()));
    for c in [
        "status",
        "final_time",
        "objective",
        "iterations",
        "seconds",
        "start",
        "from",
        "message",
    ] {
        h.push(c.to_string());
    }
    h.extend(m.sensitivity_keys.iter().map(|k| format!("dJ/d({k})")));
    h.extend(m.sensitivity_keys.iter().map(|k| format!("dT/d({k})")));
    h
}

/// The table as CSV text.
pub fn csv(t: &Table) -> String {
    let mut out = header(&t.manifest)
        .iter()
        .map(|h| field(h))
        .collect::<Vec<_>>()
        .join(",");
    out.push('\n');
    let ns = t.manifest.sensitivity_keys.len();
    for r in &t.rows {
        let mut f = vec![r.point.to_string()];
        f.extend(r.values.iter().map(|&v| number(v)));
        f.push(r.status.name().to_string());
        f.push(number(r.final_time));
        f.push(number(r.objective));
        f.push(r.iterations.to_string());
        f.push(number(r.seconds));
        f.push(r.start.name().to_string());
        f.push(r.from.map_or(String::new(), |p| p.to_string()));
        f.push(field(r.message.as_deref().unwrap_or("")));
        for k in 0..ns {
            f.push(number(r.sensitivities.get(k).copied().unwrap_or(f64::NAN)));
        }
        for k in 0..ns {
            f.push(number(
                r.final_time_sensitivities
                    .get(k)
                    .copied()
                    .unwrap_or(f64::NAN),
            ));
        }
        out.push_str(&f.join(","));
        out.push('\n');
    }
    out
}

fn column(name: &str, physical: Physical, optional: bool, text: bool) -> Arc<Type> {
    let rep = if optional {
        Repetition::OPTIONAL
    } else {
        Repetition::REQUIRED
    };
    let mut b = Type::primitive_type_builder(name, physical).with_repetition(rep);
    if text {
        b = b.with_logical_type(Some(LogicalType::String));
    }
    Arc::new(b.build().expect("a valid column"))
}

/// One column's values, as Parquet stores them (a missing value: `None`).
enum Values {
    Int(Vec<Option<i64>>),
    Float(Vec<Option<f64>>),
    Text(Vec<Option<String>>),
}

fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// The table's columns in header order, with their Parquet types.
fn columns(t: &Table) -> Vec<(Arc<Type>, Values)> {
    let names = header(&t.manifest);
    let rows = &t.rows;
    let np = t.manifest.parameters.len();
    let mut out = Vec::new();
    let mut push = |name: &String, v: Values| {
        let (physical, optional, text) = match &v {
            Values::Int(x) => (Physical::INT64, x.iter().any(Option::is_none), false),
            Values::Float(x) => (Physical::DOUBLE, x.iter().any(Option::is_none), false),
            Values::Text(x) => (Physical::BYTE_ARRAY, x.iter().any(Option::is_none), true),
        };
        out.push((column(name, physical, optional, text), v));
    };
    let mut n = names.iter();
    let mut next = || n.next().expect("a name per column");
    push(
        next(),
        Values::Int(rows.iter().map(|r| Some(r.point as i64)).collect()),
    );
    for k in 0..np {
        push(
            next(),
            Values::Float(rows.iter().map(|r| finite(r.values[k])).collect()),
        );
    }
    push(
        next(),
        Values::Text(rows.iter().map(|r| Some(r.status.name().into())).collect()),
    );
    push(
        next(),
        Values::Float(rows.iter().map(|r| finite(r.final_time)).collect()),
    );
    push(
        next(),
        Values::Float(rows.iter().map(|r| finite(r.objective)).collect()),
    );
    push(
        next(),
        Values::Int(rows.iter().map(|r| Some(r.iterations as i64)).collect()),
    );
    push(
        next(),
        Values::Float(rows.iter().map(|r| finite(r.seconds)).collect()),
    );
    push(
        next(),
        Values::Text(rows.iter().map(|r| Some(r.start.name().into())).collect()),
    );
    push(
        next(),
        Values::Int(rows.iter().map(|r| r.from.map(|p| p as i64)).collect()),
    );
    push(
        next(),
        Values::Text(rows.iter().map(|r| r.message.clone()).collect()),
    );
    for k in 0..t.manifest.sensitivity_keys.len() {
        push(
            next(),
            Values::Float(
                rows.iter()
                    .map(|r| r.sensitivities.get(k).copied().and_then(finite))
                    .collect(),
            ),
        );
    }
    for k in 0..t.manifest.sensitivity_keys.len() {
        push(
            next(),
            Values::Float(
                rows.iter()
                    .map(|r| r.final_time_sensitivities.get(k).copied().and_then(finite))
                    .collect(),
            ),
        );
    }
    out
}

/// Splits optional values into Parquet's definition levels and values.
fn levels<T: Clone>(v: &[Option<T>]) -> (Vec<i16>, Vec<T>) {
    let defs = v.iter().map(|x| i16::from(x.is_some())).collect();
    (defs, v.iter().flatten().cloned().collect())
}

/// The table as the bytes of a Parquet file (one row group).
pub fn parquet(t: &Table) -> Result<Vec<u8>, String> {
    let cols = columns(t);
    let schema = Arc::new(
        Type::group_type_builder("vdm_sweep")
            .with_fields(cols.iter().map(|(c, _)| c.clone()).collect())
            .build()
            .map_err(|e| e.to_string())?,
    );
    let manifest = serde_json::to_string(&t.manifest).expect("a manifest serialises");
    let props = WriterProperties::builder()
        .set_key_value_metadata(Some(vec![KeyValue::new("vdm.study".into(), manifest)]))
        .build();
    let mut buf = Vec::new();
    let mut w =
        SerializedFileWriter::new(&mut buf, schema, Arc::new(props)).map_err(|e| e.to_string())?;
    let mut group = w.next_row_group().map_err(|e| e.to_string())?;
    for (ty, values) in &cols {
        let mut col = group
            .next_column()
            .map_err(|e| e.to_string())?
            .ok_or("fewer columns than the schema's")?;
        let optional = ty.get_basic_info().repetition() == Repetition::OPTIONAL;
        let r = match values {
            Values::Int(v) => {
                let (d, x) = levels(v);
                col.typed::<Int64Type>()
                    .write_batch(&x, optional.then_some(&d[..]), None)
            }
            Values::Float(v) => {
                let (d, x) = levels(v);
                col.typed::<DoubleType>()
                    .write_batch(&x, optional.then_some(&d[..]), None)
            }
            Values::Text(v) => {
                let (d, x) = levels(v);
                let x: Vec<ByteArray> = x
                    .into_iter()
                    .map(|s| ByteArray::from(s.into_bytes()))
                    .collect();
                col.typed::<ByteArrayType>()
                    .write_batch(&x, optional.then_some(&d[..]), None)
            }
        };
        r.map_err(|e| e.to_string())?;
        col.close().map_err(|e| e.to_string())?;
    }
    group.close().map_err(|e| e.to_string())?;
    w.close().map_err(|e| e.to_string())?;
    Ok(buf)
}

/// Writes `table.csv` and `table.parquet` into `dir`; the paths written.
pub fn write(t: &Table, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let csv_path = dir.join("table.csv");
    write_atomic(&csv_path, csv(t).as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", csv_path.display()))?;
    let pq_path = dir.join("table.parquet");
    let bytes = parquet(t).map_err(|e| format!("cannot encode {}: {e}", pq_path.display()))?;
    write_atomic(&pq_path, &bytes)
        .map_err(|e| format!("cannot write {}: {e}", pq_path.display()))?;
    Ok(vec![csv_path, pq_path])
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    use vdm::sweep::PointStart;
    use vdm::SolveStatus;

    fn table() -> Table {
        let manifest = Manifest {
            study: "s.toml".into(),
            fingerprint: "00".into(),
            problem: "p".into(),
            design: "list".into(),
            parameters: vec![super::super::store::Column {
                key: "chassis.m".into(),
                unit: "kg".into(),
                values: vec![270.0, 280.0],
            }],
            sensitivity_keys: vec!["chassis.m".into()],
            points: 2,
            shard: None,
            shard_points: vec![0, 1],
        };
        let row = |point: usize, status, t: f64, message: Option<&str>| Row {
            point,
            values: vec![270.0 + 10.0 * point as f64],
            status,
            final_time: t,
            objective: t,
            iterations: 12,
            seconds: 0.5,
            start: PointStart::Neighbour,
            from: (point > 0).then_some(point - 1),
            sensitivities: if t.is_finite() { vec![0.01] } else { vec![] },
            final_time_sensitivities: if t.is_finite() { vec![0.02] } else { vec![] },
            message: message.map(String::from),
        };
        Table {
            manifest,
            rows: vec![
                row(0, SolveStatus::Solved, 4.5, None),
                row(1, SolveStatus::NotSolved, f64::NAN, Some("bad, \"very\"")),
            ],
        }
    }

    #[test]
    fn csv_leaves_missing_values_empty_and_quotes_text() {
        let text = csv(&table());
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "point,chassis.m,status,final_time,objective,iterations,seconds,start,from,message,dJ/d(chassis.m),dT/d(chassis.m)"
        );
        assert_eq!(
            lines[1],
            "0,270,solved,4.5,4.5,12,0.5,neighbour,,,0.01,0.02"
        );
        assert_eq!(
            lines[2],
            "1,280,not_solved,,,12,0.5,neighbour,0,\"bad, \"\"very\"\"\",,"
        );
    }

    #[test]
    fn parquet_reads_back_the_same_rows() {
        let t = table();
        let path = std::env::temp_dir().join(format!("vdm-table-{}.parquet", std::process::id()));
        std::fs::write(&path, parquet(&t).unwrap()).unwrap();
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        let meta = reader.metadata().file_metadata();
        let kv = meta.key_value_metadata().unwrap();
        assert_eq!(kv[0].key, "vdm.study");
        let rows: Vec<_> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(rows.len(), 2);
        let get = |r: usize, name: &str| {
            rows[r]
                .get_column_iter()
                .find(|(n, _)| n.as_str() == name)
                .map(|(_, f)| f.clone())
                .unwrap()
        };
        assert_eq!(get(0, "final_time"), Field::Double(4.5));
        assert_eq!(get(1, "final_time"), Field::Null);
        assert_eq!(get(1, "status"), Field::Str("not_solved".into()));
        assert_eq!(get(1, "from"), Field::Long(0));
        assert_eq!(get(0, "from"), Field::Null);
        assert_eq!(get(0, "dJ/d(chassis.m)"), Field::Double(0.01));
        assert_eq!(get(0, "dT/d(chassis.m)"), Field::Double(0.02));
        assert_eq!(get(1, "chassis.m"), Field::Double(280.0));
        let _ = std::fs::remove_file(&path);
    }
}
