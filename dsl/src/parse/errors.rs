//! Syntax errors: the nesting guard, and pest errors turned into diagnostics that name what was expected.

use super::Rule;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};

/// Deepest bracket nesting the parser accepts.
const MAX_DEPTH: usize = 128;
/// Most right-nested operators (`^`, unary `-`, `not`) in one statement.
const MAX_CHAIN: usize = 256;

/// Rejects pathologically nested input before the recursive descent sees it,
/// so that no input can exhaust the stack.
pub(super) fn nesting_guard(file: FileId, text: &str) -> Result<(), Diagnostic> {
    let mut depth = 0usize;
    let mut chain = 0usize;
    let mut prev = ';';
    for (i, c) in text.char_indices() {
        let too_deep = |what: &str| {
            Diagnostic::Syntax {
            span: Span::new(file, i, i + c.len_utf8()),
            expected: vec![],
            found: format!("{what} (nested too deeply: at most {MAX_DEPTH} brackets and {MAX_CHAIN} chained `^`, `-` or `not` per statement)"),
        }
        };
        match c {
            '(' | '[' => {
                depth += 1;
                if depth > MAX_DEPTH {
                    return Err(too_deep("`(`"));
                }
            }
            ')' | ']' => depth = depth.saturating_sub(1),
            ';' | '{' | '}' => chain = 0,
            '^' => chain += 1,
            'n' if text[i..].starts_with("not")
                && !text[i + 3..].starts_with(|x: char| x.is_alphanumeric() || x == '_') =>
            {
                chain += 1
            }
            '-' if matches!(
                prev,
                '(' | '[' | ',' | '=' | '+' | '-' | '*' | '/' | '^' | '<' | '>' | 't' | 'e' | 'n'
            ) =>
            {
                chain += 1
            }
            _ => {}
        }
        if chain > MAX_CHAIN {
            return Err(too_deep(&format!("`{c}`")));
        }
        if !c.is_whitespace() {
            prev = c;
        }
    }
    Ok(())
}

pub(super) fn syntax_error(file: FileId, text: &str, e: pest::error::Error<Rule>) -> Diagnostic {
    let pos = match e.location {
        pest::error::InputLocation::Pos(p) => p,
        pest::error::InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let pest::error::ErrorVariant::ParsingError { positives, .. } = &e.variant {
        for r in positives {
            if let Some(name) = rule_name(*r) {
                if !expected.iter().any(|x| x == name) {
                    expected.push(name.to_string());
                }
            }
        }
    }
    if let Some(attempts) = e.parse_attempts() {
        for t in attempts.expected_tokens() {
            let token = t.to_string();
            let s = format!("`{token}`");
            let comment = token.starts_with("//") || token == "/*" || token == "\"";
            let punctuation = !comment
                && !token.is_empty()
                && !token.contains("..")
                && token
                    .chars()
                    .all(|c| !c.is_alphanumeric() && !c.is_whitespace());
            if punctuation && !expected.contains(&s) {
                expected.push(s);
            }
        }
    }
    // Rule names that only repeat single tokens already listed.
    for (combined, parts) in [
        ("`+` or `-`", ["`+`", "`-`"]),
        ("`*` or `/`", ["`*`", "`/`"]),
    ] {
        if parts.iter().any(|p| expected.iter().any(|e| e == p)) {
            expected.retain(|e| e != combined);
        }
    }
    expected.sort_by_key(|s| {
        (
            !matches!(s.as_str(), "`;`" | "`}`" | "`)`"),
            !s.starts_with('`'),
            s.clone(),
        )
    });
    let rest = text.get(pos..).unwrap_or("");
    let found = match rest.chars().next() {
        None => "end of file".to_string(),
        Some(c) if c.is_alphanumeric() || c == '_' => {
            let w: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            format!("`{w}`")
        }
        Some(c) => format!("`{c}`"),
    };
    let len = if rest.is_empty() {
        0
    } else {
        rest.chars().next().map(|c| c.len_utf8()).unwrap_or(0)
    };
    // A missing `;` at the end of a line is best shown where it is missing.
    let before = text.get(..pos).unwrap_or("");
    let trimmed = before.trim_end();
    if expected.first().map(String::as_str) == Some("`;`") && before[trimmed.len()..].contains('\n')
    {
        if let Some(c) = trimmed.chars().last() {
            let at = trimmed.len() - c.len_utf8();
            return Diagnostic::Syntax {
                span: Span::new(file, at, trimmed.len()),
                expected,
                found,
            };
        }
    }
    Diagnostic::Syntax {
        span: Span::new(file, pos, pos + len),
        expected,
        found,
    }
}

/// A reader's name for a rule in "expected ..." lists.
fn rule_name(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::import | Rule::kw_import => "`import`",
        Rule::group | Rule::kw_group => "`group`",
        Rule::constant_decl | Rule::kw_constant => "`constant`",
        Rule::parameter_decl | Rule::kw_parameter => "`parameter`",
        Rule::function | Rule::kw_function => "`function`",
        Rule::model | Rule::kw_model | Rule::p_model => "`model`",
        Rule::track | Rule::kw_track | Rule::p_track => "`track`",
        Rule::problem | Rule::kw_problem => "`problem`",
        Rule::model_item | Rule::var_decl | Rule::var_kind => "a declaration",
        Rule::let_decl | Rule::kw_let => "`let`",
        Rule::problem_item => "a problem statement",
        Rule::track_item => "a track statement",
        Rule::expr
        | Rule::arith
        | Rule::term
        | Rule::factor
        | Rule::power
        | Rule::comparison
        | Rule::disj
        | Rule::conj
        | Rule::negation
        | Rule::weight
        | Rule::arith_noobj => "an expression",
        Rule::quantity | Rule::number => "a number",
        Rule::integer => "an integer",
        Rule::ident | Rule::name | Rule::label => "a name",
        Rule::unit_expr | Rule::unit_term | Rule::unit_annot => "a unit",
        Rule::unit_suffix | Rule::unit_word | Rule::unit_name => "a unit",
        Rule::string | Rule::description => "a string",
        Rule::add_op => "`+` or `-`",
        Rule::mul_op => "`*` or `/`",
        Rule::cmp_op => "a comparison",
        Rule::rel_op => "`<=`, `>=` or `==`",
        Rule::attributes => "attributes `(...)`",
        Rule::kw_then => "`then`",
        Rule::kw_else => "`else`",
        Rule::kw_in => "`in`",
        Rule::kw_heading => "`heading`",
        Rule::obj_atom | Rule::obj_term | Rule::objective => "an objective term",
        Rule::range => "a range `[lo, hi]`",
        Rule::EOI => "end of file",
        _ => return None,
    })
}
