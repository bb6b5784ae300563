//! The message of an `evaluation_error` in the source's terms: where the
//! model could not be evaluated (the runtime's
//! [`EvaluationSite`], found at the solver's last iterate) becomes the
//! `let`, equation or constraint with its file, line and column, the
//! operation that failed with its values, and the point along the horizon.
//! A value that is not a number is found by evaluating the source; a first
//! or second derivative that is not finite, by evaluating the source with
//! its derivatives along the variables of the failing entry (hyper-dual
//! numbers, taking only the branches of `if`, `min` and `max` that the
//! point takes, as the compiled derivatives do). This module reads the
//! checked program, the model and the last iterate; it changes nothing.

use std::collections::HashMap;

use vdm_dsl::check::consteval::{eval_checked, EvalError};
use vdm_dsl::checked::{Builtin, CExpr, Model, Op, Program, Ref};
use vdm_runtime::collocation::{self, EvaluationSite, OcpSpec, SiteKind, WarmPoint};

/// The most entries of the model point that a message lists.
const SHOWN_VALUES: usize = 12;

/// Where a step that ended `evaluation_error` could not evaluate its model
/// (`model`, compiled or interpreted, of `source` in `program`), at the
/// solver's last iterate `raw`, described by [`describe`]; `None` when no
/// collocation point fails there (a track or boundary row).
pub fn message(
    program: &Program,
    source: &Model,
    model: &dyn vdm_runtime::model::Model,
    spec: &OcpSpec,
    raw: &WarmPoint,
) -> Option<String> {
    let tr = collocation::Transcription::new(model, spec).ok()?;
    let site = tr.evaluation_site(&raw.solution().x)?;
    let spatial = spec.spatial.is_some();
    if site.kind == SiteKind::SecondDerivative {
        let pairs = non_finite_hessian_entries(model, &site);
        return Some(describe_derivative(program, source, &site, &pairs, spatial));
    }
    Some(describe(program, source, &site, spatial))
}

/// The `(row, col)` variable names of the Hessian entries (of the sum of the
/// rows) that are not finite at `site`, in the model's pattern order; every
/// pair of variables when the model cannot say.
fn non_finite_hessian_entries(
    model: &dyn vdm_runtime::model::Model,
    site: &EvaluationSite,
) -> Vec<(String, String)> {
    let info = model.info();
    let v: Vec<f64> = site.values.iter().map(|(_, x)| *x).collect();
    let p: Vec<f64> = site.params.iter().map(|(_, x)| *x).collect();
    let pattern = model.hessian_pattern();
    let mut h = vec![0.0; pattern.len()];
    let ones = vec![1.0; info.n_rows()];
    let name = |i: u32| info.vars[i as usize].name.to_string();
    match model.hessian(&v, &p, &ones, &mut h) {
        Ok(()) if h.iter().any(|x| !x.is_finite()) => (pattern.iter().zip(&h))
            .filter(|(_, x)| !x.is_finite())
            .map(|(&(r, c), _)| (name(r), name(c)))
            .collect(),
        _ => all_pairs(site),
    }
}

/// Every pair `(x, y)` of the site's variables with `y` not after `x`.
fn all_pairs(site: &EvaluationSite) -> Vec<(String, String)> {
    let names: Vec<&String> = site.values.iter().map(|(n, _)| n).collect();
    let mut out = Vec::new();
    for (i, x) in names.iter().enumerate() {
        for y in &names[..=i] {
            out.push(((*x).clone(), (*y).clone()));
        }
    }
    out
}

/// Describes `site` of `model` (a model of `program`) for a user: the first
/// `let` whose value is not a number there, else the row itself, with its
/// source location; for a first or second derivative that is not finite, the
/// first `let` on the way whose derivative is not, else the row, with the
/// operation (a second derivative of an unknown row is looked for along
/// every pair of variables). `spatial`: the horizon is the arc length, not time.
pub fn describe(program: &Program, model: &Model, site: &EvaluationSite, spatial: bool) -> String {
    match &site.kind {
        SiteKind::Derivative(x) => {
            let pairs = [(x.clone(), x.clone())];
            return describe_derivative(program, model, site, &pairs, spatial);
        }
        SiteKind::SecondDerivative => {
            return describe_derivative(program, model, site, &all_pairs(site), spatial);
        }
        SiteKind::Value(_) | SiteKind::Refused(_) => {}
    }
    let values: HashMap<&str, f64> = site.values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let params: HashMap<&str, f64> = site.params.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let mut lets: Vec<Option<f64>> = vec![None; model.lets.len()];
    let where_ = position(site, spatial);
    let point = point_values(model, &values);
    let at = |span| program.sources.location(span);
    let found = {
        let mut found = None;
        for (i, l) in model.lets.iter().enumerate() {
            match evaluate(&l.value, model, &values, &params, &lets, site, spatial) {
                Ok(v) => lets[i] = Some(v),
                Err(EvalError::Meaningless(m)) => {
                    found = Some(format!("{}: `let {}`: {m}", at(l.span), l.name));
                    break;
                }
                Err(_) => {}
            }
        }
        found
    };
    let found = found.or_else(|| {
        let row = site.row.as_deref()?;
        let eval = |e: &CExpr| evaluate(e, model, &values, &params, &lets, site, spatial);
        if let Some(eq) = model.equations.iter().find(|e| e.name == row) {
            let m = match (eval(&eq.lhs), eval(&eq.rhs)) {
                (Err(EvalError::Meaningless(m)), _) | (_, Err(EvalError::Meaningless(m))) => m,
                _ => site.what(),
            };
            return Some(format!("{}: equation `{row}`: {m}", at(eq.span)));
        }
        let c = model.constraints.iter().find(|c| c.name == row)?;
        let m = match eval(&c.expr) {
            Err(EvalError::Meaningless(m)) => m,
            _ => site.what(),
        };
        Some(format!("{}: constraint `{row}`: {m}", at(c.span)))
    });
    let what = found.unwrap_or_else(|| site.what());
    format!("the model cannot be evaluated: {what}, {where_}; there (SI) {point}")
}

/// Where along the horizon `site` is, as the messages say it.
fn position(site: &EvaluationSite, spatial: bool) -> String {
    format!(
        "at collocation point {} ({} = {:.6} {})",
        site.point,
        if spatial { "s" } else { "t" },
        site.at,
        if spatial { "m" } else { "s" }
    )
}

/// Describes a derivative of `site` that is not finite: with `site.kind` a
/// first derivative, of `site.row` along its variable (`pairs` holds it
/// twice); a second derivative, of the first equation or constraint (or
/// `site.row` when it is known) whose second derivative along one of `pairs`
/// (variable names) is not finite. Names the first `let` on the way whose
/// derivative is not finite there, else the row, with the operation.
fn describe_derivative(
    program: &Program,
    model: &Model,
    site: &EvaluationSite,
    pairs: &[(String, String)],
    spatial: bool,
) -> String {
    let second = !matches!(site.kind, SiteKind::Derivative(_));
    let values: HashMap<&str, f64> = site.values.iter().map(|(n, v)| (n.as_str(), *v)).collect();
    let params: HashMap<&str, f64> = site.params.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let at = |span| program.sources.location(span);
    let equations = (model.equations.iter())
        .map(|e| ("equation", e.name.as_str(), e.span, vec![&e.lhs, &e.rhs]));
    let constraints =
        (model.constraints.iter()).map(|c| ("constraint", c.name.as_str(), c.span, vec![&c.expr]));
    let rows = equations
        .chain(constraints)
        .filter(|(_, name, ..)| site.row.as_deref().is_none_or(|r| r == *name));
    let mut found = None;
    'search: for (kind, name, span, sides) in rows {
        for (x, y) in pairs {
            for e in &sides {
                let mut d = Derivatives {
                    program,
                    model,
                    values: &values,
                    params: &params,
                    time: (!spatial).then_some(site.at),
                    along: (x, y),
                    second,
                    lets: vec![None; model.lets.len()],
                    first_let: None,
                    first_op: None,
                };
                if d.eval(e, &mut None).is_some_and(|v| d.bad(&v)) {
                    found = Some((kind, name, span, x, y, d.first_let, d.first_op));
                    break 'search;
                }
            }
        }
    }
    let what = match found {
        Some((kind, name, span, x, y, first_let, op)) => {
            let which = match (second, x == y) {
                (false, _) => format!("derivative with respect to `{x}`"),
                (true, true) => format!("second derivative with respect to `{x}`"),
                (true, false) => format!("second derivative with respect to `{x}` and `{y}`"),
            };
            let op = op.map(|o| format!(" in `{o}`")).unwrap_or_default();
            match first_let.and_then(|i| model.lets.get(i)) {
                Some(l) => format!(
                    "{}: `let {}` (in {kind} `{name}`): its {which} is not finite{op}",
                    at(l.span),
                    l.name
                ),
                None => format!(
                    "{}: {kind} `{name}`: its {which} is not finite{op}",
                    at(span)
                ),
            }
        }
        None => site.what(),
    };
    let point = point_values(model, &values);
    let where_ = position(site, spatial);
    format!("the model cannot be evaluated: {what}, {where_}; there (SI) {point}")
}

/// A value with its derivatives along two variables `a` and `b` and the
/// second derivative along both (a hyper-dual number).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Dual {
    v: f64,
    a: f64,
    b: f64,
    ab: f64,
}

impl Dual {
    fn constant(v: f64) -> Dual {
        Dual {
            v,
            a: 0.0,
            b: 0.0,
            ab: 0.0,
        }
    }
}

/// `f * d`, zero where `d` is: along a variable that an operand does not
/// depend on, the derivative is zero (as the compiled model has no entry
/// there), whatever the local derivative.
fn times(f: f64, d: f64) -> f64 {
    if d == 0.0 {
        0.0
    } else {
        f * d
    }
}

/// `f(x)` from `[f, f', f'']` at `x.v`.
fn chain1(x: Dual, [f, f1, f2]: [f64; 3]) -> Dual {
    Dual {
        v: f,
        a: times(f1, x.a),
        b: times(f1, x.b),
        ab: times(f1, x.ab) + times(f2, x.a * x.b),
    }
}

/// `f(x, y)` from `[f, f_x, f_y, f_xx, f_xy, f_yy]` at `(x.v, y.v)`.
fn chain2(x: Dual, y: Dual, [f, fx, fy, fxx, fxy, fyy]: [f64; 6]) -> Dual {
    Dual {
        v: f,
        a: times(fx, x.a) + times(fy, y.a),
        b: times(fx, x.b) + times(fy, y.b),
        ab: times(fx, x.ab)
            + times(fy, y.ab)
            + times(fxx, x.a * x.b)
            + times(fxy, x.a * y.b + x.b * y.a)
            + times(fyy, y.a * y.b),
    }
}

fn add(x: Dual, y: Dual) -> Dual {
    chain2(x, y, [x.v + y.v, 1.0, 1.0, 0.0, 0.0, 0.0])
}

fn sub(x: Dual, y: Dual) -> Dual {
    chain2(x, y, [x.v - y.v, 1.0, -1.0, 0.0, 0.0, 0.0])
}

fn mul(x: Dual, y: Dual) -> Dual {
    chain2(x, y, [x.v * y.v, y.v, x.v, 0.0, 1.0, 0.0])
}

fn div(x: Dual, y: Dual) -> Dual {
    let (p, q) = (x.v, y.v);
    chain2(
        x,
        y,
        [
            p / q,
            1.0 / q,
            -p / (q * q),
            0.0,
            -1.0 / (q * q),
            2.0 * p / (q * q * q),
        ],
    )
}

fn pow(x: Dual, y: Dual) -> Dual {
    let (p, q) = (x.v, y.v);
    let l = p.ln();
    let f = p.powf(q);
    chain2(
        x,
        y,
        [
            f,
            q * p.powf(q - 1.0),
            f * l,
            q * (q - 1.0) * p.powf(q - 2.0),
            p.powf(q - 1.0) * (1.0 + q * l),
            f * l * l,
        ],
    )
}

fn sqrt(x: Dual) -> Dual {
    let r = x.v.sqrt();
    chain1(x, [r, 0.5 / r, -0.25 / (r * x.v)])
}

/// `min(x, y)` or `max(x, y)` (`min`): the operand the value takes (the other
/// one when one is NaN, as `f64::min` and `f64::max` do), with its derivatives.
fn min_max(x: Dual, y: Dual, min: bool) -> Dual {
    let first = if min { x.v <= y.v } else { x.v >= y.v };
    if first || y.v.is_nan() {
        x
    } else {
        y
    }
}

/// `smin(x, y, e)` or `smax(x, y, e)` (`sign` -1 or 1), by its definition.
fn smooth(x: Dual, y: Dual, e: Dual, sign: f64) -> Dual {
    let d = sub(x, y);
    let r = sqrt(add(mul(d, d), mul(e, e)));
    let s = add(x, y);
    let s = if sign < 0.0 { sub(s, r) } else { add(s, r) };
    mul(s, Dual::constant(0.5))
}

fn truth(b: bool) -> Dual {
    Dual::constant(if b { 1.0 } else { 0.0 })
}

/// The arguments and local `let`s of a user function being evaluated.
struct Frame {
    function: usize,
    args: Vec<Dual>,
    locals: Vec<Option<Dual>>,
}

/// Evaluation of checked expressions with their derivatives along two
/// variables (by name; the same name twice for one variable), recording the
/// first model `let` and the first operation whose derivatives are not
/// finite while their operands' are.
struct Derivatives<'a> {
    program: &'a Program,
    model: &'a Model,
    values: &'a HashMap<&'a str, f64>,
    params: &'a HashMap<&'a str, f64>,
    time: Option<f64>,
    along: (&'a str, &'a str),
    /// Whether the second derivative counts (else the first only).
    second: bool,
    lets: Vec<Option<Dual>>,
    first_let: Option<usize>,
    first_op: Option<String>,
}

impl Derivatives<'_> {
    /// Whether the derivatives that count are not finite (the value is).
    fn bad(&self, d: &Dual) -> bool {
        d.v.is_finite()
            && !(d.a.is_finite() && (!self.second || (d.b.is_finite() && d.ab.is_finite())))
    }

    fn input(&self, name: &str) -> Option<Dual> {
        let v = *self.values.get(name)?;
        let seed = |n: &str| if n == name { 1.0 } else { 0.0 };
        Some(Dual {
            v,
            a: seed(self.along.0),
            b: seed(self.along.1),
            ab: 0.0,
        })
    }

    /// Records `op` (shown with the operands' values) when `result` is bad and
    /// no operand is.
    fn check(&mut self, result: Dual, operands: &[Dual], op: impl FnOnce() -> String) -> Dual {
        if self.first_op.is_none() && self.bad(&result) && !operands.iter().any(|d| self.bad(d)) {
            self.first_op = Some(op());
        }
        result
    }

    fn reference(&mut self, r: Ref, frame: &mut Option<Frame>) -> Option<Dual> {
        let m = self.model;
        match (r, frame.as_mut()) {
            (Ref::State(i), _) => self.input(&m.states.get(i)?.name),
            (Ref::Der(i), _) => self.input(&format!("der({})", m.states.get(i)?.name)),
            (Ref::Algebraic(i), _) => self.input(&m.algebraics.get(i)?.name),
            (Ref::Control(i), _) => self.input(&m.controls.get(i)?.name),
            (Ref::Param(i), None) => Some(Dual::constant(
                *self.params.get(m.params.get(i)?.key.as_str())?,
            )),
            (Ref::Param(i), Some(_)) => Some(Dual::constant(
                *self.params.get(self.program.params.get(i)?.key.as_str())?,
            )),
            (Ref::Time, _) => self.time.map(Dual::constant),
            (Ref::Arg(i), Some(f)) => f.args.get(i).copied(),
            (Ref::Local(i), Some(f)) => {
                if let Some(d) = f.locals.get(i).copied().flatten() {
                    return Some(d);
                }
                let e = self.program.functions.get(f.function)?.lets.get(i)?;
                let d = self.eval(e, frame)?;
                *frame.as_mut()?.locals.get_mut(i)? = Some(d);
                Some(d)
            }
            (Ref::Let(i), None) => {
                if let Some(d) = self.lets.get(i).copied().flatten() {
                    return Some(d);
                }
                let d = self.eval(&m.lets.get(i)?.value, &mut None)?;
                self.lets[i] = Some(d);
                if self.first_let.is_none() && self.bad(&d) {
                    self.first_let = Some(i);
                }
                Some(d)
            }
            (Ref::Arg(_) | Ref::Local(_), None) | (Ref::Let(_), Some(_)) => None,
        }
    }

    /// `e` with its derivatives; `None` when it cannot be evaluated here.
    fn eval(&mut self, e: &CExpr, frame: &mut Option<Frame>) -> Option<Dual> {
        Some(match e {
            CExpr::Const(v) => Dual::constant(*v),
            CExpr::Ref(r) => self.reference(*r, frame)?,
            CExpr::Neg(a) => {
                let x = self.eval(a, frame)?;
                chain1(x, [-x.v, -1.0, 0.0])
            }
            CExpr::Not(a) => truth(self.eval(a, frame)?.v == 0.0),
            CExpr::If(c, a, b) => {
                if self.eval(c, frame)?.v != 0.0 {
                    self.eval(a, frame)?
                } else {
                    self.eval(b, frame)?
                }
            }
            CExpr::Binary(op, a, b) => {
                let (x, y) = (self.eval(a, frame)?, self.eval(b, frame)?);
                let r = match op {
                    Op::Add => add(x, y),
                    Op::Sub => sub(x, y),
                    Op::Mul => mul(x, y),
                    Op::Div => div(x, y),
                    Op::Pow => pow(x, y),
                    Op::Lt => truth(x.v < y.v),
                    Op::Le => truth(x.v <= y.v),
                    Op::Gt => truth(x.v > y.v),
                    Op::Ge => truth(x.v >= y.v),
                    Op::Eq => truth(x.v == y.v),
                    Op::Ne => truth(x.v != y.v),
                    Op::And => truth(x.v != 0.0 && y.v != 0.0),
                    Op::Or => truth(x.v != 0.0 || y.v != 0.0),
                };
                let symbol = match op {
                    Op::Add => "+",
                    Op::Sub => "-",
                    Op::Mul => "*",
                    Op::Div => "/",
                    Op::Pow => "^",
                    _ => return Some(r),
                };
                self.check(r, &[x, y], || format!("{} {symbol} {}", x.v, y.v))
            }
            CExpr::Builtin(f, args) => {
                let mut xs = Vec::with_capacity(args.len());
                for a in args {
                    xs.push(self.eval(a, frame)?);
                }
                let arg = |k: usize| xs.get(k).copied().unwrap_or(Dual::constant(f64::NAN));
                let (x, y, z) = (arg(0), arg(1), arg(2));
                let p = x.v;
                let r = match f {
                    Builtin::Sin => chain1(x, [p.sin(), p.cos(), -p.sin()]),
                    Builtin::Cos => chain1(x, [p.cos(), -p.sin(), -p.cos()]),
                    Builtin::Tan => {
                        let t = p.tan();
                        chain1(x, [t, 1.0 + t * t, 2.0 * t * (1.0 + t * t)])
                    }
                    Builtin::Atan => {
                        let q = 1.0 + p * p;
                        chain1(x, [p.atan(), 1.0 / q, -2.0 * p / (q * q)])
                    }
                    Builtin::Exp => chain1(x, [p.exp(), p.exp(), p.exp()]),
                    Builtin::Log => chain1(x, [p.ln(), 1.0 / p, -1.0 / (p * p)]),
                    Builtin::Sqrt => sqrt(x),
                    Builtin::Tanh => {
                        let t = p.tanh();
                        chain1(x, [t, 1.0 - t * t, -2.0 * t * (1.0 - t * t)])
                    }
                    Builtin::Abs => chain1(x, [p.abs(), if p < 0.0 { -1.0 } else { 1.0 }, 0.0]),
                    Builtin::Atan2 => {
                        let (q, r) = (y.v, p * p + y.v * y.v);
                        let r2 = r * r;
                        chain2(
                            x,
                            y,
                            [
                                p.atan2(q),
                                q / r,
                                -p / r,
                                -2.0 * p * q / r2,
                                (p * p - q * q) / r2,
                                2.0 * p * q / r2,
                            ],
                        )
                    }
                    Builtin::Min => min_max(x, y, true),
                    Builtin::Max => min_max(x, y, false),
                    Builtin::Smin => smooth(x, y, z, -1.0),
                    Builtin::Smax => smooth(x, y, z, 1.0),
                };
                let shown: Vec<String> = xs.iter().map(|d| d.v.to_string()).collect();
                self.check(r, &xs, || format!("{}({})", f.name(), shown.join(", ")))
            }
            CExpr::Call(i, args) => {
                let mut xs = Vec::with_capacity(args.len());
                for a in args {
                    xs.push(self.eval(a, frame)?);
                }
                let function = self.program.functions.get(*i)?;
                let mut inner = Some(Frame {
                    function: *i,
                    args: xs,
                    locals: vec![None; function.lets.len()],
                });
                self.eval(&function.body, &mut inner)?
            }
        })
    }
}

/// The states, algebraic unknowns and controls of the point, as `name =
/// value` (at most [`SHOWN_VALUES`]).
fn point_values(model: &Model, values: &HashMap<&str, f64>) -> String {
    let names = (model.states.iter())
        .chain(&model.algebraics)
        .chain(&model.controls)
        .map(|v| v.name.as_str());
    let shown: Vec<String> = names
        .filter_map(|n| values.get(n).map(|v| format!("{n} = {v:.6}")))
        .collect();
    let more = shown.len().saturating_sub(SHOWN_VALUES);
    let mut s = shown
        .into_iter()
        .take(SHOWN_VALUES)
        .collect::<Vec<_>>()
        .join(", ");
    if more > 0 {
        s += &format!(" and {more} more");
    }
    s
}

/// Evaluates `e` at the point (SI values by name), reporting the first
/// operation that gives no number.
fn evaluate(
    e: &CExpr,
    model: &Model,
    values: &HashMap<&str, f64>,
    params: &HashMap<&str, f64>,
    lets: &[Option<f64>],
    site: &EvaluationSite,
    spatial: bool,
) -> Result<f64, EvalError> {
    let by_name = |n: &str| values.get(n).copied();
    eval_checked(e, &|r| match r {
        Ref::State(i) => by_name(&model.states.get(i)?.name),
        Ref::Der(i) => by_name(&format!("der({})", model.states.get(i)?.name)),
        Ref::Algebraic(i) => by_name(&model.algebraics.get(i)?.name),
        Ref::Control(i) => by_name(&model.controls.get(i)?.name),
        Ref::Param(i) => params.get(model.params.get(i)?.key.as_str()).copied(),
        Ref::Let(i) => lets.get(i).copied().flatten(),
        Ref::Time => (!spatial).then_some(site.at),
        Ref::Arg(_) | Ref::Local(_) => None,
    })
}
