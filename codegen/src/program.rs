//! The instruction set of the tape: a [`Schedule`] lowered to instructions over
//! one register array `[constants | v | p | lambda | temporaries]`.
//!
//! Every scheduled node becomes one instruction, except for the nodes fused into
//! their single user ([`crate::fuse`]: `a * b + c`, `a * b * c - e * g`, `-a - b`,
//! ...), which keep the roundings of the unfused nodes, so the values are those
//! of [`crate::ops`]. A negation used only as results is not computed: the
//! results read its operand negated. The instructions are then ordered in long
//! runs of one operation ([`crate::order`]); consecutive instructions with the
//! same operation form a [`Batch`] that runs as one tight loop, so the
//! interpreter ([`crate::interp`]) dispatches once per batch rather than once per
//! instruction (a long program would otherwise defeat the branch predictor).
//! Instruction `i` of the order writes temporary `i` (no reuse): the destination
//! is implicit, the instruction holds only its operands. The loads, stores and
//! field extractions per instruction, not its arithmetic, bound the speed of the
//! interpreter, and a few thousand temporaries fit the L1 cache. The code is a
//! flat array of 16-bit fields packed four to a `u64` (32-bit fields, one per
//! word, for programs with more registers), [`Op::width`] fields per
//! instruction. Used by [`crate::tape`] only; reads the DAG and schedules.

use crate::dag::{Dag, ExprId, Node};
use crate::order::by_runs;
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
    /// `-a - b * c`, a negation and a product used only by the difference.
    NegSubMul,
    /// `a * b * c + e`, a triple product used only by the sum.
    Mul3Add,
    /// `a * b * c - e`.
    Mul3Sub,
    /// `e - a * b * c`.
    SubMul3,
    /// `a * b * c + e * g`.
    Mul3AddMul,
    /// `a * b * c - e * g`.
    Mul3SubMul,
    /// `a * b - c * e * g`.
    MulSubMul3,
}

impl Op {
    /// The field of an instruction that is not a register: the exponent of
    /// `PowI`, the signs of a sum of products.
    pub(crate) fn imm_field(self) -> Option<usize> {
        match self {
            Op::PowI => Some(1),
            _ => None,
        }
    }

    /// Fields per instruction: the operand registers (for `PowI`, the operand and
    /// the exponent); the destination is implicit (see [`Batch::dst`]).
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
            | Op::Sq => 1,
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
            | Op::PowI => 2,
            Op::Smin
            | Op::Smax
            | Op::If
            | Op::MulAdd
            | Op::MulSub
            | Op::SubMul
            | Op::MulMul
            | Op::MulDiv
            | Op::DivMul
            | Op::NegSubMul => 3,
            Op::MulAddMul | Op::MulSubMul | Op::Mul3Add | Op::Mul3Sub | Op::SubMul3 => 4,
            Op::Mul3AddMul | Op::Mul3SubMul | Op::MulSubMul3 => 5,
        }
    }
}

/// The fields of a program: 16-bit when every register and exponent fits, else 32-bit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum Code {
    /// Registers below 2^16 and exponents in `i16`: four 16-bit fields per `u64`
    /// (field `k` in bits `16 k..16 k + 16`), an instruction starting a new word.
    Short(Vec<u64>),
    /// Any registers and exponents (an exponent is stored as the bits of its `i32`).
    Long(Vec<u32>),
}

/// Consecutive instructions that all have the operation `op`: the words `start..end`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Batch {
    /// The operation of every instruction of the batch.
    pub(crate) op: Op,
    /// The register the first instruction writes; instruction `k` writes `dst + k`.
    pub(crate) dst: u32,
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
/// An instruction is [`Op::width`] consecutive fields of the code (its operation
/// is its batch's), so a batch runs as one loop over equal-width chunks.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Program {
    /// The instructions' words, in order.
    pub(crate) code: Code,
    /// The runs of equal operations covering `code`.
    pub(crate) batches: Vec<Batch>,
    /// Where each result is.
    pub(crate) roots: Vec<Root>,
    /// Number of temporaries the program uses (one per instruction).
    pub(crate) n_slots: u32,
    /// The largest register an instruction reads or writes (every register field
    /// and every destination `Batch::dst + k` is at most this).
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

/// Number of operations ([`Op`] as `usize` is below it).
pub(crate) const N_OPS: usize = Op::MulSubMul3 as usize + 1;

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

    /// The instructions of `sched`: fused, ordered in long runs of one operation
    /// ([`by_runs`]), instruction `i` writing temporary `i`.
    pub(crate) fn program(&self, sched: &Schedule) -> Program {
        let n = self.dag.len();
        let (pending, results) = self.pending(sched);
        let pending = by_runs(pending, n);
        let mut slot = vec![u32::MAX; n];
        for (pos, p) in pending.iter().enumerate() {
            if let Some(s) = slot.get_mut(p.dst.index()) {
                *s = pos as u32;
            }
        }
        let n_slots = pending.len() as u32;
        let nan = self.const_reg.first().copied().unwrap_or(0);
        let reg = |id: ExprId| match slot.get(id.index()).copied().filter(|&s| s != u32::MAX) {
            Some(s) => self.t_base + s,
            None => self.leaf_reg(id).unwrap_or(nan),
        };
        let arg = |a: Option<ExprId>| a.map(reg).unwrap_or(0);
        let (mut words, mut batches, mut max_reg) = (Vec::new(), Vec::<Batch>::new(), 0u32);
        for (pos, p) in pending.iter().enumerate() {
            let start = words.len() as u32;
            let d = self.t_base + pos as u32;
            max_reg = max_reg.max(d);
            for (k, a) in p.args.iter().take(p.op.width()).enumerate() {
                if p.op.imm_field() == Some(k) {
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
                    dst: d,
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
            let mut packed = Vec::with_capacity(words.len() / 2);
            for b in &mut batches {
                let start = packed.len() as u32;
                let w = b.op.width();
                for ins in words[b.start as usize..b.end as usize].chunks_exact(w) {
                    for q in ins.chunks(4) {
                        let mut x = 0u64;
                        for (k, &y) in q.iter().enumerate() {
                            x |= ((y as u16) as u64) << (16 * k);
                        }
                        packed.push(x);
                    }
                }
                b.start = start;
                b.end = packed.len() as u32;
            }
            Code::Short(packed)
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
