//! Simplification applied by the [`Dag`] constructors while an expression is built.
//!
//! Each function returns `Some(id)` when a rule rewrites the node, `None` when the
//! node is to be stored as given. Rules may call the constructors again (on
//! strictly smaller or rearranged operands), so rewriting always terminates.
//!
//! **What "does not change the value" means here.** A model expression is *defined*
//! at a point when its value and all its subexpressions' values are finite. Every
//! rule gives exactly the same `f64` (up to the sign of a zero) wherever the
//! original is defined; it may turn an undefined result (NaN, inf) into a defined
//! one, never the reverse. (A dropped sign of zero changes only `1 / ±0`, which is
//! undefined anyway, and `atan2(±0, x < 0)` = `±pi`.) Under that convention:
//!
//! - constant folding uses [`crate::ops`], the same semantics as the tape and emitted code;
//! - `x + 0`, `0 + x`, `x - 0`, `x * 1`, `x / 1`, `x ^ 1` → `x`; `0 - x` → `-x`;
//! - `0 * x`, `x * 0` → `0` and `0 / x` → `0` (exact for finite `x`, and `x / 0` is undefined);
//! - `x - x` → `0` and `x / x` → `1` (exact for finite, nonzero `x`; `0 / 0` is undefined);
//! - `x + x` → `2 * x`, `x * x` → `x ^ 2`, `x ^ 2 * x` → `x ^ 3` (exact);
//! - signs: `--x` → `x`, `-(a - b)` → `b - a`, `-(c * x)` → `(-c) * x`, `a + -b` → `a - b`, `a - -b` → `a + b`,
//!   `a + (-c)` → `a - c` for a constant `c`, `(-a) * (-b)` → `a * b`, `(-a) * b` → `-(a * b)`,
//!   `c * (-a)` → `(-c) * a`, and the same for `/`; `a + c * x` → `a - (-c) * x` and
//!   `a - c * x` → `a + (-c) * x`, `(c * x) * y` → `-(((-c) * x) * y)`, `(c * x) / y` → `-(((-c) * x) / y)`
//!   for a negative constant `c`; `(-x) ^ n` → `±x ^ n`; `|-x|`, `||x||` → `|x|`;
//! - `x * (-1)` → `-x`, `x / (-1)` → `-x`, `x / c` → `(1/c) * x` when `c` is a power of two;
//! - `x ^ c` with an integer constant `c` → [`Node::PowI`], `x ^ 0` → `1`, `1 ^ x` → `1`: the one
//!   exception to exactness, since `PowI` computes products (see [`crate::ops::powi`]), equal to
//!   `powf` up to a few units in the last place;
//! - `min(x, x)`, `max(x, x)` → `x`; `x <= x`, `x >= x`, `x == x` → `1`; `x < x`, `x > x`, `x != x` → `0`;
//! - `and`/`or` with a constant operand, when the other operand is boolean;
//! - `if c then a else a` → `a`; `if` with a constant condition → the branch; `if not c then a else b` → `if c then b else a`.
//!
//! No rule reassociates or distributes (that would change rounding). This module
//! may read and build nodes of the DAG; it knows nothing of models or derivatives.

use crate::dag::{Dag, ExprId, Node};
use crate::ops::{powi as powi_value, BinaryOp, TernaryOp, UnaryOp};

fn node(dag: &Dag, id: ExprId) -> Option<Node> {
    dag.get(id).copied()
}

fn neg_inner(dag: &Dag, id: ExprId) -> Option<ExprId> {
    match node(dag, id) {
        Some(Node::Unary(UnaryOp::Neg, x)) => Some(x),
        _ => None,
    }
}

fn is_boolean(dag: &Dag, id: ExprId) -> bool {
    match node(dag, id) {
        Some(Node::Binary(op, _, _)) => op.is_boolean(),
        Some(Node::Unary(UnaryOp::Not, _)) => true,
        Some(Node::Const(bits)) => {
            let x = f64::from_bits(bits);
            x == 0.0 || x == 1.0
        }
        _ => false,
    }
}

/// Whether `a` goes after `b` as an operand of the commutative operator `op`
/// (a constant goes last in a sum, first otherwise; other operands by id).
pub fn operand_after(dag: &Dag, op: BinaryOp, a: ExprId, b: ExprId) -> bool {
    let (ca, cb) = (dag.as_const(a).is_some(), dag.as_const(b).is_some());
    let const_last = op == BinaryOp::Add;
    match (ca, cb) {
        (false, true) => !const_last,
        (true, false) => const_last,
        _ => a > b,
    }
}

/// Rules for a unary operator.
pub fn unary(dag: &mut Dag, op: UnaryOp, a: ExprId) -> Option<ExprId> {
    if let Some(x) = dag.as_const(a) {
        return Some(dag.constant(op.apply(x)));
    }
    let inner = node(dag, a)?;
    match (op, inner) {
        (UnaryOp::Neg, Node::Unary(UnaryOp::Neg, x)) => Some(x),
        (UnaryOp::Neg, Node::Binary(BinaryOp::Sub, x, y)) => Some(dag.sub(y, x)),
        (UnaryOp::Neg, Node::Binary(BinaryOp::Mul, c, x)) => {
            let k = dag.as_const(c)?;
            let mc = dag.constant(-k);
            Some(dag.mul(mc, x))
        }
        (UnaryOp::Abs, Node::Unary(UnaryOp::Neg, x)) => Some(dag.abs(x)),
        (UnaryOp::Abs, Node::Unary(UnaryOp::Abs, _)) => Some(a),
        _ => None,
    }
}

fn is_power_of_two(c: f64) -> bool {
    c.is_normal() && (c.to_bits() & ((1u64 << 52) - 1)) == 0 && (1.0 / c).is_normal()
}

/// Rules for a binary operator.
pub fn binary(dag: &mut Dag, op: BinaryOp, a: ExprId, b: ExprId) -> Option<ExprId> {
    let (ca, cb) = (dag.as_const(a), dag.as_const(b));
    if let (Some(x), Some(y)) = (ca, cb) {
        return Some(dag.constant(op.apply(x, y)));
    }
    match op {
        BinaryOp::Add => add(dag, a, b, ca, cb),
        BinaryOp::Sub => sub(dag, a, b, ca, cb),
        BinaryOp::Mul => mul(dag, a, b, ca, cb),
        BinaryOp::Div => div(dag, a, b, ca, cb),
        BinaryOp::Pow => match cb {
            Some(y) if y == y.trunc() && y.abs() <= i32::MAX as f64 => Some(dag.powi(a, y as i32)),
            _ if ca == Some(1.0) => Some(a),
            _ => None,
        },
        BinaryOp::Min | BinaryOp::Max if a == b => Some(a),
        BinaryOp::Le | BinaryOp::Ge | BinaryOp::Eq if a == b => Some(dag.constant(1.0)),
        BinaryOp::Lt | BinaryOp::Gt | BinaryOp::Ne if a == b => Some(dag.constant(0.0)),
        BinaryOp::And | BinaryOp::Or => logic(dag, op, a, b, ca, cb),
        _ => None,
    }
}

/// `(c, x)` if `id` is `c * x` with a negative constant `c`.
fn negative_multiple(dag: &Dag, id: ExprId) -> Option<(f64, ExprId)> {
    match node(dag, id) {
        Some(Node::Binary(BinaryOp::Mul, c, x)) => {
            dag.as_const(c).filter(|c| *c < 0.0).map(|c| (c, x))
        }
        _ => None,
    }
}

fn add(dag: &mut Dag, a: ExprId, b: ExprId, ca: Option<f64>, cb: Option<f64>) -> Option<ExprId> {
    if ca == Some(0.0) {
        return Some(b);
    }
    if cb == Some(0.0) {
        return Some(a);
    }
    if a == b {
        let two = dag.constant(2.0);
        return Some(dag.mul(two, a));
    }
    if let Some(y) = neg_inner(dag, b) {
        return Some(dag.sub(a, y));
    }
    if let Some(x) = neg_inner(dag, a) {
        return Some(dag.sub(b, x));
    }
    if let Some(y) = cb.filter(|y| *y < 0.0) {
        let c = dag.constant(-y);
        return Some(dag.sub(a, c));
    }
    if let Some(x) = ca.filter(|x| *x < 0.0) {
        let c = dag.constant(-x);
        return Some(dag.sub(b, c));
    }
    if let Some((c, x)) = negative_multiple(dag, b) {
        let mc = dag.constant(-c);
        let m = dag.mul(mc, x);
        return Some(dag.sub(a, m));
    }
    if let Some((c, x)) = negative_multiple(dag, a) {
        let mc = dag.constant(-c);
        let m = dag.mul(mc, x);
        return Some(dag.sub(b, m));
    }
    None
}

fn sub(dag: &mut Dag, a: ExprId, b: ExprId, ca: Option<f64>, cb: Option<f64>) -> Option<ExprId> {
    if cb == Some(0.0) {
        return Some(a);
    }
    if ca == Some(0.0) {
        return Some(dag.neg(b));
    }
    if a == b {
        return Some(dag.constant(0.0));
    }
    if let Some(y) = neg_inner(dag, b) {
        return Some(dag.add(a, y));
    }
    if let Some(y) = cb.filter(|y| *y < 0.0) {
        let c = dag.constant(-y);
        return Some(dag.add(a, c));
    }
    if let Some((c, x)) = negative_multiple(dag, b) {
        let mc = dag.constant(-c);
        let m = dag.mul(mc, x);
        return Some(dag.add(a, m));
    }
    None
}

fn mul(dag: &mut Dag, a: ExprId, b: ExprId, ca: Option<f64>, cb: Option<f64>) -> Option<ExprId> {
    if ca == Some(0.0) || cb == Some(0.0) {
        return Some(dag.constant(0.0));
    }
    if ca == Some(1.0) {
        return Some(b);
    }
    if cb == Some(1.0) {
        return Some(a);
    }
    if ca == Some(-1.0) {
        return Some(dag.neg(b));
    }
    if cb == Some(-1.0) {
        return Some(dag.neg(a));
    }
    if a == b {
        return Some(dag.powi(a, 2));
    }
    let (na, nb) = (neg_inner(dag, a), neg_inner(dag, b));
    match (na, nb) {
        (Some(x), Some(y)) => return Some(dag.mul(x, y)),
        (None, Some(y)) => {
            if let Some(c) = ca {
                let mc = dag.constant(-c);
                return Some(dag.mul(mc, y));
            }
            let m = dag.mul(a, y);
            return Some(dag.neg(m));
        }
        (Some(x), None) => {
            if let Some(c) = cb {
                let mc = dag.constant(-c);
                return Some(dag.mul(mc, x));
            }
            let m = dag.mul(x, b);
            return Some(dag.neg(m));
        }
        (None, None) => {}
    }
    if cb.is_none() {
        if let Some((c, x)) = negative_multiple(dag, a) {
            let mc = dag.constant(-c);
            let m = dag.mul(mc, x);
            let p = dag.mul(m, b);
            return Some(dag.neg(p));
        }
    }
    match (node(dag, a), node(dag, b)) {
        (Some(Node::PowI(x, 2)), _) if x == b => Some(dag.powi(x, 3)),
        (_, Some(Node::PowI(y, 2))) if y == a => Some(dag.powi(y, 3)),
        _ => None,
    }
}

fn div(dag: &mut Dag, a: ExprId, b: ExprId, ca: Option<f64>, cb: Option<f64>) -> Option<ExprId> {
    if cb == Some(1.0) {
        return Some(a);
    }
    if cb == Some(-1.0) {
        return Some(dag.neg(a));
    }
    if ca == Some(0.0) {
        return Some(dag.constant(0.0));
    }
    if a == b {
        return Some(dag.constant(1.0));
    }
    if let Some(c) = cb.filter(|c| is_power_of_two(*c)) {
        let r = dag.constant(1.0 / c);
        return Some(dag.mul(r, a));
    }
    if let Some((c, x)) = negative_multiple(dag, a) {
        let mc = dag.constant(-c);
        let m = dag.mul(mc, x);
        let q = dag.div(m, b);
        return Some(dag.neg(q));
    }
    match (neg_inner(dag, a), neg_inner(dag, b)) {
        (Some(x), Some(y)) => Some(dag.div(x, y)),
        (Some(x), None) => {
            let q = dag.div(x, b);
            Some(dag.neg(q))
        }
        (None, Some(y)) => {
            let q = dag.div(a, y);
            Some(dag.neg(q))
        }
        (None, None) => None,
    }
}

fn logic(
    dag: &mut Dag,
    op: BinaryOp,
    a: ExprId,
    b: ExprId,
    ca: Option<f64>,
    cb: Option<f64>,
) -> Option<ExprId> {
    let (c, other) = match (ca, cb) {
        (Some(c), None) => (c, b),
        (None, Some(c)) => (c, a),
        _ => return None,
    };
    let truthy = c != 0.0;
    match (op, truthy) {
        (BinaryOp::And, false) => Some(dag.constant(0.0)),
        (BinaryOp::Or, true) => Some(dag.constant(1.0)),
        _ if is_boolean(dag, other) => Some(other),
        _ => None,
    }
}

/// Rules for an integer power.
pub fn powi(dag: &mut Dag, a: ExprId, n: i32) -> Option<ExprId> {
    if let Some(x) = dag.as_const(a) {
        return Some(dag.constant(powi_value(x, n)));
    }
    if n == 0 {
        return Some(dag.constant(1.0));
    }
    if n == 1 {
        return Some(a);
    }
    match node(dag, a)? {
        Node::Unary(UnaryOp::Neg, x) => {
            let p = dag.powi(x, n);
            Some(if n % 2 == 0 { p } else { dag.neg(p) })
        }
        Node::Unary(UnaryOp::Abs, x) if n % 2 == 0 => Some(dag.powi(x, n)),
        _ => None,
    }
}

/// Rules for a ternary operator.
pub fn ternary(dag: &mut Dag, op: TernaryOp, a: ExprId, b: ExprId, c: ExprId) -> Option<ExprId> {
    let consts = (dag.as_const(a), dag.as_const(b), dag.as_const(c));
    if let (Some(x), Some(y), Some(z)) = consts {
        return Some(dag.constant(op.apply(x, y, z)));
    }
    if op != TernaryOp::If {
        return None;
    }
    if let Some(cond) = consts.0 {
        return Some(if cond != 0.0 { b } else { c });
    }
    if b == c {
        return Some(b);
    }
    if let Some(Node::Unary(UnaryOp::Not, inner)) = node(dag, a) {
        return Some(dag.if_(inner, c, b));
    }
    None
}
