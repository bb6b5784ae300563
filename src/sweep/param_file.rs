//! A study's parameter file checked before any point is solved, against
//! the model of every problem of the chain, with the file, line and column
//! of the key or value that is wrong (the values themselves are applied by
//! [`crate::params`] when each point is solved). This module reads the file
//! and the checked program; it solves nothing.

use std::path::Path;

use serde::Deserialize;
use toml::Spanned;
use vdm_dsl::checked::Program;
use vdm_dsl::source::SourceMap;

/// A table of a TOML file with the span of every key and value, for
/// messages that point into a parameter file (toml's `Spanned`, table by
/// table; a value that is not a table is a leaf, whatever it holds).
enum Node {
    Table(Vec<(Spanned<String>, Spanned<Node>)>),
    Leaf,
}

impl<'de> Deserialize<'de> for Node {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Node, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Node;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a TOML value")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut m: A) -> Result<Node, A::Error> {
                let mut out = Vec::new();
                while let Some(k) = m.next_key::<Spanned<String>>()? {
                    out.push((k, m.next_value::<Spanned<Node>>()?));
                }
                Ok(Node::Table(out))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut s: A) -> Result<Node, A::Error> {
                while s.next_element::<serde::de::IgnoredAny>()?.is_some() {}
                Ok(Node::Leaf)
            }
            fn visit_bool<E>(self, _: bool) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_i64<E>(self, _: i64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_u64<E>(self, _: u64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_f64<E>(self, _: f64) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
            fn visit_str<E>(self, _: &str) -> Result<Node, E> {
                Ok(Node::Leaf)
            }
        }
        d.deserialize_any(Visit)
    }
}

/// The spans of the key and of the value of every dotted key of a table
/// (`[chassis] m = 280` gives `chassis.m`), tables included.
fn spans(
    prefix: &str,
    table: &[(Spanned<String>, Spanned<Node>)],
    out: &mut Vec<(String, std::ops::Range<usize>, std::ops::Range<usize>)>,
) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.get_ref().clone()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        out.push((key.clone(), k.span(), v.span()));
        if let Node::Table(inner) = v.get_ref() {
            spans(&key, inner, out);
        }
    }
}

/// Checks the parameter file `path` (its `text`) as the chain of problem
/// `top` will apply it, against the model of every problem of the chain:
/// valid TOML, every key a parameter of the files, every value of the
/// step's model a finite number or quantity in its unit and declared range.
/// The error names the file, line and column of the key or value and what
/// is wrong.
pub(super) fn check(program: &Program, top: usize, path: &Path, text: &str) -> Result<(), String> {
    let name = path.display().to_string();
    let mut map = SourceMap::new();
    map.add(name.clone(), Some(path.to_path_buf()), text);
    let at = |offset: usize| {
        let (line, col) = map.files()[0].line_col(offset);
        format!("{name}:{line}:{col}")
    };
    let root = match toml::from_str::<Node>(text) {
        Ok(Node::Table(t)) => t,
        Ok(Node::Leaf) => Vec::new(),
        Err(e) => {
            let offset = e.span().map_or(0, |s| s.start);
            return Err(format!(
                "{}: not a valid parameter file (TOML with dotted keys, as models/fsae.toml): {}",
                at(offset),
                e.message()
            ));
        }
    };
    let mut located = Vec::new();
    spans("", &root, &mut located);
    let find = |key: &str, value: bool| {
        located.iter().find(|(k, _, _)| k == key).map_or_else(
            || name.clone(),
            |(_, ks, vs)| at(if value { vs.start } else { ks.start }),
        )
    };
    crate::problem::check_file_against_set(program, &program.problems[top], (path, text))?;
    let known: Vec<String> = program.params.iter().map(|p| p.key.clone()).collect();
    let mut problems: Vec<usize> = crate::chain::plan(program, top, None, None, None)
        .iter()
        .map(|s| s.problem)
        .collect();
    problems.dedup();
    let mut models: Vec<usize> = Vec::new();
    for pr in problems {
        let m = program.problems[pr].model;
        if models.contains(&m) {
            continue;
        }
        models.push(m);
        let model = &program.models[m];
        let mut values: Vec<f64> = model.params.iter().map(|p| p.default).collect();
        let checked = crate::params::apply_text(&name, text, &model.params, &known, &mut values);
        match checked {
            Ok(()) => {}
            Err(crate::params::ParamError::UnknownKey {
                key, suggestion, ..
            }) => {
                let hint = suggestion.map_or(String::new(), |k| format!(" (did you mean `{k}`?)"));
                return Err(format!(
                    "{}: `{key}` is not a parameter of model `{}`, nor of any model of the files{hint}",
                    find(&key, false),
                    model.name
                ));
            }
            Err(crate::params::ParamError::BadValue { key, message, .. }) => {
                return Err(format!(
                    "{}: `{key}` (a parameter of model `{}`): {message}",
                    find(&key, true),
                    model.name
                ));
            }
            Err(e) => return Err(e.to_string()),
        }
    }
    Ok(())
}
