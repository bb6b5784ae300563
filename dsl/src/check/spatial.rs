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
use super::problem::{Once, M};
use super::{const_value, Globals};
use crate::ast::{self, ProblemItemKind};
use crate::checked::{self, Independent, MeshRule, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// The heading state the spatial formulation replaces.
pub const HEADING: &str = "psi";

fn bad(diags: &mut Vec<Diagnostic>, span: Span, message: String) {
    diags.push(Diagnostic::BadValue { span, message });
}

/// Checks `independent`, `periodic` and `mesh` of one problem into `cp`.
pub(super) fn check(
    g: &Globals,
    m: &checked::Model,
    tracks: &[checked::Track],
    diags: &mut Vec<Diagnostic>,
    once: &mut Once,
    items: &[&ast::ProblemItem],
    cp: &mut checked::Problem,
) {
    let mut periodic_span = None;
    let mut independent_span = None;
    let mut mesh_span = None;
    for it in items {
        match &it.kind {
            ProblemItemKind::Mesh(rule, length) if !once.dup(diags, "mesh", it.span) => {
                mesh_span = Some(it.span);
                cp.mesh = mesh_rule(g, diags, rule, length.as_ref());
            }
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
                let mut list: Vec<String> = Vec::new();
                for n in names {
                    let state = m.states.iter().any(|v| v.name == n.name);
                    let pose = cp
                        .track
                        .as_ref()
                        .is_some_and(|(_, x, y)| n.name == *x || n.name == *y);
                    if list.contains(&n.name) {
                        bad(
                            diags,
                            n.span,
                            format!("`{}` is named twice in `periodic`", n.name),
                        );
                    } else if n.name == "w" || (state && !pose) {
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
                    } else if let Some(message) = not_a_state(m, &n.name) {
                        bad(diags, n.span, message);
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
    let spacing = super::spacing::read(g, diags, items);
    if let (Some(sp), Independent::Time) = (&spacing, cp.independent) {
        bad(
            diags,
            sp.span,
            "`intervals every` gives the longest interval along the track: it needs the spatial formulation (add `independent s;`); in time, give the number of intervals".into(),
        );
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
            horizon_on_track(t, items, cp, periodic_span, spacing.as_ref(), diags);
        }
    }
    if let (Some(span), Independent::Time) = (mesh_span, cp.independent) {
        bad(
            diags,
            span,
            "`mesh` lays the intervals along the track: it needs the spatial formulation (add `independent s;`)".into(),
        );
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
                let why = if t.csv.is_some() {
                    "which is an open piece (`csv \"...\" open;`)"
                } else {
                    "which is not closed (its end does not meet its start)"
                };
                bad(
                    diags,
                    span,
                    format!("`periodic` on track `{}`, {why}", t.name),
                );
            }
        }
    }
}

/// `mesh uniform;` or `mesh turning L;` (L a length of at least 0 m).
fn mesh_rule(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    rule: &ast::Ident,
    length: Option<&ast::Expr>,
) -> Option<MeshRule> {
    match (rule.name.as_str(), length) {
        ("uniform", None) => Some(MeshRule::Uniform),
        ("uniform", Some(e)) => {
            bad(
                diags,
                e.span,
                "`mesh uniform` takes no length (`mesh turning L;` weighs the bends)".into(),
            );
            None
        }
        ("turning", None) => {
            bad(
                diags,
                rule.span,
                "`mesh turning` needs its turning length, e.g. `mesh turning 50 m;`".into(),
            );
            None
        }
        ("turning", Some(e)) => {
            let what = "the turning length of a mesh";
            let (v, _) = const_value(g, diags, e, Some(M), what)?;
            if v.is_finite() && v >= 0.0 {
                Some(MeshRule::Turning(v))
            } else {
                bad(
                    diags,
                    e.span,
                    format!("{what} must be a length >= 0 m, found {v}"),
                );
                None
            }
        }
        (other, _) => {
            diags.push(Diagnostic::UnknownChoice {
                span: rule.span,
                what: "mesh rule",
                name: other.to_string(),
                choices: "uniform, turning",
            });
            None
        }
    }
}

/// The horizon of a spatial problem lies on its track (only a closed curve
/// repeats beyond its ends; pieces and open curves continue as straight
/// lines), and on a track of pieces every grid gives each piece in the
/// horizon an interval of its own (the runtime's mesh puts a node where the
/// curvature jumps; with fewer intervals a piece is sampled at no point,
/// and a stadium's arcs vanish). Horizons that depend on parameters are
/// checked when the problem is solved. The grids of `intervals every` are
/// counted here, from the horizon's length.
fn horizon_on_track(
    t: &checked::Track,
    items: &[&ast::ProblemItem],
    cp: &mut checked::Problem,
    periodic_span: Option<Span>,
    spacing: Option<&super::spacing::Spacing>,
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
        if let Some(sp) = spacing {
            bad(
                diags,
                sp.span,
                "`intervals every` needs a horizon known when the file is checked (here `initial s` or `final s` depends on a parameter): give the number of intervals".into(),
            );
        }
        return;
    };
    let s0 = if s0.is_nan() { 0.0 } else { s0 };
    let s1 = if s1.is_nan() { s0 + t.length() } else { s1 };
    // The span of the first `initial s` (or `final s`, or either) statement.
    let condition_span = |initial: bool, fin: bool| {
        items.iter().find_map(|it| match &it.kind {
            ProblemItemKind::Initial(c) if initial && c.name.name == "s" => Some(it.span),
            ProblemItemKind::Final(c) if fin && c.name.name == "s" => Some(it.span),
            _ => None,
        })
    };
    if s1 <= s0 {
        let span = condition_span(false, true)
            .or_else(|| condition_span(true, false))
            .unwrap_or(cp.span);
        bad(
            diags,
            span,
            format!(
                "the horizon from s = {} m to s = {} m is empty: `final s` must be greater than `initial s`",
                checked::metres(s0),
                checked::metres(s1)
            ),
        );
        return;
    }
    if let Some(sp) = spacing {
        super::spacing::counts(diags, sp, s1 - s0, cp);
    }
    let Some((covers, pieces)) = with_track(t, |tr| {
        (tr.covers(s0, s1), 1 + tr.breakpoints_between(s0, s1).len())
    }) else {
        return;
    };
    if !covers {
        let span = condition_span(true, true).unwrap_or(cp.span);
        bad(
            diags,
            span,
            format!(
                "the horizon from s = {} m to s = {} m leaves track `{}`, which runs from s = 0 m to s = {} m (only a closed track from a CSV file repeats beyond its ends)",
                checked::metres(s0),
                checked::metres(s1),
                t.name,
                checked::metres(t.length())
            ),
        );
        return;
    }
    if let (Some(periodic), true) = (periodic_span, closed(t)) {
        if let Err(laps) = checked::whole_laps(s1 - s0, t.length()) {
            // The horizon's statements make the lap partial (without them
            // it is one lap).
            let span = condition_span(false, true)
                .or_else(|| condition_span(true, false))
                .unwrap_or(periodic);
            bad(
                diags,
                span,
                checked::periodic_horizon_message(s1 - s0, t.length(), laps),
            );
        }
    }
    let span = items
        .iter()
        .find(|it| {
            matches!(
                it.kind,
                ProblemItemKind::Intervals { .. } | ProblemItemKind::IntervalsEvery { .. }
            )
        })
        .map_or(cp.span, |it| it.span);
    let fewest = cp
        .intervals_after
        .iter()
        .chain(std::iter::once(&cp.intervals))
        .copied()
        .min()
        .unwrap_or(cp.intervals);
    let points = t.csv.as_ref().and_then(|c| c.track.points());
    if let Some((length, spacing)) =
        points.and_then(|d| checked::coarse_mesh(s1 - s0, fewest, t.length(), d.points.len()))
    {
        diags.push(Diagnostic::CoarseMesh {
            span,
            problem: cp.name.clone(),
            track: t.name.clone(),
            intervals: fewest,
            length,
            spacing,
        });
    }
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

/// Why `name` cannot be in a `periodic` list when it names something of
/// the model or the formulation other than a state (`None`: nothing known).
fn not_a_state(m: &checked::Model, name: &str) -> Option<String> {
    const NAMES: &str = "`periodic` names states of the model, or `w`";
    let what = if m.controls.iter().any(|v| v.name == name) {
        "a control (each interval has its own)"
    } else if m.algebraics.iter().any(|v| v.name == name) {
        "an algebraic variable (it follows the states and controls)"
    } else if name == "time" {
        return Some(format!(
            "the time is not periodic (it grows by the lap time): {NAMES}"
        ));
    } else if name == "s" {
        "the independent variable"
    } else if name == "xi" {
        return Some(format!(
            "name the heading `psi` in `periodic`: the relative heading `xi` is the formulation's ({NAMES})"
        ));
    } else {
        return None;
    };
    Some(format!("`{name}` is {what}: {NAMES}"))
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
/// solution of one cannot start the other (its grid is in the other
/// variable); between problems on different tracks, a warning.
pub(super) fn guess_chains(
    problems: &[checked::Problem],
    tracks: &[checked::Track],
    diags: &mut Vec<Diagnostic>,
) {
    let track_of = |p: &checked::Problem| p.track.as_ref().and_then(|(i, _, _)| tracks.get(*i));
    for p in problems {
        if let checked::Guess::From(other) = &p.guess {
            if let Some(q) = problems.iter().find(|q| &q.name == other) {
                if let (Some(a), Some(b)) = (track_of(p), track_of(q)) {
                    if a.name != b.name && p.independent == q.independent {
                        diags.push(Diagnostic::GuessTrack {
                            span: p.span,
                            problem: p.name.clone(),
                            track: a.name.clone(),
                            guess: q.name.clone(),
                            guess_track: b.name.clone(),
                        });
                    }
                }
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
