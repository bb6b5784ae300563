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
    /// An operation on finite numbers gave no finite number (division by
    /// zero, overflow, `sqrt` of a negative, ...): the reason, with the values.
    Meaningless(String),
}

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            EvalError::NotConstant(r) => {
                write!(f, "it refers to {r:?}, which is not known before solving")
            }
            EvalError::Call => write!(f, "it calls a user function"),
            EvalError::Meaningless(m) => write!(f, "{m}"),
        }
    }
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

/// A number as messages print it.
fn show(x: f64) -> String {
    if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x}")
    }
}

/// Like [`eval_with`], but an operation whose operands are numbers and
/// whose result is not (NaN), or whose operands are finite and whose result
/// is infinite (division by zero, overflow, `log(0)`), is an error that
/// names the operation and its values. `inf` written as such, and
/// arithmetic on it that stays meaningful (`2 * inf`), pass.
pub fn eval_checked(e: &CExpr, lookup: &dyn Fn(Ref) -> Option<f64>) -> Result<f64, EvalError> {
    let go = |x: &CExpr| eval_checked(x, lookup);
    let bad = |m: String| Err(EvalError::Meaningless(m));
    let v = match e {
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
            let r = eval_with(
                &CExpr::Binary(*op, Box::new(CExpr::Const(x)), Box::new(CExpr::Const(y))),
                &|_| None,
            )?;
            let finite_in = x.is_finite() && y.is_finite();
            let (xs, ys) = (show(x), show(y));
            if r.is_nan() {
                return bad(match op {
                    Op::Div => format!("`{xs} / {ys}` is not a number"),
                    Op::Pow if x < 0.0 => {
                        format!("a negative number to a fractional power in `({xs}) ^ {ys}`")
                    }
                    Op::Add => format!("`{xs} + {ys}` is not a number"),
                    Op::Sub => format!("`{xs} - {ys}` is not a number"),
                    Op::Mul => format!("`{xs} * {ys}` is not a number"),
                    _ => format!("`{xs} ^ {ys}` is not a number"),
                });
            }
            if r.is_infinite() && finite_in {
                return bad(match op {
                    Op::Div => format!("division by zero in `{xs} / {ys}`"),
                    Op::Pow if x == 0.0 => format!("zero to a negative power in `{xs} ^ {ys}`"),
                    Op::Pow => format!("overflow in `{xs} ^ {ys}` (too large for a number)"),
                    Op::Add => format!("overflow in `{xs} + {ys}` (too large for a number)"),
                    Op::Sub => format!("overflow in `{xs} - {ys}` (too large for a number)"),
                    _ => format!("overflow in `{xs} * {ys}` (too large for a number)"),
                });
            }
            r
        }
        CExpr::Builtin(b, args) => {
            let v: Vec<f64> = args.iter().map(go).collect::<Result<_, _>>()?;
            let r = eval_with(
                &CExpr::Builtin(*b, v.iter().map(|x| CExpr::Const(*x)).collect()),
                &|_| None,
            )?;
            let finite_in = v.iter().all(|x| x.is_finite());
            let any_nan = v.iter().any(|x| x.is_nan());
            let a = v.first().copied().unwrap_or(f64::NAN);
            let args = v.iter().map(|x| show(*x)).collect::<Vec<_>>().join(", ");
            let call = format!("{}({args})", b.name());
            if r.is_nan() && !any_nan {
                return bad(match b {
                    Builtin::Sqrt => format!("the square root of a negative number in `{call}`"),
                    Builtin::Log => format!("the logarithm of a negative number in `{call}`"),
                    _ => format!("`{call}` is not a number"),
                });
            }
            if r.is_infinite() && finite_in {
                return bad(match b {
                    Builtin::Log if a == 0.0 => format!("the logarithm of zero in `{call}`"),
                    _ => format!("overflow in `{call}` (too large for a number)"),
                });
            }
            r
        }
        CExpr::Call(..) => return Err(EvalError::Call),
        CExpr::If(c, a, b) => {
            if go(c)? != 0.0 {
                go(a)?
            } else {
                go(b)?
            }
        }
    };
    Ok(v)
}
