//! The checker: from parsed modules to a [`Program`], collecting every error
//! and warning rather than stopping at the first.
//!
//! Passes, in order (each in its own file): global names and constants
//! (here), functions, models (`model`: inheritance, declarations, units),
//! structure (`structure`: der(), counts, matching), tracks and problems
//! (`problem`, each problem's statements in `statement`). The checker never
//! evaluates a model numerically beyond constant folding of bounds and
//! defaults.

pub mod consteval;
mod constraint;
mod depth;
pub(crate) mod expr;
mod extends;
mod function;
mod lets;
mod model;
mod problem;
mod spacing;
mod spatial;
mod statement;
mod structure;
mod track;
mod values;

use std::collections::HashMap;

use crate::ast::{self, Item};
use crate::checked::{self, Builtin, Program};
use crate::diagnostic::Diagnostic;
use crate::source::{FileId, SourceMap, Span};
use crate::units::{self, Dim};
pub use depth::{MAX_CALL_NESTING, MAX_EXPANDED_DEPTH};

/// Longest chain of `extends` (a model or problem extending one that
/// extends another ...).
pub const MAX_EXTENDS: usize = 256;
use expr::{ExprChecker, Mode, Scope, Sym};

/// The outcome of checking: a program when there is no error, and every diagnostic.
pub struct CheckResult {
    /// The checked program, if no error was found.
    pub program: Option<Program>,
    /// Errors and warnings, in source order.
    pub diagnostics: Vec<Diagnostic>,
}

/// Top-level declarations visible everywhere.
pub(crate) struct Globals {
    pub consts: HashMap<String, (f64, Dim, Span)>,
    pub params: Vec<checked::Param>,
    pub param_index: HashMap<String, usize>,
    pub functions: Vec<checked::Function>,
    pub fn_index: HashMap<String, usize>,
    pub fn_sigs: Vec<(Vec<Dim>, Dim)>,
    /// Global parameters each function uses (transitively).
    pub fn_params: Vec<Vec<usize>>,
    /// The sources (with the track files the loader read), for tracks.
    pub sources: SourceMap,
    /// Spans of every top-level value name, for shadowing.
    pub value_spans: HashMap<String, Span>,
    /// How deep each function is once inlined.
    pub fn_depths: depth::FnDepths,
}

impl Scope for Globals {
    fn get(&self, name: &str) -> Option<Sym> {
        if let Some((v, d, _)) = self.consts.get(name) {
            return Some(Sym::Const(*v, *d));
        }
        if let Some(&i) = self.param_index.get(name) {
            return Some(Sym::Value(
                checked::Ref::Param(i),
                self.params[i].unit,
                "parameter",
            ));
        }
        if let Some(&i) = self.fn_index.get(name) {
            let (a, r) = self.fn_sigs.get(i).cloned().unwrap_or_default();
            return Some(Sym::Func(i, a, r));
        }
        None
    }

    fn names(&self) -> Vec<String> {
        let mut v: Vec<String> = self.consts.keys().cloned().collect();
        v.extend(self.param_index.keys().cloned());
        v.extend(self.fn_index.keys().cloned());
        v.sort();
        v
    }
}

/// Evaluates a written unit; reports unknown names and scaled units.
pub(crate) fn declared_unit(u: &ast::UnitExpr, diags: &mut Vec<Diagnostic>) -> Option<Dim> {
    match units::eval(u) {
        Ok(unit) => {
            if (unit.scale - 1.0).abs() > 1e-12 {
                diags.push(Diagnostic::NonSiUnit {
                    span: u.span,
                    unit: units::text(u),
                    si: unit.dim,
                });
                None
            } else {
                Some(unit.dim)
            }
        }
        Err(id) => {
            diags.push(Diagnostic::UnknownUnit {
                span: id.span,
                name: id.name.clone(),
            });
            None
        }
    }
}

/// Checks a constant expression of a unit and evaluates it.
pub(crate) fn const_value(
    scope: &dyn Scope,
    diags: &mut Vec<Diagnostic>,
    e: &ast::Expr,
    unit: Option<Dim>,
    what: &'static str,
) -> Option<(f64, Dim)> {
    let before = diags.len();
    let mut cx = ExprChecker::new(scope, diags, Mode::constant(what));
    let (c, t) = cx.number(e);
    if let Some(u) = unit {
        cx.require(e, &t, u, what);
    }
    if diags.len() > before || t.err {
        return None;
    }
    match consteval::eval_checked(&c, &|_| None) {
        Ok(v) => Some((v, unit.unwrap_or(t.dim))),
        Err(consteval::EvalError::Meaningless(why)) => {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!("{what} cannot be computed: {why}"),
            });
            None
        }
        Err(_) => {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!("{what} must be a number known before solving"),
            });
            None
        }
    }
}

/// Checks modules (the root file's first) and builds the program.
pub fn check(
    sources: SourceMap,
    modules: &[(FileId, ast::Module)],
    roots: &[FileId],
) -> CheckResult {
    let mut diags = Vec::new();
    let mut g = Globals {
        consts: HashMap::new(),
        params: Vec::new(),
        param_index: HashMap::new(),
        functions: Vec::new(),
        fn_index: HashMap::new(),
        fn_sigs: Vec::new(),
        fn_params: Vec::new(),
        sources,
        value_spans: HashMap::new(),
        fn_depths: depth::FnDepths::default(),
    };
    let items: Vec<(FileId, &Item)> = modules
        .iter()
        .flat_map(|(f, m)| m.items.iter().map(move |i| (*f, i)))
        .collect();

    // Constants and parameters, in order.
    let mut param_decls: Vec<&ast::ParamDecl> = Vec::new();
    for (_, item) in &items {
        match item {
            Item::Constant(c) => global_constant(&mut g, &mut diags, c),
            Item::Parameter(p) => param_decls.push(p),
            Item::Group(gr) => {
                for c in &gr.constants {
                    global_constant(&mut g, &mut diags, c);
                }
                param_decls.extend(gr.parameters.iter());
            }
            _ => {}
        }
    }
    for p in param_decls {
        if let Some(prev) = g.value_spans.get(&p.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: p.name.span,
                name: p.name.name.clone(),
                previous: *prev,
            });
            continue;
        }
        if let Some(param) = model::parameter(&g, &mut diags, p) {
            g.value_spans.insert(p.name.name.clone(), p.name.span);
            g.param_index.insert(param.name.clone(), g.params.len());
            g.params.push(param);
        }
    }

    let fns: Vec<&ast::Function> = items
        .iter()
        .filter_map(|(_, i)| {
            if let Item::Function(f) = i {
                Some(f)
            } else {
                None
            }
        })
        .collect();
    function::check_functions(&mut g, &mut diags, &fns);

    let models: Vec<&ast::Model> = items
        .iter()
        .filter_map(|(_, i)| {
            if let Item::Model(m) = i {
                Some(m)
            } else {
                None
            }
        })
        .collect();
    let mut checked_models = Vec::new();
    let mut model_spans: HashMap<String, Span> = HashMap::new();
    for m in &models {
        if let Some(prev) = model_spans.get(&m.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: m.name.span,
                name: m.name.name.clone(),
                previous: *prev,
            });
            continue;
        }
        model_spans.insert(m.name.name.clone(), m.name.span);
    }
    let mut seen = std::collections::HashSet::new();
    for m in &models {
        if !seen.insert(m.name.name.clone()) {
            continue;
        }
        let root = roots.contains(&m.span.file);
        if let Some(cm) = model::check_model(&mut g, &mut diags, m, &models, root) {
            checked_models.push(cm);
        }
    }

    let tracks: Vec<&ast::Track> = items
        .iter()
        .filter_map(|(_, i)| {
            if let Item::Track(t) = i {
                Some(t)
            } else {
                None
            }
        })
        .collect();
    let problems: Vec<&ast::Problem> = items
        .iter()
        .filter_map(|(_, i)| {
            if let Item::Problem(p) = i {
                Some(p)
            } else {
                None
            }
        })
        .collect();
    let (checked_tracks, checked_problems) = problem::check_all(
        &g,
        &mut diags,
        &checked_models,
        &model_spans,
        &tracks,
        &problems,
    );

    unused_globals(&g, &mut diags, &checked_models, roots, &items);

    diags.sort_by_key(|d| {
        let s = d.span();
        (s.file, s.start, s.end)
    });
    // A base model's error is found again in every model derived from it.
    diags.dedup();
    let errors = diags
        .iter()
        .any(|d| d.severity() == crate::diagnostic::Severity::Error);
    let program = if errors {
        None
    } else {
        Some(Program {
            sources: g.sources,
            params: g.params,
            functions: g.functions,
            models: checked_models,
            tracks: checked_tracks,
            problems: checked_problems,
        })
    };
    CheckResult {
        program,
        diagnostics: diags,
    }
}

fn global_constant(g: &mut Globals, diags: &mut Vec<Diagnostic>, c: &ast::ConstDecl) {
    if let Some(prev) = g.value_spans.get(&c.name.name) {
        diags.push(Diagnostic::Duplicate {
            span: c.name.span,
            name: c.name.name.clone(),
            previous: *prev,
        });
        return;
    }
    if Builtin::from_name(&c.name.name).is_some() || c.name.name == "pi" {
        diags.push(Diagnostic::Shadowed {
            span: c.name.span,
            name: c.name.name.clone(),
            outer: c.name.span,
        });
    }
    let unit = match &c.unit {
        Some(u) => match declared_unit(u, diags) {
            Some(d) => Some(d),
            None => return,
        },
        None => None,
    };
    g.value_spans.insert(c.name.name.clone(), c.name.span);
    if let Some((v, d)) = const_value(g, diags, &c.value, unit, "the value of a constant") {
        g.consts.insert(c.name.name.clone(), (v, d, c.name.span));
    }
}

/// Warns about top-level parameters of the root files that no model uses.
fn unused_globals(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    models: &[checked::Model],
    roots: &[FileId],
    items: &[(FileId, &Item)],
) {
    let has_models = items.iter().any(|(_, i)| matches!(i, Item::Model(_)));
    if !has_models {
        return;
    }
    for p in &g.params {
        if !roots.contains(&p.span.file) {
            continue;
        }
        let used = models
            .iter()
            .any(|m| m.params.iter().any(|q| q.key == p.key));
        if !used {
            diags.push(Diagnostic::UnusedParameter {
                span: p.span,
                name: p.name.clone(),
            });
        }
    }
}
