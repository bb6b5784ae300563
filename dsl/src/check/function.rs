//! User functions: signatures, bodies with sequential local `let`s, the
//! call graph (no recursion, since the compiler inlines every call), and the
//! global parameters each function uses.

use std::collections::HashMap;

use super::expr::{ExprChecker, Mode, Scope, Sym};
use super::{declared_unit, Globals};
use crate::ast;
use crate::checked::{self, Builtin, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::units::Dim;

/// Arguments and locals of one function, over the globals.
struct FnScope<'a> {
    g: &'a Globals,
    args: Vec<(String, Dim)>,
    /// Locals defined so far.
    locals: Vec<(String, Dim)>,
    /// Every local with its span, to report use before definition.
    later: HashMap<String, Span>,
}

impl Scope for FnScope<'_> {
    fn get(&self, name: &str) -> Option<Sym> {
        if let Some(i) = self.locals.iter().rposition(|(n, _)| n == name) {
            return Some(Sym::Value(
                Ref::Local(i),
                self.locals[i].1,
                "local definition",
            ));
        }
        if let Some(i) = self.args.iter().position(|(n, _)| n == name) {
            return Some(Sym::Value(Ref::Arg(i), self.args[i].1, "function argument"));
        }
        self.g.get(name)
    }

    fn names(&self) -> Vec<String> {
        let mut v = self.g.names();
        v.extend(self.args.iter().map(|a| a.0.clone()));
        v.extend(self.locals.iter().map(|a| a.0.clone()));
        v
    }
}

/// Checks every function: signatures first (so calls in any order resolve), then bodies.
pub(crate) fn check_functions(
    g: &mut Globals,
    diags: &mut Vec<Diagnostic>,
    fns: &[&ast::Function],
) {
    let mut valid = Vec::new();
    for f in fns {
        if let Some(prev) = g.value_spans.get(&f.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: f.name.span,
                name: f.name.name.clone(),
                previous: *prev,
            });
            continue;
        }
        if Builtin::from_name(&f.name.name).is_some() {
            diags.push(Diagnostic::Shadowed {
                span: f.name.span,
                name: f.name.name.clone(),
                outer: f.name.span,
            });
            continue;
        }
        g.value_spans.insert(f.name.name.clone(), f.name.span);
        let mut ok = true;
        let mut args = Vec::new();
        for (_, u) in &f.params {
            match declared_unit(u, diags) {
                Some(d) => args.push(d),
                None => ok = false,
            }
        }
        let ret = declared_unit(&f.ret, diags);
        let ret = match ret {
            Some(r) if ok => r,
            _ => Dim::ONE,
        };
        g.fn_index.insert(f.name.name.clone(), g.fn_sigs.len());
        g.fn_sigs.push((args, ret));
        valid.push(*f);
    }
    let mut calls: Vec<Vec<usize>> = Vec::new();
    for f in &valid {
        let (cf, called, params) = body(g, diags, f);
        g.functions.push(cf);
        calls.push(called);
        g.fn_params.push(params);
    }
    // Recursion: a cycle in the call graph.
    let n = calls.len();
    let mut state = vec![0u8; n];
    let mut stack = Vec::new();
    for i in 0..n {
        find_cycle(i, &calls, &mut state, &mut stack, &valid, diags);
    }
    g.fn_depths = super::depth::functions(&g.functions, diags);
    // Parameters used transitively.
    for _ in 0..n {
        for (i, callees) in calls.iter().enumerate() {
            let mut extra = Vec::new();
            for &c in callees {
                if let Some(ps) = g.fn_params.get(c) {
                    extra.extend(ps.iter().copied());
                }
            }
            let ps = &mut g.fn_params[i];
            for e in extra {
                if !ps.contains(&e) {
                    ps.push(e);
                }
            }
        }
    }
}

/// Depth-first search from `root` (iterative: call chains may be long),
/// reporting the first cycle through each function on it.
fn find_cycle(
    root: usize,
    calls: &[Vec<usize>],
    state: &mut [u8],
    stack: &mut Vec<usize>,
    fns: &[&ast::Function],
    diags: &mut Vec<Diagnostic>,
) {
    if state[root] != 0 {
        return;
    }
    // The functions on the current path, each with the next callee to visit.
    let mut next: Vec<usize> = vec![0];
    state[root] = 1;
    stack.push(root);
    while let (Some(&i), Some(k)) = (stack.last(), next.last_mut()) {
        let Some(&c) = calls.get(i).and_then(|v| v.get(*k)) else {
            stack.pop();
            next.pop();
            state[i] = 2;
            continue;
        };
        *k += 1;
        if c >= state.len() {
            continue;
        }
        match state[c] {
            0 => {
                state[c] = 1;
                stack.push(c);
                next.push(0);
            }
            1 => {
                if let Some(pos) = stack.iter().position(|&x| x == c) {
                    let mut cycle: Vec<String> = stack[pos..]
                        .iter()
                        .map(|&k| fns[k].name.name.clone())
                        .collect();
                    cycle.push(fns[c].name.name.clone());
                    diags.push(Diagnostic::RecursiveFunction {
                        span: fns[c].name.span,
                        cycle,
                    });
                }
            }
            _ => {}
        }
    }
}

fn body(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    f: &ast::Function,
) -> (checked::Function, Vec<usize>, Vec<usize>) {
    let idx = g.fn_index.get(&f.name.name).copied().unwrap_or(0);
    let (arg_units, ret) = g.fn_sigs.get(idx).cloned().unwrap_or_default();
    let mut scope = FnScope {
        g,
        args: Vec::new(),
        locals: Vec::new(),
        later: HashMap::new(),
    };
    let mut seen: HashMap<String, Span> = HashMap::new();
    for ((n, _), d) in f.params.iter().zip(arg_units.iter()) {
        if let Some(prev) = seen.get(&n.name) {
            diags.push(Diagnostic::Duplicate {
                span: n.span,
                name: n.name.clone(),
                previous: *prev,
            });
        } else if let Some(outer) = g.value_spans.get(&n.name) {
            diags.push(Diagnostic::Shadowed {
                span: n.span,
                name: n.name.clone(),
                outer: *outer,
            });
        }
        seen.insert(n.name.clone(), n.span);
        scope.args.push((n.name.clone(), *d));
    }
    for l in &f.lets {
        scope.later.insert(l.name.name.clone(), l.name.span);
    }
    let mut lets = Vec::new();
    let mut used = Vec::new();
    let mut called = Vec::new();
    for l in &f.lets {
        if let Some(prev) = seen.get(&l.name.name) {
            diags.push(Diagnostic::Duplicate {
                span: l.name.span,
                name: l.name.name.clone(),
                previous: *prev,
            });
        } else if let Some(outer) = g.value_spans.get(&l.name.name) {
            diags.push(Diagnostic::Shadowed {
                span: l.name.span,
                name: l.name.name.clone(),
                outer: *outer,
            });
        }
        seen.insert(l.name.name.clone(), l.name.span);
        let forward = report_forward_uses(&scope, &l.value, diags);
        let unit = l.unit.as_ref().and_then(|u| declared_unit(u, diags));
        let (c, t) = {
            let mut cx = ExprChecker::new(&scope, diags, Mode::function());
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
            (c, t)
        };
        drop_undeclared(diags, &forward);
        lets.push(c);
        scope
            .locals
            .push((l.name.name.clone(), unit.unwrap_or(t.dim)));
        scope.later.remove(&l.name.name);
    }
    let forward = report_forward_uses(&scope, &f.body, diags);
    let body = {
        let mut cx = ExprChecker::new(&scope, diags, Mode::function());
        let c = cx.expect(&f.body, ret, &format!("the result of `{}`", f.name.name));
        used.append(&mut cx.used);
        called.append(&mut cx.called);
        c
    };
    drop_undeclared(diags, &forward);
    let mut params: Vec<usize> = used
        .iter()
        .filter_map(|r| {
            if let Ref::Param(i) = r {
                Some(*i)
            } else {
                None
            }
        })
        .collect();
    params.sort_unstable();
    params.dedup();
    called.sort_unstable();
    called.dedup();
    let cf = checked::Function {
        name: f.name.name.clone(),
        params: f
            .params
            .iter()
            .map(|(n, _)| n.name.clone())
            .zip(arg_units.iter().copied())
            .collect(),
        ret,
        lets,
        local_names: f.lets.iter().map(|l| l.name.name.clone()).collect(),
        body,
        doc: f.doc.clone(),
        span: f.span,
    };
    (cf, called, params)
}

/// Removes the "not declared" errors of names already reported as used too early.
fn drop_undeclared(diags: &mut Vec<Diagnostic>, forward: &[Span]) {
    diags.retain(|d| !matches!(d, Diagnostic::Undeclared { span, .. } if forward.contains(span)));
}

/// Reports names that refer to a local defined further down; returns their spans.
fn report_forward_uses(scope: &FnScope, e: &ast::Expr, diags: &mut Vec<Diagnostic>) -> Vec<Span> {
    let mut spans = Vec::new();
    let mut names = Vec::new();
    collect_names(e, &mut names);
    for (n, span) in names {
        if scope.locals.iter().any(|(l, _)| *l == n) || scope.args.iter().any(|(a, _)| *a == n) {
            continue;
        }
        if let Some(defined) = scope.later.get(&n) {
            diags.push(Diagnostic::UsedBeforeDefined {
                span,
                name: n,
                defined: *defined,
            });
            spans.push(span);
        }
    }
    spans
}

/// Every plain name an expression mentions, with its span.
pub(crate) fn collect_names(e: &ast::Expr, out: &mut Vec<(String, Span)>) {
    use ast::ExprKind::*;
    match &e.kind {
        Number { .. } => {}
        Name(n) => out.push((n.clone(), e.span)),
        Der(_) => {}
        Call { args, .. } => args.iter().for_each(|a| collect_names(a, out)),
        Unary(_, a) => collect_names(a, out),
        Binary(_, a, b) => {
            collect_names(a, out);
            collect_names(b, out);
        }
        If(c, a, b) => {
            collect_names(c, out);
            collect_names(a, out);
            collect_names(b, out);
        }
    }
}
