//! A readable infix printer of expressions, with the names of the model's
//! variables and parameters, for snapshots and diagnostics.
//!
//! Parentheses are the fewest that keep the reading unambiguous: `+ -` bind
//! looser than `* /`, which bind looser than unary minus, which binds looser
//! than `^` (so `-x^2` is `-(x^2)`); operators associate to the left, `^` to the
//! right; comparisons, `and`, `or` and `if c then a else b` bind loosest, in that
//! order. [`infix`] prints the whole tree (shared subexpressions repeated; the
//! text is cut after [`MAX_LEN`] characters), [`with_bindings`] prints every
//! subexpression used more than once as a `let` binding first. This module only
//! reads the DAG.

use std::fmt::Write;

use crate::dag::{Dag, ExprId, Node};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};

/// Longest text [`infix`] writes before cutting it with `...`.
pub const MAX_LEN: usize = 200_000;

/// The names that leaves print as. Missing names print as `v[i]`, `p[i]`, `lambda[i]`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Names {
    /// Names of the entries of `v`.
    pub vars: Vec<String>,
    /// Names of the entries of `p`.
    pub params: Vec<String>,
    /// Names of the rows (for their multipliers, printed `lambda[name]`).
    pub rows: Vec<String>,
}

const P_IF: u8 = 0;
const P_OR: u8 = 1;
const P_AND: u8 = 2;
const P_CMP: u8 = 3;
const P_ADD: u8 = 4;
const P_MUL: u8 = 5;
const P_NEG: u8 = 6;
const P_POW: u8 = 7;
const P_ATOM: u8 = 8;

fn number(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf" } else { "-inf" }.into()
    } else if x != 0.0 && (x.abs() < 1e-4 || x.abs() >= 1e15) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

struct Printer<'a> {
    dag: &'a Dag,
    names: &'a Names,
    bound: &'a [Option<String>],
    out: String,
}

impl Printer<'_> {
    fn prec(&self, id: ExprId) -> u8 {
        if self.bound.get(id.index()).is_some_and(Option::is_some) {
            return P_ATOM;
        }
        match self.dag.get(id) {
            Some(Node::Const(bits)) => {
                let x = f64::from_bits(*bits);
                if x < 0.0 || (x == 0.0 && x.is_sign_negative()) {
                    P_NEG
                } else {
                    P_ATOM
                }
            }
            Some(Node::Unary(UnaryOp::Neg, _)) => P_NEG,
            Some(Node::PowI(..)) | Some(Node::Binary(BinaryOp::Pow, ..)) => P_POW,
            Some(Node::Binary(op, ..)) => match op {
                BinaryOp::Add | BinaryOp::Sub => P_ADD,
                BinaryOp::Mul | BinaryOp::Div => P_MUL,
                BinaryOp::And => P_AND,
                BinaryOp::Or => P_OR,
                BinaryOp::Atan2 | BinaryOp::Min | BinaryOp::Max => P_ATOM,
                _ => P_CMP,
            },
            Some(Node::Ternary(TernaryOp::If, ..)) => P_IF,
            _ => P_ATOM,
        }
    }

    fn expr(&mut self, id: ExprId, min: u8) {
        if self.out.len() > MAX_LEN {
            return;
        }
        let paren = self.prec(id) < min;
        if paren {
            self.out.push('(');
        }
        self.body(id);
        if paren {
            self.out.push(')');
        }
    }

    fn leaf_name(&mut self, list: &[String], prefix: &str, i: u32) {
        match list.get(i as usize) {
            Some(n) => self.out.push_str(n),
            None => {
                let _ = write!(self.out, "{prefix}[{i}]");
            }
        }
    }

    fn call(&mut self, name: &str, args: &[ExprId]) {
        self.out.push_str(name);
        self.out.push('(');
        for (k, &a) in args.iter().enumerate() {
            if k > 0 {
                self.out.push_str(", ");
            }
            self.expr(a, P_IF);
        }
        self.out.push(')');
    }

    fn body(&mut self, id: ExprId) {
        if let Some(Some(name)) = self.bound.get(id.index()) {
            self.out.push_str(name);
            return;
        }
        let Some(node) = self.dag.get(id).copied() else {
            let _ = write!(self.out, "<missing {}>", id.0);
            return;
        };
        match node {
            Node::Const(bits) => self.out.push_str(&number(f64::from_bits(bits))),
            Node::Var(i) => self.leaf_name(&self.names.vars.clone(), "v", i),
            Node::Param(i) => self.leaf_name(&self.names.params.clone(), "p", i),
            Node::Lambda(i) => {
                self.out.push_str("lambda[");
                self.leaf_name(&self.names.rows.clone(), "", i);
                self.out.push(']');
            }
            Node::Unary(UnaryOp::Neg, a) => {
                self.out.push('-');
                self.expr(a, P_POW);
            }
            Node::Unary(op, a) => self.call(op.name(), &[a]),
            Node::PowI(a, n) => {
                self.expr(a, P_ATOM);
                if n < 0 {
                    let _ = write!(self.out, "^({n})");
                } else {
                    let _ = write!(self.out, "^{n}");
                }
            }
            Node::Binary(op @ (BinaryOp::Atan2 | BinaryOp::Min | BinaryOp::Max), a, b) => {
                self.call(op.symbol(), &[a, b])
            }
            Node::Binary(op, a, b) => {
                let p = self.prec(id);
                let (lmin, rmin) = match p {
                    P_POW => (P_ATOM, P_NEG),
                    P_CMP => (P_ADD, P_ADD),
                    _ => (p, p + 1),
                };
                self.expr(a, lmin);
                if op == BinaryOp::Pow {
                    self.out.push('^');
                } else {
                    let _ = write!(self.out, " {} ", op.symbol());
                }
                self.expr(b, rmin);
            }
            Node::Ternary(TernaryOp::If, c, a, b) => {
                self.out.push_str("if ");
                self.expr(c, P_OR);
                self.out.push_str(" then ");
                self.expr(a, P_OR);
                self.out.push_str(" else ");
                self.expr(b, P_IF);
            }
            Node::Ternary(op, a, b, c) => self.call(op.name(), &[a, b, c]),
        }
        if self.out.len() > MAX_LEN && !self.out.ends_with("...") {
            self.out.push_str("...");
        }
    }
}

/// `id` as infix text, every shared subexpression written out in full.
pub fn infix(dag: &Dag, id: ExprId, names: &Names) -> String {
    let mut p = Printer {
        dag,
        names,
        bound: &[],
        out: String::new(),
    };
    p.expr(id, P_IF);
    p.out
}

/// `roots` as text: one line `tK = ...` per non-leaf subexpression used more than
/// once (in evaluation order), then one line per root (`= ...` for one root,
/// `[i] = ...` for several).
pub fn with_bindings(dag: &Dag, roots: &[ExprId], names: &Names) -> String {
    let n = dag.len();
    let mut uses = vec![0u32; n];
    let mut seen = vec![false; n];
    let mut stack: Vec<ExprId> = roots.iter().copied().filter(|r| r.index() < n).collect();
    while let Some(id) = stack.pop() {
        if std::mem::replace(&mut seen[id.index()], true) {
            continue;
        }
        if let Some(node) = dag.get(id) {
            for c in node.children().filter(|c| c.index() < n) {
                uses[c.index()] += 1;
                stack.push(c);
            }
        }
    }
    let mut bound: Vec<Option<String>> = vec![None; n];
    let mut out = String::new();
    let mut next = 1;
    for k in 0..n {
        let leaf = dag.nodes().get(k).is_none_or(Node::is_leaf);
        if !seen[k] || leaf || uses[k] < 2 {
            continue;
        }
        let name = format!("t{next}");
        next += 1;
        let mut p = Printer {
            dag,
            names,
            bound: &bound,
            out: String::new(),
        };
        p.expr(ExprId(k as u32), P_IF);
        let _ = writeln!(out, "{name} = {}", p.out);
        bound[k] = Some(name);
    }
    for (i, &r) in roots.iter().enumerate() {
        let mut p = Printer {
            dag,
            names,
            bound: &bound,
            out: String::new(),
        };
        p.expr(r, P_IF);
        if roots.len() == 1 {
            let _ = writeln!(out, "= {}", p.out);
        } else {
            let _ = writeln!(out, "[{i}] = {}", p.out);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Names {
        Names {
            vars: vec!["x".into(), "y".into()],
            params: vec!["k".into()],
            rows: vec![],
        }
    }

    #[test]
    fn minimal_parentheses() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let k = d.param(0);
        let s = d.add(x, y);
        let m = d.mul(k, s);
        assert_eq!(infix(&d, m, &names()), "k * (x + y)");
        let q = d.sub(x, s);
        assert_eq!(infix(&d, q, &names()), "x - (x + y)");
        let q2 = d.sub(s, x);
        assert_eq!(infix(&d, q2, &names()), "x + y - x");
        let x2 = d.powi(x, 2);
        let nx2 = d.neg(x2);
        assert_eq!(infix(&d, nx2, &names()), "-x^2");
        let sq = d.powi(s, -1);
        assert_eq!(infix(&d, sq, &names()), "(x + y)^(-1)");
        let c = d.lt(x, y);
        let i = d.if_(c, x, y);
        let e = d.mul(i, k);
        assert_eq!(infix(&d, e, &names()), "k * (if x < y then x else y)");
        let z = d.var(7);
        let s2 = d.sin(z);
        assert_eq!(infix(&d, s2, &names()), "sin(v[7])");
        let c2 = d.constant(1e-5);
        assert_eq!(infix(&d, c2, &names()), "1e-5");
    }

    #[test]
    fn bindings_for_shared_nodes() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let s = d.add(x, y);
        let a = d.sin(s);
        let b = d.cos(s);
        let r = d.mul(a, b);
        assert_eq!(
            with_bindings(&d, &[r], &names()),
            "t1 = x + y\n= sin(t1) * cos(t1)\n"
        );
    }
}
