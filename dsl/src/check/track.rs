//! Tracks: a track's start, heading, width, margin and segments (straights
//! and arcs, or a CSV centre line), each checked for its unit and sign. Used by
//! `problem.rs` before the problems that bind the tracks.

use super::problem::M;
use super::{const_value, Globals};
use crate::ast::{self, TrackItemKind, Turn};
use crate::checked;
use crate::diagnostic::Diagnostic;
use crate::units::Dim;

/// The checked track of `t`, or `None` (with diagnostics) if a value is wrong.
pub(super) fn track(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    t: &ast::Track,
) -> Option<checked::Track> {
    let mut ct = checked::Track {
        name: t.name.name.clone(),
        start: (0.0, 0.0),
        heading: 0.0,
        width: f64::NAN,
        margin: 0.0,
        segments: Vec::new(),
        csv: None,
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
    for it in &t.items {
        match &it.kind {
            TrackItemKind::Start { x, y, heading } => {
                let xv = const_value(g, diags, x, Some(M), "the start of a track");
                let yv = const_value(g, diags, y, Some(M), "the start of a track");
                let hv = const_value(g, diags, heading, Some(Dim::ONE), "the heading of a track");
                if let (Some(a), Some(b), Some(h)) = (xv, yv, hv) {
                    ct.start = (a.0, b.0);
                    ct.heading = h.0;
                }
            }
            TrackItemKind::Width(e) => {
                let v = const_value(g, diags, e, Some(M), "the width of a track");
                ct.width = positive(diags, e, v, "the width of a track").unwrap_or(1.0);
            }
            TrackItemKind::Margin(e) => {
                if let Some((v, _)) = const_value(g, diags, e, Some(M), "the margin of a track") {
                    ct.margin = v;
                }
            }
            TrackItemKind::Straight(e) => {
                let v = const_value(g, diags, e, Some(M), "the length of a straight");
                if let Some(l) = positive(diags, e, v, "the length of a straight") {
                    ct.segments.push(checked::Segment::Straight(l));
                }
            }
            TrackItemKind::Arc {
                turn,
                radius,
                angle,
            } => {
                let r = const_value(g, diags, radius, Some(M), "the radius of an arc");
                let r = positive(diags, radius, r, "the radius of an arc");
                let a = const_value(g, diags, angle, Some(Dim::ONE), "the angle of an arc");
                let a = positive(diags, angle, a, "the angle of an arc");
                if let (Some(r), Some(a)) = (r, a) {
                    let angle = if *turn == Turn::Left { a } else { -a };
                    ct.segments.push(checked::Segment::Arc { radius: r, angle });
                }
            }
            TrackItemKind::Csv(path) => ct.csv = Some(path.clone()),
        }
    }
    if ct.width.is_nan() {
        if ct.csv.is_none() {
            diags.push(Diagnostic::Missing {
                span: t.name.span,
                what: "`width` in this track".into(),
            });
        }
        ct.width = 0.0;
    }
    if ct.segments.is_empty() && ct.csv.is_none() {
        diags.push(Diagnostic::Missing {
            span: t.name.span,
            what: "a `straight`, `arc` or `csv` in this track".into(),
        });
    }
    if ct.csv.is_none() && 2.0 * ct.margin >= ct.width && ct.width > 0.0 {
        diags.push(Diagnostic::BadValue {
            span: t.name.span,
            message: format!(
                "the margin {} m leaves no road of width {} m",
                ct.margin, ct.width
            ),
        });
    }
    Some(ct)
}
