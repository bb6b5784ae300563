//! The instruction set of the tape: a [`Schedule`] lowered to a flat list of
//! instructions over one register array `[constants | v | p | lambda | temporaries]`,
//! and the loop that runs them.
//!
//! Every scheduled node becomes one instruction writing its slot; a product used
//! only by the `+ - * /` scheduled right after it is fused with it into one
//! instruction (same two roundings, so the values are those of [`crate::ops`]).
//! Register indices are checked once ([`Instr::fits`]) so that the loop can run
//! without bounds checks. Used by [`crate::tape`] only; reads the DAG and schedules.

use crate::dag::{Dag, ExprId, Node};
use crate::ops::{self, BinaryOp, TernaryOp, UnaryOp};
use crate::schedule::Schedule;

/// One operation of a [`Program`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Op {
    Neg,
    Sin,
    Cos,
    Tan,
    Atan,
    Exp,
    Log,
    Sqrt,
    Tanh,
    Abs,
    Not,
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Atan2,
    Min,
    Max,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
    Sq,
    PowI,
    Smin,
    Smax,
    If,
    /// `a * b + c`, a product used only by the sum that follows it (same two roundings).
    MulAdd,
    /// `a * b - c`.
    MulSub,
    /// `c - a * b`.
    SubMul,
    /// `a * b * c`.
    MulMul,
    /// `a * b / c`.
    MulDiv,
    /// `c / (a * b)`.
    DivMul,
}

/// `regs[d] = op(regs[a], regs[b], regs[c])`: `b` is read by every operation (0 when
/// unused), `c` only by ternary ones (for `PowI` it holds the exponent's bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Instr {
    op: Op,
    d: u32,
    a: u32,
    b: u32,
    c: u32,
}

impl Instr {
    /// Whether every register the instruction reads or writes is below `n`.
    pub(crate) fn fits(&self, n: usize) -> bool {
        let ternary = matches!(
            self.op,
            Op::Smin
                | Op::Smax
                | Op::If
                | Op::MulAdd
                | Op::MulSub
                | Op::SubMul
                | Op::MulMul
                | Op::MulDiv
                | Op::DivMul
        );
        let below = |r: u32| (r as usize) < n;
        below(self.d) && below(self.a) && below(self.b) && (!ternary || below(self.c))
    }
}

/// The instructions of one function and the registers of its results.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Program {
    /// The instructions, in order.
    pub(crate) instrs: Vec<Instr>,
    /// The register of each result.
    pub(crate) roots: Vec<u32>,
}

impl Program {
    /// Number of instructions.
    pub(crate) fn len(&self) -> usize {
        self.instrs.len()
    }
    /// Whether the program computes nothing (its results are all constants or inputs).
    pub(crate) fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }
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

/// Where every leaf and temporary lives in the register array.
pub(crate) struct Layout<'a> {
    /// The DAG of the schedules.
    pub(crate) dag: &'a Dag,
    /// Register of every constant node (`u32::MAX` for other nodes).
    pub(crate) const_reg: Vec<u32>,
    /// First register of `v`.
    pub(crate) v_base: u32,
    /// First register of `p`.
    pub(crate) p_base: u32,
    /// First register of `lambda`.
    pub(crate) l_base: u32,
    /// First register of the temporaries.
    pub(crate) t_base: u32,
}

impl Layout<'_> {
    /// The register of `id` under `sched`; `None` for an input out of range or an unscheduled node.
    fn reg(&self, sched: &Schedule, id: ExprId) -> Option<u32> {
        match *self.dag.get(id)? {
            Node::Const(_) => self
                .const_reg
                .get(id.index())
                .copied()
                .filter(|&r| r != u32::MAX),
            Node::Var(i) => (self.v_base + i < self.p_base).then_some(self.v_base + i),
            Node::Param(i) => (self.p_base + i < self.l_base).then_some(self.p_base + i),
            Node::Lambda(i) => (self.l_base + i < self.t_base).then_some(self.l_base + i),
            _ => sched.slot(id).map(|s| self.t_base + s),
        }
    }

    /// Single-use, non-root products that the next scheduled node (`+ - * /`) consumes.
    fn fusible_products(&self, sched: &Schedule) -> Vec<bool> {
        let n = self.dag.len();
        let mut uses = vec![0u32; n];
        for &id in &sched.order {
            if let Some(node) = self.dag.get(id) {
                for c in node.children().filter(|c| c.index() < n) {
                    uses[c.index()] += 1;
                }
            }
        }
        for r in sched.roots.iter().filter(|r| r.index() < n) {
            uses[r.index()] += 2;
        }
        let mut fusible = vec![false; sched.order.len()];
        for (k, pair) in sched.order.windows(2).enumerate() {
            let (m, user) = (pair[0], pair[1]);
            let is_mul = matches!(self.dag.get(m), Some(Node::Binary(BinaryOp::Mul, ..)));
            let consumes = match self.dag.get(user) {
                Some(&Node::Binary(
                    BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div,
                    a,
                    b,
                )) => (a == m) != (b == m),
                _ => false,
            };
            fusible[k] = is_mul && consumes && uses[m.index()] == 1 && (k == 0 || !fusible[k - 1]);
        }
        fusible
    }

    /// The fused instruction of the product `m` (= `node`) and its consumer `user`.
    fn fused(
        &self,
        sched: &Schedule,
        node: Node,
        m: ExprId,
        user: Option<ExprId>,
    ) -> Option<Instr> {
        let nan = self.const_reg.first().copied().unwrap_or(0);
        let reg = |id| self.reg(sched, id).unwrap_or(nan);
        let user = user?;
        let (Node::Binary(BinaryOp::Mul, x, y), Some(&Node::Binary(op, a, b))) =
            (node, self.dag.get(user))
        else {
            return None;
        };
        let left = a == m;
        let other = if left { b } else { a };
        let fused = match (op, left) {
            (BinaryOp::Add, _) => Op::MulAdd,
            (BinaryOp::Mul, _) => Op::MulMul,
            (BinaryOp::Sub, true) => Op::MulSub,
            (BinaryOp::Sub, false) => Op::SubMul,
            (BinaryOp::Div, true) => Op::MulDiv,
            (BinaryOp::Div, false) => Op::DivMul,
            _ => return None,
        };
        Some(Instr {
            op: fused,
            d: reg(user),
            a: reg(x),
            b: reg(y),
            c: reg(other),
        })
    }

    /// The instructions of `sched`.
    pub(crate) fn program(&self, sched: &Schedule) -> Program {
        let nan = self.const_reg.first().copied().unwrap_or(0);
        let reg = |id| self.reg(sched, id).unwrap_or(nan);
        let fusible = self.fusible_products(sched);
        let mut instrs = Vec::with_capacity(sched.order.len());
        let mut k = 0;
        while k < sched.order.len() {
            let id = sched.order[k];
            k += 1;
            let Some(node) = self.dag.get(id).copied() else {
                continue;
            };
            let d = reg(id);
            if fusible[k - 1] {
                if let Some(ins) = self.fused(sched, node, id, sched.order.get(k).copied()) {
                    instrs.push(ins);
                    k += 1;
                    continue;
                }
            }
            let ins = match node {
                Node::Unary(op, a) => Instr {
                    op: unary_op(op),
                    d,
                    a: reg(a),
                    b: 0,
                    c: 0,
                },
                Node::Binary(op, a, b) => Instr {
                    op: binary_op(op),
                    d,
                    a: reg(a),
                    b: reg(b),
                    c: 0,
                },
                Node::PowI(a, 2) => Instr {
                    op: Op::Sq,
                    d,
                    a: reg(a),
                    b: 0,
                    c: 0,
                },
                Node::PowI(a, n) => Instr {
                    op: Op::PowI,
                    d,
                    a: reg(a),
                    b: 0,
                    c: n as u32,
                },
                Node::Ternary(op, a, b, c) => {
                    let op = match op {
                        TernaryOp::Smin => Op::Smin,
                        TernaryOp::Smax => Op::Smax,
                        TernaryOp::If => Op::If,
                    };
                    Instr {
                        op,
                        d,
                        a: reg(a),
                        b: reg(b),
                        c: reg(c),
                    }
                }
                Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_) => continue,
            };
            instrs.push(ins);
        }
        let roots = sched.roots.iter().map(|&r| reg(r)).collect();
        Program { instrs, roots }
    }
}

/// Runs `instrs` on `regs`. With `CHECKED = false` registers are read and written
/// without bounds checks.
///
/// # Safety
///
/// With `CHECKED = false`, every instruction must satisfy [`Instr::fits`] for `regs.len()`.
#[inline(always)]
pub(crate) unsafe fn run<const CHECKED: bool>(regs: &mut [f64], instrs: &[Instr]) {
    for ins in instrs {
        let get = |regs: &[f64], i: u32| {
            if CHECKED {
                regs[i as usize]
            } else {
                // SAFETY: `i < regs.len()` by the caller's guarantee.
                unsafe { *regs.get_unchecked(i as usize) }
            }
        };
        let x = get(regs, ins.a);
        let y = get(regs, ins.b);
        let val = match ins.op {
            Op::Neg => -x,
            Op::Sin => x.sin(),
            Op::Cos => x.cos(),
            Op::Tan => x.tan(),
            Op::Atan => x.atan(),
            Op::Exp => x.exp(),
            Op::Log => x.ln(),
            Op::Sqrt => x.sqrt(),
            Op::Tanh => x.tanh(),
            Op::Abs => x.abs(),
            Op::Not => UnaryOp::Not.apply(x),
            Op::Add => x + y,
            Op::Sub => x - y,
            Op::Mul => x * y,
            Op::Div => x / y,
            Op::Sq => x * x,
            Op::PowI => ops::powi(x, ins.c as i32),
            Op::Pow => x.powf(y),
            Op::Atan2 => x.atan2(y),
            Op::Min => x.min(y),
            Op::Max => x.max(y),
            Op::Lt => BinaryOp::Lt.apply(x, y),
            Op::Le => BinaryOp::Le.apply(x, y),
            Op::Gt => BinaryOp::Gt.apply(x, y),
            Op::Ge => BinaryOp::Ge.apply(x, y),
            Op::Eq => BinaryOp::Eq.apply(x, y),
            Op::Ne => BinaryOp::Ne.apply(x, y),
            Op::And => BinaryOp::And.apply(x, y),
            Op::Or => BinaryOp::Or.apply(x, y),
            Op::MulAdd => x * y + get(regs, ins.c),
            Op::MulSub => x * y - get(regs, ins.c),
            Op::SubMul => get(regs, ins.c) - x * y,
            Op::MulMul => x * y * get(regs, ins.c),
            Op::MulDiv => x * y / get(regs, ins.c),
            Op::DivMul => get(regs, ins.c) / (x * y),
            Op::Smin => ops::smin(x, y, get(regs, ins.c)),
            Op::Smax => ops::smax(x, y, get(regs, ins.c)),
            Op::If => {
                if x != 0.0 {
                    y
                } else {
                    get(regs, ins.c)
                }
            }
        };
        if CHECKED {
            regs[ins.d as usize] = val;
        } else {
            // SAFETY: `ins.d < regs.len()` by the caller's guarantee.
            unsafe { *regs.get_unchecked_mut(ins.d as usize) = val };
        }
    }
}
