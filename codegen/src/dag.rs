//! The expression DAG: an arena of hash-consed nodes (in the spirit of egg's `RecExpr`).
//!
//! Every node is stored once: building an expression equal to an existing one
//! returns the existing [`ExprId`]. Children always have smaller ids than their
//! parents, so the arena order is a topological order, and the order is
//! deterministic (insertion order). The constructors (`add`, `mul`, `sin`, ...)
//! simplify as they build (see [`crate::simplify`]); [`Dag::intern`] stores a node
//! as given. Source spans do not live here. This module knows nothing of models,
//! derivatives or code generation.

use std::collections::HashMap;

use crate::ops::{BinaryOp, TernaryOp, UnaryOp};
use crate::simplify;

/// Index of a node in a [`Dag`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ExprId(pub u32);

impl ExprId {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One node of the DAG. Operands are ids of earlier nodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant, stored as the bits of its `f64` (every NaN is stored as `f64::NAN`).
    Const(u64),
    /// Entry `i` of the evaluation point `v` (differentiated).
    Var(u32),
    /// Entry `i` of the parameter vector `p` (differentiated for the parameter
    /// derivatives only, see [`crate::forward::param_jacobian`]).
    Param(u32),
    /// Multiplier `i` of the rows (only in Hessian expressions, made by [`crate::diff`]).
    Lambda(u32),
    /// A unary operator.
    Unary(UnaryOp, ExprId),
    /// A binary operator.
    Binary(BinaryOp, ExprId, ExprId),
    /// `x ^ n` with an integer exponent.
    PowI(ExprId, i32),
    /// A ternary operator (`smin`, `smax`, `if`).
    Ternary(TernaryOp, ExprId, ExprId, ExprId),
}

impl Node {
    /// The node for the constant `x`.
    pub fn constant(x: f64) -> Node {
        if x.is_nan() {
            Node::Const(f64::NAN.to_bits())
        } else {
            Node::Const(x.to_bits())
        }
    }

    /// The value, if the node is a constant.
    pub fn as_const(&self) -> Option<f64> {
        match self {
            Node::Const(bits) => Some(f64::from_bits(*bits)),
            _ => None,
        }
    }

    /// Whether the node is a leaf (constant or input).
    pub fn is_leaf(&self) -> bool {
        matches!(
            self,
            Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_)
        )
    }

    /// The operands, in order (up to three).
    pub fn children(&self) -> impl Iterator<Item = ExprId> {
        let (arr, n) = match *self {
            Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_) => ([ExprId(0); 3], 0),
            Node::Unary(_, a) | Node::PowI(a, _) => ([a, a, a], 1),
            Node::Binary(_, a, b) => ([a, b, b], 2),
            Node::Ternary(_, a, b, c) => ([a, b, c], 3),
        };
        arr.into_iter().take(n)
    }
}

/// An arena of hash-consed expression nodes.
#[derive(Clone, Debug, Default)]
pub struct Dag {
    nodes: Vec<Node>,
    var_dependent: Vec<bool>,
    param_dependent: Vec<bool>,
    index: HashMap<Node, ExprId>,
}

impl Dag {
    /// An empty DAG.
    pub fn new() -> Self {
        Dag::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the DAG has no node.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node `id`, or `None` if `id` is not in this DAG.
    pub fn get(&self, id: ExprId) -> Option<&Node> {
        self.nodes.get(id.index())
    }

    /// All nodes, in id (topological) order.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The value of `id` if it is a constant.
    pub fn as_const(&self, id: ExprId) -> Option<f64> {
        self.get(id).and_then(Node::as_const)
    }

    /// Whether `id` is the constant `x` (compared by value, so `0.0` and `-0.0` both match 0).
    pub fn is_const(&self, id: ExprId, x: f64) -> bool {
        self.as_const(id) == Some(x)
    }

    /// Whether `id` depends on some `Var` (false for ids not in the DAG).
    pub fn depends_on_var(&self, id: ExprId) -> bool {
        self.var_dependent.get(id.index()).copied().unwrap_or(false)
    }

    /// Whether `id` depends on some `Param` (false for ids not in the DAG).
    pub fn depends_on_param(&self, id: ExprId) -> bool {
        self.param_dependent
            .get(id.index())
            .copied()
            .unwrap_or(false)
    }

    /// The id of `node` if it is already stored.
    pub fn find(&self, node: &Node) -> Option<ExprId> {
        self.index.get(node).copied()
    }

    /// Stores `node` as given (no simplification) and returns its id, or the id of
    /// the equal node already stored. Operands should be ids of this DAG;
    /// [`crate::ir::ModelIr::validate`] reports those that are not.
    pub fn intern(&mut self, node: Node) -> ExprId {
        let node = match node {
            Node::Const(bits) => Node::constant(f64::from_bits(bits)),
            other => other,
        };
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = ExprId(self.nodes.len() as u32);
        let dep = match node {
            Node::Var(_) => true,
            _ => node.children().any(|c| self.depends_on_var(c)),
        };
        let param_dep = match node {
            Node::Param(_) => true,
            _ => node.children().any(|c| self.depends_on_param(c)),
        };
        self.nodes.push(node);
        self.var_dependent.push(dep);
        self.param_dependent.push(param_dep);
        self.index.insert(node, id);
        id
    }

    /// The constant `x`.
    pub fn constant(&mut self, x: f64) -> ExprId {
        self.intern(Node::constant(x))
    }
    /// Entry `i` of `v`.
    pub fn var(&mut self, i: u32) -> ExprId {
        self.intern(Node::Var(i))
    }
    /// Entry `i` of `p`.
    pub fn param(&mut self, i: u32) -> ExprId {
        self.intern(Node::Param(i))
    }
    /// Row multiplier `i`.
    pub fn lambda(&mut self, i: u32) -> ExprId {
        self.intern(Node::Lambda(i))
    }

    /// A unary operator, simplified.
    pub fn unary(&mut self, op: UnaryOp, a: ExprId) -> ExprId {
        match simplify::unary(self, op, a) {
            Some(id) => id,
            None => self.intern(Node::Unary(op, a)),
        }
    }

    /// A binary operator, simplified (commutative operands are put in a canonical order).
    pub fn binary(&mut self, op: BinaryOp, a: ExprId, b: ExprId) -> ExprId {
        if let Some(id) = simplify::binary(self, op, a, b) {
            return id;
        }
        let (a, b) = if op.is_commutative() && simplify::operand_after(self, op, a, b) {
            (b, a)
        } else {
            (a, b)
        };
        self.intern(Node::Binary(op, a, b))
    }

    /// `a ^ n`, simplified.
    pub fn powi(&mut self, a: ExprId, n: i32) -> ExprId {
        match simplify::powi(self, a, n) {
            Some(id) => id,
            None => self.intern(Node::PowI(a, n)),
        }
    }

    /// A ternary operator, simplified.
    pub fn ternary(&mut self, op: TernaryOp, a: ExprId, b: ExprId, c: ExprId) -> ExprId {
        match simplify::ternary(self, op, a, b, c) {
            Some(id) => id,
            None => self.intern(Node::Ternary(op, a, b, c)),
        }
    }

    /// `-a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Neg, a)
    }
    /// `a + b`.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Add, a, b)
    }
    /// `a - b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Sub, a, b)
    }
    /// `a * b`.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Mul, a, b)
    }
    /// `a / b`.
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Div, a, b)
    }
    /// `a ^ b` (an integer constant exponent becomes [`Node::PowI`]).
    pub fn pow(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Pow, a, b)
    }
    /// `sin(a)`.
    pub fn sin(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Sin, a)
    }
    /// `cos(a)`.
    pub fn cos(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Cos, a)
    }
    /// `tan(a)`.
    pub fn tan(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Tan, a)
    }
    /// `atan(a)`.
    pub fn atan(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Atan, a)
    }
    /// `exp(a)`.
    pub fn exp(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Exp, a)
    }
    /// `log(a)` (natural).
    pub fn log(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Log, a)
    }
    /// `sqrt(a)`.
    pub fn sqrt(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Sqrt, a)
    }
    /// `tanh(a)`.
    pub fn tanh(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Tanh, a)
    }
    /// `abs(a)`.
    pub fn abs(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Abs, a)
    }
    /// Logical `not a`.
    pub fn not(&mut self, a: ExprId) -> ExprId {
        self.unary(UnaryOp::Not, a)
    }
    /// `atan2(y, x)`.
    pub fn atan2(&mut self, y: ExprId, x: ExprId) -> ExprId {
        self.binary(BinaryOp::Atan2, y, x)
    }
    /// `min(a, b)`.
    pub fn min(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Min, a, b)
    }
    /// `max(a, b)`.
    pub fn max(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Max, a, b)
    }
    /// `a < b` (1 or 0).
    pub fn lt(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Lt, a, b)
    }
    /// `a <= b` (1 or 0).
    pub fn le(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Le, a, b)
    }
    /// `a > b` (1 or 0).
    pub fn gt(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Gt, a, b)
    }
    /// `a >= b` (1 or 0).
    pub fn ge(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Ge, a, b)
    }
    /// `a == b` (1 or 0).
    pub fn eq(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Eq, a, b)
    }
    /// `a != b` (1 or 0).
    pub fn ne(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Ne, a, b)
    }
    /// Logical `a and b`.
    pub fn and(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::And, a, b)
    }
    /// Logical `a or b`.
    pub fn or(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.binary(BinaryOp::Or, a, b)
    }
    /// `smin(a, b, eps)`.
    pub fn smin(&mut self, a: ExprId, b: ExprId, eps: ExprId) -> ExprId {
        self.ternary(TernaryOp::Smin, a, b, eps)
    }
    /// `smax(a, b, eps)`.
    pub fn smax(&mut self, a: ExprId, b: ExprId, eps: ExprId) -> ExprId {
        self.ternary(TernaryOp::Smax, a, b, eps)
    }
    /// `if cond then a else b`.
    pub fn if_(&mut self, cond: ExprId, a: ExprId, b: ExprId) -> ExprId {
        self.ternary(TernaryOp::If, cond, a, b)
    }

    /// Evaluates `id` at `(v, p, lambda)`; inputs outside the slices read as `NaN`,
    /// ids outside the DAG as `NaN`. Meant for tests and constant folding, not for speed.
    pub fn eval(&self, id: ExprId, v: &[f64], p: &[f64], lambda: &[f64]) -> f64 {
        let end = id.index().min(self.nodes.len().saturating_sub(1));
        let mut val = vec![f64::NAN; end + 1];
        let get = |val: &[f64], c: ExprId| val.get(c.index()).copied().unwrap_or(f64::NAN);
        let input = |s: &[f64], i: u32| s.get(i as usize).copied().unwrap_or(f64::NAN);
        for k in 0..=end {
            let Some(node) = self.nodes.get(k) else { break };
            let x = match *node {
                Node::Const(bits) => f64::from_bits(bits),
                Node::Var(i) => input(v, i),
                Node::Param(i) => input(p, i),
                Node::Lambda(i) => input(lambda, i),
                Node::Unary(op, a) => op.apply(get(&val, a)),
                Node::Binary(op, a, b) => op.apply(get(&val, a), get(&val, b)),
                Node::PowI(a, n) => crate::ops::powi(get(&val, a), n),
                Node::Ternary(op, a, b, c) => op.apply(get(&val, a), get(&val, b), get(&val, c)),
            };
            val[k] = x;
        }
        get(&val, id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hash_consing_shares_equal_subexpressions() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let a = d.mul(x, y);
        let b = d.mul(y, x);
        assert_eq!(a, b);
        let s1 = d.sin(a);
        let s2 = d.sin(b);
        assert_eq!(s1, s2);
        let n = d.len();
        let _ = d.add(s1, x);
        let _ = d.add(s1, x);
        assert_eq!(d.len(), n + 1);
        for (k, node) in d.nodes().iter().enumerate() {
            assert!(node.children().all(|c| c.index() < k));
        }
    }

    #[test]
    fn constants_by_bits_and_nan_canonical() {
        let mut d = Dag::new();
        let a = d.constant(0.0);
        let b = d.constant(-0.0);
        assert_ne!(a, b);
        let n1 = d.constant(f64::NAN);
        let n2 = d.constant(-f64::NAN);
        assert_eq!(n1, n2);
    }

    #[test]
    fn var_dependence_and_eval() {
        let mut d = Dag::new();
        let x = d.var(0);
        let p = d.param(0);
        let pp = d.mul(p, p);
        let e = d.add(pp, x);
        assert!(!d.depends_on_var(pp));
        assert!(d.depends_on_var(e));
        assert!(d.depends_on_param(pp) && d.depends_on_param(e));
        assert!(!d.depends_on_param(x) && !d.depends_on_param(ExprId(999)));
        assert_eq!(d.eval(e, &[1.0], &[3.0], &[]), 10.0);
        assert!(d.eval(e, &[], &[3.0], &[]).is_nan());
        assert!(d.eval(ExprId(999), &[1.0], &[3.0], &[]).is_nan());
    }
}
