//! Constraints: `a op b [op c]` normalised into rows `lower <= expr <= upper`
//! with constant bounds where a side is a number.

use super::expr::{ExprChecker, Ty};
use super::model::refs_of;
use crate::ast::{self, RelOp};
use crate::checked::{self, CExpr, Op};
use crate::diagnostic::Diagnostic;
use crate::units::Dim;

/// Normalises `a op b [op c]` into rows `lower <= expr <= upper`.
pub(crate) fn normalise(
    cx: &mut ExprChecker,
    c: &ast::Constraint,
    count: usize,
) -> Vec<checked::Constraint> {
    let base = c
        .label
        .as_ref()
        .map(|l| l.name.clone())
        .unwrap_or_else(|| format!("c{}", count + 1));
    let sides: Vec<(CExpr, Ty)> = c.sides.iter().map(|s| cx.number(s)).collect();
    let mut unit = Dim::ONE;
    let mut any_err = false;
    for w in 0..sides.len().saturating_sub(1) {
        let t = cx.unify(
            c.span,
            "compare",
            (&c.sides[w], sides[w].1),
            (&c.sides[w + 1], sides[w + 1].1),
        );
        any_err |= t.err;
        if !t.poly {
            unit = t.dim;
        }
    }
    if any_err {
        return Vec::new();
    }
    // A constant side must have a value (`1 / 0` would silently drop the bound).
    for (k, (e, _)) in sides.iter().enumerate() {
        if !refs_of(e).is_empty() {
            continue;
        }
        if let Err(super::consteval::EvalError::Meaningless(why)) =
            super::consteval::eval_checked(e, &|_| None)
        {
            cx.diags.push(Diagnostic::BadValue {
                span: c.sides[k].span,
                message: format!("a side of this constraint cannot be computed: {why}"),
            });
            return Vec::new();
        }
    }
    let is_const = |e: &CExpr| refs_of(e).is_empty() && super::consteval::eval(e, &[]).is_ok();
    let val = |e: &CExpr| super::consteval::eval(e, &[]).unwrap_or(f64::NAN);
    let sub =
        |a: &CExpr, b: &CExpr| CExpr::Binary(Op::Sub, Box::new(a.clone()), Box::new(b.clone()));
    let row = |name: String, expr: CExpr, lower: f64, upper: f64| checked::Constraint {
        name,
        expr,
        unit,
        lower,
        upper,
        span: c.span,
    };
    let two = |name: String, a: &CExpr, op: RelOp, b: &CExpr| -> checked::Constraint {
        let (lo_inf, hi_inf) = (f64::NEG_INFINITY, f64::INFINITY);
        match op {
            RelOp::Le if is_const(b) => row(name, a.clone(), lo_inf, val(b)),
            RelOp::Le if is_const(a) => row(name, b.clone(), val(a), hi_inf),
            RelOp::Le => row(name, sub(a, b), lo_inf, 0.0),
            RelOp::Ge if is_const(b) => row(name, a.clone(), val(b), hi_inf),
            RelOp::Ge if is_const(a) => row(name, b.clone(), lo_inf, val(a)),
            RelOp::Ge => row(name, sub(a, b), 0.0, hi_inf),
            RelOp::Eq if is_const(b) => row(name, a.clone(), val(b), val(b)),
            RelOp::Eq if is_const(a) => row(name, b.clone(), val(a), val(a)),
            RelOp::Eq => row(name, sub(a, b), 0.0, 0.0),
        }
    };
    match (sides.len(), c.ops.as_slice()) {
        (2, [(op, _)]) => vec![two(base, &sides[0].0, *op, &sides[1].0)],
        (3, [(o1, s1), (o2, _)]) => {
            if o1 != o2 || *o1 == RelOp::Eq {
                cx.diags.push(Diagnostic::ConstraintShape {
                    span: s1.to(c.ops[1].1),
                    message: format!(
                        "a two-sided constraint needs `<= ... <=` or `>= ... >=`, not `{} ... {}`",
                        o1.symbol(),
                        o2.symbol()
                    ),
                });
                return Vec::new();
            }
            let (a, b, cc) = (&sides[0].0, &sides[1].0, &sides[2].0);
            let (lo, hi) = if *o1 == RelOp::Le { (a, cc) } else { (cc, a) };
            if is_const(lo) && is_const(hi) {
                if val(lo) > val(hi) {
                    cx.diags.push(Diagnostic::ConstraintShape {
                        span: c.span,
                        message: format!(
                            "this constraint can never hold: {} > {}",
                            val(lo),
                            val(hi)
                        ),
                    });
                }
                vec![row(base, b.clone(), val(lo), val(hi))]
            } else {
                vec![
                    two(format!("{base}_lo"), b, RelOp::Ge, lo),
                    two(format!("{base}_hi"), b, RelOp::Le, hi),
                ]
            }
        }
        _ => Vec::new(),
    }
}
