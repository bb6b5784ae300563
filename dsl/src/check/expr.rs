//! Resolution and unit inference of one expression in a scope.
//!
//! Plain numbers are *polymorphic*: they take the unit their place needs
//! (an operand of `+`, a comparison, a side of an equation, an argument of a
//! function, a bound). A number multiplying something is a pure number. Every
//! other expression has the unit its parts give it. Errors are pushed to the
//! shared list; the returned type is then marked `err` so nothing cascades.

use crate::ast::{BinOp, Expr, ExprKind, UnOp};
use crate::checked::{Builtin, CExpr, Op, Ref};
use crate::diagnostic::Diagnostic;
use crate::source::Span;
use crate::units::{self, Dim, Ratio};

/// What a name means in a scope.
#[derive(Clone, Debug)]
pub(crate) enum Sym {
    /// A variable-like value.
    Value(Ref, Dim, &'static str),
    /// A compile-time constant.
    Const(f64, Dim),
    /// A user function (index, argument units, result unit).
    Func(usize, Vec<Dim>, Dim),
}

/// A place that resolves names.
pub(crate) trait Scope {
    /// The meaning of a name, or `None`.
    fn get(&self, name: &str) -> Option<Sym>;
    /// Every name visible, for suggestions.
    fn names(&self) -> Vec<String>;
    /// Why `name`, which [`Scope::get`] does not resolve, is not visible
    /// here though it is declared elsewhere (`None`: not known).
    fn hidden(&self, _name: &str) -> Option<String> {
        None
    }
}

/// The type of a checked expression.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Ty {
    pub dim: Dim,
    /// A plain number: adopts the unit its place needs.
    pub poly: bool,
    /// A condition (comparison or logic), not a number.
    pub cond: bool,
    /// Already reported: stay silent.
    pub err: bool,
}

impl Ty {
    fn num(dim: Dim) -> Ty {
        Ty {
            dim,
            poly: false,
            cond: false,
            err: false,
        }
    }
    fn poly() -> Ty {
        Ty {
            dim: Dim::ONE,
            poly: true,
            cond: false,
            err: false,
        }
    }
    pub(crate) fn err() -> Ty {
        Ty {
            dim: Dim::ONE,
            poly: true,
            cond: false,
            err: true,
        }
    }
}

/// Which names an expression may use.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Mode {
    /// `Some(where)` when `der()` is forbidden.
    pub no_der: Option<&'static str>,
    /// `Some(what)` when only constants and parameters may appear (or only constants if `no_params`).
    pub constant: Option<&'static str>,
    /// With `constant`: parameters are not allowed either.
    pub no_params: bool,
}

impl Mode {
    pub(crate) fn model() -> Mode {
        Mode {
            no_der: None,
            constant: None,
            no_params: false,
        }
    }
    pub(crate) fn function() -> Mode {
        Mode {
            no_der: Some("functions (pass the derivative as an argument)"),
            constant: None,
            no_params: false,
        }
    }
    pub(crate) fn constant(what: &'static str) -> Mode {
        Mode {
            no_der: Some("a constant expression"),
            constant: Some(what),
            no_params: true,
        }
    }
    pub(crate) fn parametric(what: &'static str) -> Mode {
        Mode {
            no_der: Some("a problem statement"),
            constant: Some(what),
            no_params: false,
        }
    }
}

/// Checks expressions against one scope, recording what they use.
pub(crate) struct ExprChecker<'a> {
    pub scope: &'a dyn Scope,
    pub diags: &'a mut Vec<Diagnostic>,
    pub mode: Mode,
    /// Every reference resolved, in order.
    pub used: Vec<Ref>,
    /// User functions called.
    pub called: Vec<usize>,
    /// Names that are allowed to be used by `time` (problem `fix`).
    pub allow_time: bool,
}

fn op_word(op: BinOp) -> &'static str {
    match op {
        BinOp::Add => "add",
        BinOp::Sub => "subtract",
        _ => "compare",
    }
}

impl<'a> ExprChecker<'a> {
    pub(crate) fn new(scope: &'a dyn Scope, diags: &'a mut Vec<Diagnostic>, mode: Mode) -> Self {
        ExprChecker {
            scope,
            diags,
            mode,
            used: Vec::new(),
            called: Vec::new(),
            allow_time: false,
        }
    }

    /// Checks a number-valued expression of a required unit.
    pub(crate) fn expect(&mut self, e: &Expr, unit: Dim, context: &str) -> CExpr {
        let (c, t) = self.check(e);
        self.require(e, &t, unit, context);
        c
    }

    /// Reports if `t` is not `unit` (plain numbers adapt).
    pub(crate) fn require(&mut self, e: &Expr, t: &Ty, unit: Dim, context: &str) -> bool {
        if t.err {
            return false;
        }
        if t.cond {
            self.diags.push(Diagnostic::KindMismatch {
                span: e.span,
                expected: "a number",
            });
            return false;
        }
        if t.poly || t.dim == unit {
            return true;
        }
        let hint = literal_hint(e, t.dim, unit);
        self.diags.push(Diagnostic::UnitExpected {
            span: e.span,
            context: context.to_string(),
            expected: unit,
            found: t.dim,
            hint,
        });
        false
    }

    /// Checks a number-valued expression.
    pub(crate) fn number(&mut self, e: &Expr) -> (CExpr, Ty) {
        let (c, t) = self.check(e);
        if t.cond && !t.err {
            self.diags.push(Diagnostic::KindMismatch {
                span: e.span,
                expected: "a number",
            });
            return (c, Ty::err());
        }
        (c, t)
    }

    /// Unifies the units of two operands of `op`.
    pub(crate) fn unify(&mut self, span: Span, op: &str, l: (&Expr, Ty), r: (&Expr, Ty)) -> Ty {
        let (le, lt) = l;
        let (re, rt) = r;
        if lt.err || rt.err {
            return Ty::err();
        }
        for (e, t) in [(le, lt), (re, rt)] {
            if t.cond {
                self.diags.push(Diagnostic::KindMismatch {
                    span: e.span,
                    expected: "a number",
                });
                return Ty::err();
            }
        }
        if lt.poly && rt.poly {
            return Ty::poly();
        }
        if lt.poly {
            return Ty::num(rt.dim);
        }
        if rt.poly || lt.dim == rt.dim {
            return Ty::num(lt.dim);
        }
        self.diags.push(Diagnostic::UnitMismatch {
            span,
            op: op.to_string(),
            left_span: le.span,
            left: lt.dim,
            right_span: re.span,
            right: rt.dim,
        });
        Ty::err()
    }

    fn undeclared(&mut self, span: Span, name: &str) {
        let suggestion = suggest(name, &self.scope.names());
        let hint = if units::KNOWN_UNITS.split(' ').any(|u| u == name) {
            Some(format!(
                "`{name}` is a unit here only after a number, as in `2 {name}`"
            ))
        } else {
            self.scope.hidden(name)
        };
        self.diags.push(Diagnostic::Undeclared {
            span,
            name: name.to_string(),
            suggestion,
            hint,
        });
    }

    fn constant_violation(&mut self, span: Span, name: &str, is_param: bool) -> bool {
        if let Some(what) = self.mode.constant {
            if !is_param || self.mode.no_params {
                self.diags.push(Diagnostic::NotConstant {
                    span,
                    context: what,
                    name: name.to_string(),
                });
                return true;
            }
        }
        false
    }

    /// Resolves and types an expression.
    pub(crate) fn check(&mut self, e: &Expr) -> (CExpr, Ty) {
        match &e.kind {
            ExprKind::Number { value, unit } => match unit {
                None => (CExpr::Const(*value), Ty::poly()),
                Some(u) => match units::eval(u) {
                    Ok(unit) => (CExpr::Const(value * unit.scale), Ty::num(unit.dim)),
                    Err(id) => {
                        self.diags.push(Diagnostic::UnknownUnit {
                            span: id.span,
                            name: id.name.clone(),
                        });
                        (CExpr::Const(*value), Ty::err())
                    }
                },
            },
            ExprKind::Name(n) => self.name(e.span, n),
            ExprKind::Der(id) => self.der(e.span, &id.name, id.span),
            ExprKind::Unary(UnOp::Neg, a) => {
                let (c, t) = self.number(a);
                (CExpr::Neg(Box::new(c)), t)
            }
            ExprKind::Unary(UnOp::Not, a) => {
                let (c, t) = self.check(a);
                if !t.cond && !t.err {
                    self.diags.push(Diagnostic::KindMismatch {
                        span: a.span,
                        expected: "a condition",
                    });
                }
                (
                    CExpr::Not(Box::new(c)),
                    Ty {
                        cond: true,
                        ..Ty::num(Dim::ONE)
                    },
                )
            }
            ExprKind::Binary(op, a, b) => self.binary(e, *op, a, b),
            ExprKind::If(c, a, b) => {
                let (cc, ct) = self.check(c);
                if !ct.cond && !ct.err {
                    self.diags.push(Diagnostic::KindMismatch {
                        span: c.span,
                        expected: "a condition",
                    });
                }
                let (ca, ta) = self.check(a);
                let (cb, tb) = self.check(b);
                let t = self.unify(e.span, "choose between", (a, ta), (b, tb));
                (CExpr::If(Box::new(cc), Box::new(ca), Box::new(cb)), t)
            }
            ExprKind::Call { func, args } => self.call(e, &func.name, func.span, args),
        }
    }

    fn name(&mut self, span: Span, n: &str) -> (CExpr, Ty) {
        match n {
            "pi" => return (CExpr::Const(std::f64::consts::PI), Ty::num(Dim::ONE)),
            "inf" => return (CExpr::Const(f64::INFINITY), Ty::poly()),
            "time" if self.allow_time => {
                return (CExpr::Ref(Ref::Time), Ty::num(Dim::of(0, 0, 1, 0, 0)))
            }
            _ => {}
        }
        match self.scope.get(n) {
            None => {
                self.undeclared(span, n);
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Const(v, d)) => (CExpr::Const(v), Ty::num(d)),
            Some(Sym::Func(..)) => {
                self.diags.push(Diagnostic::NotAValue {
                    span,
                    name: n.to_string(),
                });
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Value(r, d, _)) => {
                let is_param = matches!(r, Ref::Param(_));
                let is_let = matches!(r, Ref::Let(_) | Ref::Local(_) | Ref::Arg(_));
                if !is_let && self.constant_violation(span, n, is_param) {
                    return (CExpr::Const(0.0), Ty::err());
                }
                self.used.push(r);
                (CExpr::Ref(r), Ty::num(d))
            }
        }
    }

    fn der(&mut self, span: Span, n: &str, name_span: Span) -> (CExpr, Ty) {
        if let Some(ctx) = self.mode.no_der {
            self.diags
                .push(Diagnostic::DerNotAllowed { span, context: ctx });
            return (CExpr::Const(0.0), Ty::err());
        }
        match self.scope.get(n) {
            None => {
                self.undeclared(name_span, n);
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Value(Ref::State(i), d, _)) => {
                self.used.push(Ref::Der(i));
                (
                    CExpr::Ref(Ref::Der(i)),
                    Ty::num(d.div(&Dim::of(0, 0, 1, 0, 0))),
                )
            }
            Some(Sym::Value(_, _, what)) => {
                self.diags.push(Diagnostic::DerOfNonState {
                    span,
                    name: n.to_string(),
                    what,
                });
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Const(..)) => {
                self.diags.push(Diagnostic::DerOfNonState {
                    span,
                    name: n.to_string(),
                    what: "constant",
                });
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Func(..)) => {
                self.diags.push(Diagnostic::DerOfNonState {
                    span,
                    name: n.to_string(),
                    what: "function",
                });
                (CExpr::Const(0.0), Ty::err())
            }
        }
    }

    fn binary(&mut self, e: &Expr, op: BinOp, a: &Expr, b: &Expr) -> (CExpr, Ty) {
        let cop = match op {
            BinOp::Add => Op::Add,
            BinOp::Sub => Op::Sub,
            BinOp::Mul => Op::Mul,
            BinOp::Div => Op::Div,
            BinOp::Pow => Op::Pow,
            BinOp::Lt => Op::Lt,
            BinOp::Le => Op::Le,
            BinOp::Gt => Op::Gt,
            BinOp::Ge => Op::Ge,
            BinOp::Eq => Op::Eq,
            BinOp::Ne => Op::Ne,
            BinOp::And => Op::And,
            BinOp::Or => Op::Or,
        };
        let (ca, ta) = self.check(a);
        let (cb, tb) = self.check(b);
        let node = CExpr::Binary(cop, Box::new(ca), Box::new(cb.clone()));
        let t = match op {
            BinOp::Add | BinOp::Sub => self.unify(e.span, op_word(op), (a, ta), (b, tb)),
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
                let t = self.unify(e.span, op_word(op), (a, ta), (b, tb));
                Ty {
                    cond: true,
                    err: t.err,
                    ..Ty::num(Dim::ONE)
                }
            }
            BinOp::And | BinOp::Or => {
                for (x, t) in [(a, ta), (b, tb)] {
                    if !t.cond && !t.err {
                        self.diags.push(Diagnostic::KindMismatch {
                            span: x.span,
                            expected: "a condition",
                        });
                    }
                }
                Ty {
                    cond: true,
                    err: ta.err || tb.err,
                    ..Ty::num(Dim::ONE)
                }
            }
            BinOp::Mul | BinOp::Div => {
                if ta.err || tb.err {
                    return (node, Ty::err());
                }
                for (x, t) in [(a, ta), (b, tb)] {
                    if t.cond {
                        self.diags.push(Diagnostic::KindMismatch {
                            span: x.span,
                            expected: "a number",
                        });
                        return (node, Ty::err());
                    }
                }
                let dim = if op == BinOp::Mul {
                    ta.dim.mul(&tb.dim)
                } else {
                    ta.dim.div(&tb.dim)
                };
                Ty {
                    dim,
                    poly: ta.poly && tb.poly,
                    cond: false,
                    err: false,
                }
            }
            BinOp::Pow => {
                if ta.err || tb.err {
                    return (node, Ty::err());
                }
                self.require(b, &tb, Dim::ONE, "the exponent");
                if ta.cond {
                    self.diags.push(Diagnostic::KindMismatch {
                        span: a.span,
                        expected: "a number",
                    });
                    return (node, Ty::err());
                }
                if ta.poly || ta.dim.is_one() {
                    Ty {
                        dim: Dim::ONE,
                        poly: ta.poly && tb.poly,
                        cond: false,
                        err: false,
                    }
                } else {
                    match super::consteval::eval(&cb, &[])
                        .ok()
                        .and_then(Ratio::from_f64)
                    {
                        Some(r) => Ty::num(ta.dim.pow(r)),
                        None => {
                            self.diags.push(Diagnostic::NonConstantExponent {
                                span: b.span,
                                base: ta.dim,
                            });
                            Ty::err()
                        }
                    }
                }
            }
        };
        (node, t)
    }

    fn call(&mut self, e: &Expr, name: &str, name_span: Span, args: &[Expr]) -> (CExpr, Ty) {
        let sym = self.scope.get(name);
        if let Some(b) = Builtin::from_name(name).filter(|_| sym.is_none()) {
            if args.len() != b.arity() {
                self.diags.push(Diagnostic::Arity {
                    span: e.span,
                    name: name.into(),
                    expected: b.arity().to_string(),
                    found: args.len(),
                });
                return (CExpr::Const(0.0), Ty::err());
            }
            return self.builtin(e, b, args);
        }
        match sym {
            None => {
                self.undeclared(name_span, name);
                for a in args {
                    self.check(a);
                }
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Func(i, params, ret)) => {
                if args.len() != params.len() {
                    self.diags.push(Diagnostic::Arity {
                        span: e.span,
                        name: name.into(),
                        expected: params.len().to_string(),
                        found: args.len(),
                    });
                    return (CExpr::Const(0.0), Ty::err());
                }
                let mut cargs = Vec::new();
                for (k, (a, u)) in args.iter().zip(params.iter()).enumerate() {
                    cargs.push(self.expect(a, *u, &format!("argument {} of `{name}`", k + 1)));
                }
                self.called.push(i);
                (CExpr::Call(i, cargs), Ty::num(ret))
            }
            Some(Sym::Value(_, _, what)) => {
                self.diags.push(Diagnostic::NotAFunction {
                    span: name_span,
                    name: name.into(),
                    what,
                });
                (CExpr::Const(0.0), Ty::err())
            }
            Some(Sym::Const(..)) => {
                self.diags.push(Diagnostic::NotAFunction {
                    span: name_span,
                    name: name.into(),
                    what: "constant",
                });
                (CExpr::Const(0.0), Ty::err())
            }
        }
    }

    fn builtin(&mut self, e: &Expr, b: Builtin, args: &[Expr]) -> (CExpr, Ty) {
        use Builtin::*;
        let checked: Vec<(CExpr, Ty)> = args.iter().map(|a| self.number(a)).collect();
        if checked.iter().any(|(_, t)| t.err) {
            return (
                CExpr::Builtin(b, checked.into_iter().map(|c| c.0).collect()),
                Ty::err(),
            );
        }
        let tys: Vec<Ty> = checked.iter().map(|c| c.1).collect();
        let t = match b {
            Sin | Cos | Tan | Atan | Exp | Log | Tanh => {
                if !self.require(
                    &args[0],
                    &tys[0],
                    Dim::ONE,
                    &format!("the argument of `{}`", b.name()),
                ) {
                    return (
                        CExpr::Builtin(b, checked.into_iter().map(|c| c.0).collect()),
                        Ty::err(),
                    );
                }
                Ty {
                    dim: Dim::ONE,
                    poly: tys[0].poly,
                    cond: false,
                    err: false,
                }
            }
            Sqrt => Ty {
                dim: tys[0].dim.pow(Ratio::new(1, 2)),
                ..tys[0]
            },
            Abs => tys[0],
            Atan2 => {
                let t = self.unify(
                    e.span,
                    "take atan2 of",
                    (&args[0], tys[0]),
                    (&args[1], tys[1]),
                );
                if t.err {
                    t
                } else {
                    Ty::num(Dim::ONE)
                }
            }
            Min | Max => self.unify(
                e.span,
                &format!("take the {} of", b.name()),
                (&args[0], tys[0]),
                (&args[1], tys[1]),
            ),
            Smin | Smax => {
                let t = self.unify(
                    e.span,
                    &format!("take the {} of", b.name()),
                    (&args[0], tys[0]),
                    (&args[1], tys[1]),
                );
                if !t.err && !t.poly {
                    self.require(
                        &args[2],
                        &tys[2],
                        t.dim,
                        &format!("the smoothing width of `{}`", b.name()),
                    );
                }
                t
            }
        };
        (
            CExpr::Builtin(b, checked.into_iter().map(|c| c.0).collect()),
            t,
        )
    }
}

/// Advice for `10 * omega` in a dimensionless place: give the 10 a unit.
fn literal_hint(e: &Expr, found: Dim, expected: Dim) -> Option<String> {
    if let ExprKind::Binary(BinOp::Mul, a, b) = &e.kind {
        for x in [a, b] {
            if let ExprKind::Number { value, unit: None } = x.kind {
                let needed = expected.div(&found);
                return Some(format!("a number that multiplies is a pure number; give it a unit: `{value} [{needed}]`"));
            }
        }
    }
    None
}

/// `name` (used at `span`) is not declared: the diagnostic, with the closest
/// of the declared `names` as a suggestion.
pub(crate) fn undeclared(
    span: Span,
    name: &str,
    names: &[String],
    hint: Option<String>,
) -> Diagnostic {
    Diagnostic::Undeclared {
        span,
        name: name.to_string(),
        suggestion: suggest(name, names),
        hint,
    }
}

/// The closest name by edit distance, if close enough.
pub(crate) fn suggest(name: &str, names: &[String]) -> Option<String> {
    let mut best: Option<(usize, &String)> = None;
    for n in names {
        let d = edit_distance(name, n);
        let limit = (name.chars().count().max(n.chars().count()) / 3).max(1);
        if d <= limit && d > 0 && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, n));
        }
    }
    best.map(|(_, n)| n.clone())
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let cost = if ca == cb { 0 } else { 1 };
            cur.push((prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}
