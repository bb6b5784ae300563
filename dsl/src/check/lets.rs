//! The lets of a model: their order (each after those it names, cycles
//! reported), the controls each reaches, the remapping of parameter and let
//! indices, and the depth of every expression with lets and functions inlined.

use std::collections::HashMap;

use super::function::collect_names;
use crate::ast;
use crate::checked::{self, CExpr, Ref};
use crate::diagnostic::Diagnostic;

/// For each let (by index), the controls it reaches through other lets:
/// one sweep in dependency order (`order`), so long chains of lets need no
/// stack (a let on a reported cycle may miss some).
pub(super) fn let_controls(lets: &[Option<checked::Named>], order: &[usize]) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); lets.len()];
    for &i in order {
        let Some(l) = lets.get(i).and_then(|l| l.as_ref()) else {
            continue;
        };
        let mut v = Vec::new();
        for r in refs_of(&l.value) {
            match r {
                Ref::Control(k) => v.push(k),
                Ref::Let(j) if j != i => v.extend(out.get(j).into_iter().flatten().copied()),
                _ => {}
            }
        }
        v.sort_unstable();
        v.dedup();
        out[i] = v;
    }
    out
}

/// Reports the lets, outputs, equations and constraints of a model that
/// are too deep once the lets and functions they use are inlined (the first
/// of a chain: the lets that use it are not reported again).
pub(super) fn expanded_depths(
    fns: &super::depth::FnDepths,
    diags: &mut Vec<Diagnostic>,
    lets: &[checked::Named],
    outputs: &[checked::Named],
    equations: &[checked::Equation],
    constraints: &[checked::Constraint],
) {
    use super::depth::{depth, report, MAX_EXPANDED_DEPTH};
    let mut ld: Vec<usize> = vec![0; lets.len()];
    for (k, l) in lets.iter().enumerate() {
        let (d, _) = depth(&l.value, &ld, fns);
        // A let over a reported one counts as shallow, so that only the first is reported.
        ld[k] = if report(diags, d, l.span, || {
            format!(
                "`let {}`, with the lets and functions it uses inlined",
                l.name
            )
        }) {
            1
        } else {
            d
        };
    }
    for o in outputs {
        report(diags, depth(&o.value, &ld, fns).0, o.span, || {
            format!(
                "`output {}`, with the lets and functions it uses inlined",
                o.name
            )
        });
    }
    for e in equations {
        let d = depth(&e.lhs, &ld, fns).0.max(depth(&e.rhs, &ld, fns).0);
        report(diags, d, e.span, || {
            format!(
                "equation `{}`, with the lets and functions it uses inlined",
                e.name
            )
        });
    }
    for c in constraints {
        let d = depth(&c.expr, &ld, fns).0;
        if d > MAX_EXPANDED_DEPTH
            && !diags
                .iter()
                .any(|x| matches!(x, Diagnostic::TooDeep { span, .. } if *span == c.span))
        {
            report(diags, d, c.span, || {
                format!(
                    "constraint `{}`, with the lets and functions it uses inlined",
                    c.name
                )
            });
        }
    }
}

/// The inlined depth of every let of a checked model (in its order).
pub(crate) fn let_depths(m: &checked::Model, fns: &super::depth::FnDepths) -> Vec<usize> {
    let mut ld: Vec<usize> = vec![0; m.lets.len()];
    for (k, l) in m.lets.iter().enumerate() {
        ld[k] = super::depth::depth(&l.value, &ld, fns)
            .0
            .min(super::depth::MAX_EXPANDED_DEPTH);
    }
    ld
}

/// Every reference in an expression.
pub(crate) fn refs_of(e: &CExpr) -> Vec<Ref> {
    e.refs()
}

pub(super) fn remap_expr(e: &mut CExpr, params: &HashMap<usize, usize>, lets: &[usize]) {
    match e {
        CExpr::Const(_) => {}
        CExpr::Ref(r) => match r {
            Ref::Param(i) => {
                if let Some(j) = params.get(i) {
                    *i = *j;
                }
            }
            Ref::Let(i) => {
                if let Some(j) = lets.get(*i) {
                    *i = *j;
                }
            }
            _ => {}
        },
        CExpr::Neg(a) | CExpr::Not(a) => remap_expr(a, params, lets),
        CExpr::Binary(_, a, b) => {
            remap_expr(a, params, lets);
            remap_expr(b, params, lets);
        }
        CExpr::Builtin(_, args) | CExpr::Call(_, args) => {
            args.iter_mut().for_each(|a| remap_expr(a, params, lets))
        }
        CExpr::If(c, a, b) => {
            remap_expr(c, params, lets);
            remap_expr(a, params, lets);
            remap_expr(b, params, lets);
        }
    }
}

/// Orders lets so each follows those it names; reports cycles.
pub(super) fn let_order(lets: &[(&ast::LetDecl, bool)], diags: &mut Vec<Diagnostic>) -> Vec<usize> {
    let index: HashMap<&str, usize> = lets
        .iter()
        .enumerate()
        .map(|(i, (l, _))| (l.name.name.as_str(), i))
        .collect();
    let deps: Vec<Vec<usize>> = lets
        .iter()
        .map(|(l, _)| {
            let mut names = Vec::new();
            collect_names(&l.value, &mut names);
            let mut d: Vec<usize> = names
                .iter()
                .filter_map(|(n, _)| index.get(n.as_str()).copied())
                .collect();
            d.dedup();
            d
        })
        .collect();
    let mut state = vec![0u8; lets.len()];
    let mut order = Vec::new();
    let mut reported = false;
    for start in 0..lets.len() {
        // Iterative DFS: (node, next dependency to visit).
        if state[start] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(start, 0)];
        state[start] = 1;
        while let Some(&mut (node, ref mut k)) = stack.last_mut() {
            if let Some(&d) = deps[node].get(*k) {
                *k += 1;
                match state[d] {
                    0 => {
                        state[d] = 1;
                        stack.push((d, 0));
                    }
                    1 if !reported => {
                        let pos = stack.iter().position(|(n, _)| *n == d).unwrap_or(0);
                        let mut cycle: Vec<String> = stack[pos..]
                            .iter()
                            .map(|(n, _)| lets[*n].0.name.name.clone())
                            .collect();
                        cycle.push(lets[d].0.name.name.clone());
                        diags.push(Diagnostic::CyclicLet {
                            span: lets[d].0.name.span,
                            cycle,
                        });
                        reported = true;
                    }
                    _ => {}
                }
            } else {
                state[node] = 2;
                order.push(node);
                stack.pop();
            }
        }
    }
    // Lets on a cycle keep a provisional unit; the model is rejected anyway.
    order
}
