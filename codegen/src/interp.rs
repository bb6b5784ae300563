//! The loop that runs a [`Program`] on a register array.
//!
//! The interpreter dispatches once per [`crate::program::Batch`]: every
//! instruction of a batch has the batch's operation and width, so the batch runs
//! as one tight loop (unrolled twice) over fixed-size chunks of the code, in which
//! the fields of an instruction are read without bounds checks (the chunk length
//! is a constant). Short code packs four 16-bit fields in a `u64`, read with one
//! load and shifts: the loads, not the arithmetic, bound the speed of the loop.
//! Instruction `k` of a batch writes register `Batch::dst + k`. A run may
//! evaluate `L` points at once, each instruction on all of them before the next
//! (register `r` of point `l` at `L * r + l`), which shares the decoding and the
//! dispatch between the points; `L = 1` is the one-point run. The registers are
//! read and written without bounds checks too, once [`Program::max_reg`] has
//! been checked against the array's length: that is the one `unsafe` of the
//! interpreter, and [`run`] also has a checked variant. Each operation computes
//! exactly what [`crate::ops`] defines (fused instructions keep the roundings of
//! the nodes they replace), on every point. Used by [`crate::tape`] only.

use crate::ops::{self, BinaryOp, UnaryOp};
use crate::program::{Code, Op, Program};

/// A word of the code, holding [`Word::FIELDS`] fields: register indices or an exponent.
trait Word: Copy {
    /// Fields per word.
    const FIELDS: usize;
    /// Field `k` of the instruction `ins` as a register index.
    fn reg(ins: &[Self], k: usize) -> usize;
    /// Field `k` of the instruction `ins` as an exponent.
    fn exponent(ins: &[Self], k: usize) -> i32;
}

impl Word for u64 {
    const FIELDS: usize = 4;
    #[inline(always)]
    fn reg(ins: &[u64], k: usize) -> usize {
        (ins[k / 4] >> (16 * (k % 4))) as u16 as usize
    }
    #[inline(always)]
    fn exponent(ins: &[u64], k: usize) -> i32 {
        Self::reg(ins, k) as u16 as i16 as i32
    }
}

impl Word for u32 {
    const FIELDS: usize = 1;
    #[inline(always)]
    fn reg(ins: &[u32], k: usize) -> usize {
        ins[k] as usize
    }
    #[inline(always)]
    fn exponent(ins: &[u32], k: usize) -> i32 {
        ins[k] as i32
    }
}

/// `regs[r]`, unchecked when `CHECKED` is false.
///
/// # Safety
///
/// With `CHECKED = false`, `r` must be below `regs.len()`.
#[inline(always)]
unsafe fn load<const CHECKED: bool>(regs: &[f64], r: usize) -> f64 {
    if CHECKED {
        regs[r]
    } else {
        // SAFETY: the caller guarantees `r < regs.len()`.
        unsafe { *regs.get_unchecked(r) }
    }
}

/// `regs[r] = x`, unchecked when `CHECKED` is false.
///
/// # Safety
///
/// With `CHECKED = false`, `r` must be below `regs.len()`.
#[inline(always)]
unsafe fn store<const CHECKED: bool>(regs: &mut [f64], r: usize, x: f64) {
    if CHECKED {
        regs[r] = x;
    } else {
        // SAFETY: the caller guarantees `r < regs.len()`.
        unsafe { *regs.get_unchecked_mut(r) = x }
    }
}

/// Runs every `N`-field instruction `[a, b, ...]` of `code` on `L` lanes,
/// instruction `k` writing `regs[dst + k] = f(regs[a], regs[b], ...)` (the operands
/// past `N` read as 0), two instructions per iteration. Register `r` of lane `l` is
/// `regs[L * r + l]`.
///
/// # Safety
///
/// With `CHECKED = false`, `L * (r + 1) <= regs.len()` for every field `r` of
/// `code` and every destination `r = dst + k`.
#[inline(always)]
unsafe fn each<W: Word, const N: usize, const L: usize, const CHECKED: bool>(
    regs: &mut [f64],
    code: &[W],
    dst: usize,
    f: impl Fn([f64; 5]) -> f64,
) {
    let one = |regs: &mut [f64], ins: &[W], d: usize| {
        let mut x = [[0.0; 5]; L];
        for k in 0..N {
            let r = L * W::reg(ins, k);
            for (l, x) in x.iter_mut().enumerate() {
                // SAFETY: the caller's guarantee covers every field.
                x[k] = unsafe { load::<CHECKED>(regs, r + l) };
            }
        }
        for (l, &x) in x.iter().enumerate() {
            // SAFETY: as above.
            unsafe { store::<CHECKED>(regs, L * d + l, f(x)) }
        }
    };
    let w = N.div_ceil(W::FIELDS);
    let mut pairs = code.chunks_exact(2 * w);
    let mut d = dst;
    for ins in &mut pairs {
        one(regs, &ins[..w], d);
        one(regs, &ins[w..], d + 1);
        d += 2;
    }
    for ins in pairs.remainder().chunks_exact(w) {
        one(regs, ins, d);
    }
}

/// Runs `prog` on `regs` at `L` points at once (register `r` of point `l` is
/// `regs[L * r + l]`), one batch at a time; each point gets exactly the values of
/// a run of its own. With `CHECKED = false` registers are read and written
/// without bounds checks.
///
/// # Safety
///
/// With `CHECKED = false`, `L * (prog.max_reg + 1)` must be at most `regs.len()`.
pub(crate) unsafe fn run<const L: usize, const CHECKED: bool>(regs: &mut [f64], prog: &Program) {
    // SAFETY: every register field and destination is at most `prog.max_reg` (by construction).
    unsafe {
        match &prog.code {
            Code::Short(code) => run_code::<u64, L, CHECKED>(regs, prog, code),
            Code::Long(code) => run_code::<u32, L, CHECKED>(regs, prog, code),
        }
    }
}

/// [`run`] on the words `code` of `prog`.
///
/// # Safety
///
/// With `CHECKED = false`, `L * (r + 1) <= regs.len()` for every register field `r`
/// of `code` and every destination `r` of the batches of `prog`.
unsafe fn run_code<W: Word, const L: usize, const CHECKED: bool>(
    regs: &mut [f64],
    prog: &Program,
    code: &[W],
) {
    for b in &prog.batches {
        let Some(s) = code.get(b.start as usize..b.end as usize) else {
            continue;
        };
        let r = &mut *regs;
        let d = b.dst as usize;
        // SAFETY (every arm): the caller's guarantee covers every register field of `s`
        // and every destination `d + k` of the batch.
        unsafe {
            match b.op {
                Op::Neg => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| -x),
                Op::Sin => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.sin()),
                Op::Cos => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.cos()),
                Op::Tan => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.tan()),
                Op::Atan => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.atan()),
                Op::Exp => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.exp()),
                Op::Log => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.ln()),
                Op::Sqrt => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.sqrt()),
                Op::Tanh => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.tanh()),
                Op::Abs => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x.abs()),
                Op::Not => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| UnaryOp::Not.apply(x)),
                Op::Sq => each::<W, 1, L, CHECKED>(r, s, d, |[x, ..]| x * x),
                Op::Add => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x + y),
                Op::Sub => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x - y),
                Op::Mul => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x * y),
                Op::Div => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x / y),
                Op::Pow => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x.powf(y)),
                Op::Atan2 => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x.atan2(y)),
                Op::Min => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x.min(y)),
                Op::Max => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| x.max(y)),
                Op::Lt => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Lt.apply(x, y)),
                Op::Le => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Le.apply(x, y)),
                Op::Gt => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Gt.apply(x, y)),
                Op::Ge => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Ge.apply(x, y)),
                Op::Eq => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Eq.apply(x, y)),
                Op::Ne => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Ne.apply(x, y)),
                Op::And => {
                    each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::And.apply(x, y))
                }
                Op::Or => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| BinaryOp::Or.apply(x, y)),
                Op::Smin => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| ops::smin(x, y, z)),
                Op::Smax => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| ops::smax(x, y, z)),
                Op::If => {
                    each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| if x != 0.0 { y } else { z })
                }
                Op::MulAdd => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| x * y + z),
                Op::MulSub => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| x * y - z),
                Op::SubMul => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| z - x * y),
                Op::MulMul => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| x * y * z),
                Op::MulDiv => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| x * y / z),
                Op::DivMul => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| z / (x * y)),
                Op::NegSub => each::<W, 2, L, CHECKED>(r, s, d, |[x, y, ..]| -x - y),
                Op::NegSubMul => each::<W, 3, L, CHECKED>(r, s, d, |[x, y, z, ..]| -x - y * z),
                Op::MulAddMul => each::<W, 4, L, CHECKED>(r, s, d, |[x, y, z, w, _]| x * y + z * w),
                Op::MulSubMul => each::<W, 4, L, CHECKED>(r, s, d, |[x, y, z, w, _]| x * y - z * w),
                Op::Mul3Add => each::<W, 4, L, CHECKED>(r, s, d, |[x, y, z, w, _]| x * y * z + w),
                Op::Mul3Sub => each::<W, 4, L, CHECKED>(r, s, d, |[x, y, z, w, _]| x * y * z - w),
                Op::SubMul3 => each::<W, 4, L, CHECKED>(r, s, d, |[x, y, z, w, _]| w - x * y * z),
                Op::Mul3AddMul => {
                    each::<W, 5, L, CHECKED>(r, s, d, |[x, y, z, u, w]| x * y * z + u * w)
                }
                Op::Mul3SubMul => {
                    each::<W, 5, L, CHECKED>(r, s, d, |[x, y, z, u, w]| x * y * z - u * w)
                }
                Op::MulSubMul3 => {
                    each::<W, 5, L, CHECKED>(r, s, d, |[x, y, z, u, w]| x * y - z * u * w)
                }
                Op::PowI => {
                    for (k, ins) in s.chunks_exact(2usize.div_ceil(W::FIELDS)).enumerate() {
                        let (x, e) = (L * W::reg(ins, 0), W::exponent(ins, 1));
                        for l in 0..L {
                            let y = ops::powi(load::<CHECKED>(r, x + l), e);
                            store::<CHECKED>(r, L * (d + k) + l, y);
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
    use crate::dag::{Dag, ExprId};
    use crate::program::Layout;
    use crate::schedule::Schedule;

    /// `sin x_k + cos x_k`, `x_k^5 * x_k + y`, `x_k * y - 2 * x_k`, `-(sin x_k * y)`
    /// and `-cos x_k - y` for four `x_k` and one `y`, run with the inputs at register
    /// `base`; checks the values.
    fn run_at(base: u32) -> Program {
        let mut dag = Dag::new();
        let vars: Vec<ExprId> = (0..5).map(|i| dag.var(i)).collect();
        let (y, two) = (vars[4], dag.constant(2.0));
        let mut roots = Vec::new();
        for &x in &vars[..4] {
            let (s, c) = (dag.sin(x), dag.cos(x));
            roots.push(dag.add(s, c));
            let p = dag.powi(x, 5);
            let m = dag.mul(p, x);
            roots.push(dag.add(m, y));
            let (xy, x2) = (dag.mul(x, y), dag.mul(x, two));
            roots.push(dag.sub(xy, x2));
            let sy = dag.mul(s, y);
            roots.push(dag.neg(sy));
            let nc = dag.neg(c);
            roots.push(dag.sub(nc, y));
        }
        let sched = Schedule::new(&dag, &roots);
        let mut const_reg = vec![u32::MAX; dag.len()];
        const_reg[two.index()] = 1;
        let layout = Layout {
            dag: &dag,
            const_reg,
            v_base: base,
            p_base: base + 5,
            l_base: base + 5,
            t_base: base + 5,
        };
        let prog = layout.program(&sched);
        let mut regs = vec![0.0; (base + 5 + prog.n_slots) as usize];
        regs[1] = 2.0;
        let v = [0.1, 0.2, 0.3, 0.4, 1.5];
        regs[base as usize..base as usize + 5].copy_from_slice(&v);
        assert!((prog.max_reg as usize) < regs.len());
        // SAFETY: every register is below `regs.len()` (checked just above).
        unsafe { run::<1, false>(&mut regs, &prog) };
        let mut checked = regs.clone();
        // SAFETY: the checked run has no precondition.
        unsafe { run::<1, true>(&mut checked, &prog) };
        for (k, r) in prog.roots.iter().enumerate() {
            let x = v[k / 5];
            let want = match k % 5 {
                0 => x.sin() + x.cos(),
                1 => x * x * x * x * x * x + 1.5,
                2 => x * 1.5 - 2.0 * x,
                3 => -(x.sin() * 1.5),
                _ => -x.cos() - 1.5,
            };
            let sign = if r.neg { -1.0 } else { 1.0 };
            assert_eq!(sign * regs[r.reg as usize], want, "root {k}");
            assert_eq!(sign * checked[r.reg as usize], want, "root {k}, checked");
        }
        assert_eq!(prog.roots.iter().filter(|r| r.neg).count(), 4);
        prog
    }

    #[test]
    fn short_and_long_code_give_the_same_values() {
        let short = run_at(2);
        assert!(matches!(short.code, Code::Short(_)));
        let long = run_at(70_000);
        assert!(matches!(long.code, Code::Long(_)));
        assert_eq!(short.len(), long.len());
        let ops: Vec<Op> = short.batches.iter().map(|b| b.op).collect();
        for op in [Op::MulAdd, Op::MulSubMul, Op::PowI, Op::Sin, Op::NegSub] {
            assert!(ops.contains(&op), "{op:?} in {ops:?}");
        }
    }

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
        let Code::Short(code) = &prog.code else {
            panic!("16-bit code expected");
        };
        assert_eq!(code.len(), 12, "one packed word per instruction");
        let firsts: Vec<u32> = prog.batches.iter().map(|b| b.dst).collect();
        assert_eq!(
            firsts,
            vec![5, 9, 13],
            "each instruction writes its own register, in order"
        );
        assert!((prog.max_reg as usize) < 5 + prog.n_slots as usize);
    }
}
