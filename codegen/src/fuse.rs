//! Fusion of the tape's instructions: which scheduled nodes are computed inside
//! their single user's instruction, and the instruction of every other node.
//!
//! An operand used only by one instruction need not be stored to and loaded from
//! the register array: the user computes it in machine registers. The fused
//! shapes are fixed ([`Op`] lists them): a product absorbed by a `+ - * /`
//! (`a * b + c`, `a * b * c`, ...); a product of a product and a register (a
//! triple product) absorbed by a `+ -`; a sum or difference of two such products
//! (`a * b - c * d`, `a * b * c + d * e`, at most one of them triple); a negation
//! absorbed as the left operand of a difference (`-a - b`, `-a - b * c`). Every
//! fused instruction keeps the roundings of the nodes it replaces (multiplication
//! and addition commute exactly in IEEE arithmetic, so operand order is free), so
//! the values are those of [`crate::ops`]. Used by [`crate::program`] only.

use crate::dag::{ExprId, Node};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};
use crate::program::{Layout, Op};
use crate::schedule::Schedule;

/// An instruction before register allocation: its result node and operand nodes.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pending {
    /// The operation.
    pub(crate) op: Op,
    /// The node the instruction computes.
    pub(crate) dst: ExprId,
    /// The operand nodes, in the order of [`Op`]'s definition.
    pub(crate) args: [Option<ExprId>; 5],
    /// The exponent of `PowI`.
    pub(crate) imm: i32,
}

/// The fusion decisions of one schedule (see [`Layout::fusion`]).
struct Fusion {
    /// Whether the node is computed inside its user's instruction (or not at all).
    absorbed: Vec<bool>,
    /// The operands each node's instruction absorbs.
    absorber: Vec<[Option<ExprId>; 2]>,
    /// Each result: the node whose register holds it, and whether it is negated.
    roots: Vec<(ExprId, bool)>,
}

/// What an operand of a sum or difference is, once fusion is decided.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Term {
    /// A register.
    Reg(ExprId),
    /// `-x`.
    Neg(ExprId),
    /// `x * y`.
    Prod(ExprId, ExprId),
    /// `(x * y) * z`.
    Triple(ExprId, ExprId, ExprId),
}

/// What an absorbable node is: a negation, a product, or a triple product.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    Neg,
    Prod,
    Triple,
}

fn unary_op(op: UnaryOp) -> Op {
    match op {
        UnaryOp::Neg => Op::Neg,
        UnaryOp::Sin => Op::Sin,
        UnaryOp::Cos => Op::Cos,
        UnaryOp::Tan => Op::Tan,
        UnaryOp::Atan => Op::Atan,
        UnaryOp::Exp => Op::Exp,
        UnaryOp::Log => Op::Log,
        UnaryOp::Sqrt => Op::Sqrt,
        UnaryOp::Tanh => Op::Tanh,
        UnaryOp::Abs => Op::Abs,
        UnaryOp::Not => Op::Not,
    }
}

fn binary_op(op: BinaryOp) -> Op {
    match op {
        BinaryOp::Add => Op::Add,
        BinaryOp::Sub => Op::Sub,
        BinaryOp::Mul => Op::Mul,
        BinaryOp::Div => Op::Div,
        BinaryOp::Pow => Op::Pow,
        BinaryOp::Atan2 => Op::Atan2,
        BinaryOp::Min => Op::Min,
        BinaryOp::Max => Op::Max,
        BinaryOp::Lt => Op::Lt,
        BinaryOp::Le => Op::Le,
        BinaryOp::Gt => Op::Gt,
        BinaryOp::Ge => Op::Ge,
        BinaryOp::Eq => Op::Eq,
        BinaryOp::Ne => Op::Ne,
        BinaryOp::And => Op::And,
        BinaryOp::Or => Op::Or,
    }
}

impl Layout<'_> {
    fn node(&self, id: ExprId) -> Option<Node> {
        self.dag.get(id).copied()
    }

    /// Which nodes are fused into their single user (see the module documentation):
    /// for every node, the up to two operands it absorbs, and whether it is absorbed
    /// itself. A negation used only as results is not computed at all: its results
    /// are its operand's register, negated when written out.
    fn fusion(&self, sched: &Schedule) -> Fusion {
        let n = self.dag.len();
        let mut uses = vec![0u32; n];
        let mut consumer = vec![ExprId(u32::MAX); n];
        for &id in &sched.order {
            let Some(nd) = self.node(id) else { continue };
            for c in nd.children().filter(|c| c.index() < n) {
                uses[c.index()] += 1;
                consumer[c.index()] = id;
            }
        }
        let mut f = Fusion {
            absorbed: vec![false; n],
            absorber: vec![[None; 2]; n],
            roots: Vec::with_capacity(sched.roots.len()),
        };
        for &r in &sched.roots {
            f.roots.push(match self.node(r) {
                Some(Node::Unary(UnaryOp::Neg, x)) if uses[r.index()] == 0 => {
                    f.absorbed[r.index()] = true;
                    (x, true)
                }
                _ => (r, false),
            });
        }
        for r in sched.roots.iter().filter(|r| r.index() < n) {
            uses[r.index()] += 2;
        }
        for &id in &sched.order {
            let k = id.index();
            let user = consumer.get(k).copied().unwrap_or(ExprId(u32::MAX));
            let Some(Node::Binary(op, a, b)) = self.node(user) else {
                continue;
            };
            if uses[k] != 1 || (a == id) == (b == id) {
                continue;
            }
            let Some(kind) = self.kind(&f, id) else {
                continue;
            };
            let sum = matches!(op, BinaryOp::Add | BinaryOp::Sub);
            let fits = match kind {
                Kind::Prod => sum || matches!(op, BinaryOp::Mul | BinaryOp::Div),
                Kind::Triple => sum,
                Kind::Neg => op == BinaryOp::Sub && a == id,
            };
            let slot = match f.absorber[user.index()] {
                [None, _] => 0,
                [Some(m), None] => {
                    let first = self.kind(&f, m);
                    let pair = match (first, kind) {
                        (Some(Kind::Prod), Kind::Prod | Kind::Triple) => sum,
                        (Some(Kind::Triple), Kind::Prod) => sum,
                        (Some(Kind::Prod), Kind::Neg) | (Some(Kind::Neg), Kind::Prod) => {
                            op == BinaryOp::Sub
                        }
                        _ => false,
                    };
                    if !pair {
                        continue;
                    }
                    1
                }
                _ => continue,
            };
            if !fits {
                continue;
            }
            f.absorbed[k] = true;
            f.absorber[user.index()][slot] = Some(id);
        }
        f
    }

    /// The kind of `id` as an absorbed operand, given what it absorbs itself.
    fn kind(&self, f: &Fusion, id: ExprId) -> Option<Kind> {
        let absorbs = *f.absorber.get(id.index())?;
        match (self.node(id)?, absorbs) {
            (Node::Unary(UnaryOp::Neg, _), [None, None]) => Some(Kind::Neg),
            (Node::Binary(BinaryOp::Mul, ..), [None, None]) => Some(Kind::Prod),
            (Node::Binary(BinaryOp::Mul, ..), [Some(m), None]) => {
                matches!(self.node(m), Some(Node::Binary(BinaryOp::Mul, ..)))
                    .then_some(Kind::Triple)
            }
            _ => None,
        }
    }

    /// Operand `x` of an instruction that absorbs `absorbs`, as a term.
    fn term(&self, f: &Fusion, x: ExprId, absorbs: [Option<ExprId>; 2]) -> Option<Term> {
        if !absorbs.contains(&Some(x)) {
            return Some(Term::Reg(x));
        }
        Some(match (self.node(x)?, f.absorber.get(x.index())?) {
            (Node::Unary(UnaryOp::Neg, y), _) => Term::Neg(y),
            (Node::Binary(BinaryOp::Mul, p, q), [Some(m), None]) => {
                let Some(Node::Binary(BinaryOp::Mul, u, w)) = self.node(*m) else {
                    return None;
                };
                Term::Triple(u, w, if p == *m { q } else { p })
            }
            (Node::Binary(BinaryOp::Mul, p, q), _) => Term::Prod(p, q),
            _ => return None,
        })
    }

    /// The instruction of `+` or `-` (`add`) of the terms `ta` and `tb`.
    fn sum(add: bool, ta: Term, tb: Term) -> Option<(Op, [Option<ExprId>; 5])> {
        use Term::*;
        let s = Some;
        Some(match (add, ta, tb) {
            (_, Reg(x), Reg(y)) => (
                if add { Op::Add } else { Op::Sub },
                [s(x), s(y), None, None, None],
            ),
            (true, Prod(x, y), Reg(z)) | (true, Reg(z), Prod(x, y)) => {
                (Op::MulAdd, [s(x), s(y), s(z), None, None])
            }
            (false, Prod(x, y), Reg(z)) => (Op::MulSub, [s(x), s(y), s(z), None, None]),
            (false, Reg(z), Prod(x, y)) => (Op::SubMul, [s(x), s(y), s(z), None, None]),
            (true, Prod(x, y), Prod(z, w)) => (Op::MulAddMul, [s(x), s(y), s(z), s(w), None]),
            (false, Prod(x, y), Prod(z, w)) => (Op::MulSubMul, [s(x), s(y), s(z), s(w), None]),
            (false, Neg(x), Reg(y)) => (Op::NegSub, [s(x), s(y), None, None, None]),
            (false, Neg(x), Prod(y, z)) => (Op::NegSubMul, [s(x), s(y), s(z), None, None]),
            (true, Triple(x, y, z), Reg(w)) | (true, Reg(w), Triple(x, y, z)) => {
                (Op::Mul3Add, [s(x), s(y), s(z), s(w), None])
            }
            (false, Triple(x, y, z), Reg(w)) => (Op::Mul3Sub, [s(x), s(y), s(z), s(w), None]),
            (false, Reg(w), Triple(x, y, z)) => (Op::SubMul3, [s(x), s(y), s(z), s(w), None]),
            (true, Triple(x, y, z), Prod(u, w)) | (true, Prod(u, w), Triple(x, y, z)) => {
                (Op::Mul3AddMul, [s(x), s(y), s(z), s(u), s(w)])
            }
            (false, Triple(x, y, z), Prod(u, w)) => {
                (Op::Mul3SubMul, [s(x), s(y), s(z), s(u), s(w)])
            }
            (false, Prod(x, y), Triple(z, u, w)) => {
                (Op::MulSubMul3, [s(x), s(y), s(z), s(u), s(w)])
            }
            _ => return None,
        })
    }

    /// The instruction computing `id` (= `nd`), given the fusion decisions.
    fn instruction(&self, f: &Fusion, id: ExprId, nd: Node) -> Option<Pending> {
        let absorbs = f.absorber.get(id.index()).copied().unwrap_or([None; 2]);
        let p = |op, a: [Option<ExprId>; 3], imm| Pending {
            op,
            dst: id,
            args: [a[0], a[1], a[2], None, None],
            imm,
        };
        let product = |m: ExprId| match self.node(m) {
            Some(Node::Binary(BinaryOp::Mul, x, y)) => Some((x, y)),
            _ => None,
        };
        Some(match (nd, absorbs) {
            (Node::Binary(op @ (BinaryOp::Add | BinaryOp::Sub), a, b), [Some(_), _]) => {
                let (ta, tb) = (self.term(f, a, absorbs)?, self.term(f, b, absorbs)?);
                let (op, args) = Self::sum(op == BinaryOp::Add, ta, tb)?;
                Pending {
                    op,
                    dst: id,
                    args,
                    imm: 0,
                }
            }
            (Node::Binary(op, a, b), [Some(m), None]) => {
                let (x, y) = product(m)?;
                let left = a == m;
                let other = if left { b } else { a };
                let fused = match (op, left) {
                    (BinaryOp::Mul, _) => Op::MulMul,
                    (BinaryOp::Div, true) => Op::MulDiv,
                    (BinaryOp::Div, false) => Op::DivMul,
                    _ => return None,
                };
                p(fused, [Some(x), Some(y), Some(other)], 0)
            }
            (Node::Unary(op, a), _) => p(unary_op(op), [Some(a), None, None], 0),
            (Node::Binary(op, a, b), _) => p(binary_op(op), [Some(a), Some(b), None], 0),
            (Node::PowI(a, 2), _) => p(Op::Sq, [Some(a), None, None], 0),
            (Node::PowI(a, e), _) => p(Op::PowI, [Some(a), None, None], e),
            (Node::Ternary(op, a, b, c), _) => {
                let op = match op {
                    TernaryOp::Smin => Op::Smin,
                    TernaryOp::Smax => Op::Smax,
                    TernaryOp::If => Op::If,
                };
                p(op, [Some(a), Some(b), Some(c)], 0)
            }
            (Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_), _) => return None,
        })
    }

    /// The scheduled nodes as instructions, in schedule order, fused; and the results.
    pub(crate) fn pending(&self, sched: &Schedule) -> (Vec<Pending>, Vec<(ExprId, bool)>) {
        let f = self.fusion(sched);
        let mut out = Vec::with_capacity(sched.order.len());
        for &id in &sched.order {
            let (Some(nd), Some(false)) = (self.node(id), f.absorbed.get(id.index())) else {
                continue;
            };
            out.extend(self.instruction(&f, id, nd));
        }
        (out, f.roots)
    }
}

#[cfg(test)]
mod tests {
    use crate::dag::{Dag, ExprId, Node};
    use crate::interp::run;
    use crate::ops::{BinaryOp, UnaryOp};
    use crate::program::{Code, Layout, Op};
    use crate::schedule::Schedule;

    /// Each fused shape over its own five variables: the nodes, built unsimplified,
    /// and the value computed directly with the same operations in the same order.
    #[allow(clippy::type_complexity)]
    fn shapes() -> Vec<(Op, fn(&mut Dag, [ExprId; 5]) -> ExprId, fn([f64; 5]) -> f64)> {
        fn b(d: &mut Dag, op: BinaryOp, x: ExprId, y: ExprId) -> ExprId {
            d.intern(Node::Binary(op, x, y))
        }
        use BinaryOp::{Add, Mul, Sub};
        vec![
            (
                Op::Mul3Add,
                |d, [a, b_, c, e, _]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    b(d, Add, t, e)
                },
                |[a, b, c, e, _]| a * b * c + e,
            ),
            (
                Op::Mul3Add,
                |d, [a, b_, c, e, _]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, c, m);
                    b(d, Add, e, t)
                },
                |[a, b, c, e, _]| e + c * (a * b),
            ),
            (
                Op::Mul3Sub,
                |d, [a, b_, c, e, _]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    b(d, Sub, t, e)
                },
                |[a, b, c, e, _]| a * b * c - e,
            ),
            (
                Op::SubMul3,
                |d, [a, b_, c, e, _]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    b(d, Sub, e, t)
                },
                |[a, b, c, e, _]| e - a * b * c,
            ),
            (
                Op::Mul3AddMul,
                |d, [a, b_, c, e, g]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    let p = b(d, Mul, e, g);
                    b(d, Add, p, t)
                },
                |[a, b, c, e, g]| e * g + a * b * c,
            ),
            (
                Op::Mul3SubMul,
                |d, [a, b_, c, e, g]| {
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    let p = b(d, Mul, e, g);
                    b(d, Sub, t, p)
                },
                |[a, b, c, e, g]| a * b * c - e * g,
            ),
            (
                Op::MulSubMul3,
                |d, [a, b_, c, e, g]| {
                    let p = b(d, Mul, e, g);
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    b(d, Sub, p, t)
                },
                |[a, b, c, e, g]| e * g - a * b * c,
            ),
            (
                Op::NegSubMul,
                |d, [a, b_, c, _, _]| {
                    let n = d.intern(Node::Unary(UnaryOp::Neg, a));
                    let p = b(d, Mul, b_, c);
                    b(d, Sub, n, p)
                },
                |[a, b, c, _, _]| -a - b * c,
            ),
            (
                Op::NegSubMul,
                |d, [a, b_, c, _, _]| {
                    let p = b(d, Mul, b_, c);
                    let n = d.intern(Node::Unary(UnaryOp::Neg, a));
                    b(d, Sub, n, p)
                },
                |[a, b, c, _, _]| -a - b * c,
            ),
            (
                Op::MulMul,
                |d, [a, b_, c, e, g]| {
                    // Two triple products: one is fused, the other stays a `MulMul`.
                    let m = b(d, Mul, a, b_);
                    let t = b(d, Mul, m, c);
                    let n = b(d, Mul, e, g);
                    let u = b(d, Mul, n, a);
                    b(d, Sub, t, u)
                },
                |[a, b, c, e, g]| a * b * c - e * g * a,
            ),
        ]
    }

    fn check(base: u32) -> Code {
        let shapes = shapes();
        let mut dag = Dag::new();
        let n_v = 5 * shapes.len() as u32;
        let mut roots = Vec::new();
        for (k, (_, build, _)) in shapes.iter().enumerate() {
            let vars = std::array::from_fn(|i| dag.var(5 * k as u32 + i as u32));
            roots.push(build(&mut dag, vars));
        }
        let sched = Schedule::new(&dag, &roots);
        let t_base = base + n_v;
        let layout = Layout {
            dag: &dag,
            const_reg: vec![u32::MAX; dag.len()],
            v_base: base,
            p_base: t_base,
            l_base: t_base,
            t_base,
        };
        let prog = layout.program(&sched);
        let ops: Vec<Op> = prog.batches.iter().map(|b| b.op).collect();
        for (op, ..) in &shapes {
            assert!(ops.contains(op), "{op:?} in {ops:?}");
        }
        let v: Vec<f64> = (0..n_v).map(|i| 0.37 + 1.13 * i as f64).collect();
        let mut regs = vec![0.0; (t_base + prog.n_slots) as usize];
        regs[base as usize..t_base as usize].copy_from_slice(&v);
        assert!((prog.max_reg as usize) < regs.len());
        // SAFETY: every register is below `regs.len()` (checked just above).
        unsafe { run::<1, false>(&mut regs, &prog) };
        for (k, ((op, _, value), root)) in shapes.iter().zip(&prog.roots).enumerate() {
            let x = std::array::from_fn(|i| v[5 * k + i]);
            let got = if root.neg {
                -regs[root.reg as usize]
            } else {
                regs[root.reg as usize]
            };
            assert_eq!(got.to_bits(), value(x).to_bits(), "shape {k} ({op:?})");
        }
        prog.code
    }

    #[test]
    fn fused_shapes_compute_exactly_the_unfused_values() {
        assert!(matches!(check(1), Code::Short(_)));
        assert!(matches!(check(70_000), Code::Long(_)));
    }
}
