//! The instruction set of the tape: a [`Schedule`] lowered to instructions over
//! one register array `[constants | v | p | lambda | temporaries]`, and the loop
//! that runs them.
//!
//! Every scheduled node becomes one instruction, except that a product used only
//! by one `+ - * /` is fused into it (same two roundings, so the values are those
//! of [`crate::ops`]). The instructions are then ordered by dependency level and,
//! within a level, by operation, and temporaries get slots by liveness in that
//! order; consecutive instructions with the same operation form a [`Batch`] that
//! runs as one tight loop, so the interpreter dispatches once per batch rather
//! than once per instruction (a long program would otherwise defeat the branch
//! predictor). Register indices are checked once ([`Instr::fits`]) so that the
//! loops can run without bounds checks. Used by [`crate::tape`] only; reads the
//! DAG and schedules.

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

/// `regs[d] = op(regs[a], regs[b], regs[c])`; unused operands are register 0 (for
/// `PowI`, `c` holds the exponent's bits).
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
        let below = |r: u32| (r as usize) < n;
        below(self.d) && below(self.a) && below(self.b) && (self.op == Op::PowI || below(self.c))
    }
}

/// Consecutive instructions `start..end` that all have the operation `op`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Batch {
    op: Op,
    start: u32,
    end: u32,
}

/// The instructions of one function, their batches and the registers of its results.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Program {
    /// The instructions, in order.
    pub(crate) instrs: Vec<Instr>,
    /// The runs of equal operations covering `instrs`.
    pub(crate) batches: Vec<Batch>,
    /// The register of each result.
    pub(crate) roots: Vec<u32>,
    /// Number of temporaries the program uses.
    pub(crate) n_slots: u32,
}

impl Program {
    /// Number of instructions.
    pub(crate) fn len(&self) -> usize {
        self.instrs.len()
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

/// An instruction before register allocation: its result node and operand nodes.
#[derive(Clone, Copy, Debug)]
struct Pending {
    op: Op,
    dst: ExprId,
    args: [Option<ExprId>; 3],
    imm: i32,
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
    /// The register of a leaf; `None` for an input out of range or a non-leaf.
    fn leaf_reg(&self, id: ExprId) -> Option<u32> {
        match *self.dag.get(id)? {
            Node::Const(_) => self
                .const_reg
                .get(id.index())
                .copied()
                .filter(|&r| r != u32::MAX),
            Node::Var(i) => (self.v_base + i < self.p_base).then_some(self.v_base + i),
            Node::Param(i) => (self.p_base + i < self.l_base).then_some(self.p_base + i),
            Node::Lambda(i) => (self.l_base + i < self.t_base).then_some(self.l_base + i),
            _ => None,
        }
    }

    /// The scheduled nodes as instructions, in schedule order, with single-use products fused.
    fn pending(&self, sched: &Schedule) -> Vec<Pending> {
        let n = self.dag.len();
        let node = |id: ExprId| self.dag.get(id).copied();
        let mut uses = vec![0u32; n];
        let mut consumer = vec![ExprId(u32::MAX); n];
        for &id in &sched.order {
            for c in node(id)
                .into_iter()
                .flat_map(|nd| nd.children().collect::<Vec<_>>())
            {
                if c.index() < n {
                    uses[c.index()] += 1;
                    consumer[c.index()] = id;
                }
            }
        }
        for r in sched.roots.iter().filter(|r| r.index() < n) {
            uses[r.index()] += 2;
        }
        let mut absorbed = vec![false; n];
        let mut absorber: Vec<Option<ExprId>> = vec![None; n];
        for &id in &sched.order {
            let k = id.index();
            let is_mul = matches!(node(id), Some(Node::Binary(BinaryOp::Mul, ..)));
            let user = consumer.get(k).copied().unwrap_or(ExprId(u32::MAX));
            let fits_user = match node(user) {
                Some(Node::Binary(
                    BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div,
                    a,
                    b,
                )) => (a == id) != (b == id),
                _ => false,
            };
            let free_user = user.index() < n && absorber[user.index()].is_none();
            if is_mul && uses[k] == 1 && fits_user && free_user && absorber[k].is_none() {
                absorbed[k] = true;
                absorber[user.index()] = Some(id);
            }
        }
        let mut out = Vec::with_capacity(sched.order.len());
        for &id in &sched.order {
            let Some(nd) = node(id) else { continue };
            if absorbed[id.index()] {
                continue;
            }
            let p = |op, args: [Option<ExprId>; 3], imm| Pending {
                op,
                dst: id,
                args,
                imm,
            };
            let pend = match (nd, absorber[id.index()]) {
                (Node::Binary(op, a, b), Some(m)) => {
                    let Some(Node::Binary(BinaryOp::Mul, x, y)) = node(m) else {
                        continue;
                    };
                    let left = a == m;
                    let other = if left { b } else { a };
                    let fused = match (op, left) {
                        (BinaryOp::Add, _) => Op::MulAdd,
                        (BinaryOp::Mul, _) => Op::MulMul,
                        (BinaryOp::Sub, true) => Op::MulSub,
                        (BinaryOp::Sub, false) => Op::SubMul,
                        (BinaryOp::Div, true) => Op::MulDiv,
                        _ => Op::DivMul,
                    };
                    p(fused, [Some(x), Some(y), Some(other)], 0)
                }
                (Node::Unary(op, a), _) => p(unary_op(op), [Some(a), None, None], 0),
                (Node::Binary(op, a, b), None) => p(binary_op(op), [Some(a), Some(b), None], 0),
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
                (Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_), _) => continue,
            };
            out.push(pend);
        }
        out
    }

    /// The instructions of `sched`: fused, ordered by level then operation, slots by liveness.
    pub(crate) fn program(&self, sched: &Schedule) -> Program {
        let n = self.dag.len();
        let mut pending = self.pending(sched);
        let mut level = vec![0u32; n];
        for p in &pending {
            let l = p
                .args
                .iter()
                .flatten()
                .filter(|a| a.index() < n)
                .map(|a| level[a.index()])
                .max();
            if p.dst.index() < n {
                level[p.dst.index()] = 1 + l.unwrap_or(0);
            }
        }
        let lev = |p: &Pending| level.get(p.dst.index()).copied().unwrap_or(0);
        pending.sort_by_key(|p| (lev(p), p.op as u8));

        const FOREVER: usize = usize::MAX;
        let mut is_dst = vec![false; n];
        for p in &pending {
            if p.dst.index() < n {
                is_dst[p.dst.index()] = true;
            }
        }
        let mut last_use = vec![0usize; n];
        for (pos, p) in pending.iter().enumerate() {
            for a in p.args.iter().flatten().filter(|a| a.index() < n) {
                last_use[a.index()] = pos;
            }
        }
        for r in sched.roots.iter().filter(|r| r.index() < n) {
            last_use[r.index()] = FOREVER;
        }
        let mut slot = vec![u32::MAX; n];
        let (mut free, mut n_slots, mut expiring) = (Vec::new(), 0u32, Vec::new());
        for (pos, p) in pending.iter().enumerate() {
            expiring.clear();
            for a in p
                .args
                .iter()
                .flatten()
                .filter(|a| a.index() < n && is_dst[a.index()])
            {
                let s = slot[a.index()];
                if last_use[a.index()] == pos && s != u32::MAX && !expiring.contains(&s) {
                    expiring.push(s);
                }
            }
            free.extend(expiring.iter().copied());
            let s = free.pop().unwrap_or_else(|| {
                n_slots += 1;
                n_slots - 1
            });
            if p.dst.index() < n {
                slot[p.dst.index()] = s;
            }
        }
        let nan = self.const_reg.first().copied().unwrap_or(0);
        let reg = |id: ExprId| match slot.get(id.index()).copied().filter(|&s| s != u32::MAX) {
            Some(s) => self.t_base + s,
            None => self.leaf_reg(id).unwrap_or(nan),
        };
        let arg = |a: Option<ExprId>| a.map(reg).unwrap_or(0);
        let instrs: Vec<Instr> = pending
            .iter()
            .map(|p| Instr {
                op: p.op,
                d: reg(p.dst),
                a: arg(p.args[0]),
                b: arg(p.args[1]),
                c: if p.op == Op::PowI {
                    p.imm as u32
                } else {
                    arg(p.args[2])
                },
            })
            .collect();
        let mut batches: Vec<Batch> = Vec::new();
        for (k, ins) in instrs.iter().enumerate() {
            match batches.last_mut() {
                Some(b) if b.op == ins.op => b.end = k as u32 + 1,
                _ => batches.push(Batch {
                    op: ins.op,
                    start: k as u32,
                    end: k as u32 + 1,
                }),
            }
        }
        let roots = sched.roots.iter().map(|&r| reg(r)).collect();
        Program {
            instrs,
            batches,
            roots,
            n_slots,
        }
    }
}

/// Runs `f(regs[a], regs[b], regs[c])` into `regs[d]` for every instruction of `slice`.
///
/// # Safety
///
/// With `CHECKED = false`, `d`, `a`, `b` and `c` of every instruction must be below `regs.len()`.
#[inline(always)]
unsafe fn each<const CHECKED: bool>(
    regs: &mut [f64],
    slice: &[Instr],
    f: impl Fn(f64, f64, f64) -> f64,
) {
    for ins in slice {
        if CHECKED {
            let v = f(
                regs[ins.a as usize],
                regs[ins.b as usize],
                regs[ins.c as usize],
            );
            regs[ins.d as usize] = v;
        } else {
            // SAFETY: the caller guarantees every index is below `regs.len()`.
            unsafe {
                let v = f(
                    *regs.get_unchecked(ins.a as usize),
                    *regs.get_unchecked(ins.b as usize),
                    *regs.get_unchecked(ins.c as usize),
                );
                *regs.get_unchecked_mut(ins.d as usize) = v;
            }
        }
    }
}

/// Runs `prog` on `regs`, one batch at a time. With `CHECKED = false` registers are
/// read and written without bounds checks.
///
/// # Safety
///
/// With `CHECKED = false`, every instruction must satisfy [`Instr::fits`] for `regs.len()`.
pub(crate) unsafe fn run<const CHECKED: bool>(regs: &mut [f64], prog: &Program) {
    for b in &prog.batches {
        let Some(s) = prog.instrs.get(b.start as usize..b.end as usize) else {
            continue;
        };
        let r = &mut *regs;
        // SAFETY (every arm): the caller's guarantee covers every instruction of `s`.
        unsafe {
            match b.op {
                Op::Neg => each::<CHECKED>(r, s, |x, _, _| -x),
                Op::Sin => each::<CHECKED>(r, s, |x, _, _| x.sin()),
                Op::Cos => each::<CHECKED>(r, s, |x, _, _| x.cos()),
                Op::Tan => each::<CHECKED>(r, s, |x, _, _| x.tan()),
                Op::Atan => each::<CHECKED>(r, s, |x, _, _| x.atan()),
                Op::Exp => each::<CHECKED>(r, s, |x, _, _| x.exp()),
                Op::Log => each::<CHECKED>(r, s, |x, _, _| x.ln()),
                Op::Sqrt => each::<CHECKED>(r, s, |x, _, _| x.sqrt()),
                Op::Tanh => each::<CHECKED>(r, s, |x, _, _| x.tanh()),
                Op::Abs => each::<CHECKED>(r, s, |x, _, _| x.abs()),
                Op::Not => each::<CHECKED>(r, s, |x, _, _| UnaryOp::Not.apply(x)),
                Op::Add => each::<CHECKED>(r, s, |x, y, _| x + y),
                Op::Sub => each::<CHECKED>(r, s, |x, y, _| x - y),
                Op::Mul => each::<CHECKED>(r, s, |x, y, _| x * y),
                Op::Div => each::<CHECKED>(r, s, |x, y, _| x / y),
                Op::Sq => each::<CHECKED>(r, s, |x, _, _| x * x),
                Op::Pow => each::<CHECKED>(r, s, |x, y, _| x.powf(y)),
                Op::Atan2 => each::<CHECKED>(r, s, |x, y, _| x.atan2(y)),
                Op::Min => each::<CHECKED>(r, s, |x, y, _| x.min(y)),
                Op::Max => each::<CHECKED>(r, s, |x, y, _| x.max(y)),
                Op::Lt => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Lt.apply(x, y)),
                Op::Le => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Le.apply(x, y)),
                Op::Gt => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Gt.apply(x, y)),
                Op::Ge => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Ge.apply(x, y)),
                Op::Eq => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Eq.apply(x, y)),
                Op::Ne => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Ne.apply(x, y)),
                Op::And => each::<CHECKED>(r, s, |x, y, _| BinaryOp::And.apply(x, y)),
                Op::Or => each::<CHECKED>(r, s, |x, y, _| BinaryOp::Or.apply(x, y)),
                Op::Smin => each::<CHECKED>(r, s, ops::smin),
                Op::Smax => each::<CHECKED>(r, s, ops::smax),
                Op::If => each::<CHECKED>(r, s, |x, y, z| if x != 0.0 { y } else { z }),
                Op::MulAdd => each::<CHECKED>(r, s, |x, y, z| x * y + z),
                Op::MulSub => each::<CHECKED>(r, s, |x, y, z| x * y - z),
                Op::SubMul => each::<CHECKED>(r, s, |x, y, z| z - x * y),
                Op::MulMul => each::<CHECKED>(r, s, |x, y, z| x * y * z),
                Op::MulDiv => each::<CHECKED>(r, s, |x, y, z| x * y / z),
                Op::DivMul => each::<CHECKED>(r, s, |x, y, z| z / (x * y)),
                Op::PowI => {
                    for ins in s {
                        let x = if CHECKED {
                            r[ins.a as usize]
                        } else {
                            *r.get_unchecked(ins.a as usize)
                        };
                        let v = ops::powi(x, ins.c as i32);
                        if CHECKED {
                            r[ins.d as usize] = v;
                        } else {
                            *r.get_unchecked_mut(ins.d as usize) = v;
                        }
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn independent_operations_share_a_batch() {
        let mut dag = Dag::new();
        let vars: Vec<ExprId> = (0..4).map(|i| dag.var(i)).collect();
        let sines: Vec<ExprId> = vars.iter().map(|&x| dag.sin(x)).collect();
        let cosines: Vec<ExprId> = vars.iter().map(|&x| dag.cos(x)).collect();
        let mut roots = Vec::new();
        for (&s, &c) in sines.iter().zip(&cosines) {
            roots.push(dag.add(s, c));
        }
        let sched = Schedule::new(&dag, &roots);
        let layout = Layout {
            dag: &dag,
            const_reg: vec![u32::MAX; dag.len()],
            v_base: 1,
            p_base: 5,
            l_base: 5,
            t_base: 5,
        };
        let prog = layout.program(&sched);
        assert_eq!(prog.len(), 12);
        let ops: Vec<Op> = prog.batches.iter().map(|b| b.op).collect();
        assert_eq!(ops, vec![Op::Sin, Op::Cos, Op::Add]);
        let mut regs = vec![0.0; 5 + prog.n_slots as usize];
        regs[1..5].copy_from_slice(&[0.1, 0.2, 0.3, 0.4]);
        assert!(prog.instrs.iter().all(|i| i.fits(regs.len())));
        // SAFETY: every instruction fits `regs` (checked just above).
        unsafe { run::<false>(&mut regs, &prog) };
        for (k, &r) in prog.roots.iter().enumerate() {
            let x = 0.1 * (k + 1) as f64;
            assert_eq!(regs[r as usize], x.sin() + x.cos());
        }
    }
}
