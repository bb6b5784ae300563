//! The one place that turns model names into Rust identifiers.
//!
//! Names from a model (`der(u)`, `Fx11`, `chassis.m`, `type`) become readable
//! identifiers in a chosen case, never a Rust keyword, never starting with a
//! digit, and unique within one [`Namer`] (a clash gets a `_2`, `_3`, ...
//! suffix). This module only makes strings.

use std::collections::HashSet;

/// Rust's strict, reserved and weak keywords, and names that cannot be raw identifiers.
const KEYWORDS: &[&str] = &[
    "as",
    "async",
    "await",
    "break",
    "const",
    "continue",
    "crate",
    "dyn",
    "else",
    "enum",
    "extern",
    "false",
    "fn",
    "for",
    "if",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "return",
    "self",
    "Self",
    "static",
    "struct",
    "super",
    "trait",
    "true",
    "type",
    "unsafe",
    "use",
    "where",
    "while",
    "abstract",
    "become",
    "box",
    "do",
    "final",
    "gen",
    "macro",
    "override",
    "priv",
    "try",
    "typeof",
    "unsized",
    "virtual",
    "yield",
    "union",
    "macro_rules",
];

/// The case of an identifier.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// `snake_case` (functions, locals, modules).
    Snake,
    /// `CamelCase` (types).
    Camel,
    /// `SCREAMING_SNAKE_CASE` (constants).
    Screaming,
}

/// Splits `name` into lowercase words at non-alphanumeric characters and at
/// lower-to-upper case changes (`Fx11` stays one word, `chassisMass` is two).
fn words(name: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut cur = String::new();
    let mut prev_lower = false;
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() {
            if ch.is_ascii_uppercase() && prev_lower && !cur.is_empty() {
                words.push(std::mem::take(&mut cur));
            }
            prev_lower = ch.is_ascii_lowercase() || ch.is_ascii_digit();
            cur.push(ch.to_ascii_lowercase());
        } else {
            prev_lower = false;
            if !cur.is_empty() {
                words.push(std::mem::take(&mut cur));
            }
        }
    }
    if !cur.is_empty() {
        words.push(cur);
    }
    words
}

/// `name` in the case `case`, as a valid identifier that is not a keyword (not yet made unique).
pub fn identifier(name: &str, case: Case) -> String {
    let ws = words(name);
    let mut id = match case {
        Case::Snake => ws.join("_"),
        Case::Screaming => ws.join("_").to_ascii_uppercase(),
        Case::Camel => ws
            .iter()
            .map(|w| {
                let mut c = w.chars();
                match c.next() {
                    Some(f) => f.to_ascii_uppercase().to_string() + c.as_str(),
                    None => String::new(),
                }
            })
            .collect(),
    };
    if id.is_empty() {
        id = match case {
            Case::Camel => "Unnamed".into(),
            Case::Screaming => "UNNAMED".into(),
            Case::Snake => "unnamed".into(),
        };
    }
    if id.starts_with(|c: char| c.is_ascii_digit()) {
        id = match case {
            Case::Camel => format!("N{id}"),
            Case::Screaming => format!("N_{id}"),
            Case::Snake => format!("n_{id}"),
        };
    }
    if KEYWORDS.contains(&id.as_str()) {
        id.push('_');
    }
    id
}

/// Gives unique identifiers within one scope.
#[derive(Clone, Debug, Default)]
pub struct Namer {
    used: HashSet<String>,
}

impl Namer {
    /// A namer with no name taken.
    pub fn new() -> Self {
        Namer::default()
    }

    /// Marks `id` as taken (e.g. a fixed name of the generated code).
    pub fn reserve(&mut self, id: &str) {
        self.used.insert(id.to_string());
    }

    /// A fresh identifier for `name` in case `case`.
    pub fn fresh(&mut self, name: &str, case: Case) -> String {
        let base = identifier(name, case);
        let mut id = base.clone();
        let mut k = 2;
        while self.used.contains(&id) {
            id = match case {
                Case::Camel => format!("{base}{k}"),
                Case::Snake | Case::Screaming => format!("{base}_{k}"),
            };
            k += 1;
        }
        self.used.insert(id.clone());
        id
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readable_valid_unique() {
        assert_eq!(identifier("der(u)", Case::Snake), "der_u");
        assert_eq!(identifier("der(u)", Case::Screaming), "DER_U");
        assert_eq!(identifier("single_track_mf", Case::Camel), "SingleTrackMf");
        assert_eq!(identifier("chassis.m", Case::Snake), "chassis_m");
        assert_eq!(identifier("chassisMass", Case::Snake), "chassis_mass");
        assert_eq!(identifier("Fx11", Case::Snake), "fx11");
        assert_eq!(identifier("type", Case::Snake), "type_");
        assert_eq!(identifier("self", Case::Snake), "self_");
        assert_eq!(identifier("4wheel", Case::Camel), "N4wheel");
        assert_eq!(identifier("()", Case::Snake), "unnamed");
        let mut n = Namer::new();
        n.reserve("v");
        assert_eq!(n.fresh("v", Case::Snake), "v_2");
        assert_eq!(n.fresh("x y", Case::Snake), "x_y");
        assert_eq!(n.fresh("x.y", Case::Snake), "x_y_2");
        assert_eq!(n.fresh("x y", Case::Camel), "XY");
        assert_eq!(n.fresh("x_y", Case::Camel), "XY2");
    }
}
