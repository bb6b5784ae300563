//! Tracks: a track's start, heading, width, margin and segments (straights
//! and arcs), or a centre line from a CSV file (read by the loader, parsed,
//! smoothed and validated here through `vdm-track`), each value checked for
//! its unit and sign. Errors in a track file are reported on the file's line
//! with a label on the `csv` statement. Used by `problem.rs` before the
//! problems that bind the tracks.

use super::problem::M;
use super::{const_value, Globals};
use crate::ast::{self, TrackItemKind, Turn};
use crate::checked;
use crate::diagnostic::{Diagnostic, Severity};
use crate::source::{SourceFile, Span};
use crate::units::Dim;
use vdm_track::{At, PointsDef, TrackError, TrackWarning};

/// The most crossings a track may declare (a figure eight has one; a file
/// whose points are out of order crosses itself hundreds of times).
const MAX_CROSSINGS: usize = 100;

/// The `csv` statement of a track: where it is, the path, open or closed.
struct CsvStatement<'a> {
    span: Span,
    path: &'a str,
    open: bool,
}

/// The checked track of `t`, or `None` (with diagnostics) if a value is wrong.
pub(super) fn track(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    t: &ast::Track,
) -> Option<checked::Track> {
    let errors = |d: &[Diagnostic]| d.iter().filter(|d| d.severity() == Severity::Error).count();
    let before = errors(diags);
    let mut ct = build(g, diags, t)?;
    ct.complete = errors(diags) == before;
    Some(ct)
}

/// [`track`] before it knows whether every statement was accepted.
fn build(g: &Globals, diags: &mut Vec<Diagnostic>, t: &ast::Track) -> Option<checked::Track> {
    let mut ct = checked::Track {
        name: t.name.name.clone(),
        start: (0.0, 0.0),
        heading: 0.0,
        width: f64::NAN,
        margin: 0.0,
        segments: Vec::new(),
        csv: None,
        complete: true,
        span: t.name.span,
    };
    let positive = |diags: &mut Vec<Diagnostic>,
                    e: &ast::Expr,
                    v: Option<(f64, Dim)>,
                    what: &str|
     -> Option<f64> {
        let v = v?.0;
        if !(v.is_finite() && v > 0.0) {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!("{what} must be positive, found {v}"),
            });
            return None;
        }
        Some(v)
    };
    // A length (m) within the sizes the track's arithmetic can hold
    // (`vdm_track::csv::MAX_METRES`; a radius also at least its inverse).
    let sized = |diags: &mut Vec<Diagnostic>, e: &ast::Expr, v: f64, what: &str, min: f64| {
        let (lo, hi) = (min, vdm_track::csv::MAX_METRES);
        if (lo..=hi).contains(&v.abs()) {
            return Some(v);
        }
        diags.push(Diagnostic::BadValue {
            span: e.span,
            message: if v.abs() > hi {
                format!("{what} must be at most {hi:e} m in size, found {v:e} m")
            } else {
                format!("{what} must be at least {lo:e} m, found {v:e} m")
            },
        });
        None
    };
    let mut csv: Option<CsvStatement> = None;
    let (mut start_span, mut piece_span) = (None, None);
    let (mut margin_expr, mut smoothing, mut crossings) = (None, None, None);
    // A bad count of crossings: the file is not checked against another.
    let mut bad_crossings = false;
    for it in &t.items {
        match &it.kind {
            TrackItemKind::Start { x, y, heading } => {
                start_span = Some(it.span);
                let xv = const_value(g, diags, x, Some(M), "the start of a track");
                let yv = const_value(g, diags, y, Some(M), "the start of a track");
                let hv = const_value(g, diags, heading, Some(Dim::ONE), "the heading of a track");
                let xv = xv.and_then(|v| sized(diags, x, v.0, "the start of a track", 0.0));
                let yv = yv.and_then(|v| sized(diags, y, v.0, "the start of a track", 0.0));
                if let (Some(a), Some(b), Some(h)) = (xv, yv, hv) {
                    ct.start = (a, b);
                    ct.heading = h.0;
                }
            }
            TrackItemKind::Width(e) => {
                let v = const_value(g, diags, e, Some(M), "the width of a track");
                ct.width = positive(diags, e, v, "the width of a track")
                    .and_then(|w| sized(diags, e, w, "the width of a track", 0.0))
                    .unwrap_or(1.0);
            }
            TrackItemKind::Margin(e) => {
                margin_expr = Some(e);
                if let Some((v, _)) = const_value(g, diags, e, Some(M), "the margin of a track") {
                    ct.margin = v;
                }
            }
            TrackItemKind::Straight(e) => {
                piece_span.get_or_insert(it.span);
                let v = const_value(g, diags, e, Some(M), "the length of a straight");
                let l = positive(diags, e, v, "the length of a straight");
                if let Some(l) = l.and_then(|l| sized(diags, e, l, "the length of a straight", 0.0))
                {
                    ct.segments.push(checked::Segment::Straight(l));
                }
            }
            TrackItemKind::Arc {
                turn,
                radius,
                angle,
            } => {
                piece_span.get_or_insert(it.span);
                let r = const_value(g, diags, radius, Some(M), "the radius of an arc");
                let min_radius = 1.0 / vdm_track::csv::MAX_METRES;
                let r = positive(diags, radius, r, "the radius of an arc")
                    .and_then(|r| sized(diags, radius, r, "the radius of an arc", min_radius));
                let a = const_value(g, diags, angle, Some(Dim::ONE), "the angle of an arc");
                let a = positive(diags, angle, a, "the angle of an arc");
                let a = match (r, a) {
                    (Some(r), Some(a)) => {
                        sized(diags, angle, r * a, "the length of an arc", 0.0).map(|_| a)
                    }
                    _ => a,
                };
                if let (Some(r), Some(a)) = (r, a) {
                    let angle = if *turn == Turn::Left { a } else { -a };
                    ct.segments.push(checked::Segment::Arc { radius: r, angle });
                }
            }
            TrackItemKind::Csv { path, open } => {
                if let Some(prev) = &csv {
                    diags.push(Diagnostic::Duplicate {
                        span: it.span,
                        name: "csv".into(),
                        previous: prev.span,
                    });
                    continue;
                }
                csv = Some(CsvStatement {
                    span: it.span,
                    path,
                    open: *open,
                });
            }
            TrackItemKind::Smoothing(e) => {
                let what = "the smoothing of a track";
                if let Some((v, _)) = const_value(g, diags, e, Some(M), what) {
                    if !(v.is_finite() && v >= 0.0) {
                        diags.push(Diagnostic::BadValue {
                            span: e.span,
                            message: format!("{what} must be a length >= 0 m, found {v}"),
                        });
                    } else {
                        smoothing = Some((v, it.span));
                    }
                }
            }
            TrackItemKind::Crossings(e) => {
                let what = "the number of crossings of a track";
                match const_value(g, diags, e, Some(Dim::ONE), what) {
                    Some((v, _))
                        if (0.0..=MAX_CROSSINGS as f64).contains(&v) && v.fract() == 0.0 =>
                    {
                        crossings = Some((v as usize, it.span));
                    }
                    Some((v, _)) => {
                        diags.push(Diagnostic::BadValue {
                            span: e.span,
                            message: format!(
                                "{what} must be a whole number from 0 to {MAX_CROSSINGS}, found {v}"
                            ),
                        });
                        bad_crossings = true;
                    }
                    None => bad_crossings = true,
                }
            }
        }
    }
    let Some(st) = csv else {
        for (what, span) in [
            ("smoothing", smoothing.map(|s| s.1)),
            ("crossings", crossings.map(|c| c.1)),
        ] {
            if let Some(span) = span {
                diags.push(Diagnostic::BadValue {
                    span,
                    message: format!("`{what}` applies only to a track from a `csv` file"),
                });
            }
        }
        segment_track(diags, t, &mut ct, piece_span.is_some());
        return Some(ct);
    };
    let conflict = |span: Span, message: &str| Diagnostic::ValueConflict {
        span,
        message: message.into(),
        other: st.span,
        other_label: "the centre line comes from this file".into(),
    };
    let mut ok = !bad_crossings;
    if let Some(span) = start_span {
        diags.push(conflict(
            span,
            "`start` and `heading` cannot be given with `csv`: the file places the centre line",
        ));
        ok = false;
    }
    if let Some(span) = piece_span {
        diags.push(conflict(
            span,
            "a track is made of `straight` and `arc` pieces or of a `csv` file, not both",
        ));
        ok = false;
    }
    if let Some(e) = margin_expr {
        if !(ct.margin.is_finite() && ct.margin >= 0.0) {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!(
                    "the margin of a track must be a length >= 0 m, found {}",
                    ct.margin
                ),
            });
            ok = false;
        }
    }
    if ok {
        let smoothing = smoothing.map_or(vdm_track::DEFAULT_SMOOTHING, |s| s.0);
        ct.csv = csv_track(g, diags, &st, &ct, smoothing, crossings);
    }
    if let Some(c) = &ct.csv {
        let def = c.track.def();
        ct.start = (def.start[0], def.start[1]);
        ct.heading = def.heading;
        ct.width = def.width;
    } else if ct.width.is_nan() {
        ct.width = 0.0;
    }
    Some(ct)
}

/// The checks of a track of pieces after its statements; `pieces`: it has
/// piece statements (each wrong one has its own error).
fn segment_track(
    diags: &mut Vec<Diagnostic>,
    t: &ast::Track,
    ct: &mut checked::Track,
    pieces: bool,
) {
    if ct.width.is_nan() {
        diags.push(Diagnostic::Missing {
            span: t.name.span,
            what: "`width` in this track".into(),
        });
        ct.width = 0.0;
    }
    if ct.segments.is_empty() && !pieces {
        diags.push(Diagnostic::Missing {
            span: t.name.span,
            what: "a `straight`, `arc` or `csv` in this track".into(),
        });
    }
    if 2.0 * ct.margin >= ct.width && ct.width > 0.0 {
        diags.push(Diagnostic::BadValue {
            span: t.name.span,
            message: format!(
                "the margin {} m leaves no road of width {} m",
                ct.margin, ct.width
            ),
        });
    }
}

/// Reads, smooths and checks the track file of `st` (already loaded into
/// the sources); `None` with a diagnostic if it is not a usable centre line.
fn csv_track(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    st: &CsvStatement,
    ct: &checked::Track,
    smoothing: f64,
    crossings: Option<(usize, Span)>,
) -> Option<checked::CsvTrack> {
    let from = g.sources.file(st.span.file);
    let from_path = from
        .path
        .clone()
        .unwrap_or_else(|| std::path::PathBuf::from(&from.name));
    let target = crate::load::track_file(&from_path, st.path);
    let Some(id) = g.sources.find_path(&target) else {
        diags.push(Diagnostic::Io {
            span: st.span,
            path: target.display().to_string(),
            message: "the file was not loaded".into(),
        });
        return None;
    };
    let file = g.sources.file(id);
    let report = |e: TrackError| {
        let place = |at: At| at_span(file, id, at).unwrap_or(st.span);
        Diagnostic::TrackFile {
            span: e.at().map_or(st.span, place),
            message: e.message(),
            statement: st.span,
            related: e.related().map(|(at, what)| (place(at), what.to_string())),
        }
    };
    let width = ct.width.is_finite().then_some(ct.width);
    let mut points = match vdm_track::parse_csv_with(&file.text, width) {
        Ok(p) => p,
        Err(e) => {
            diags.push(report(e));
            return None;
        }
    };
    if ct.width.is_finite() {
        // `width w;` replaces the file's widths by w/2 on each side.
        for p in &mut points.points {
            p.left = ct.width / 2.0;
            p.right = ct.width / 2.0;
        }
    }
    let def = PointsDef {
        points: points.points,
        closed: !st.open,
        smoothing,
        margin: ct.margin,
        crossings: crossings.map_or(0, |c| c.0),
        lines: points.lines,
    };
    match vdm_track::Track::from_points(def) {
        Ok(track) => {
            for w in track.warnings() {
                diags.push(stray(file, id, st, &w));
            }
            Some(checked::CsvTrack {
                path: st.path.to_string(),
                file: file.name.clone(),
                track,
            })
        }
        Err(e @ TrackError::FewerCrossings { .. }) => {
            // No place on the curve: the error is the statement's.
            let mut d = report(e);
            if let (Diagnostic::TrackFile { span, .. }, Some((_, at))) = (&mut d, crossings) {
                *span = at;
            }
            diags.push(d);
            None
        }
        Err(e) => {
            diags.push(report(e));
            None
        }
    }
}

/// The warning of a track that could be built but looks wrong: sizes of
/// another unit than metres, or a curve that strays from its points
/// ([`vdm_track::TrackWarning`]), on the file's line.
fn stray(
    file: &SourceFile,
    id: crate::source::FileId,
    st: &CsvStatement,
    w: &TrackWarning,
) -> Diagnostic {
    let place = |at: At| at_span(file, id, at).unwrap_or(st.span);
    Diagnostic::TrackShape {
        span: w.at().map_or(st.span, place),
        message: w.message(),
        statement: st.span,
        related: w.related().map(|(at, what)| (place(at), what.to_string())),
    }
}

/// The span of a place in a track file: the field at the column (up to the
/// next comma or blank; at a CR, the text up to the next CR), or the line
/// without its end.
fn at_span(file: &SourceFile, id: crate::source::FileId, at: At) -> Option<Span> {
    let line = at.line?;
    let start = file
        .text
        .split_inclusive('\n')
        .take(line.saturating_sub(1))
        .map(str::len)
        .sum::<usize>();
    let rest = file.text.get(start..)?;
    let row = rest.split('\n').next().unwrap_or("");
    let row = row.strip_suffix('\r').unwrap_or(row);
    let (from, to) = match at.column {
        Some(c) => {
            let from = row
                .char_indices()
                .nth(c.saturating_sub(1))
                .map_or(row.len(), |(i, _)| i);
            // At a CR inside the line (CR-only line ends), the would-be
            // line after it, up to the next CR; else the field.
            let len = match row[from..].strip_prefix('\r') {
                Some(rest) => 1 + rest.find('\r').unwrap_or(rest.len()),
                None => row[from..]
                    .find(|ch: char| ch == ',' || ch.is_whitespace())
                    .unwrap_or(row.len() - from),
            };
            (from, from + len.max(usize::from(from < row.len())))
        }
        None => {
            let lead = row.len() - row.trim_start().len();
            (lead, row.trim_end().len().max(lead))
        }
    };
    Some(Span::new(id, start + from, start + to))
}
