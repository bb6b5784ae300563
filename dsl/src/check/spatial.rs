//! The independent variable of a problem (`independent s;` for the spatial
//! formulation) and its periodic conditions (`periodic;`), checked after the
//! other statements: what the spatial formulation needs of the model and
//! the track, and the statements it cannot honour.
//!
//! In the spatial formulation the model's position `(X, Y)` and heading
//! `psi` become the lateral offset `w` and the heading relative to the
//! centre line; the time becomes a state. So conditions name `s` (fixed
//! start and end only), `w` and `psi` (the heading, converted by the
//! runtime), never `X` or `Y`; a `fix` cannot depend on `time`. The
//! horizon stays on the track, and on a track of pieces every grid gives
//! each piece an interval.

use super::consteval::eval_checked;
use super::problem::Once;
use crate::ast::{self, ProblemItemKind};
use crate::checked::{self, Independent, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// The heading state the spatial formulation replaces.
pub const HEADING: &str = "psi";

fn bad(diags: &mut Vec<Diagnostic>, span: Span, message: String) {
    diags.push(Diagnostic::BadValue { span, message });
}

/// Checks `independent` and `periodic` of one problem into `cp`.
pub(super) fn check(
    m: &checked::Model,
    tracks: &[checked::Track],
    diags: &mut Vec<Diagnostic>,
    once: &mut Once,
    items: &[&ast::ProblemItem],
    cp: &mut checked::Problem,
) {
    let mut periodic_span = None;
    let mut independent_span = None;
    for it in items {
        match &it.kind {
            ProblemItemKind::Independent(id) => {
                if once.dup(diags, "independent", it.span) {
                    continue;
                }
                independent_span = Some(it.span);
                cp.independent = match id.name.as_str() {
                    "s" => Independent::Space,
                    "time" => Independent::Time,
                    other => {
                        bad(
                            diags,
                            id.span,
                            format!("unknown independent variable `{other}` (known: s, time)"),
                        );
                        Independent::Time
                    }
                };
            }
            ProblemItemKind::Periodic(names) => {
                if once.dup(diags, "periodic", it.span) {
                    continue;
                }
                periodic_span = Some(it.span);
                let mut list = Vec::new();
                for n in names {
                    let state = m.states.iter().any(|v| v.name == n.name);
                    let pose = cp
                        .track
                        .as_ref()
                        .is_some_and(|(_, x, y)| n.name == *x || n.name == *y);
                    if n.name == "w" || (state && !pose) {
                        list.push(n.name.clone());
                    } else if pose {
                        bad(
                            diags,
                            n.span,
                            format!(
                                "`{}` is the position: on a closed track it is periodic by construction (name `w` for the lateral offset)",
                                n.name
                            ),
                        );
                    } else {
                        let mut known: Vec<String> =
                            m.states.iter().map(|v| v.name.clone()).collect();
                        known.push("w".into());
                        diags.push(super::expr::undeclared(
                            n.span,
                            &n.name,
                            &known,
                            Some("`periodic` names states of the model, or `w`".into()),
                        ));
                    }
                }
                cp.periodic = Some(list);
            }
            _ => {}
        }
    }
    let track = cp.track.as_ref().and_then(|(i, _, _)| tracks.get(*i));
    if let (Independent::Time, Some(t)) = (cp.independent, track) {
        if t.csv.is_some() {
            bad(
                diags,
                cp.span,
                format!(
                    "track `{}` comes from a CSV file, whose widths vary along the track: solve it in the spatial formulation (add `independent s;`)",
                    t.name
                ),
            );
        }
    }
    if cp.independent == Independent::Space {
        let span = independent_span.unwrap_or(cp.span);
        let Some((_, x, y)) = cp.track.clone() else {
            bad(
                diags,
                span,
                "`independent s` needs a `track` (s is the arc length along it)".into(),
            );
            return;
        };
        if !m.states.iter().any(|v| v.name == HEADING) {
            bad(
                diags,
                span,
                format!(
                    "the spatial formulation needs the heading state `{HEADING}` (rad) of model `{}`",
                    m.name
                ),
            );
        }
        for (x_or_y, role) in [(&x, "position"), (&y, "position")] {
            if !m.states.iter().any(|v| &v.name == x_or_y) {
                bad(
                    diags,
                    span,
                    format!(
                        "the spatial formulation needs `{x_or_y}` as a state ({role}) of model `{}`",
                        m.name
                    ),
                );
            }
        }
        spatial_statements(m, diags, items, cp, &x, &y);
        if let Some(t) = track {
            horizon_on_track(t, items, cp, diags);
        }
    }
    if let Some(span) = periodic_span {
        if cp.independent != Independent::Space {
            bad(
                diags,
                span,
                "`periodic` needs the spatial formulation: add `independent s;`".into(),
            );
        } else if let Some(t) = track {
            // A track with errors of its own (its file or a piece) is
            // neither closed nor open.
            if t.complete && !closed(t) {
                bad(
                    diags,
                    span,
                    format!(
                        "`periodic` on track `{}`, which is not closed (its end does not meet its start)",
                        t.name
                    ),
                );
            }
        }
    }
}

/// The horizon of a spatial problem lies on its track (only a closed curve
/// repeats beyond its ends; pieces and open curves continue as straight
/// lines), and on a track of pieces every grid gives each piece in the
/// horizon an interval of its own (the runtime's mesh puts a node where the
/// curvature jumps; with fewer intervals a piece is sampled at no point,
/// and a stadium's arcs vanish). Horizons that depend on parameters are
/// checked when the problem is solved.
fn horizon_on_track(
    t: &checked::Track,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    // A track with errors of its own has no length to judge against.
    if !t.complete {
        return;
    }
    let end = |list: &[checked::Bound]| match list.iter().find(|b| b.name == "s" && b.fixed) {
        Some(b) => eval_checked(&b.lower, &|_| None).ok(),
        None => Some(f64::NAN),
    };
    let (Some(s0), Some(s1)) = (end(&cp.initial), end(&cp.final_)) else {
        return;
    };
    let s0 = if s0.is_nan() { 0.0 } else { s0 };
    let s1 = if s1.is_nan() { s0 + t.length() } else { s1 };
    let Some((covers, pieces)) = with_track(t, |tr| {
        (tr.covers(s0, s1), 1 + tr.breakpoints_between(s0, s1).len())
    }) else {
        return;
    };
    if !covers {
        let span = items
            .iter()
            .find_map(|it| match &it.kind {
                ProblemItemKind::Initial(c) | ProblemItemKind::Final(c) if c.name.name == "s" => {
                    Some(it.span)
                }
                _ => None,
            })
            .unwrap_or(cp.span);
        bad(
            diags,
            span,
            format!(
                "the horizon from s = {s0} m to s = {s1} m leaves track `{}`, which runs from s = 0 m to s = {:.3} m (only a closed track from a CSV file repeats beyond its ends)",
                t.name,
                t.length()
            ),
        );
        return;
    }
    let span = items
        .iter()
        .find(|it| matches!(it.kind, ProblemItemKind::Intervals { .. }))
        .map_or(cp.span, |it| it.span);
    let fewest = cp
        .intervals_after
        .iter()
        .chain(std::iter::once(&cp.intervals))
        .copied()
        .min()
        .unwrap_or(cp.intervals);
    if fewest < pieces {
        bad(
            diags,
            span,
            format!(
                "a grid of {fewest} intervals cannot give each of the {pieces} pieces of track `{}` an interval of its own in the spatial formulation (the mesh puts a node where the curvature jumps): use at least {pieces}",
                t.name
            ),
        );
    }
}

/// `f` of the track crate's track of `t` (the file's curve, or its pieces
/// placed); `None` if the pieces do not make one.
fn with_track<R>(t: &checked::Track, f: impl FnOnce(&vdm_track::Track) -> R) -> Option<R> {
    if let Some(c) = &t.csv {
        return Some(f(&c.track));
    }
    let pieces = t
        .segments
        .iter()
        .map(|s| match *s {
            checked::Segment::Straight(length) => vdm_track::Piece::Straight { length },
            checked::Segment::Arc { radius, angle } => vdm_track::Piece::Arc { radius, angle },
        })
        .collect();
    let def = vdm_track::TrackDef {
        start: [t.start.0, t.start.1],
        heading: t.heading,
        pieces,
        width: t.width,
        margin: t.margin,
    };
    vdm_track::Track::new(def).ok().map(|tr| f(&tr))
}

/// Statements that the spatial formulation cannot honour.
fn spatial_statements(
    m: &checked::Model,
    diags: &mut Vec<Diagnostic>,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    x: &str,
    y: &str,
) {
    let pose = |n: &str| n == x || n == y;
    for it in items {
        match &it.kind {
            ProblemItemKind::Initial(c) | ProblemItemKind::Final(c) if pose(&c.name.name) => bad(
                diags,
                c.name.span,
                format!(
                    "in the spatial formulation the position is (s, w): give conditions on `s` and `w`, not `{}`",
                    c.name.name
                ),
            ),
            ProblemItemKind::Initial(c) | ProblemItemKind::Final(c)
                if c.name.name == "s" && !matches!(c.value, ast::CondValue::Fixed(_)) =>
            {
                bad(
                    diags,
                    c.name.span,
                    "in the spatial formulation `s` is the independent variable: fix its start and end (`initial s = ...;`, `final s = ...;`)".into(),
                )
            }
            ProblemItemKind::Bound(n, ..) if pose(&n.name) || n.name == "s" || n.name == HEADING => {
                bad(
                    diags,
                    n.span,
                    format!(
                        "in the spatial formulation `bound {}` is not available (the track bounds `w`; `s` is the independent variable)",
                        n.name
                    ),
                )
            }
            ProblemItemKind::Fix(n, _) => {
                let uses_time = cp.fixed.iter().any(|(i, e)| {
                    m.controls.get(*i).is_some_and(|c| c.name == n.name)
                        && e.refs().contains(&Ref::Time)
                });
                if uses_time {
                    bad(
                        diags,
                        n.span,
                        "in the spatial formulation a `fix` cannot depend on `time` (the grid is in s)".into(),
                    );
                }
            }
            _ => {}
        }
    }
}

/// `guess from` between problems of different independent variables: the
/// solution of one cannot start the other (its grid is in the other variable).
pub(super) fn guess_chains(problems: &[checked::Problem], diags: &mut Vec<Diagnostic>) {
    for p in problems {
        if let checked::Guess::From(other) = &p.guess {
            if let Some(q) = problems.iter().find(|q| &q.name == other) {
                if q.independent != p.independent {
                    bad(
                        diags,
                        p.span,
                        format!(
                            "problem `{}` is solved in {} and `{}` in {}: `guess from` needs the same independent variable",
                            p.name,
                            name(p.independent),
                            q.name,
                            name(q.independent)
                        ),
                    );
                }
            }
        }
    }
}

fn name(i: Independent) -> &'static str {
    match i {
        Independent::Time => "time",
        Independent::Space => "s",
    }
}

/// Whether a track is a circuit a lap can be driven on
/// ([`vdm_track::Track::is_circuit`]).
pub(crate) fn closed(t: &checked::Track) -> bool {
    with_track(t, vdm_track::Track::is_circuit).unwrap_or(false)
}
