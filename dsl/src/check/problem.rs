//! Tracks and problems: checks every track, then each problem's `extends`
//! chain and its model and track binding, then hands the problem's other
//! statements to [`statement`]; last, the `guess from` references across
//! problems.

use std::collections::HashMap;

use super::statement::{self, Ctx};
use super::Globals;
use crate::ast::{self, ProblemItemKind};
use crate::checked::{self, Ref};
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
                diags.push(super::expr::undeclared(
                    span,
                    n,
                    &names,
                    Some("`guess from` names a problem".into()),
                ));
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
    super::spatial::guess_chains(&out, &out_tracks, diags);
    state_constraints_off_nodes(models, &out, diags);
    (out_tracks, out)
}

/// The constraints of states alone (through `let`s too) that a midpoint
/// problem imposes at the interval midpoints only: a warning, once a
/// constraint, naming the first such problem.
fn state_constraints_off_nodes(
    models: &[checked::Model],
    problems: &[checked::Problem],
    diags: &mut Vec<Diagnostic>,
) {
    let mut seen: std::collections::HashSet<(usize, usize)> = Default::default();
    for p in problems.iter().filter(|p| p.scheme == "midpoint") {
        let m = &models[p.model];
        let states_only = states_only_lets(m);
        for (ci, c) in m.constraints.iter().enumerate() {
            let refs = c.expr.refs();
            let only = refs.iter().all(|r| match r {
                Ref::State(_) | Ref::Param(_) => true,
                Ref::Let(j) => states_only[*j] == Some(true),
                _ => false,
            });
            let any_state = refs.iter().any(|r| {
                matches!(r, Ref::State(_))
                    || matches!(r, Ref::Let(j) if states_only[*j] == Some(true))
            });
            if only && any_state && seen.insert((p.model, ci)) {
                diags.push(Diagnostic::StateConstraintOffNodes {
                    span: c.span,
                    name: c.name.clone(),
                    problem: p.name.clone(),
                    scheme: p.scheme.clone(),
                });
            }
        }
    }
}

/// For each `let` of `m`: whether it depends on states and parameters
/// alone (`None` while undecided, for a cycle the checker reports
/// elsewhere).
fn states_only_lets(m: &checked::Model) -> Vec<Option<bool>> {
    let mut memo: Vec<Option<bool>> = vec![None; m.lets.len()];
    // Lets refer to earlier ones in a checked model; a few passes settle
    // any order.
    for _ in 0..m.lets.len().min(64) + 1 {
        let mut changed = false;
        for (k, l) in m.lets.iter().enumerate() {
            if memo[k].is_some() {
                continue;
            }
            let mut decided = Some(true);
            for r in l.value.refs() {
                match r {
                    Ref::State(_) | Ref::Param(_) => {}
                    Ref::Let(j) => match memo.get(j).copied().flatten() {
                        Some(true) => {}
                        Some(false) => decided = Some(false),
                        None => {
                            if decided == Some(true) {
                                decided = None;
                            }
                        }
                    },
                    _ => decided = Some(false),
                }
                if decided == Some(false) {
                    break;
                }
            }
            if decided.is_some() {
                memo[k] = decided;
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    memo
}

/// Statements a problem may have only once, by key, with where each was first seen.
#[derive(Default)]
pub(super) struct Once(HashMap<&'static str, Span>);

impl Once {
    /// Records the statement `key` at `span`; reports it and answers true if it was seen before.
    pub(super) fn dup(
        &mut self,
        diags: &mut Vec<Diagnostic>,
        key: &'static str,
        span: Span,
    ) -> bool {
        if let Some(prev) = self.0.get(key) {
            diags.push(Diagnostic::Duplicate {
                span,
                name: key.to_string(),
                previous: *prev,
            });
            return true;
        }
        self.0.insert(key, span);
        false
    }
}

/// A problem's track: its index, and the model's position variables it constrains.
type TrackRef = (usize, String, String);

/// One problem from its flattened statements: the model and the track first
/// (everything else is relative to them), then every other statement in order.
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
    let mut once = Once::default();
    let (mi, track_ref) = model_and_track(
        diags,
        &mut once,
        models,
        model_spans,
        tracks,
        track_spans,
        p,
        items,
    )?;
    let m = &models[mi];
    let cx = Ctx::new(g, m, tracks, track_ref.as_ref());
    let mut cp = defaults(p, mi, track_ref);
    statement::all(&cx, diags, &mut once, items, &mut cp);
    super::values::check(m, tracks, items, &cp, diags);
    super::spatial::check(g, m, tracks, diags, &mut once, items, &mut cp);
    Some(cp)
}

/// The `model` and `track` statements: the model's index and the track, the
/// track's position variables checked against the model. `None` when the
/// model is missing, or the model or the track is unknown or failed its checks.
#[allow(clippy::too_many_arguments)]
fn model_and_track(
    diags: &mut Vec<Diagnostic>,
    once: &mut Once,
    models: &[checked::Model],
    model_spans: &HashMap<String, Span>,
    tracks: &[checked::Track],
    track_spans: &HashMap<String, Span>,
    p: &ast::Problem,
    items: &[&ast::ProblemItem],
) -> Option<(usize, Option<TrackRef>)> {
    let mut model = None;
    let mut track_ref: Option<TrackRef> = None;
    for it in items {
        match &it.kind {
            ProblemItemKind::Model(id) => {
                if once.dup(diags, "model", it.span) {
                    continue;
                }
                match models.iter().position(|m| m.name == id.name) {
                    Some(i) => model = Some(i),
                    None if model_spans.contains_key(&id.name) => return None,
                    None => {
                        let names: Vec<String> = model_spans.keys().cloned().collect();
                        diags.push(super::expr::undeclared(id.span, &id.name, &names, None));
                        return None;
                    }
                }
            }
            ProblemItemKind::Track { name, on } => {
                if once.dup(diags, "track", it.span) {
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
                        diags.push(super::expr::undeclared(name.span, &name.name, &names, None));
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
    Some((mi, track_ref))
}

/// A problem on model `model` and track `track` with every other setting at its default.
fn defaults(p: &ast::Problem, model: usize, track: Option<TrackRef>) -> checked::Problem {
    checked::Problem {
        name: p.name.name.clone(),
        doc: p.doc.clone(),
        model,
        track,
        set: Vec::new(),
        fixed: Vec::new(),
        initial: Vec::new(),
        final_: Vec::new(),
        bounds: Vec::new(),
        optimize: Vec::new(),
        objective: Vec::new(),
        time: checked::FinalTime::Free,
        intervals: 200,
        intervals_after: Vec::new(),
        scheme: "midpoint".into(),
        controls: "constant".into(),
        guess: checked::Guess::Centerline(None),
        guess_profile: None,
        independent: checked::Independent::Time,
        periodic: None,
        mesh: None,
        span: p.name.span,
    }
}

/// What an inherited statement is replaced by: the same key, except that a
/// parameter is either set or optimised, so `set p` and `optimize p`
/// replace each other (in one problem both are a conflict, `values.rs`).
fn replaces(key: &str) -> String {
    match key.strip_prefix("optimize ") {
        Some(name) => format!("set {name}"),
        None => key.to_string(),
    }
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
        ProblemItemKind::Intervals { .. } | ProblemItemKind::IntervalsEvery { .. } => {
            "intervals".into()
        }
        ProblemItemKind::Scheme(_) => "scheme".into(),
        ProblemItemKind::Controls(_) => "controls".into(),
        ProblemItemKind::Mesh(..) => "mesh".into(),
        ProblemItemKind::Guess(_) => "guess".into(),
        ProblemItemKind::Independent(_) => "independent".into(),
        ProblemItemKind::Periodic(_) => "periodic".into(),
        ProblemItemKind::Optimize(n, ..) => format!("optimize {}", n.name),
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
        if chain.len() >= super::MAX_EXTENDS {
            diags.push(Diagnostic::TooDeep {
                span: base.span,
                what: format!("the `extends` chain of `{}`", p.name.name),
                depth: chain.len() + 1,
                limit: super::MAX_EXTENDS,
                unit: "problems",
            });
            return None;
        }
        let Some(bp) = all.iter().find(|x| x.name.name == base.name) else {
            let names: Vec<String> = all.iter().map(|x| x.name.name.clone()).collect();
            diags.push(super::expr::undeclared(
                base.span,
                &base.name,
                &names,
                Some("`extends` names a problem here".into()),
            ));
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
        let target = replaces(&k);
        if let Some(i) = out[..inherited]
            .iter()
            .position(|x| replaces(&key(&x.kind)) == target)
        {
            out[i] = it;
        } else {
            out.push(it);
        }
    }
    Some(out)
}
