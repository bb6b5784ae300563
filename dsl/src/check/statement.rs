//! The statements of one problem block after its `model` and `track`:
//! parameter overrides, fixed controls, boundary conditions and bounds,
//! objective, final time, grid, scheme, control interpolation and guess.
//!
//! Each kind of statement has its own pass; [`all`] runs them in statement
//! order, so diagnostics come out in source order. The names the statements
//! see are given by [`Ctx`].

use super::expr::{ExprChecker, Mode, Scope, Sym};
use super::problem::{Once, M};
use super::{const_value, Globals};
use crate::ast::{self, CondValue, ObjAtom, ProblemItemKind};
use crate::checked::{self, CExpr, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::units::Dim;

/// The dimension of a time (s).
fn seconds() -> Dim {
    Dim::of(0, 0, 1, 0, 0)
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
    fn hidden(&self, name: &str) -> Option<String> {
        matches!(self.g.get(name), Some(Sym::Value(Ref::Param(_), _, _))).then(|| {
            format!(
                "`{name}` is a parameter that model `{}` does not use, so it has no value in a run of it: \
                 a problem's values may use the model's parameters and constants; use `{name}` in the model, \
                 or write its value here",
                self.m.name
            )
        })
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
            diags.push(super::expr::undeclared(id.span, &id.name, &names, hint));
        }
    }
    None
}

/// What a problem's statements are checked against: the globals, the
/// problem's model, whether it has a track, and the two scopes of names.
pub(super) struct Ctx<'a> {
    g: &'a Globals,
    m: &'a checked::Model,
    has_track: bool,
    /// Parameters and constants: for values fixed before a run.
    scope: ProblemScope<'a>,
    /// Also the model's unknowns and lets: for objective integrands and terminal terms.
    model_scope: ProblemScope<'a>,
}

impl<'a> Ctx<'a> {
    /// The context of a problem on model `m`, on the track `track` (an index into `tracks`) if any.
    pub(super) fn new(
        g: &'a Globals,
        m: &'a checked::Model,
        tracks: &[checked::Track],
        track: Option<&(usize, String, String)>,
    ) -> Self {
        // A centre line from a file has the length of its smoothed curve.
        let track_length = track
            .and_then(|(i, _, _)| tracks.get(*i))
            .map(|t| t.length());
        Ctx {
            g,
            m,
            has_track: track.is_some(),
            scope: ProblemScope {
                g,
                m,
                track_length,
                unknowns: false,
            },
            model_scope: ProblemScope {
                g,
                m,
                track_length,
                unknowns: true,
            },
        }
    }

    /// A value of unit `unit` from parameters and constants (`what` names it in errors).
    fn value(
        &self,
        diags: &mut Vec<Diagnostic>,
        e: &ast::Expr,
        unit: Dim,
        what: &'static str,
    ) -> CExpr {
        let mut cx = ExprChecker::new(&self.scope, diags, Mode::parametric(what));
        cx.expect(e, unit, what)
    }
}

/// Checks every statement but `model` and `track`, in order, into `cp`.
pub(super) fn all(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    once: &mut Once,
    items: &[&ast::ProblemItem],
    cp: &mut checked::Problem,
) {
    for it in items {
        match &it.kind {
            ProblemItemKind::Model(_)
            | ProblemItemKind::Track { .. }
            | ProblemItemKind::Independent(_)
            | ProblemItemKind::Mesh(..)
            | ProblemItemKind::Periodic(_) => {}
            ProblemItemKind::Set(id, e) => set(cx, diags, id, e, cp),
            ProblemItemKind::Optimize(id, lo, hi) => optimize(cx, diags, id, lo, hi, it.span, cp),
            ProblemItemKind::Fix(id, e) => fix(cx, diags, id, e, cp),
            ProblemItemKind::Initial(c) => {
                cp.initial
                    .extend(condition(cx, diags, &c.name, &c.value, it.span));
            }
            ProblemItemKind::Final(c) => {
                cp.final_
                    .extend(condition(cx, diags, &c.name, &c.value, it.span));
            }
            ProblemItemKind::Bound(id, lo, hi) => {
                let v = CondValue::Range(lo.clone(), hi.clone());
                cp.bounds.extend(condition(cx, diags, id, &v, it.span));
            }
            ProblemItemKind::Minimize(terms) => {
                if !once.dup(diags, "minimize", it.span) {
                    objective(cx, diags, terms, cp);
                }
            }
            ProblemItemKind::Time(ts) => {
                if !once.dup(diags, "time", it.span) {
                    cp.time = final_time(cx.g, diags, ts, it.span);
                }
            }
            ProblemItemKind::Intervals { n, after } => {
                if !once.dup(diags, "intervals", it.span) {
                    intervals(diags, *n, after, it.span, cp);
                }
            }
            // The counts come from the horizon's length (`spatial.rs`).
            ProblemItemKind::IntervalsEvery { .. } => {
                once.dup(diags, "intervals", it.span);
            }
            ProblemItemKind::Scheme(id) => {
                if !once.dup(diags, "scheme", it.span) {
                    scheme(diags, id, cp);
                }
            }
            ProblemItemKind::Controls(id) => {
                if !once.dup(diags, "controls", it.span) {
                    controls(diags, id, cp);
                }
            }
            ProblemItemKind::Guess(gs) => {
                if !once.dup(diags, "guess", it.span) {
                    (cp.guess, cp.guess_profile) = guess(cx.g, diags, gs, it.span);
                }
            }
        }
    }
    conditions_at_points(cx.m, diags, cp);
}

/// An algebraic unknown exists at the collocation points only: `initial`
/// or `final` of one needs a point at that end of the horizon, which the
/// midpoint scheme has at neither end and `radau3` not at the start (the
/// condition would hold half an interval, or a Radau node, away). Judged
/// for the problem's own scheme here, for `vdm solve --scheme` when solved.
fn conditions_at_points(m: &checked::Model, diags: &mut Vec<Diagnostic>, cp: &checked::Problem) {
    let ends = [
        (&cp.initial, "initial", "start"),
        (&cp.final_, "final", "end"),
    ];
    for (conds, what, end) in ends {
        let none_there = cp.scheme == "midpoint" || (cp.scheme == "radau3" && end == "start");
        if !none_there {
            continue;
        }
        for b in conds
            .iter()
            .filter(|b| kind_of(m, &b.name) == Some("algebraic unknown"))
        {
            diags.push(Diagnostic::Unsupported {
                span: b.span,
                message: format!(
                    "`{what} {}`: the algebraic unknown `{}` is known only at the collocation points, and the {} scheme has none at the {end}",
                    b.name, b.name, cp.scheme
                ),
                help: "give the condition on a state, or use a scheme with points at both ends (`scheme trapezoidal;` or `scheme hermite_simpson;`)".into(),
            });
        }
    }
}

/// `set parameter = value;`: overrides one of the model's parameters.
fn set(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    e: &ast::Expr,
    cp: &mut checked::Problem,
) {
    let m = cx.m;
    match m.params.iter().position(|q| q.name == id.name) {
        Some(i) => {
            let v = cx.value(diags, e, m.params[i].unit, "a parameter override");
            cp.set.push((i, v));
        }
        None => {
            let names: Vec<String> = m.params.iter().map(|q| q.name.clone()).collect();
            let hint = Some(format!("model `{}` uses no parameter of this name", m.name));
            diags.push(super::expr::undeclared(id.span, &id.name, &names, hint));
        }
    }
}

/// `optimize parameter in [lo, hi];`: frees one of the model's parameters
/// within a range (a decision variable, constant over the horizon).
fn optimize(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    lo: &ast::Expr,
    hi: &ast::Expr,
    span: Span,
    cp: &mut checked::Problem,
) {
    let m = cx.m;
    match m.params.iter().position(|q| q.name == id.name) {
        Some(i) => {
            let unit = m.params[i].unit;
            let lower = cx.value(diags, lo, unit, "the lower end of an optimised parameter");
            let upper = cx.value(diags, hi, unit, "the upper end of an optimised parameter");
            cp.optimize.push(checked::Bound {
                name: id.name.clone(),
                lower,
                upper,
                fixed: false,
                span,
            });
        }
        None => {
            let names: Vec<String> = m.params.iter().map(|q| q.name.clone()).collect();
            let hint = Some(format!("model `{}` uses no parameter of this name", m.name));
            diags.push(super::expr::undeclared(id.span, &id.name, &names, hint));
        }
    }
}

/// `fix control = value;`: holds one of the model's controls at a value, which may depend on time.
fn fix(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    e: &ast::Expr,
    cp: &mut checked::Problem,
) {
    let m = cx.m;
    match m.controls.iter().position(|c| c.name == id.name) {
        Some(i) => {
            let mut ec = ExprChecker::new(&cx.scope, diags, Mode::parametric("a fixed control"));
            ec.allow_time = true;
            let v = ec.expect(e, m.controls[i].unit, "the value of a fixed control");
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
                let names: Vec<String> = m.controls.iter().map(|c| c.name.clone()).collect();
                diags.push(super::expr::undeclared(id.span, &id.name, &names, None));
            }
        }
    }
}

/// `initial`, `final` or `bound` on `id`: its target, then its value or range in the target's unit.
fn condition(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    v: &CondValue,
    span: Span,
) -> Option<checked::Bound> {
    let unit = target(cx.m, cx.has_track, id, diags)?;
    let before = diags.len();
    let b = bound(cx, diags, id, v, unit, span);
    // A value with errors of its own is no value to judge the problem by.
    let clean = diags[before..]
        .iter()
        .all(|d| d.severity() != crate::Severity::Error);
    clean.then_some(b)
}

/// `minimize ...;`: each term's weight (a constant), then its atom.
fn objective(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    terms: &[ast::ObjTerm],
    cp: &mut checked::Problem,
) {
    let m = cx.m;
    for t in terms {
        let w = match &t.weight {
            Some(e) => match const_value(cx.g, diags, e, None, "an objective weight") {
                Some((v, _)) if v.is_finite() => v,
                Some((v, _)) => {
                    diags.push(Diagnostic::BadValue {
                        span: e.span,
                        message: format!("an objective weight must be a finite number, not {v}"),
                    });
                    1.0
                }
                None => 1.0,
            },
            None => 1.0,
        } * t.sign;
        match &t.atom {
            ObjAtom::FinalTime => cp.objective.push(checked::Objective::FinalTime(w)),
            ObjAtom::Integral(e) | ObjAtom::Terminal(e) => {
                let before = diags.len();
                let mut ec = ExprChecker::new(&cx.model_scope, diags, Mode::model());
                let (c, _) = ec.number(e);
                if diags.len() == before {
                    objective_term(cx, diags, t, e, &c);
                }
                cp.objective
                    .push(if matches!(t.atom, ObjAtom::Integral(_)) {
                        checked::Objective::Integral(w, c)
                    } else {
                        checked::Objective::Terminal(w, c)
                    });
            }
            ObjAtom::Rate(id) => match m.controls.iter().position(|c| c.name == id.name) {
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
            },
        }
    }
}

/// An objective term's expression: not too deep once inlined, and for
/// `terminal`, a state (the only Mayer term the solver has).
fn objective_term(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    t: &ast::ObjTerm,
    e: &ast::Expr,
    c: &CExpr,
) {
    let lets = super::model::let_depths(cx.m, &cx.g.fn_depths);
    let d = super::depth::depth(c, &lets, &cx.g.fn_depths).0;
    if super::depth::report(diags, d, e.span, || {
        "this objective term, with the lets and functions it uses inlined".into()
    }) {
        return;
    }
    if !matches!(t.atom, ObjAtom::Terminal(_)) {
        return;
    }
    let what = match c {
        CExpr::Ref(Ref::State(_)) => return,
        CExpr::Ref(Ref::Control(_)) => "a control",
        CExpr::Ref(Ref::Algebraic(_)) => "an algebraic unknown",
        CExpr::Ref(Ref::Let(_)) => "a `let`",
        CExpr::Ref(Ref::Param(_)) | CExpr::Const(_) => "a constant or parameter",
        _ => "an expression",
    };
    diags.push(Diagnostic::Unsupported {
        span: t.span,
        message: format!("`terminal(...)` takes a state, not {what}"),
        help: "write `terminal(x)` with a state `x` (a weighted sum of states is a sum of `terminal` terms); for another quantity at the final time, add a state whose equation tracks it".into(),
    });
}

/// `time free|T|in [a, b];`: the final time; free when its value is wrong.
fn final_time(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    ts: &ast::TimeSpec,
    span: Span,
) -> checked::FinalTime {
    match ts {
        ast::TimeSpec::Free => checked::FinalTime::Free,
        ast::TimeSpec::Fixed(e) => {
            match const_value(g, diags, e, Some(seconds()), "the final time") {
                Some((v, _)) if v > 0.0 && v.is_finite() => checked::FinalTime::Fixed(v),
                Some((v, _)) => {
                    diags.push(Diagnostic::BadValue {
                        span: e.span,
                        message: if v > 0.0 {
                            format!("the final time must be a finite number, not {v}")
                        } else {
                            format!("the final time must be positive, found {v}")
                        },
                    });
                    checked::FinalTime::Free
                }
                None => checked::FinalTime::Free,
            }
        }
        ast::TimeSpec::Range(a, b) => {
            let lo =
                const_value(g, diags, a, Some(seconds()), "a bound of the final time").map(|x| x.0);
            let hi =
                const_value(g, diags, b, Some(seconds()), "a bound of the final time").map(|x| x.0);
            match (lo, hi) {
                (Some(l), Some(_)) if l < 0.0 => {
                    diags.push(Diagnostic::BadValue {
                        span: a.span,
                        message: format!("the final time cannot be negative: the lower end is {l}"),
                    });
                    checked::FinalTime::Free
                }
                (Some(l), Some(h)) if l <= h && l.is_finite() => checked::FinalTime::Range(l, h),
                (Some(l), Some(h)) => {
                    diags.push(Diagnostic::BadValue {
                        span,
                        message: format!("empty range of final times: {l} > {h}"),
                    });
                    checked::FinalTime::Free
                }
                _ => checked::FinalTime::Free,
            }
        }
    }
}

/// `intervals N after A, B;`: the final grid and the coarser grids solved first.
fn intervals(
    diags: &mut Vec<Diagnostic>,
    n: u64,
    after: &[u64],
    span: Span,
    cp: &mut checked::Problem,
) {
    let mut ok = (1..=1_000_000).contains(&n);
    let mut prev = 0;
    for a in after {
        ok &= *a > prev && *a < n;
        prev = *a;
    }
    if !ok {
        diags.push(Diagnostic::BadValue {
            span,
            message: "`intervals N after A, B` needs 1 <= A < B < ... < N <= 1000000".into(),
        });
    }
    cp.intervals = n as usize;
    cp.intervals_after = after.iter().map(|a| *a as usize).collect();
}

/// `scheme name;`: one of [`checked::SCHEMES`].
fn scheme(diags: &mut Vec<Diagnostic>, id: &ast::Ident, cp: &mut checked::Problem) {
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

/// `controls constant|linear;`: how controls are interpolated between nodes.
fn controls(diags: &mut Vec<Diagnostic>, id: &ast::Ident, cp: &mut checked::Problem) {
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

/// `guess file|from problem|centerline(speed = v);`: where the solver starts.
/// The guess, and the quasi-steady speed profile of a centre-line guess
/// (`lateral`, `accel`, `brake`: all three or none).
fn guess(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    gs: &ast::Guess,
    span: Span,
) -> (checked::Guess, Option<[f64; 3]>) {
    match gs {
        ast::Guess::File(f, _) => (checked::Guess::File(f.clone()), None),
        ast::Guess::From(id) => (checked::Guess::From(id.name.clone()), None),
        ast::Guess::Centerline(attrs) => {
            let mut speed = None;
            let mut prof = [None; 3];
            // Which keys are written (a wrong value has its own error and
            // does not make its key missing).
            let (mut speed_given, mut given) = (false, [false; 3]);
            let accel = Dim::of(0, 1, -2, 0, 0);
            for a in attrs {
                let slot = match a.key.name.as_str() {
                    "speed" => None,
                    "lateral" => Some(0),
                    "accel" => Some(1),
                    "brake" => Some(2),
                    _ => {
                        diags.push(Diagnostic::UnknownAttribute {
                            span: a.key.span,
                            name: a.key.name.clone(),
                            allowed: "speed, lateral, accel, brake",
                        });
                        continue;
                    }
                };
                match slot {
                    None => speed_given = true,
                    Some(k) => given[k] = true,
                }
                let (dim, what) = match slot {
                    None => (Dim::of(0, 1, -1, 0, 0), "the guess speed"),
                    Some(_) => (accel, "an acceleration of the guess"),
                };
                let v = const_value(g, diags, &a.value, Some(dim), what).map(|x| x.0);
                if let Some(x) = v {
                    if !(x.is_finite() && x > 0.0) {
                        diags.push(Diagnostic::BadValue {
                            span: a.value.span,
                            message: format!("{what} must be positive, found {x}"),
                        });
                        continue;
                    }
                }
                match slot {
                    None => speed = v,
                    Some(k) => prof[k] = v,
                }
            }
            let profile = match prof {
                [Some(a), Some(b), Some(c)] => Some([a, b, c]),
                _ if given == [true; 3] || given == [false; 3] => None,
                _ => {
                    diags.push(Diagnostic::BadValue {
                        span,
                        message: "a speed-profile guess needs all of `lateral`, `accel` and `brake` (and `speed` as its top speed)".into(),
                    });
                    None
                }
            };
            if given == [true; 3] && !speed_given {
                diags.push(Diagnostic::BadValue {
                    span,
                    message: "a speed-profile guess needs `speed`, its top speed".into(),
                });
            }
            (checked::Guess::Centerline(speed), profile)
        }
    }
}

/// What `name` is in model `m` when it is not a control, if anything.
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

/// A bound on `id` of unit `unit`: fixed to one value, or a range.
fn bound(
    cx: &Ctx,
    diags: &mut Vec<Diagnostic>,
    id: &ast::Ident,
    v: &CondValue,
    unit: Dim,
    span: Span,
) -> checked::Bound {
    match v {
        CondValue::Fixed(e) => {
            let c = cx.value(diags, e, unit, "a boundary value");
            checked::Bound {
                name: id.name.clone(),
                lower: c.clone(),
                upper: c,
                fixed: true,
                span,
            }
        }
        CondValue::Range(a, b) => {
            let lo = cx.value(diags, a, unit, "a bound");
            let hi = cx.value(diags, b, unit, "a bound");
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
