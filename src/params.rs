//! Parameter values for a run: the model's defaults, overridden by a TOML
//! file of dotted keys (`[chassis] m = 280` gives `chassis.m`), then by the
//! problem's `set` statements. Values are numbers in SI or strings with a
//! unit (`"230 mm"`), converted and checked against the parameter's unit.
//! Every bad key or value is an error that names the key.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use vdm_dsl::checked::Param;

/// A problem with a parameter file.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamError {
    /// The file cannot be read.
    Io(String, String),
    /// The file is not TOML.
    Toml(String, String),
    /// A key that no parameter of the model has.
    UnknownKey {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// A close key that exists.
        suggestion: Option<String>,
    },
    /// A value that is not a finite number or a quantity.
    BadValue {
        /// The file.
        file: String,
        /// The key.
        key: String,
        /// What is wrong.
        message: String,
    },
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamError::Io(file, e) => write!(f, "{file}: cannot read: {e}"),
            ParamError::Toml(file, e) => write!(f, "{file}: not a valid TOML file: {e}"),
            ParamError::UnknownKey {
                file,
                key,
                suggestion,
            } => {
                write!(f, "{file}: `{key}` is not a parameter of this model")?;
                if let Some(s) = suggestion {
                    write!(f, " (did you mean `{s}`?)")?;
                }
                Ok(())
            }
            ParamError::BadValue { file, key, message } => write!(f, "{file}: `{key}`: {message}"),
        }
    }
}

impl std::error::Error for ParamError {}

/// Flattens a TOML table into dotted keys.
fn flatten(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => flatten(&key, inner, out),
            other => {
                out.insert(key, other.clone());
            }
        }
    }
}

/// The edit distance of two keys, for suggestions.
pub(crate) fn distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push(
                (prev[j] + usize::from(ca != cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1),
            );
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Reads a parameter file and applies it to `values` (indexed like `params`).
///
/// Keys of other models' parameters are allowed when `known_keys` lists them
/// (a shared vehicle file serves every model); any other key is an error.
pub fn apply_file(
    path: &Path,
    params: &[Param],
    known_keys: &[String],
    values: &mut [f64],
) -> Result<(), ParamError> {
    let text = read_file(path)?;
    apply_text(
        &path.display().to_string(),
        &text,
        params,
        known_keys,
        values,
    )
}

/// The text of a parameter file.
pub fn read_file(path: &Path) -> Result<String, ParamError> {
    std::fs::read_to_string(path)
        .map_err(|e| ParamError::Io(path.display().to_string(), e.to_string()))
}

/// The dotted keys of the text of a parameter file (`[chassis] m = 280`
/// gives `chassis.m`), in sorted order; `file` names it in an error.
pub fn keys_of_text(file: &str, text: &str) -> Result<Vec<String>, ParamError> {
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        ParamError::Toml(file.to_string(), e.message().to_string())
    })?;
    let mut flat = BTreeMap::new();
    flatten("", &table, &mut flat);
    Ok(flat.into_keys().collect())
}

/// Applies the text of a parameter file; see [`apply_file`].
pub fn apply_text(
    file: &str,
    text: &str,
    params: &[Param],
    known_keys: &[String],
    values: &mut [f64],
) -> Result<(), ParamError> {
    let table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        ParamError::Toml(file.to_string(), e.message().to_string())
    })?;
    let mut flat = BTreeMap::new();
    flatten("", &table, &mut flat);
    for (key, v) in &flat {
        let Some(i) = params.iter().position(|p| &p.key == key) else {
            if known_keys.contains(key) {
                continue;
            }
            let suggestion = params
                .iter()
                .map(|p| &p.key)
                .chain(known_keys.iter())
                .min_by_key(|k| distance(k, key))
                .filter(|k| distance(k, key) <= 3)
                .cloned();
            return Err(ParamError::UnknownKey {
                file: file.to_string(),
                key: key.clone(),
                suggestion,
            });
        };
        values[i] = quantity(&params[i], v).map_err(|message| ParamError::BadValue {
            file: file.to_string(),
            key: key.clone(),
            message,
        })?;
    }
    Ok(())
}

/// A value of parameter `p` in SI: a number (SI), or a string with a unit
/// (`"230 mm"`) in the parameter's dimension; finite and inside the range
/// the model declares. The error says what is wrong with the value.
pub fn quantity(p: &Param, v: &toml::Value) -> Result<f64, String> {
    let value = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(n) => *n as f64,
        toml::Value::String(s) => {
            // The whole string is one quantity, so a compound unit needs no
            // brackets here: "36 km/h" reads as the language's `36 [km/h]`.
            let bracketed = s
                .trim()
                .split_once(char::is_whitespace)
                .filter(|(_, unit)| !unit.contains('['))
                .map(|(num, unit)| format!("{num} [{}]", unit.trim()));
            let (x, dim) = vdm_dsl::parse::parse_quantity(s)
                .or_else(|e| {
                    bracketed.as_deref().map_or(Err(e.clone()), |b| {
                        vdm_dsl::parse::parse_quantity(b).map_err(|_| e)
                    })
                })
                .map_err(|e| format!("`{s}`: {e}"))?;
            if dim != p.unit && !(dim.is_one() && s.trim().parse::<f64>().is_ok()) {
                return Err(format!(
                    "`{s}` is in `{dim}`, but the parameter is in `{}` ({})",
                    p.unit, p.unit_text
                ));
            }
            x
        }
        other => {
            return Err(format!(
                "expected a number or a quantity such as \"0.23 m\", found {}",
                other.type_str()
            ))
        }
    };
    if !value.is_finite() {
        return Err(format!(
            "the value {} is not a finite number",
            format_number(value)
        ));
    }
    let (lo, hi) = (
        p.min.unwrap_or(f64::NEG_INFINITY),
        p.max.unwrap_or(f64::INFINITY),
    );
    if !(lo..=hi).contains(&value) {
        let unit = if p.unit_text == "1" {
            String::new()
        } else {
            format!(" {}", p.unit_text)
        };
        let end = |x: f64| {
            if x.is_infinite() {
                format!("{}inf", if x < 0.0 { "-" } else { "" })
            } else {
                format!("{}{unit}", format_number(x))
            }
        };
        return Err(format!(
            "{}{unit} is outside [{}, {}], the valid range of parameter `{}` declared in the model",
            format_number(value),
            end(lo),
            end(hi),
            p.name
        ));
    }
    Ok(value)
}

/// A number as a message shows it: the shortest form that reads back as
/// the same `f64`, in scientific notation (`1e300`, `2.5e-9`) when its
/// magnitude is 1e6 or more or below 1e-4, so that an extreme value is
/// never a line of hundreds of digits; `NaN`, `inf` and `-inf` as such.
pub fn format_number(x: f64) -> String {
    let a = x.abs();
    if x.is_finite() && a != 0.0 && !(1e-4..1e6).contains(&a) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}
