//! Evaluation of constant and parametric expressions (bounds, defaults,
//! problem conditions) to numbers. Used by the checker for compile-time
//! values and by the CLI for problem values that depend on parameters.

use crate::checked::{Builtin, CExpr, Op, Ref};

/// Why an expression has no value.
#[derive(Clone, Debug, PartialEq)]
pub enum EvalError {
    /// It refers to something that is not a parameter.
    NotConstant(Ref),
    /// It calls a user function (not available here).
    Call,
}

/// Evaluates `e` with `params[i]` for `Ref::Param(i)`.
pub fn eval(e: &CExpr, params: &[f64]) -> Result<f64, EvalError> {
    eval_with(e, &|r| match r {
        Ref::Param(i) => params.get(i).copied(),
        _ => None,
    })
}

/// Evaluates `e`, resolving references through `lookup`.
pub fn eval_with(e: &CExpr, lookup: &dyn Fn(Ref) -> Option<f64>) -> Result<f64, EvalError> {
    let go = |x: &CExpr| eval_with(x, lookup);
    Ok(match e {
        CExpr::Const(v) => *v,
        CExpr::Ref(r) => lookup(*r).ok_or(EvalError::NotConstant(*r))?,
        CExpr::Neg(a) => -go(a)?,
        CExpr::Not(a) => {
            if go(a)? != 0.0 {
                0.0
            } else {
                1.0
            }
        }
        CExpr::Binary(op, a, b) => {
            let (x, y) = (go(a)?, go(b)?);
            let t = |c: bool| if c { 1.0 } else { 0.0 };
            match op {
                Op::Add => x + y,
                Op::Sub => x - y,
                Op::Mul => x * y,
                Op::Div => x / y,
                Op::Pow => x.powf(y),
                Op::Lt => t(x < y),
                Op::Le => t(x <= y),
                Op::Gt => t(x > y),
                Op::Ge => t(x >= y),
                Op::Eq => t(x == y),
                Op::Ne => t(x != y),
                Op::And => t(x != 0.0 && y != 0.0),
                Op::Or => t(x != 0.0 || y != 0.0),
            }
        }
        CExpr::Builtin(b, args) => {
            let v: Vec<f64> = args.iter().map(go).collect::<Result<_, _>>()?;
            let a = v.first().copied().unwrap_or(f64::NAN);
            let b2 = v.get(1).copied().unwrap_or(f64::NAN);
            let c = v.get(2).copied().unwrap_or(f64::NAN);
            match b {
                Builtin::Sin => a.sin(),
                Builtin::Cos => a.cos(),
                Builtin::Tan => a.tan(),
                Builtin::Atan => a.atan(),
                Builtin::Atan2 => a.atan2(b2),
                Builtin::Exp => a.exp(),
                Builtin::Log => a.ln(),
                Builtin::Sqrt => a.sqrt(),
                Builtin::Tanh => a.tanh(),
                Builtin::Abs => a.abs(),
                Builtin::Min => a.min(b2),
                Builtin::Max => a.max(b2),
                Builtin::Smin => (a + b2 - ((a - b2).powi(2) + c * c).sqrt()) / 2.0,
                Builtin::Smax => (a + b2 + ((a - b2).powi(2) + c * c).sqrt()) / 2.0,
            }
        }
        CExpr::Call(..) => return Err(EvalError::Call),
        CExpr::If(c, a, b) => {
            if go(c)? != 0.0 {
                go(a)?
            } else {
                go(b)?
            }
        }
    })
}
