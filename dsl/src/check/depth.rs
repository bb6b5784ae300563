//! How deep the compiler recurses over an expression once lets and
//! functions are inlined: the compiler lowers a `let` where it is first used
//! and every call of a user function in place, so a chain of lets each using
//! the previous one, or functions calling functions, nests as deeply as one
//! long expression. The parser bounds each written expression
//! ([`crate::parse::MAX_EXPR_DEPTH`]); this bounds what they add up to, and
//! the nesting of calls the compiler inlines.

use crate::checked::{CExpr, Function, Ref};
use crate::diagnostic::Diagnostic;

/// Deepest expression, lets and function bodies inlined, that the checker
/// accepts.
pub const MAX_EXPANDED_DEPTH: usize = 2000;

/// Deepest nesting of user-function calls (a function calling a function
/// ...), as the compiler inlines every call.
pub const MAX_CALL_NESTING: usize = 256;

/// The inlined depth and call nesting of every function, by index.
#[derive(Clone, Debug, Default)]
pub(crate) struct FnDepths {
    /// Depth of the deepest local `let` or body, calls inlined.
    pub depth: Vec<usize>,
    /// Calls nested inside (1 for a function that calls none).
    pub nesting: Vec<usize>,
}

/// The depth (a leaf is 1) and call nesting of `e`, with `lets[i]` the
/// inlined depth of the model's `Ref::Let(i)`.
pub(crate) fn depth(e: &CExpr, lets: &[usize], fns: &FnDepths) -> (usize, usize) {
    let kids = |xs: &mut dyn Iterator<Item = &CExpr>| {
        xs.map(|x| depth(x, lets, fns))
            .fold((0, 0), |(d, n), (a, b)| (d.max(a), n.max(b)))
    };
    match e {
        CExpr::Const(_) => (1, 0),
        CExpr::Ref(Ref::Let(i)) => (1 + lets.get(*i).copied().unwrap_or(0), 0),
        CExpr::Ref(_) => (1, 0),
        CExpr::Neg(a) | CExpr::Not(a) => {
            let (d, n) = depth(a, lets, fns);
            (d + 1, n)
        }
        CExpr::Binary(_, a, b) => {
            let (d, n) = kids(&mut [a.as_ref(), b.as_ref()].into_iter());
            (d + 1, n)
        }
        CExpr::If(c, a, b) => {
            let (d, n) = kids(&mut [c.as_ref(), a.as_ref(), b.as_ref()].into_iter());
            (d + 1, n)
        }
        CExpr::Builtin(_, args) => {
            let (d, n) = kids(&mut args.iter());
            (d + 1, n)
        }
        CExpr::Call(f, args) => {
            let (d, n) = kids(&mut args.iter());
            let fd = fns.depth.get(*f).copied().unwrap_or(0);
            let fnest = fns.nesting.get(*f).copied().unwrap_or(0);
            ((d + 1).max(1 + fd), n.max(fnest))
        }
    }
}

/// The functions each function calls.
fn callees(f: &Function) -> Vec<usize> {
    fn go(e: &CExpr, out: &mut Vec<usize>) {
        match e {
            CExpr::Const(_) | CExpr::Ref(_) => {}
            CExpr::Neg(a) | CExpr::Not(a) => go(a, out),
            CExpr::Binary(_, a, b) => {
                go(a, out);
                go(b, out);
            }
            CExpr::If(c, a, b) => {
                go(c, out);
                go(a, out);
                go(b, out);
            }
            CExpr::Builtin(_, args) => args.iter().for_each(|a| go(a, out)),
            CExpr::Call(i, args) => {
                out.push(*i);
                args.iter().for_each(|a| go(a, out));
            }
        }
    }
    let mut out = Vec::new();
    for e in f.lets.iter().chain(std::iter::once(&f.body)) {
        go(e, &mut out);
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The depths of every function (callees first, by an iterative search, so
/// that long call chains need no stack), reporting those past the limits.
/// Calls in a cycle (reported elsewhere) count as leaves.
pub(crate) fn functions(fs: &[Function], diags: &mut Vec<Diagnostic>) -> FnDepths {
    let n = fs.len();
    let calls: Vec<Vec<usize>> = fs.iter().map(callees).collect();
    let mut out = FnDepths {
        depth: vec![0; n],
        nesting: vec![0; n],
    };
    // 0: not seen, 1: on the stack, 2: done.
    let mut state = vec![0u8; n];
    for root in 0..n {
        if state[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        state[root] = 1;
        while let Some(&mut (f, ref mut k)) = stack.last_mut() {
            if let Some(&c) = calls[f].get(*k) {
                *k += 1;
                if c < n && state[c] == 0 {
                    state[c] = 1;
                    stack.push((c, 0));
                }
                continue;
            }
            stack.pop();
            state[f] = 2;
            let mut d = 0;
            let mut nest = 0;
            for e in fs[f].lets.iter().chain(std::iter::once(&fs[f].body)) {
                let (a, b) = depth(e, &[], &out);
                d = d.max(a);
                nest = nest.max(b);
            }
            out.depth[f] = d;
            out.nesting[f] = nest + 1;
            if out.nesting[f] == MAX_CALL_NESTING + 1 {
                diags.push(Diagnostic::TooDeep {
                    span: fs[f].span,
                    what: format!(
                        "the calls inside `{}` (the compiler inlines every call)",
                        fs[f].name
                    ),
                    depth: out.nesting[f],
                    limit: MAX_CALL_NESTING,
                    unit: "functions",
                });
            } else if out.nesting[f] <= MAX_CALL_NESTING
                && d > MAX_EXPANDED_DEPTH
                && calls[f]
                    .iter()
                    .all(|&c| out.depth.get(c).is_none_or(|&x| x <= MAX_EXPANDED_DEPTH))
            {
                diags.push(Diagnostic::TooDeep {
                    span: fs[f].span,
                    what: format!(
                        "the body of `{}`, with the functions it calls inlined",
                        fs[f].name
                    ),
                    depth: d,
                    limit: MAX_EXPANDED_DEPTH,
                    unit: "levels",
                });
            }
        }
    }
    out
}

/// Reports an expression of a model deeper than the limit, lets and calls inlined.
pub(crate) fn report(
    diags: &mut Vec<Diagnostic>,
    d: usize,
    span: crate::source::Span,
    what: impl FnOnce() -> String,
) -> bool {
    if d > MAX_EXPANDED_DEPTH {
        diags.push(Diagnostic::TooDeep {
            span,
            what: what(),
            depth: d,
            limit: MAX_EXPANDED_DEPTH,
            unit: "levels",
        });
        return true;
    }
    false
}
