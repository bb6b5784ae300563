//! The instruction set of the tape: a [`Schedule`] lowered to instructions over
//! one register array `[constants | v | p | lambda | temporaries]`.
//!
//! Every scheduled node becomes one instruction, except for fusion into the single
//! user: a product used only by one `+ - * /` is fused into it, a sum or
//! difference can take two such products (`a * b ± c * e`), and a negation used
//! only as the left operand of a difference is fused into it (`-a - b`). All keep
//! the roundings of the unfused nodes, so the values are those of [`crate::ops`].
//! A negation used only as results is not computed: the results read its operand
//! negated. The instructions are then ordered so that one operation runs for long
//! stretches ([`by_runs`]) and temporaries get slots by liveness in that order;
//! consecutive instructions with the same operation form a [`Batch`] that runs as
//! one tight loop, so the interpreter ([`crate::interp`]) dispatches once per batch
//! rather than once per instruction (a long program would otherwise defeat the
//! branch predictor). The code is a flat array of 16-bit words (32-bit for
//! programs with more registers), [`Op::width`] words per instruction, so that a
//! long program stays in the L1 cache. Used by [`crate::tape`] only; reads the DAG
//! and schedules.

use crate::dag::{Dag, ExprId, Node};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};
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
    /// `-a - b`, a negation used only by the difference.
    NegSub,
    /// `a * b + c * e`, two products used only by the sum.
    MulAddMul,
    /// `a * b - c * e`.
    MulSubMul,
}

impl Op {
    /// Words per instruction: the destination register, then the operand
    /// registers (for `PowI`, the operand and the exponent).
    pub(crate) fn width(self) -> usize {
        match self {
            Op::Neg
            | Op::Sin
            | Op::Cos
            | Op::Tan
            | Op::Atan
            | Op::Exp
            | Op::Log
            | Op::Sqrt
            | Op::Tanh
            | Op::Abs
            | Op::Not
            | Op::Sq => 2,
            Op::Add
            | Op::Sub
            | Op::Mul
            | Op::Div
            | Op::Pow
            | Op::Atan2
            | Op::Min
            | Op::Max
            | Op::Lt
            | Op::Le
            | Op::Gt
            | Op::Ge
            | Op::Eq
            | Op::Ne
            | Op::And
            | Op::Or
            | Op::NegSub
            | Op::PowI => 3,
            Op::Smin
            | Op::Smax
            | Op::If
            | Op::MulAdd
            | Op::MulSub
            | Op::SubMul
            | Op::MulMul
            | Op::MulDiv
            | Op::DivMul => 4,
            Op::MulAddMul | Op::MulSubMul => 5,
        }
    }
}

/// The words of a program: 16-bit when every register and exponent fits, else 32-bit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Code {
    /// Registers below 2^16 and exponents in `i16`.
    Short(Vec<u16>),
    /// Any registers and exponents (an exponent is stored as the bits of its `i32`).
    Long(Vec<u32>),
}

/// Consecutive instructions that all have the operation `op`: the words `start..end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Batch {
    /// The operation of every instruction of the batch.
    pub(crate) op: Op,
    /// First word.
    pub(crate) start: u32,
    /// One past the last word.
    pub(crate) end: u32,
}

/// Where a result of a program is: a register, read negated if `neg`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Root {
    /// The register.
    pub(crate) reg: u32,
    /// Whether the result is minus the register.
    pub(crate) neg: bool,
}

/// The instructions of one function, their batches and the registers of its results.
///
/// An instruction is [`Op::width`] consecutive words of the code (its operation
/// is its batch's), so a batch runs as one loop over equal-width chunks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Program {
    /// The instructions' words, in order.
    pub(crate) code: Code,
    /// The runs of equal operations covering `code`.
    pub(crate) batches: Vec<Batch>,
    /// Where each result is.
    pub(crate) roots: Vec<Root>,
    /// Number of temporaries the program uses.
    pub(crate) n_slots: u32,
    /// The largest register an instruction reads or writes.
    pub(crate) max_reg: u32,
    /// Number of instructions.
    n_instrs: usize,
}

impl Program {
    /// Number of instructions.
    pub(crate) fn len(&self) -> usize {
        self.n_instrs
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
    args: [Option<ExprId>; 4],
    imm: i32,
}

/// Number of operations ([`Op`] as `usize` is below it).
const N_OPS: usize = Op::MulSubMul as usize + 1;

/// Orders `pending` (in a topological order, nodes below `n`) so that one
/// operation runs for long stretches: repeatedly takes the operation with the
/// most ready instructions and appends its ready instructions, then those that
/// became ready meanwhile, until it has none (instructions of one batch run in
/// order, so they may depend on each other).
fn by_runs(pending: Vec<Pending>, n: usize) -> Vec<Pending> {
    let mut producer = vec![usize::MAX; n];
    for (i, p) in pending.iter().enumerate() {
        if let Some(slot) = producer.get_mut(p.dst.index()) {
            *slot = i;
        }
    }
    let mut waiting = vec![0u32; pending.len()];
    let mut users: Vec<Vec<usize>> = vec![Vec::new(); pending.len()];
    for (i, p) in pending.iter().enumerate() {
        for a in p.args.iter().flatten() {
            let j = producer.get(a.index()).copied().unwrap_or(usize::MAX);
            if j < i {
                waiting[i] += 1;
                users[j].push(i);
            }
        }
    }
    let mut ready: Vec<Vec<usize>> = vec![Vec::new(); N_OPS];
    for (i, p) in pending.iter().enumerate() {
        if waiting[i] == 0 {
            ready[p.op as usize].push(i);
        }
    }
    let mut order = Vec::with_capacity(pending.len());
    while let Some(k) = (0..N_OPS)
        .filter(|&k| !ready[k].is_empty())
        .max_by_key(|&k| (ready[k].len(), std::cmp::Reverse(k)))
    {
        while !ready[k].is_empty() {
            for i in std::mem::take(&mut ready[k]) {
                order.push(i);
                for &u in &users[i] {
                    waiting[u] -= 1;
                    if waiting[u] == 0 {
                        ready[pending[u].op as usize].push(u);
                    }
                }
            }
        }
    }
    order.into_iter().map(|i| pending[i]).collect()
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

    /// Which nodes are fused into their single user: for every node, the up to two
    /// operands it absorbs, and whether it is absorbed itself. A product (not itself
    /// absorbing) is absorbed by a `+ - * /` it is one operand of, and a sum or
    /// difference may absorb two; a negation is absorbed by a difference it is the
    /// left operand of. A negation used only as results is not computed at all:
    /// its results are its operand's register, negated when written out.
    fn fusion(&self, sched: &Schedule) -> Fusion {
        let n = self.dag.len();
        let node = |id: ExprId| self.dag.get(id).copied();
        let mut uses = vec![0u32; n];
        let mut consumer = vec![ExprId(u32::MAX); n];
        for nd in sched
            .order
            .iter()
            .filter_map(|&id| node(id).map(|nd| (id, nd)))
        {
            for c in nd.1.children().filter(|c| c.index() < n) {
                uses[c.index()] += 1;
                consumer[c.index()] = nd.0;
            }
        }
        let mut f = Fusion {
            absorbed: vec![false; n],
            absorber: vec![[None; 2]; n],
            roots: Vec::with_capacity(sched.roots.len()),
        };
        for &r in &sched.roots {
            f.roots.push(match node(r) {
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
            let Some(Node::Binary(op, a, b)) = node(user) else {
                continue;
            };
            let fits = match node(id) {
                Some(Node::Binary(BinaryOp::Mul, ..)) => {
                    matches!(
                        op,
                        BinaryOp::Add | BinaryOp::Sub | BinaryOp::Mul | BinaryOp::Div
                    ) && (a == id) != (b == id)
                }
                Some(Node::Unary(UnaryOp::Neg, _)) => op == BinaryOp::Sub && a == id && b != id,
                _ => false,
            };
            if !(fits && uses[k] == 1 && f.absorber[k] == [None; 2]) {
                continue;
            }
            let pair = matches!(op, BinaryOp::Add | BinaryOp::Sub) && self.is_mul(id);
            let slot = match f.absorber[user.index()] {
                [None, _] => 0,
                [Some(m), None] if pair && self.is_mul(m) => 1,
                _ => continue,
            };
            f.absorbed[k] = true;
            f.absorber[user.index()][slot] = Some(id);
        }
        f
    }

    fn is_mul(&self, id: ExprId) -> bool {
        matches!(self.dag.get(id), Some(Node::Binary(BinaryOp::Mul, ..)))
    }

    /// The instruction computing `id` (= `nd`), given what it absorbs (see [`Layout::fusion`]).
    fn instruction(&self, id: ExprId, nd: Node, absorbs: [Option<ExprId>; 2]) -> Option<Pending> {
        let node = |id: ExprId| self.dag.get(id).copied();
        let p = |op, args: [Option<ExprId>; 4], imm| Pending {
            op,
            dst: id,
            args,
            imm,
        };
        let product = |m: ExprId| match node(m) {
            Some(Node::Binary(BinaryOp::Mul, x, y)) => Some((x, y)),
            _ => None,
        };
        Some(match (nd, absorbs) {
            (Node::Binary(op, a, b), [Some(_), Some(_)]) => {
                let ((x, y), (z, w)) = (product(a)?, product(b)?);
                let fused = match op {
                    BinaryOp::Add => Op::MulAddMul,
                    _ => Op::MulSubMul,
                };
                p(fused, [Some(x), Some(y), Some(z), Some(w)], 0)
            }
            (Node::Binary(BinaryOp::Sub, a, b), [Some(m), None]) if !self.is_mul(m) => {
                let Some(Node::Unary(UnaryOp::Neg, x)) = node(a) else {
                    return None;
                };
                p(Op::NegSub, [Some(x), Some(b), None, None], 0)
            }
            (Node::Binary(op, a, b), [Some(m), None]) => {
                let (x, y) = product(m)?;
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
                p(fused, [Some(x), Some(y), Some(other), None], 0)
            }
            (Node::Unary(op, a), _) => p(unary_op(op), [Some(a), None, None, None], 0),
            (Node::Binary(op, a, b), _) => p(binary_op(op), [Some(a), Some(b), None, None], 0),
            (Node::PowI(a, 2), _) => p(Op::Sq, [Some(a), None, None, None], 0),
            (Node::PowI(a, e), _) => p(Op::PowI, [Some(a), None, None, None], e),
            (Node::Ternary(op, a, b, c), _) => {
                let op = match op {
                    TernaryOp::Smin => Op::Smin,
                    TernaryOp::Smax => Op::Smax,
                    TernaryOp::If => Op::If,
                };
                p(op, [Some(a), Some(b), Some(c), None], 0)
            }
            (Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_), _) => return None,
        })
    }

    /// The scheduled nodes as instructions, in schedule order, fused; and the results.
    fn pending(&self, sched: &Schedule) -> (Vec<Pending>, Vec<(ExprId, bool)>) {
        let f = self.fusion(sched);
        let mut out = Vec::with_capacity(sched.order.len());
        for &id in &sched.order {
            let (Some(nd), Some(false)) = (self.dag.get(id).copied(), f.absorbed.get(id.index()))
            else {
                continue;
            };
            out.extend(self.instruction(id, nd, f.absorber[id.index()]));
        }
        (out, f.roots)
    }

    /// The instructions of `sched`: fused, ordered in long runs of one operation ([`by_runs`]), slots by liveness.
    pub(crate) fn program(&self, sched: &Schedule) -> Program {
        let n = self.dag.len();
        let (pending, results) = self.pending(sched);
        let pending = by_runs(pending, n);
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
        for (r, _) in results.iter().filter(|r| r.0.index() < n) {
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
        let (mut words, mut batches, mut max_reg) = (Vec::new(), Vec::<Batch>::new(), 0u32);
        for p in &pending {
            let start = words.len() as u32;
            let d = reg(p.dst);
            words.push(d);
            max_reg = max_reg.max(d);
            for (k, a) in p.args.iter().take(p.op.width() - 1).enumerate() {
                if p.op == Op::PowI && k == 1 {
                    words.push(p.imm as u32);
                } else {
                    let r = arg(*a);
                    max_reg = max_reg.max(r);
                    words.push(r);
                }
            }
            match batches.last_mut() {
                Some(b) if b.op == p.op => b.end = words.len() as u32,
                _ => batches.push(Batch {
                    op: p.op,
                    start,
                    end: words.len() as u32,
                }),
            }
        }
        let short = max_reg <= u16::MAX as u32
            && pending
                .iter()
                .all(|p| p.op != Op::PowI || i16::try_from(p.imm).is_ok());
        let code = if short {
            Code::Short(words.iter().map(|&w| w as u16).collect())
        } else {
            Code::Long(words)
        };
        let roots = results
            .iter()
            .map(|&(r, neg)| Root { reg: reg(r), neg })
            .collect();
        Program {
            code,
            batches,
            roots,
            n_slots,
            max_reg,
            n_instrs: pending.len(),
        }
    }
}
