//! Tracks and problems: geometry of tracks, and for each problem its model,
//! track binding, parameter overrides, fixed controls, boundary conditions,
//! objective, time, grid, scheme and guess chain.

use std::collections::HashMap;

use super::expr::{ExprChecker, Mode, Scope, Sym};
use super::{const_value, Globals};
use crate::ast::{self, CondValue, ObjAtom, ProblemItemKind};
use crate::checked::{self, CExpr, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::units::Dim;

/// The dimension of a length (m).
pub(super) const M: Dim = Dim([
    crate::units::Ratio { num: 0, den: 1 },
    crate::units::Ratio { num: 1, den: 1 },
    crate::units::Ratio { num: 0, den: 1 },
    crate::units::Ratio { num: 0, den: 1 },
    crate::units::Ratio { num: 0, den: 1 },
    crate::units::Ratio { num: 0, den: 1 },
    crate::units::Ratio { num: 0, den: 1 },
]);

fn seconds() -> Dim {
    Dim::of(0, 0, 1, 0, 0)
}

/// Checks tracks, then problems.
pub(crate) fn check_all(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    models: &[checked::Model],
    model_spans: &HashMap<String, Span>,
    tracks: &[&ast::Track],
    problems: &[&ast::Problem],
) -> (Vec<checked::Track>, Vec<checked::Problem>) {
    let mut out_tracks = Vec::new();
    let mut spans: HashMap<String, Span> = HashMap::new();
    for t in tracks {
        if let Some(prev) = spans.get(&t.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: t.name.span,
                name: t.name.name.clone(),
                previous: *prev,
            });
            continue;
        }
        spans.insert(t.name.name.clone(), t.name.span);
        if let Some(ct) = super::track::track(g, diags, t) {
            out_tracks.push(ct);
        }
    }
    let mut out = Vec::new();
    let mut pspans: HashMap<String, Span> = HashMap::new();
    for p in problems {
        if let Some(prev) = pspans.get(&p.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: p.name.span,
                name: p.name.name.clone(),
                previous: *prev,
            });
            continue;
        }
        pspans.insert(p.name.name.clone(), p.name.span);
        let Some(items) = flatten(p, problems, diags, &mut Vec::new()) else {
            continue;
        };
        if let Some(cp) = problem(
            g,
            diags,
            models,
            model_spans,
            &out_tracks,
            &spans,
            p,
            &items,
        ) {
            out.push(cp);
        }
    }
    for (p, ast_p) in out.iter().zip(
        problems
            .iter()
            .filter(|q| pspans.get(&q.name.name) == Some(&q.name.span)),
    ) {
        if let checked::Guess::From(n) = &p.guess {
            if !pspans.contains_key(n) {
                let span = ast_p
                    .items
                    .iter()
                    .find(|i| matches!(i.kind, ProblemItemKind::Guess(_)))
                    .map(|i| i.span)
                    .unwrap_or(p.span);
                let names: Vec<String> = pspans.keys().cloned().collect();
                diags.push(Diagnostic::Undeclared {
                    span,
                    name: n.clone(),
                    suggestion: super::expr::suggest(n, &names),
                    hint: Some("`guess from` names a problem".into()),
                });
            }
        }
    }
    // `guess from` chains must end.
    for p in &out {
        let mut seen = vec![p.name.clone()];
        let mut cur = p;
        while let checked::Guess::From(next) = &cur.guess {
            if seen.contains(next) {
                diags.push(Diagnostic::GuessCycle {
                    span: p.span,
                    problem: p.name.clone(),
                });
                break;
            }
            seen.push(next.clone());
            match out.iter().find(|q| &q.name == next) {
                Some(q) => cur = q,
                None => break,
            }
        }
    }
    (out_tracks, out)
}

/// Names a problem's expressions see: the model's parameters and lets,
/// the globals' constants, and `track_length`.
struct ProblemScope<'a> {
    g: &'a Globals,
    m: &'a checked::Model,
    track_length: Option<f64>,
    unknowns: bool,
}

impl Scope for ProblemScope<'_> {
    fn get(&self, name: &str) -> Option<Sym> {
        if name == "track_length" {
            if let Some(l) = self.track_length {
                return Some(Sym::Const(l, M));
            }
        }
        if let Some(i) = self.m.params.iter().position(|p| p.name == name) {
            return Some(Sym::Value(
                Ref::Param(i),
                self.m.params[i].unit,
                "parameter",
            ));
        }
        if self.unknowns {
            let m = self.m;
            if let Some(i) = m.states.iter().position(|v| v.name == name) {
                return Some(Sym::Value(Ref::State(i), m.states[i].unit, "state"));
            }
            if let Some(i) = m.algebraics.iter().position(|v| v.name == name) {
                return Some(Sym::Value(
                    Ref::Algebraic(i),
                    m.algebraics[i].unit,
                    "algebraic unknown",
                ));
            }
            if let Some(i) = m.controls.iter().position(|v| v.name == name) {
                return Some(Sym::Value(Ref::Control(i), m.controls[i].unit, "control"));
            }
            if let Some(i) = m.lets.iter().position(|v| v.name == name) {
                return Some(Sym::Value(Ref::Let(i), m.lets[i].unit, "let"));
            }
        }
        match self.g.get(name) {
            // A parameter the model does not use has no value in a run of it.
            Some(Sym::Value(Ref::Param(_), _, _)) => None,
            Some(Sym::Func(..)) if !self.unknowns => None,
            other => other,
        }
    }
    fn names(&self) -> Vec<String> {
        let mut v = self.g.names();
        v.extend(self.m.params.iter().map(|p| p.name.clone()));
        if self.unknowns {
            v.extend(
                self.m
                    .states
                    .iter()
                    .chain(&self.m.algebraics)
                    .chain(&self.m.controls)
                    .map(|x| x.name.clone()),
            );
            v.extend(self.m.lets.iter().map(|x| x.name.clone()));
        }
        v
    }
}

/// A target of a boundary condition: its unit, or an error.
fn target(
    m: &checked::Model,
    has_track: bool,
    id: &ast::Ident,
    diags: &mut Vec<Diagnostic>,
) -> Option<Dim> {
    if has_track
        && (id.name == "s" || id.name == "w")
        && !m
            .states
            .iter()
            .chain(&m.algebraics)
            .any(|v| v.name == id.name)
    {
        return Some(M);
    }
    if let Some(v) = m
        .states
        .iter()
        .chain(&m.algebraics)
        .chain(&m.controls)
        .find(|v| v.name == id.name)
    {
        return Some(v.unit);
    }
    let what = if m.params.iter().any(|p| p.name == id.name) {
        Some("parameter")
    } else if m.lets.iter().any(|p| p.name == id.name) {
        Some("let")
    } else {
        None
    };
    match what {
        Some(found) => diags.push(Diagnostic::WrongKind {
            span: id.span,
            name: id.name.clone(),
            expected: "a state, algebraic unknown or control",
            found,
        }),
        None => {
            let mut names: Vec<String> = m
                .states
                .iter()
                .chain(&m.algebraics)
                .chain(&m.controls)
                .map(|v| v.name.clone())
                .collect();
            if has_track {
                names.extend(["s".to_string(), "w".to_string()]);
            }
            let hint = if !has_track && (id.name == "s" || id.name == "w") {
                Some("`s` and `w` exist once the problem has a `track`".into())
            } else {
                None
            };
            diags.push(Diagnostic::Undeclared {
                span: id.span,
                name: id.name.clone(),
                suggestion: super::expr::suggest(&id.name, &names),
                hint,
            });
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn problem(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    models: &[checked::Model],
    model_spans: &HashMap<String, Span>,
    tracks: &[checked::Track],
    track_spans: &HashMap<String, Span>,
    p: &ast::Problem,
    items: &[&ast::ProblemItem],
) -> Option<checked::Problem> {
    let mut once: HashMap<&'static str, Span> = HashMap::new();
    let mut dup = |diags: &mut Vec<Diagnostic>, key: &'static str, span: Span| -> bool {
        if let Some(prev) = once.get(key) {
            diags.push(Diagnostic::Duplicate {
                span,
                name: key.to_string(),
                previous: *prev,
            });
            return true;
        }
        once.insert(key, span);
        false
    };
    // The model and the track first: everything else is relative to them.
    let mut model = None;
    let mut track_ref: Option<(usize, String, String)> = None;
    for it in items {
        match &it.kind {
            ProblemItemKind::Model(id) => {
                if dup(diags, "model", it.span) {
                    continue;
                }
                match models.iter().position(|m| m.name == id.name) {
                    Some(i) => model = Some(i),
                    None if model_spans.contains_key(&id.name) => return None,
                    None => {
                        let names: Vec<String> = model_spans.keys().cloned().collect();
                        diags.push(Diagnostic::Undeclared {
                            span: id.span,
                            name: id.name.clone(),
                            suggestion: super::expr::suggest(&id.name, &names),
                            hint: None,
                        });
                        return None;
                    }
                }
            }
            ProblemItemKind::Track { name, on } => {
                if dup(diags, "track", it.span) {
                    continue;
                }
                match tracks.iter().position(|t| t.name == name.name) {
                    Some(i) => {
                        let (x, y) = on
                            .as_ref()
                            .map(|(x, y)| (x.name.clone(), y.name.clone()))
                            .unwrap_or(("X".into(), "Y".into()));
                        track_ref = Some((i, x, y));
                    }
                    None if track_spans.contains_key(&name.name) => return None,
                    None => {
                        let names: Vec<String> = track_spans.keys().cloned().collect();
                        diags.push(Diagnostic::Undeclared {
                            span: name.span,
                            name: name.name.clone(),
                            suggestion: super::expr::suggest(&name.name, &names),
                            hint: None,
                        });
                        return None;
                    }
                }
            }
            _ => {}
        }
    }
    let Some(mi) = model else {
        diags.push(Diagnostic::Missing {
            span: p.name.span,
            what: format!("`model` in problem `{}`", p.name.name),
        });
        return None;
    };
    let m = &models[mi];
    if let Some((_, x, y)) = &track_ref {
        for (n, sp) in [(x, p.name.span), (y, p.name.span)] {
            if !m
                .states
                .iter()
                .chain(&m.algebraics)
                .any(|v| &v.name == n && v.unit == M)
            {
                diags.push(Diagnostic::BadValue {
                    span: sp,
                    message: format!(
                        "the track needs `{n}`, a position (m) of model `{}`",
                        m.name
                    ),
                });
            }
        }
    }
    // A centre line from a file has its length only once the file is read.
    let track_length = track_ref
        .as_ref()
        .and_then(|(i, _, _)| tracks.get(*i))
        .filter(|t| t.csv.is_none())
        .map(|t| t.length());
    let scope = ProblemScope {
        g,
        m,
        track_length,
        unknowns: false,
    };
    let model_scope = ProblemScope {
        g,
        m,
        track_length,
        unknowns: true,
    };
    let has_track = track_ref.is_some();

    let mut cp = checked::Problem {
        name: p.name.name.clone(),
        doc: p.doc.clone(),
        model: mi,
        track: track_ref.clone(),
        set: Vec::new(),
        fixed: Vec::new(),
        initial: Vec::new(),
        final_: Vec::new(),
        bounds: Vec::new(),
        objective: Vec::new(),
        time: checked::FinalTime::Free,
        intervals: 200,
        intervals_after: Vec::new(),
        scheme: "midpoint".into(),
        controls: "constant".into(),
        guess: checked::Guess::Centerline(None),
        span: p.name.span,
    };
    let value =
        |diags: &mut Vec<Diagnostic>, e: &ast::Expr, unit: Dim, what: &'static str| -> CExpr {
            let mut cx = ExprChecker::new(&scope, diags, Mode::parametric(what));
            cx.expect(e, unit, what)
        };
    for it in items {
        match &it.kind {
            ProblemItemKind::Model(_) | ProblemItemKind::Track { .. } => {}
            ProblemItemKind::Set(id, e) => match m.params.iter().position(|q| q.name == id.name) {
                Some(i) => {
                    let v = value(diags, e, m.params[i].unit, "a parameter override");
                    cp.set.push((i, v));
                }
                None => {
                    let names: Vec<String> = m.params.iter().map(|q| q.name.clone()).collect();
                    let hint = Some(format!("model `{}` uses no parameter of this name", m.name));
                    diags.push(Diagnostic::Undeclared {
                        span: id.span,
                        name: id.name.clone(),
                        suggestion: super::expr::suggest(&id.name, &names),
                        hint,
                    });
                }
            },
            ProblemItemKind::Fix(id, e) => {
                match m.controls.iter().position(|c| c.name == id.name) {
                    Some(i) => {
                        let mut cx =
                            ExprChecker::new(&scope, diags, Mode::parametric("a fixed control"));
                        cx.allow_time = true;
                        let v = cx.expect(e, m.controls[i].unit, "the value of a fixed control");
                        cp.fixed.push((i, v));
                    }
                    None => {
                        if let Some(found) = kind_of(m, &id.name) {
                            diags.push(Diagnostic::WrongKind {
                                span: id.span,
                                name: id.name.clone(),
                                expected: "a control",
                                found,
                            });
                        } else {
                            let names: Vec<String> =
                                m.controls.iter().map(|c| c.name.clone()).collect();
                            diags.push(Diagnostic::Undeclared {
                                span: id.span,
                                name: id.name.clone(),
                                suggestion: super::expr::suggest(&id.name, &names),
                                hint: None,
                            });
                        }
                    }
                }
            }
            ProblemItemKind::Initial(c) | ProblemItemKind::Final(c) => {
                let Some(unit) = target(m, has_track, &c.name, diags) else {
                    continue;
                };
                let b = bound(diags, &c.name, &c.value, unit, &value, it.span);
                if matches!(it.kind, ProblemItemKind::Initial(_)) {
                    cp.initial.push(b);
                } else {
                    cp.final_.push(b);
                }
            }
            ProblemItemKind::Bound(id, lo, hi) => {
                let Some(unit) = target(m, has_track, id, diags) else {
                    continue;
                };
                let b = bound(
                    diags,
                    id,
                    &CondValue::Range(lo.clone(), hi.clone()),
                    unit,
                    &value,
                    it.span,
                );
                cp.bounds.push(b);
            }
            ProblemItemKind::Minimize(terms) => {
                if dup(diags, "minimize", it.span) {
                    continue;
                }
                for t in terms {
                    let w = match &t.weight {
                        Some(e) => {
                            let mut cx =
                                ExprChecker::new(g, diags, Mode::constant("an objective weight"));
                            let (c, _) = cx.number(e);
                            super::consteval::eval(&c, &[]).unwrap_or(1.0)
                        }
                        None => 1.0,
                    } * t.sign;
                    match &t.atom {
                        ObjAtom::FinalTime => cp.objective.push(checked::Objective::FinalTime(w)),
                        ObjAtom::Integral(e) | ObjAtom::Terminal(e) => {
                            let mut cx = ExprChecker::new(&model_scope, diags, Mode::model());
                            let (c, _) = cx.number(e);
                            cp.objective
                                .push(if matches!(t.atom, ObjAtom::Integral(_)) {
                                    checked::Objective::Integral(w, c)
                                } else {
                                    checked::Objective::Terminal(w, c)
                                });
                        }
                        ObjAtom::Rate(id) => {
                            match m.controls.iter().position(|c| c.name == id.name) {
                                Some(i) => cp.objective.push(checked::Objective::Rate(w, i)),
                                None => match kind_of(m, &id.name) {
                                    Some(found) => diags.push(Diagnostic::WrongKind {
                                        span: id.span,
                                        name: id.name.clone(),
                                        expected: "a control",
                                        found,
                                    }),
                                    None => diags.push(Diagnostic::Undeclared {
                                        span: id.span,
                                        name: id.name.clone(),
                                        suggestion: None,
                                        hint: None,
                                    }),
                                },
                            }
                        }
                    }
                }
            }
            ProblemItemKind::Time(ts) => {
                if dup(diags, "time", it.span) {
                    continue;
                }
                cp.time = match ts {
                    ast::TimeSpec::Free => checked::FinalTime::Free,
                    ast::TimeSpec::Fixed(e) => {
                        match const_value(g, diags, e, Some(seconds()), "the final time") {
                            Some((v, _)) if v > 0.0 => checked::FinalTime::Fixed(v),
                            Some((v, _)) => {
                                diags.push(Diagnostic::BadValue {
                                    span: e.span,
                                    message: format!("the final time must be positive, found {v}"),
                                });
                                checked::FinalTime::Free
                            }
                            None => checked::FinalTime::Free,
                        }
                    }
                    ast::TimeSpec::Range(a, b) => {
                        let lo =
                            const_value(g, diags, a, Some(seconds()), "a bound of the final time")
                                .map(|x| x.0);
                        let hi =
                            const_value(g, diags, b, Some(seconds()), "a bound of the final time")
                                .map(|x| x.0);
                        match (lo, hi) {
                            (Some(l), Some(h)) if l <= h => checked::FinalTime::Range(l, h),
                            (Some(l), Some(h)) => {
                                diags.push(Diagnostic::BadValue {
                                    span: it.span,
                                    message: format!("empty range of final times: {l} > {h}"),
                                });
                                checked::FinalTime::Free
                            }
                            _ => checked::FinalTime::Free,
                        }
                    }
                };
            }
            ProblemItemKind::Intervals { n, after } => {
                if dup(diags, "intervals", it.span) {
                    continue;
                }
                let mut ok = *n >= 1 && *n <= 1_000_000;
                let mut prev = 0;
                for a in after {
                    ok &= *a > prev && *a < *n;
                    prev = *a;
                }
                if !ok {
                    diags.push(Diagnostic::BadValue {
                        span: it.span,
                        message: "`intervals N after A, B` needs 1 <= A < B < ... < N <= 1000000"
                            .into(),
                    });
                }
                cp.intervals = *n as usize;
                cp.intervals_after = after.iter().map(|a| *a as usize).collect();
            }
            ProblemItemKind::Scheme(id) => {
                if dup(diags, "scheme", it.span) {
                    continue;
                }
                if checked::SCHEMES.split(", ").any(|s| s == id.name) {
                    cp.scheme = id.name.clone();
                } else {
                    diags.push(Diagnostic::UnknownChoice {
                        span: id.span,
                        what: "scheme",
                        name: id.name.clone(),
                        choices: checked::SCHEMES,
                    });
                }
            }
            ProblemItemKind::Controls(id) => {
                if dup(diags, "controls", it.span) {
                    continue;
                }
                if id.name == "constant" || id.name == "linear" {
                    cp.controls = id.name.clone();
                } else {
                    diags.push(Diagnostic::UnknownChoice {
                        span: id.span,
                        what: "control interpolation",
                        name: id.name.clone(),
                        choices: "constant, linear",
                    });
                }
            }
            ProblemItemKind::Guess(gs) => {
                if dup(diags, "guess", it.span) {
                    continue;
                }
                cp.guess = match gs {
                    ast::Guess::File(f, _) => checked::Guess::File(f.clone()),
                    ast::Guess::From(id) => checked::Guess::From(id.name.clone()),
                    ast::Guess::Centerline(attrs) => {
                        let mut speed = None;
                        for a in attrs {
                            if a.key.name == "speed" {
                                speed = const_value(
                                    g,
                                    diags,
                                    &a.value,
                                    Some(Dim::of(0, 1, -1, 0, 0)),
                                    "the guess speed",
                                )
                                .map(|x| x.0);
                            } else {
                                diags.push(Diagnostic::UnknownAttribute {
                                    span: a.key.span,
                                    name: a.key.name.clone(),
                                    allowed: "speed",
                                });
                            }
                        }
                        checked::Guess::Centerline(speed)
                    }
                };
            }
        }
    }
    Some(cp)
}

/// What a statement sets: statements with the same key replace each other.
fn key(k: &ProblemItemKind) -> String {
    match k {
        ProblemItemKind::Model(_) => "model".into(),
        ProblemItemKind::Track { .. } => "track".into(),
        ProblemItemKind::Set(n, _) => format!("set {}", n.name),
        ProblemItemKind::Fix(n, _) => format!("fix {}", n.name),
        ProblemItemKind::Initial(c) => format!("initial {}", c.name.name),
        ProblemItemKind::Final(c) => format!("final {}", c.name.name),
        ProblemItemKind::Bound(n, ..) => format!("bound {}", n.name),
        ProblemItemKind::Minimize(_) => "minimize".into(),
        ProblemItemKind::Time(_) => "time".into(),
        ProblemItemKind::Intervals { .. } => "intervals".into(),
        ProblemItemKind::Scheme(_) => "scheme".into(),
        ProblemItemKind::Controls(_) => "controls".into(),
        ProblemItemKind::Guess(_) => "guess".into(),
    }
}

/// The base's statements, then this problem's, each replacing the base's of the same key.
fn flatten<'a>(
    p: &'a ast::Problem,
    all: &[&'a ast::Problem],
    diags: &mut Vec<Diagnostic>,
    chain: &mut Vec<String>,
) -> Option<Vec<&'a ast::ProblemItem>> {
    let mut out: Vec<&ast::ProblemItem> = Vec::new();
    if let Some(base) = &p.extends {
        if chain.contains(&base.name) || base.name == p.name.name {
            diags.push(Diagnostic::ExtendsCycle {
                span: base.span,
                model: p.name.name.clone(),
            });
            return None;
        }
        let Some(bp) = all.iter().find(|x| x.name.name == base.name) else {
            let names: Vec<String> = all.iter().map(|x| x.name.name.clone()).collect();
            diags.push(Diagnostic::Undeclared {
                span: base.span,
                name: base.name.clone(),
                suggestion: super::expr::suggest(&base.name, &names),
                hint: Some("`extends` names a problem here".into()),
            });
            return None;
        };
        chain.push(p.name.name.clone());
        out = flatten(bp, all, diags, chain)?;
        chain.pop();
    }
    let inherited = out.len();
    let mut own: HashMap<String, Span> = HashMap::new();
    for it in &p.items {
        let k = key(&it.kind);
        if let Some(prev) = own.get(&k) {
            diags.push(Diagnostic::Duplicate {
                span: it.span,
                name: k.clone(),
                previous: *prev,
            });
            continue;
        }
        own.insert(k.clone(), it.span);
        if let Some(i) = out[..inherited].iter().position(|x| key(&x.kind) == k) {
            out[i] = it;
        } else {
            out.push(it);
        }
    }
    Some(out)
}

fn kind_of(m: &checked::Model, name: &str) -> Option<&'static str> {
    if m.states.iter().any(|v| v.name == name) {
        Some("state")
    } else if m.algebraics.iter().any(|v| v.name == name) {
        Some("algebraic unknown")
    } else if m.params.iter().any(|v| v.name == name) {
        Some("parameter")
    } else if m.lets.iter().any(|v| v.name == name) {
        Some("let")
    } else {
        None
    }
}

fn bound(
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    v: &CondValue,
    unit: Dim,
    value: &dyn Fn(&mut Vec<Diagnostic>, &ast::Expr, Dim, &'static str) -> CExpr,
    span: Span,
) -> checked::Bound {
    match v {
        CondValue::Fixed(e) => {
            let c = value(diags, e, unit, "a boundary value");
            checked::Bound {
                name: id.name.clone(),
                lower: c.clone(),
                upper: c,
                fixed: true,
                span,
            }
        }
        CondValue::Range(a, b) => {
            let lo = value(diags, a, unit, "a bound");
            let hi = value(diags, b, unit, "a bound");
            checked::Bound {
                name: id.name.clone(),
                lower: lo,
                upper: hi,
                fixed: false,
                span,
            }
        }
    }
}
