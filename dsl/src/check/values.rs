//! The values of a problem that the checker can judge before solving, once
//! every statement is checked: constant values that mean nothing (division
//! by zero, overflow, an infinite fixed value, an empty range), values that
//! contradict a declaration or another statement (an `initial` value outside
//! the variable's `min`/`max` or a `bound`, a `set` value outside the
//! parameter's valid range, a `fix` outside the control's bounds), and
//! statements the solver does not run (a `fix` that varies in time with a
//! free final time, a model variable named `s` or `w` on a track).
//!
//! Only *constant* values are judged: a value that uses a parameter depends
//! on the run (a parameter file may change it), and is checked when the
//! problem is solved.

use super::consteval::{eval_checked, EvalError};
use crate::ast::{self, CondValue, ProblemItemKind};
use crate::checked::{self, CExpr, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// The value of `c` if it uses no parameter (nor anything else): `None` if
/// it depends on the run, `Some(Err)` if it cannot be computed.
fn constant(c: &CExpr) -> Option<Result<f64, String>> {
    if !c.refs().is_empty() {
        return None;
    }
    Some(eval_checked(c, &|_| None).map_err(|e| match e {
        EvalError::Meaningless(m) => m,
        other => other.to_string(),
    }))
}

/// A number with the unit its declaration was written in (values are SI,
/// and declarations are in SI units).
pub(crate) fn qty(v: f64, unit: &str) -> String {
    let n = if v == f64::INFINITY {
        "inf".to_string()
    } else if v == f64::NEG_INFINITY {
        "-inf".to_string()
    } else {
        format!("{v}")
    };
    if unit == "1" || unit.is_empty() || v.is_infinite() {
        n
    } else {
        format!("{n} {unit}")
    }
}

/// One source of bounds on a variable: the interval, where it is written and how to call it.
#[derive(Clone)]
struct Limit {
    lo: f64,
    hi: f64,
    span: Span,
    label: String,
}

/// The variable `name` of the model (or `s`/`w` of the track): its unit as
/// written and the bounds its declaration (or the track) gives it.
fn declared(
    m: &checked::Model,
    track: Option<&checked::Track>,
    name: &str,
) -> Option<(String, Option<Limit>)> {
    if let Some(v) = m
        .states
        .iter()
        .chain(&m.algebraics)
        .chain(&m.controls)
        .find(|v| v.name == name)
    {
        let limit = (v.min.is_some() || v.max.is_some()).then(|| {
            let (lo, hi) = (
                v.min.unwrap_or(f64::NEG_INFINITY),
                v.max.unwrap_or(f64::INFINITY),
            );
            let words: Vec<String> = [("min", v.min), ("max", v.max)]
                .iter()
                .filter_map(|(k, x)| x.map(|x| format!("`{k} = {}`", qty(x, &v.unit_text))))
                .collect();
            Limit {
                lo,
                hi,
                span: v.span,
                label: format!("`{}` is declared with {} here", v.name, words.join(" and ")),
            }
        });
        return Some((v.unit_text.clone(), limit));
    }
    let t = track?;
    match name {
        "w" => {
            let (lo, hi) = t.w_bounds();
            Some((
                "m".into(),
                Some(Limit {
                    lo,
                    hi,
                    span: t.span,
                    label: format!(
                        "track `{}` keeps `w` in [{}, {}] (its width and margin)",
                        t.name,
                        qty(lo, "m"),
                        qty(hi, "m")
                    ),
                }),
            ))
        }
        "s" => Some(("m".into(), None)),
        _ => None,
    }
}

/// The unit `name` is declared in, as written.
fn unit_of(m: &checked::Model, track: Option<&checked::Track>, name: &str) -> String {
    declared(m, track, name).map(|d| d.0).unwrap_or_default()
}

/// The span of the expression of a statement's value, or of the statement.
fn spans_of(kind: &ProblemItemKind, whole: Span) -> (Span, Span) {
    let cond = |v: &CondValue| match v {
        CondValue::Fixed(e) => (e.span, e.span),
        CondValue::Range(a, b) => (a.span, b.span),
    };
    match kind {
        ProblemItemKind::Initial(c) | ProblemItemKind::Final(c) => cond(&c.value),
        ProblemItemKind::Bound(_, a, b) => (a.span, b.span),
        _ => (whole, whole),
    }
}

/// Checks the values of problem `cp` (on model `m`, its statements `items`).
pub(super) fn check(
    m: &checked::Model,
    tracks: &[checked::Track],
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    let track = cp.track.as_ref().and_then(|(i, _, _)| tracks.get(*i));
    names_on_track(m, items, cp, diags);
    params(m, items, cp, diags);
    optimized(m, items, cp, diags);
    fixed(m, items, cp, diags);
    // The constant `bound`s, by variable, to judge the conditions against.
    let mut bounds: Vec<(String, Limit)> = Vec::new();
    for b in &cp.bounds {
        if let Some(l) = range(b, &unit_of(m, track, &b.name), items, diags) {
            bounds.push((
                b.name.clone(),
                Limit {
                    label: format!("`bound {}` here", b.name),
                    ..l
                },
            ));
        }
    }
    for (name, l) in &bounds {
        let Some((unit, Some(d))) = declared(m, track, name) else {
            continue;
        };
        if l.lo > d.hi || l.hi < d.lo {
            diags.push(Diagnostic::ValueConflict {
                span: l.span,
                message: format!(
                    "`bound {name} in [{}, {}]` leaves no value within [{}, {}], the bounds of `{name}`",
                    qty(l.lo, &unit),
                    qty(l.hi, &unit),
                    qty(d.lo, &unit),
                    qty(d.hi, &unit)
                ),
                other: d.span,
                other_label: d.label,
            });
        }
    }
    for (word, conds) in [("initial", &cp.initial), ("final", &cp.final_)] {
        for b in conds {
            let Some(l) = range(b, &unit_of(m, track, &b.name), items, diags) else {
                continue;
            };
            let Some((unit, decl)) = declared(m, track, &b.name) else {
                continue;
            };
            let limits = decl
                .into_iter()
                .chain(
                    bounds
                        .iter()
                        .filter(|(n, _)| *n == b.name)
                        .map(|(_, x)| Limit {
                            label: x.label.clone(),
                            ..*x
                        }),
                );
            for d in limits {
                let message = if b.fixed && l.lo < d.lo {
                    format!(
                        "`{word} {} = {}` is below {}, the lower bound of `{}`",
                        b.name,
                        qty(l.lo, &unit),
                        qty(d.lo, &unit),
                        b.name
                    )
                } else if b.fixed && l.lo > d.hi {
                    format!(
                        "`{word} {} = {}` is above {}, the upper bound of `{}`",
                        b.name,
                        qty(l.lo, &unit),
                        qty(d.hi, &unit),
                        b.name
                    )
                } else if !b.fixed && (l.lo > d.hi || l.hi < d.lo) {
                    format!(
                        "`{word} {} in [{}, {}]` leaves no value within [{}, {}], the bounds of `{}`",
                        b.name,
                        qty(l.lo, &unit),
                        qty(l.hi, &unit),
                        qty(d.lo, &unit),
                        qty(d.hi, &unit),
                        b.name
                    )
                } else {
                    continue;
                };
                diags.push(Diagnostic::ValueConflict {
                    span: l.span,
                    message,
                    other: d.span,
                    other_label: d.label,
                });
                break;
            }
        }
    }
}

/// The constant ends of an `initial`, `final` or `bound` statement (`None`
/// if an end uses a parameter), reporting ends that mean nothing: one that
/// cannot be computed, an infinite fixed value, an empty range.
fn range(
    b: &checked::Bound,
    unit: &str,
    items: &[&ast::ProblemItem],
    diags: &mut Vec<Diagnostic>,
) -> Option<Limit> {
    let item = items.iter().find(|it| it.span == b.span);
    let (lo_span, hi_span) = item
        .map(|it| spans_of(&it.kind, it.span))
        .unwrap_or((b.span, b.span));
    let end = |c: &CExpr, span: Span, diags: &mut Vec<Diagnostic>| match constant(c)? {
        Ok(v) => Some(v),
        Err(why) => {
            diags.push(Diagnostic::BadValue {
                span,
                message: format!("the value for `{}` cannot be computed: {why}", b.name),
            });
            None
        }
    };
    let lo = end(&b.lower, lo_span, diags);
    let hi = if b.fixed {
        lo
    } else {
        end(&b.upper, hi_span, diags)
    };
    let (lo, hi) = (lo?, hi?);
    if b.fixed && !lo.is_finite() {
        diags.push(Diagnostic::BadValue {
            span: lo_span,
            message: format!(
                "a fixed value of `{}` must be a finite number, not {}",
                b.name,
                qty(lo, "")
            ),
        });
        return None;
    }
    if !b.fixed && (lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY) {
        diags.push(Diagnostic::BadValue {
            span: b.span,
            message: format!(
                "the range [{}, {}] of `{}` is empty: its lower end is above its upper end",
                qty(lo, unit),
                qty(hi, unit),
                b.name
            ),
        });
        return None;
    }
    Some(Limit {
        lo,
        hi,
        span: b.span,
        label: String::new(),
    })
}

/// `set p = v;` with a constant `v`: a finite number within the parameter's valid range.
fn params(
    m: &checked::Model,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    for it in items {
        let ProblemItemKind::Set(id, e) = &it.kind else {
            continue;
        };
        let Some(i) = m.params.iter().position(|p| p.name == id.name) else {
            continue;
        };
        let Some((_, c)) = cp.set.iter().rev().find(|(k, _)| *k == i) else {
            continue;
        };
        let p = &m.params[i];
        let v = match constant(c) {
            None => continue,
            Some(Err(why)) => {
                diags.push(Diagnostic::BadValue {
                    span: e.span,
                    message: format!("`set {}` cannot be computed: {why}", p.name),
                });
                continue;
            }
            Some(Ok(v)) => v,
        };
        if !v.is_finite() {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!(
                    "`set {}`: a parameter must be a finite number, not {}",
                    p.name,
                    qty(v, "")
                ),
            });
        } else if let Some(why) = param_range_violation(p, v) {
            diags.push(Diagnostic::ValueConflict {
                span: e.span,
                message: format!("`set {} = {}` is {why}", p.name, qty(v, &p.unit_text)),
                other: p.span,
                other_label: "the valid range is declared here".into(),
            });
        }
    }
}

/// "outside [lo, hi], the valid range of parameter `p` (key `k`)" if value
/// `v` of parameter `p` is outside its declared `min`/`max`.
pub(crate) fn param_range_violation(p: &checked::Param, v: f64) -> Option<String> {
    let lo = p.min.unwrap_or(f64::NEG_INFINITY);
    let hi = p.max.unwrap_or(f64::INFINITY);
    if v >= lo && v <= hi {
        return None;
    }
    Some(format!(
        "outside [{}, {}], the valid range of parameter `{}` (key `{}`)",
        qty(lo, &p.unit_text),
        qty(hi, &p.unit_text),
        p.name,
        p.key
    ))
}

/// `fix u = v;`: a constant `v` must be finite and within the control's
/// bounds; a `v` that varies in time needs a fixed final time.
fn fixed(
    m: &checked::Model,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    for it in items {
        let ProblemItemKind::Fix(id, e) = &it.kind else {
            continue;
        };
        let Some(i) = m.controls.iter().position(|c| c.name == id.name) else {
            continue;
        };
        let Some((_, c)) = cp.fixed.iter().rev().find(|(k, _)| *k == i) else {
            continue;
        };
        let u = &m.controls[i];
        if c.refs().contains(&Ref::Time) {
            if !matches!(cp.time, checked::FinalTime::Fixed(_)) {
                diags.push(Diagnostic::Unsupported {
                    span: it.span,
                    message: format!(
                        "`fix {}` varies in time, which the solver supports only with a fixed final time",
                        u.name
                    ),
                    help: "write `time = T;` in the problem, or hold the control at a value that does not use `time`".into(),
                });
            }
            continue;
        }
        let v = match constant(c) {
            None => continue,
            Some(Err(why)) => {
                diags.push(Diagnostic::BadValue {
                    span: e.span,
                    message: format!("`fix {}` cannot be computed: {why}", u.name),
                });
                continue;
            }
            Some(Ok(v)) => v,
        };
        if !v.is_finite() {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!(
                    "`fix {}`: a held control must be a finite number, not {}",
                    u.name,
                    qty(v, "")
                ),
            });
            continue;
        }
        let (lo, hi) = (
            u.min.unwrap_or(f64::NEG_INFINITY),
            u.max.unwrap_or(f64::INFINITY),
        );
        if v < lo || v > hi {
            diags.push(Diagnostic::ValueConflict {
                span: e.span,
                message: format!(
                    "`fix {} = {}` is outside [{}, {}], the bounds of control `{}`",
                    u.name,
                    qty(v, &u.unit_text),
                    qty(lo, &u.unit_text),
                    qty(hi, &u.unit_text),
                    u.name
                ),
                other: u.span,
                other_label: format!("`{}` is declared here", u.name),
            });
        }
    }
}

/// `optimize p in [lo, hi];`: constant, finite ends with `lo < hi`, within
/// the parameter's valid range; not also `set`; once per parameter.
fn optimized(
    m: &checked::Model,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    for (k, b) in cp.optimize.iter().enumerate() {
        let Some(p) = m.params.iter().find(|p| p.name == b.name) else {
            continue;
        };
        if let Some(first) = cp.optimize[..k].iter().find(|o| o.name == b.name) {
            diags.push(Diagnostic::ValueConflict {
                span: b.span,
                message: format!("`{}` is optimised twice", b.name),
                other: first.span,
                other_label: "first here".into(),
            });
            continue;
        }
        let set = items
            .iter()
            .find(|it| matches!(&it.kind, ProblemItemKind::Set(id, _) if id.name == b.name));
        if let Some(set) = set {
            diags.push(Diagnostic::ValueConflict {
                span: b.span,
                message: format!(
                    "`{}` is optimised here and set to a value by the problem",
                    b.name
                ),
                other: set.span,
                other_label: "the `set`".into(),
            });
            continue;
        }
        let ends = [constant(&b.lower), constant(&b.upper)];
        let [Some(Ok(lo)), Some(Ok(hi))] = ends else {
            diags.push(Diagnostic::BadValue {
                span: b.span,
                message: format!(
                    "the range of `optimize {}` must be two constants (numbers and parameters)",
                    b.name
                ),
            });
            continue;
        };
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            diags.push(Diagnostic::BadValue {
                span: b.span,
                message: format!(
                    "the range of `optimize {}` must be finite with lower < upper, not [{}, {}]",
                    b.name,
                    qty(lo, &p.unit_text),
                    qty(hi, &p.unit_text)
                ),
            });
            continue;
        }
        for v in [lo, hi] {
            if let Some(why) = param_range_violation(p, v) {
                diags.push(Diagnostic::ValueConflict {
                    span: b.span,
                    message: format!(
                        "`optimize {}`: the end {} is {why}",
                        b.name,
                        qty(v, &p.unit_text)
                    ),
                    other: p.span,
                    other_label: "the valid range is declared here".into(),
                });
                break;
            }
        }
    }
}

/// A problem on a track adds `s` and `w`; the solver refuses a model that
/// has a variable of either name.
fn names_on_track(
    m: &checked::Model,
    items: &[&ast::ProblemItem],
    cp: &checked::Problem,
    diags: &mut Vec<Diagnostic>,
) {
    if cp.track.is_none() {
        return;
    }
    let span = items
        .iter()
        .find(|it| matches!(it.kind, ProblemItemKind::Track { .. }))
        .map(|it| it.span)
        .unwrap_or(cp.span);
    for n in ["s", "w"] {
        if let Some(v) = m
            .states
            .iter()
            .chain(&m.algebraics)
            .chain(&m.controls)
            .find(|v| v.name == n)
        {
            diags.push(Diagnostic::ValueConflict {
                span,
                message: format!(
                    "model `{}` has a variable named `{n}`, the name a track gives its {}",
                    m.name,
                    if n == "s" {
                        "distance along the centre line"
                    } else {
                        "lateral offset"
                    }
                ),
                other: v.span,
                other_label: format!(
                    "`{n}` is declared here; rename it to put the model on a track"
                ),
            });
        }
    }
}
