//! Models: inheritance (`extends`, `override`), declarations and their
//! attributes, `let`s (order-free, cycles reported), outputs, equations and
//! constraints, the parameters a model uses, and unused-name warnings.
//! Inheritance is flattened in `extends`, the lets ordered and analysed in
//! `lets`, and structural analysis is handed to `structure`.

use std::collections::{HashMap, HashSet};

use super::expr::{ExprChecker, Mode, Scope, Sym};
use super::extends::flatten;
use super::lets::{expanded_depths, let_controls, let_order, remap_expr};
pub(crate) use super::lets::{let_depths, refs_of};
use super::{const_value, declared_unit, structure, Globals};
use crate::ast::{self, ModelItemKind, VarKind};
use crate::checked::{self, Ref};
use crate::diagnostic::Diagnostic;
use crate::units::{self, Dim};

/// Checks a parameter declaration (global or model-local).
pub(crate) fn parameter(
    scope: &dyn Scope,
    diags: &mut Vec<Diagnostic>,
    p: &ast::ParamDecl,
) -> Option<checked::Param> {
    let unit = declared_unit(&p.unit, diags)?;
    let (default, _) = const_value(
        scope,
        diags,
        &p.value,
        Some(unit),
        "the default value of a parameter",
    )?;
    let mut min = None;
    let mut max = None;
    for a in &p.attrs {
        match a.key.name.as_str() {
            "min" => {
                min = const_value(scope, diags, &a.value, Some(unit), "a parameter's `min`")
                    .map(|v| v.0)
            }
            "max" => {
                max = const_value(scope, diags, &a.value, Some(unit), "a parameter's `max`")
                    .map(|v| v.0)
            }
            _ => diags.push(Diagnostic::UnknownAttribute {
                span: a.key.span,
                name: a.key.name.clone(),
                allowed: "min, max",
            }),
        }
    }
    let key = match &p.group {
        Some(g) => format!("{g}.{}", p.name.name),
        None => p.name.name.clone(),
    };
    let param = checked::Param {
        name: p.name.name.clone(),
        key,
        unit,
        unit_text: units::text(&p.unit),
        default,
        min,
        max,
        doc: p.doc.clone(),
        span: p.name.span,
    };
    // The default and the valid range: a finite default within `[min, max]`.
    if !default.is_finite() {
        diags.push(Diagnostic::BadValue {
            span: p.value.span,
            message: format!(
                "the default value of parameter `{}` must be a finite number, not {default}",
                param.name
            ),
        });
    } else if let Some((lo, hi)) = min.zip(max).filter(|(lo, hi)| lo > hi) {
        diags.push(Diagnostic::BadValue {
            span: p.name.span,
            message: format!(
                "parameter `{}` has `min` {lo} above `max` {hi}: no value is valid",
                param.name
            ),
        });
    } else if let Some(why) = super::values::param_range_violation(&param, default) {
        diags.push(Diagnostic::BadValue {
            span: p.value.span,
            message: format!(
                "the default value {} is {why}",
                super::values::qty(default, &param.unit_text)
            ),
        });
    }
    Some(param)
}

/// The names of a model over the globals.
struct ModelScope<'a> {
    g: &'a Globals,
    names: HashMap<String, Sym>,
}

impl Scope for ModelScope<'_> {
    fn get(&self, name: &str) -> Option<Sym> {
        self.names.get(name).cloned().or_else(|| self.g.get(name))
    }
    fn names(&self) -> Vec<String> {
        let mut v = self.g.names();
        v.extend(self.names.keys().cloned());
        v
    }
}

fn var_from(
    decl: &ast::VarDecl,
    scope: &dyn Scope,
    diags: &mut Vec<Diagnostic>,
) -> Option<checked::Var> {
    let unit = declared_unit(&decl.unit, diags)?;
    let mut v = checked::Var {
        name: decl.name.name.clone(),
        unit,
        unit_text: units::text(&decl.unit),
        min: None,
        max: None,
        start: None,
        nominal: None,
        doc: decl.doc.clone(),
        span: decl.name.span,
    };
    for a in &decl.attrs {
        let what = match a.key.name.as_str() {
            "min" => "a `min` bound",
            "max" => "a `max` bound",
            "start" => "a `start` value",
            "nominal" => "a `nominal` value",
            _ => {
                diags.push(Diagnostic::UnknownAttribute {
                    span: a.key.span,
                    name: a.key.name.clone(),
                    allowed: "min, max, start, nominal",
                });
                continue;
            }
        };
        let val = const_value(scope, diags, &a.value, Some(unit), what).map(|x| x.0);
        match a.key.name.as_str() {
            "min" => v.min = val,
            "max" => v.max = val,
            "start" => {
                if let Some(x) = val.filter(|x| !x.is_finite()) {
                    diags.push(Diagnostic::BadValue {
                        span: a.value.span,
                        message: format!("a `start` value must be a finite number, not {x}"),
                    });
                }
                v.start = val
            }
            _ => {
                if let Some(n) = val {
                    if !(n.is_finite() && n > 0.0) {
                        diags.push(Diagnostic::BadValue {
                            span: a.value.span,
                            message: "a `nominal` value must be positive and finite".into(),
                        });
                    }
                }
                v.nominal = val
            }
        }
    }
    if let (Some(lo), Some(hi)) = (v.min, v.max) {
        if lo > hi {
            diags.push(Diagnostic::BadValue {
                span: decl.name.span,
                message: format!("`{}` has `min` {lo} above `max` {hi}", v.name),
            });
        }
    }
    Some(v)
}

/// Checks one model; `None` if it is too broken to build.
pub(crate) fn check_model(
    g: &mut Globals,
    diags: &mut Vec<Diagnostic>,
    m: &ast::Model,
    all: &[&ast::Model],
    root: bool,
) -> Option<checked::Model> {
    let flat = flatten(m, all, diags, &mut Vec::new())?;
    let mut scope = ModelScope {
        g,
        names: HashMap::new(),
    };
    let (mut states, mut algebraics, mut controls) = (Vec::new(), Vec::new(), Vec::new());
    let mut local_params: Vec<(checked::Param, bool)> = Vec::new();
    let nglobal = g.params.len();

    let shadow = |diags: &mut Vec<Diagnostic>, id: &ast::Ident| {
        if matches!(id.name.as_str(), "pi" | "inf" | "time") {
            diags.push(Diagnostic::BadValue {
                span: id.span,
                message: format!("`{}` is a built-in name and cannot be declared", id.name),
            });
        }
        if let Some(outer) = g.value_spans.get(&id.name) {
            diags.push(Diagnostic::Shadowed {
                span: id.span,
                name: id.name.clone(),
                outer: *outer,
            });
        }
    };

    // Constants, parameters and unknowns first: they need nothing else.
    for f in &flat {
        match &f.item.kind {
            ModelItemKind::Constant(c) => {
                shadow(diags, &c.name);
                let unit = c.unit.as_ref().and_then(|u| declared_unit(u, diags));
                if let Some((v, d)) =
                    const_value(&scope, diags, &c.value, unit, "the value of a constant")
                {
                    scope.names.insert(c.name.name.clone(), Sym::Const(v, d));
                }
            }
            ModelItemKind::Parameter(p) => {
                shadow(diags, &p.name);
                if let Some(cp) = parameter(&scope, diags, p) {
                    let r = Ref::Param(nglobal + local_params.len());
                    scope
                        .names
                        .insert(cp.name.clone(), Sym::Value(r, cp.unit, "parameter"));
                    local_params.push((cp, f.own));
                }
            }
            ModelItemKind::Var(v) => {
                shadow(diags, &v.name);
                if let Some(cv) = var_from(v, &scope, diags) {
                    let (r, what) = match v.kind {
                        VarKind::State => (Ref::State(states.len()), "state"),
                        VarKind::Algebraic => {
                            (Ref::Algebraic(algebraics.len()), "algebraic unknown")
                        }
                        VarKind::Control => (Ref::Control(controls.len()), "control"),
                    };
                    scope
                        .names
                        .insert(cv.name.clone(), Sym::Value(r, cv.unit, what));
                    match v.kind {
                        VarKind::State => states.push(cv),
                        VarKind::Algebraic => algebraics.push(cv),
                        VarKind::Control => controls.push(cv),
                    }
                }
            }
            _ => {}
        }
    }

    // Lets: order-free, checked in dependency order.
    let let_items: Vec<(&ast::LetDecl, bool)> = flat
        .iter()
        .filter_map(|f| {
            if let ModelItemKind::Let(l) = &f.item.kind {
                Some((l, f.own))
            } else {
                None
            }
        })
        .collect();
    for (l, _) in &let_items {
        shadow(diags, &l.name);
    }
    let order = let_order(&let_items, diags);
    let mut lets: Vec<Option<checked::Named>> = vec![None; let_items.len()];
    let mut used: Vec<Ref> = Vec::new();
    let mut called: Vec<usize> = Vec::new();
    // Provisional entries so that lets in a reported cycle still resolve.
    for (i, (l, _)) in let_items.iter().enumerate() {
        scope.names.insert(
            l.name.name.clone(),
            Sym::Value(Ref::Let(i), Dim::ONE, "let"),
        );
    }
    for &i in &order {
        let (l, _) = let_items[i];
        let unit = l.unit.as_ref().and_then(|u| declared_unit(u, diags));
        let mut cx = ExprChecker::new(&scope, diags, Mode::model());
        let (c, t) = cx.number(&l.value);
        if let Some(u) = unit {
            cx.require(
                &l.value,
                &t,
                u,
                &format!("the definition of `{}`", l.name.name),
            );
        }
        used.append(&mut cx.used);
        called.append(&mut cx.called);
        let dim = unit.unwrap_or(t.dim);
        scope
            .names
            .insert(l.name.name.clone(), Sym::Value(Ref::Let(i), dim, "let"));
        lets[i] = Some(checked::Named {
            name: l.name.name.clone(),
            unit: dim,
            value: c,
            doc: l.doc.clone(),
            span: l.name.span,
        });
    }

    // Outputs, equations, constraints.
    let mut outputs = Vec::new();
    let mut equations = Vec::new();
    let mut constraints = Vec::new();
    let mut eq_spans = Vec::new();
    let mut control_uses: Vec<Ref> = Vec::new();
    for f in &flat {
        match &f.item.kind {
            ModelItemKind::Output(o) => {
                shadow(diags, &o.name);
                let unit = o.unit.as_ref().and_then(|u| declared_unit(u, diags));
                let mut cx = ExprChecker::new(&scope, diags, Mode::model());
                let (c, t) = cx.number(&o.value);
                if let Some(u) = unit {
                    cx.require(
                        &o.value,
                        &t,
                        u,
                        &format!("the definition of `{}`", o.name.name),
                    );
                }
                used.append(&mut cx.used);
                called.append(&mut cx.called);
                outputs.push(checked::Named {
                    name: o.name.name.clone(),
                    unit: unit.unwrap_or(t.dim),
                    value: c,
                    doc: o.doc.clone(),
                    span: o.name.span,
                });
            }
            ModelItemKind::Equation(e) => {
                let mut cx = ExprChecker::new(&scope, diags, Mode::model());
                let (l, lt) = cx.number(&e.lhs);
                let (r, rt) = cx.number(&e.rhs);
                let mut unit = Dim::ONE;
                if !lt.err && !rt.err {
                    if lt.poly || rt.poly || lt.dim == rt.dim {
                        unit = if lt.poly { rt.dim } else { lt.dim };
                    } else {
                        cx.diags.push(Diagnostic::EquationUnits {
                            span: e.span,
                            lhs_span: e.lhs.span,
                            lhs: lt.dim,
                            rhs_span: e.rhs.span,
                            rhs: rt.dim,
                        });
                    }
                }
                control_uses.extend(cx.used.iter().copied());
                used.append(&mut cx.used);
                called.append(&mut cx.called);
                let name = e
                    .label
                    .as_ref()
                    .map(|l| l.name.clone())
                    .unwrap_or_else(|| format!("eq{}", equations.len() + 1));
                eq_spans.push(e.span);
                equations.push(checked::Equation {
                    name,
                    lhs: l,
                    rhs: r,
                    unit,
                    solves: Ref::Time,
                    span: e.span,
                });
            }
            ModelItemKind::Constraint(c) => {
                let mut cx = ExprChecker::new(&scope, diags, Mode::model());
                let rows = super::constraint::normalise(&mut cx, c, constraints.len());
                control_uses.extend(cx.used.iter().copied());
                used.append(&mut cx.used);
                called.append(&mut cx.called);
                constraints.extend(rows);
            }
            _ => {}
        }
    }

    // Which parameters, lets and controls are used (through lets and functions too).
    let mut let_used = vec![false; let_items.len()];
    let mut param_used: HashSet<usize> = HashSet::new();
    for r in &used {
        match r {
            Ref::Let(i) => let_used[*i] = true,
            Ref::Param(i) => {
                param_used.insert(*i);
            }
            _ => {}
        }
    }
    for c in &called {
        if let Some(ps) = g.fn_params.get(*c) {
            param_used.extend(ps.iter().copied());
        }
    }
    let controls_of_lets = let_controls(&lets, &order);
    let reach_controls: HashSet<usize> = {
        let mut s = HashSet::new();
        for r in &control_uses {
            match r {
                Ref::Control(i) => {
                    s.insert(*i);
                }
                Ref::Let(i) => {
                    s.extend(controls_of_lets.get(*i).into_iter().flatten().copied());
                }
                _ => {}
            }
        }
        s
    };
    let mname = m.name.name.clone();
    if root {
        for (i, (l, own)) in let_items.iter().enumerate() {
            if *own && !let_used[i] {
                diags.push(Diagnostic::UnusedLet {
                    span: l.name.span,
                    name: l.name.name.clone(),
                });
            }
        }
        for (k, (p, own)) in local_params.iter().enumerate() {
            if *own && !param_used.contains(&(nglobal + k)) {
                diags.push(Diagnostic::UnusedParameter {
                    span: p.span,
                    name: p.name.clone(),
                });
            }
        }
        for (i, c) in controls.iter().enumerate() {
            let own = flat
                .iter()
                .any(|f| f.own && f.item.kind.name().is_some_and(|n| n.name == c.name));
            if own && !reach_controls.contains(&i) {
                diags.push(Diagnostic::UnusedControl {
                    span: c.span,
                    name: c.name.clone(),
                });
            }
        }
    }

    // The model's parameter list: used globals, then used locals, remapped.
    let mut used_params: Vec<usize> = param_used.into_iter().collect();
    used_params.sort_unstable();
    let mut remap: HashMap<usize, usize> = HashMap::new();
    let mut params = Vec::new();
    for gi in used_params {
        let p = if gi < nglobal {
            g.params.get(gi).cloned()
        } else {
            local_params.get(gi - nglobal).map(|x| x.0.clone())
        };
        if let Some(p) = p {
            remap.insert(gi, params.len());
            params.push(p);
        }
    }
    // `order` holds every let (a cycle is reported, its lets keep their place).
    let mut position = vec![0usize; lets.len()];
    for (k, &i) in order.iter().enumerate() {
        position[i] = k;
    }
    let mut lets: Vec<checked::Named> = order.iter().filter_map(|&i| lets[i].clone()).collect();
    for l in lets.iter_mut() {
        remap_expr(&mut l.value, &remap, &position);
    }
    for o in outputs.iter_mut() {
        remap_expr(&mut o.value, &remap, &position);
    }
    for e in equations.iter_mut() {
        remap_expr(&mut e.lhs, &remap, &position);
        remap_expr(&mut e.rhs, &remap, &position);
    }
    for c in constraints.iter_mut() {
        remap_expr(&mut c.expr, &remap, &position);
    }
    expanded_depths(
        &g.fn_depths,
        diags,
        &lets,
        &outputs,
        &equations,
        &constraints,
    );
    let mut model = checked::Model {
        name: mname,
        extends: m.extends.as_ref().map(|e| e.name.clone()),
        doc: m.doc.clone(),
        states,
        algebraics,
        controls,
        params,
        lets,
        outputs,
        equations,
        constraints,
        span: m.name.span,
    };
    structure::analyse(&mut model, diags);
    Some(model)
}
