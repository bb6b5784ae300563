//! The loop that runs a [`Program`] on a register array.
//!
//! The interpreter dispatches once per [`crate::program::Batch`]: every
//! instruction of a batch has the batch's operation and width, so the batch runs
//! as one tight loop over fixed-size chunks of the code, in which the words of an
//! instruction are read without bounds checks (the chunk length is a constant).
//! The registers are read and written without bounds checks too, once
//! [`Program::max_reg`] has been checked against the array's length: that is the
//! one `unsafe` of the interpreter, and [`run`] also has a checked variant. Each
//! operation computes exactly what [`crate::ops`] defines (fused products keep
//! their two roundings). Used by [`crate::tape`] only.

use crate::ops::{self, BinaryOp, UnaryOp};
use crate::program::{Code, Op, Program};

/// A word of the code: a register index or an exponent.
trait Word: Copy {
    /// The word as a register index.
    fn reg(self) -> usize;
    /// The word as an exponent.
    fn exponent(self) -> i32;
}

impl Word for u16 {
    fn reg(self) -> usize {
        self as usize
    }
    fn exponent(self) -> i32 {
        self as i16 as i32
    }
}

impl Word for u32 {
    fn reg(self) -> usize {
        self as usize
    }
    fn exponent(self) -> i32 {
        self as i32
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

/// Runs every `N`-word instruction `[d, a, ...]` of `code`: `regs[d] = f(regs[a], ...)`
/// (the operands past `N - 1` read as 0).
///
/// # Safety
///
/// With `CHECKED = false`, every word of `code` must be below `regs.len()`.
#[inline(always)]
unsafe fn each<W: Word, const N: usize, const CHECKED: bool>(
    regs: &mut [f64],
    code: &[W],
    f: impl Fn([f64; 4]) -> f64,
) {
    for ins in code.chunks_exact(N) {
        let mut x = [0.0; 4];
        for k in 1..N {
            // SAFETY: the caller's guarantee covers every word.
            x[k - 1] = unsafe { load::<CHECKED>(regs, ins[k].reg()) };
        }
        // SAFETY: as above.
        unsafe { store::<CHECKED>(regs, ins[0].reg(), f(x)) }
    }
}

/// Runs `prog` on `regs`, one batch at a time. With `CHECKED = false` registers are
/// read and written without bounds checks.
///
/// # Safety
///
/// With `CHECKED = false`, `prog.max_reg` must be below `regs.len()`.
pub(crate) unsafe fn run<const CHECKED: bool>(regs: &mut [f64], prog: &Program) {
    // SAFETY: every register word is at most `prog.max_reg` (by construction).
    unsafe {
        match &prog.code {
            Code::Short(code) => run_code::<u16, CHECKED>(regs, prog, code),
            Code::Long(code) => run_code::<u32, CHECKED>(regs, prog, code),
        }
    }
}

/// [`run`] on the words `code` of `prog`.
///
/// # Safety
///
/// With `CHECKED = false`, every register word of `code` must be below `regs.len()`.
unsafe fn run_code<W: Word, const CHECKED: bool>(regs: &mut [f64], prog: &Program, code: &[W]) {
    for b in &prog.batches {
        let Some(s) = code.get(b.start as usize..b.end as usize) else {
            continue;
        };
        let r = &mut *regs;
        // SAFETY (every arm): the caller's guarantee covers every register word of `s`.
        unsafe {
            match b.op {
                Op::Neg => each::<W, 2, CHECKED>(r, s, |[x, ..]| -x),
                Op::Sin => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.sin()),
                Op::Cos => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.cos()),
                Op::Tan => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.tan()),
                Op::Atan => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.atan()),
                Op::Exp => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.exp()),
                Op::Log => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.ln()),
                Op::Sqrt => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.sqrt()),
                Op::Tanh => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.tanh()),
                Op::Abs => each::<W, 2, CHECKED>(r, s, |[x, ..]| x.abs()),
                Op::Not => each::<W, 2, CHECKED>(r, s, |[x, ..]| UnaryOp::Not.apply(x)),
                Op::Sq => each::<W, 2, CHECKED>(r, s, |[x, ..]| x * x),
                Op::Add => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x + y),
                Op::Sub => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x - y),
                Op::Mul => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x * y),
                Op::Div => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x / y),
                Op::Pow => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x.powf(y)),
                Op::Atan2 => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x.atan2(y)),
                Op::Min => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x.min(y)),
                Op::Max => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| x.max(y)),
                Op::Lt => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Lt.apply(x, y)),
                Op::Le => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Le.apply(x, y)),
                Op::Gt => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Gt.apply(x, y)),
                Op::Ge => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Ge.apply(x, y)),
                Op::Eq => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Eq.apply(x, y)),
                Op::Ne => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Ne.apply(x, y)),
                Op::And => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::And.apply(x, y)),
                Op::Or => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| BinaryOp::Or.apply(x, y)),
                Op::Smin => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| ops::smin(x, y, z)),
                Op::Smax => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| ops::smax(x, y, z)),
                Op::If => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| if x != 0.0 { y } else { z }),
                Op::MulAdd => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| x * y + z),
                Op::MulSub => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| x * y - z),
                Op::SubMul => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| z - x * y),
                Op::MulMul => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| x * y * z),
                Op::MulDiv => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| x * y / z),
                Op::DivMul => each::<W, 4, CHECKED>(r, s, |[x, y, z, _]| z / (x * y)),
                Op::NegSub => each::<W, 3, CHECKED>(r, s, |[x, y, ..]| -x - y),
                Op::MulAddMul => each::<W, 5, CHECKED>(r, s, |[x, y, z, w]| x * y + z * w),
                Op::MulSubMul => each::<W, 5, CHECKED>(r, s, |[x, y, z, w]| x * y - z * w),
                Op::PowI => {
                    for ins in s.chunks_exact(3) {
                        let x = load::<CHECKED>(r, ins[1].reg());
                        store::<CHECKED>(r, ins[0].reg(), ops::powi(x, ins[2].exponent()));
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
        unsafe { run::<false>(&mut regs, &prog) };
        let mut checked = regs.clone();
        // SAFETY: the checked run has no precondition.
        unsafe { run::<true>(&mut checked, &prog) };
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
        assert_eq!(code.len(), 4 * 2 + 4 * 2 + 4 * 3);
        assert!((prog.max_reg as usize) < 5 + prog.n_slots as usize);
    }
}
