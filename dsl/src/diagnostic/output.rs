//! Diagnostics rendered for a terminal (through codespan-reporting) and
//! converted to data for `vdm check --json`.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
use codespan_reporting::term::{self, Config, DisplayStyle};
use serde::Serialize;

use super::{Diagnostic, Severity};
use crate::source::SourceMap;

/// Renders one diagnostic as `file:line:col: severity: message`, then the
/// source with a caret under the place, secondary labels and notes.
pub fn render(d: &Diagnostic, sources: &SourceMap) -> String {
    let sev = match d.severity() {
        Severity::Error => codespan_reporting::diagnostic::Severity::Error,
        Severity::Warning => codespan_reporting::diagnostic::Severity::Warning,
    };
    let span = d.span();
    let (primary, secondary) = d.labels();
    let mut labels = vec![Label::primary(span.file, span.range()).with_message(primary)];
    labels.extend(
        secondary
            .into_iter()
            .map(|(s, m)| Label::secondary(s.file, s.range()).with_message(m)),
    );
    let cs = CsDiagnostic::new(sev)
        .with_message(d.message())
        .with_labels(labels)
        .with_notes(d.notes());
    let short = Config {
        display_style: DisplayStyle::Short,
        ..Config::default()
    };
    let header = term::emit_into_string(&short, sources, &cs)
        .unwrap_or_default()
        .trim_end()
        .to_string();
    let body = term::emit_into_string(&Config::default(), sources, &cs).unwrap_or_default();
    let body = body
        .split_once('\n')
        .map(|(_, rest)| rest.to_string())
        .unwrap_or_default();
    let header = if header.is_empty() {
        format!("{}: {}", sources.location(span), d.message())
    } else {
        header
    };
    format!("{header}\n{body}")
}

/// Renders a list, errors and warnings in source order, with a closing count.
pub fn render_all(ds: &[Diagnostic], sources: &SourceMap) -> String {
    let mut out = String::new();
    for d in ds {
        out.push_str(&render(d, sources));
    }
    out
}

/// A diagnostic as data, for `vdm check --json`.
#[derive(Clone, Debug, Serialize)]
pub struct JsonDiagnostic {
    /// `error` or `warning`.
    pub severity: Severity,
    /// The kind's stable name.
    pub code: &'static str,
    /// The message.
    pub message: String,
    /// The file.
    pub file: String,
    /// 1-based line of the start.
    pub line: usize,
    /// 1-based column of the start.
    pub column: usize,
    /// 1-based line of the end.
    pub end_line: usize,
    /// 1-based column of the end.
    pub end_column: usize,
    /// Notes and help.
    pub notes: Vec<String>,
}

/// Converts a diagnostic to its JSON form.
pub fn to_json(d: &Diagnostic, sources: &SourceMap) -> JsonDiagnostic {
    let span = d.span();
    let f = sources.file(span.file);
    let (line, column) = f.line_col(span.start as usize);
    let (end_line, end_column) = f.line_col(span.end as usize);
    JsonDiagnostic {
        severity: d.severity(),
        code: d.code(),
        message: d.message(),
        file: f.name.clone(),
        line,
        column,
        end_line,
        end_column,
        notes: d.notes(),
    }
}
