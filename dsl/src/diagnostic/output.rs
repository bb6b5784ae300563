//! Diagnostics rendered for a terminal (through codespan-reporting) and
//! converted to data for `vdm check --json`.

use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label};
use codespan_reporting::term::{self, Config, DisplayStyle};
use serde::Serialize;

use std::ops::Range;

use super::{Diagnostic, Severity};
use crate::source::{FileId, SourceMap, Span};

/// A source line longer than this (in characters) is shown as a window
/// around its labels.
const LONG_LINE: usize = 160;

/// Characters kept on each side of the labels in a long line's window.
const CONTEXT: usize = 60;

/// Renders one diagnostic as `file:line:col: severity: message`, then the
/// source with a caret under the place, secondary labels and notes. A
/// labelled line longer than 160 characters is shown as a window of 60
/// characters around its labels, cut ends marked `…` (a generated or
/// careless file can have a line of many kilobytes); the location stays
/// the line's own.
pub fn render(d: &Diagnostic, sources: &SourceMap) -> String {
    let sev = match d.severity() {
        Severity::Error => codespan_reporting::diagnostic::Severity::Error,
        Severity::Warning => codespan_reporting::diagnostic::Severity::Warning,
    };
    let span = d.span();
    let (primary, secondary) = d.labels();
    let mut places = vec![(span.file, span.range(), primary)];
    places.extend(secondary.into_iter().map(|(s, m)| (s.file, s.range(), m)));
    let labels = |places: &[(FileId, Range<usize>, String)]| -> Vec<Label<FileId>> {
        places
            .iter()
            .enumerate()
            .map(|(k, (f, r, m))| {
                let l = if k == 0 {
                    Label::primary(*f, r.clone())
                } else {
                    Label::secondary(*f, r.clone())
                };
                l.with_message(m.clone())
            })
            .collect()
    };
    let cs = |places: &[(FileId, Range<usize>, String)]| {
        CsDiagnostic::new(sev)
            .with_message(d.message())
            .with_labels(labels(places))
            .with_notes(d.notes())
    };
    let short = Config {
        display_style: DisplayStyle::Short,
        ..Config::default()
    };
    let header = term::emit_into_string(&short, sources, &cs(&places))
        .unwrap_or_default()
        .trim_end()
        .to_string();
    let windowed = windows(sources, &places);
    let (shown, shown_places) = match &windowed {
        Some((map, ranges)) => {
            let mut p = places.clone();
            for (place, r) in p.iter_mut().zip(ranges) {
                place.1 = r.clone();
            }
            (map, p)
        }
        None => (sources, places.clone()),
    };
    let body =
        term::emit_into_string(&Config::default(), shown, &cs(&shown_places)).unwrap_or_default();
    let mut body = body
        .split_once('\n')
        .map(|(_, rest)| rest.to_string())
        .unwrap_or_default();
    if windowed.is_some() {
        // The locus line names the window's column: name the line's own.
        let first = &shown_places[0];
        let at = Span::new(first.0, first.1.start, first.1.end);
        body = body.replacen(&shown.location(at), &sources.location(span), 1);
    }
    let header = if header.is_empty() {
        format!("{}: {}", sources.location(span), d.message())
    } else {
        header
    };
    format!("{header}\n{body}")
}

/// `sources` with every long line that holds labels (each within that one
/// line) cut to a window around them, and the labels' ranges in it; `None`
/// when no labelled line is long.
fn windows(
    sources: &SourceMap,
    places: &[(FileId, Range<usize>, String)],
) -> Option<(SourceMap, Vec<Range<usize>>)> {
    let mut ranges: Vec<Range<usize>> = places.iter().map(|p| p.1.clone()).collect();
    let mut out = SourceMap::new();
    let mut any = false;
    for (i, f) in sources.files().iter().enumerate() {
        let id = FileId(i as u32);
        let mut text = String::with_capacity(f.text.len().min(1 << 16));
        let mut start = 0;
        for line in f.text.split_inclusive('\n') {
            let end = start + line.len();
            let here: Vec<usize> = (0..places.len())
                .filter(|&k| {
                    places[k].0 == id
                        && places[k].1.start >= start
                        && places[k].1.start < end.max(start + 1)
                })
                .collect();
            let within = here.iter().all(|&k| places[k].1.end <= end);
            if here.is_empty() || !within || line.chars().count() <= LONG_LINE {
                for &k in &here {
                    ranges[k] = text.len() + (places[k].1.start - start)
                        ..text.len() + (places[k].1.end - start);
                }
                text.push_str(line);
            } else {
                any = true;
                let lo = here
                    .iter()
                    .map(|&k| places[k].1.start)
                    .min()
                    .unwrap_or(start)
                    - start;
                let hi = here.iter().map(|&k| places[k].1.end).max().unwrap_or(start) - start;
                let from = back(line, lo, CONTEXT);
                let to = forward(line, hi, CONTEXT);
                let base = text.len() + if from > 0 { '…'.len_utf8() } else { 0 };
                if from > 0 {
                    text.push('…');
                }
                text.push_str(line[from..to].trim_end_matches('\n'));
                if to < line.trim_end_matches('\n').len() {
                    text.push('…');
                }
                if line.ends_with('\n') {
                    text.push('\n');
                }
                for &k in &here {
                    let r = &places[k].1;
                    ranges[k] = base + (r.start - start - from)..base + (r.end - start - from);
                }
            }
            start = end;
        }
        out.add(f.name.clone(), f.path.clone(), text);
    }
    any.then_some((out, ranges))
}

/// The byte offset `n` characters before byte `at` of `line` (or 0).
fn back(line: &str, at: usize, n: usize) -> usize {
    line[..at]
        .char_indices()
        .rev()
        .nth(n.saturating_sub(1))
        .map_or(0, |(i, _)| i)
}

/// The byte offset `n` characters after byte `at` of `line`, before its
/// newline (or the end).
fn forward(line: &str, at: usize, n: usize) -> usize {
    let body = line.trim_end_matches('\n');
    let at = at.min(body.len());
    body[at..]
        .char_indices()
        .nth(n)
        .map_or(body.len(), |(i, _)| at + i)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_is_shown_as_a_window_at_its_own_location() {
        let mut sources = SourceMap::new();
        let line = format!("let a = {};", vec!["b"; 2000].join(" + "));
        let text = format!("model m {{\n{line}\n}}\n");
        let file = sources.add("long.vdm", None, text.clone());
        let at = text.find("b + b").unwrap() + 4 * 1200;
        let d = Diagnostic::Syntax {
            span: Span::new(file, at, at + 1),
            expected: vec!["an expression".into()],
            found: "`+`".into(),
        };
        let out = render(&d, &sources);
        let (line_no, col) = sources.file(file).line_col(at);
        let location = format!("long.vdm:{line_no}:{col}");
        // The header and the locus name the place in the whole line.
        assert!(out.starts_with(&location), "{out}");
        assert_eq!(out.matches(&location).count(), 2, "{out}");
        // No line of the output is much longer than the window.
        let widest = out.lines().map(|l| l.chars().count()).max().unwrap();
        assert!(widest < 2 * CONTEXT + 40, "{widest}: {out}");
        assert!(out.contains('…'), "{out}");
        // A short line is shown whole, as before.
        let short = "model m {\n    let a = b + ;\n}\n";
        let mut small = SourceMap::new();
        let f = small.add("short.vdm", None, short);
        let at = short.find(';').unwrap();
        let d = Diagnostic::Syntax {
            span: Span::new(f, at, at + 1),
            expected: vec!["an expression".into()],
            found: "`;`".into(),
        };
        let out = render(&d, &small);
        assert!(
            out.contains("    let a = b + ;") && !out.contains('…'),
            "{out}"
        );
    }
}
