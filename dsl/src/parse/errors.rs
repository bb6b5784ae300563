//! Syntax errors: the nesting guard, and pest errors turned into diagnostics that name what was expected.

use super::Rule;
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, Span};

/// Deepest nesting the parser accepts in one statement: brackets, `if`
/// expressions (an `else if` chain nests) and chained `^` together.
pub const MAX_NESTING: usize = 128;

/// One open level of the nesting guard.
#[derive(Clone, Copy, PartialEq)]
enum Level {
    /// `(` or `[`.
    Bracket,
    /// `if` before its `then`.
    IfCond,
    /// `if` between `then` and `else`.
    IfThen,
    /// `if` after its `else` (it ends with its bracket, a `,` or the statement).
    IfElse,
}

/// Rejects pathologically nested input before the recursive descent sees
/// it, so that no input can exhaust the stack: the nesting of brackets,
/// `if` expressions and chained `^` at every point of a statement is at most
/// [`MAX_NESTING`]. Comments and strings are skipped. Long flat chains
/// (`a + b + ...`, `- - x`, `not not c`) are the expression builder's to
/// bound (see `MAX_EXPR_DEPTH`).
pub(super) fn nesting_guard(file: FileId, text: &str) -> Result<(), Box<Diagnostic>> {
    let b = text.as_bytes();
    // Open levels, each with the `^` chained at it.
    let mut levels: Vec<(Level, usize)> = Vec::new();
    let mut root_pow = 0usize;
    // The previous token ends an operand (a `-` after it is binary).
    let mut after_operand = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        let mut word: Option<&str> = None;
        match c {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i < b.len() && !(b[i] == b'*' && b.get(i + 1) == Some(&b'/')) {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'"' => {
                i += 1;
                while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
                    i += 1;
                }
                i += 1;
                after_operand = true;
                continue;
            }
            b'0'..=b'9' | b'.' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'_')
                {
                    let e = b[i] == b'e' || b[i] == b'E';
                    i += 1;
                    if e && i < b.len() && (b[i] == b'-' || b[i] == b'+') {
                        i += 1;
                    }
                }
                after_operand = true;
                continue;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                word = Some(&text[start..i]);
            }
            _ => i += 1,
        }
        if c.is_ascii_whitespace() {
            continue;
        }
        let reset_pow = |levels: &mut Vec<(Level, usize)>, root: &mut usize| match levels.last_mut()
        {
            Some(l) => l.1 = 0,
            None => *root = 0,
        };
        let mut opened = false;
        match (c, word) {
            (_, Some(w)) => {
                match w {
                    "if" => {
                        levels.push((Level::IfCond, 0));
                        opened = true;
                    }
                    "then" | "else" => {
                        let (want, next) = if w == "then" {
                            (Level::IfCond, Level::IfThen)
                        } else {
                            (Level::IfThen, Level::IfElse)
                        };
                        // The innermost `if` of this bracket waiting for this
                        // word; the `if`s opened after it are complete.
                        let found = levels
                            .iter()
                            .rposition(|l| l.0 == want || l.0 == Level::Bracket)
                            .filter(|&k| levels[k].0 == want);
                        if let Some(k) = found {
                            levels.truncate(k + 1);
                            levels[k] = (next, 0);
                        }
                    }
                    "and" | "or" | "not" => reset_pow(&mut levels, &mut root_pow),
                    _ => {}
                }
                after_operand = !matches!(w, "if" | "then" | "else" | "and" | "or" | "not");
            }
            (b'(' | b'[', _) => {
                levels.push((Level::Bracket, 0));
                opened = true;
                after_operand = false;
            }
            (b')' | b']', _) => {
                if let Some(k) = levels.iter().rposition(|l| l.0 == Level::Bracket) {
                    levels.truncate(k);
                }
                after_operand = true;
            }
            (b';' | b'{' | b'}', _) => {
                levels.clear();
                root_pow = 0;
                after_operand = false;
            }
            (b',', _) => {
                match levels.iter().rposition(|l| l.0 == Level::Bracket) {
                    Some(k) => levels.truncate(k + 1),
                    None => levels.clear(),
                }
                reset_pow(&mut levels, &mut root_pow);
                after_operand = false;
            }
            (b'^', _) => {
                match levels.last_mut() {
                    Some(l) => l.1 += 1,
                    None => root_pow += 1,
                }
                opened = true;
                after_operand = false;
            }
            (b'-', _) => {
                if after_operand {
                    reset_pow(&mut levels, &mut root_pow);
                }
                after_operand = false;
            }
            _ => {
                reset_pow(&mut levels, &mut root_pow);
                after_operand = false;
            }
        }
        if opened {
            let depth = root_pow + levels.iter().map(|l| 1 + l.1).sum::<usize>();
            if depth > MAX_NESTING {
                let tok = word.unwrap_or(&text[start..start + 1]);
                return Err(Box::new(Diagnostic::Syntax {
                    span: Span::new(file, start, start + tok.len()),
                    expected: vec![],
                    found: format!(
                        "`{tok}` (nested too deeply: at most {MAX_NESTING} levels of brackets, `if` and chained `^` in one statement; an `else if` chain nests too)"
                    ),
                }));
            }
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
        Some(c) => match invisible(c, pos == 0) {
            Some(what) => what,
            None => format!("`{c}`"),
        },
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

/// A reader's name for a character that does not show, or shows as
/// something else, in an editor; `None` for ordinary characters.
pub fn invisible(c: char, at_start: bool) -> Option<String> {
    let name = match c {
        '\u{feff}' if at_start => return Some(
            "a UTF-8 byte-order mark (U+FEFF) at the start of the file: save the file without BOM"
                .into(),
        ),
        '\u{0}' => return Some("a NUL byte (U+0000): is this a binary file?".into()),
        '\u{fffd}' => {
            return Some(
                "a replacement character (U+FFFD), left where the file was not valid UTF-8".into(),
            )
        }
        '\u{feff}' => "a zero-width no-break space (byte-order mark)",
        '\u{a0}' => "a no-break space",
        '\u{ad}' => "a soft hyphen",
        '\u{200b}' => "a zero-width space",
        '\u{200c}' => "a zero-width non-joiner",
        '\u{200d}' => "a zero-width joiner",
        '\u{2060}' => "a word joiner",
        '\u{2028}' => "a line separator",
        '\u{2029}' => "a paragraph separator",
        '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}' => {
            "a text-direction control character"
        }
        '\u{2000}'..='\u{200a}' | '\u{202f}' | '\u{205f}' | '\u{3000}' | '\u{1680}' => {
            "a non-ASCII space"
        }
        '\u{7f}' => "a delete character",
        '\u{1b}' => "an escape character (a terminal colour code?)",
        '\n' | '\r' => return Some("the end of the line".into()),
        '\t' => "a tab",
        c if c.is_control() => "a control character",
        c if c.is_whitespace() => "a non-ASCII space",
        _ => return None,
    };
    Some(format!("{name} (U+{:04X})", c as u32))
}
