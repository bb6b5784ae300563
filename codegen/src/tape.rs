//! An interpreter of the scheduled DAG: a model that runs without compiling Rust.
//!
//! Each function of a [`CompiledIr`] (residual, Jacobian, Hessian, outputs, the
//! two combined evaluations and the two parameter derivatives) becomes a program: a flat list of instructions over
//! one register array laid out as `[constants | v | p | lambda | temporaries]`
//! (one temporary per instruction; the instruction set, fused and batched by
//! operation, is in the private `program` module). The array lives in a
//! [`Workspace`], allocated once and reused; [`Tape`] implements
//! `vdm_model::Model` with an internal workspace (or a fresh one when
//! that one is busy in another thread), and the `*_with` methods take the
//! caller's. Numeric semantics are those of [`crate::ops`]. This module reads a
//! compiled model; it builds no expressions.

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use vdm_model::{check_batch, check_len, Arg, EvalError, Model, ModelInfo};

use crate::interp::run;
use crate::ir::{CompiledIr, IrError, ModelIr};
use crate::program::{Layout, Program, Root};

/// The register array of a [`Tape`]; make one with [`Tape::workspace`].
#[derive(Clone, Debug)]
pub struct Workspace {
    owner: u64,
    regs: Vec<f64>,
}

static NEXT_TAPE: AtomicU64 = AtomicU64::new(1);

/// Points evaluated together by [`Model::evaluate_batch`]: each instruction runs
/// on this many points before the next (register `r` of point `l` at `LANES * r + l`).
const LANES: usize = 8;

/// A model interpreted from its scheduled DAG.
#[derive(Debug)]
pub struct Tape {
    id: u64,
    info: ModelInfo,
    jac_pattern: Vec<(u32, u32)>,
    hess_pattern: Vec<(u32, u32)>,
    pjac_pattern: Vec<(u32, u32)>,
    mixed_pattern: Vec<(u32, u32)>,
    consts: Vec<f64>,
    v_base: usize,
    p_base: usize,
    l_base: usize,
    n_regs: usize,
    /// Whether every program fits `n_regs` (always, by construction), allowing unchecked runs.
    fits: bool,
    residual: Program,
    jacobian: Program,
    hessian: Program,
    outputs: Program,
    eval: Program,
    eval_all: Program,
    param_jacobian: Program,
    mixed_hessian: Program,
    workspace: Mutex<Workspace>,
    /// The registers of [`LANES`] points, for batched evaluations (allocated on first use).
    lanes: Mutex<Vec<f64>>,
}

impl Tape {
    /// Builds the interpreter of a compiled model.
    pub fn new(c: &CompiledIr) -> Tape {
        let dag = &c.dag;
        let mut consts = vec![f64::NAN];
        let mut const_reg = vec![u32::MAX; dag.len()];
        for (k, node) in dag.nodes().iter().enumerate() {
            if let Some(x) = node.as_const() {
                const_reg[k] = consts.len() as u32;
                consts.push(x);
            }
        }
        let n_v = c.info.n_v() as u32;
        let n_p = c.info.n_p() as u32;
        let n_rows = c.info.n_rows() as u32;
        let v_base = consts.len() as u32;
        let (p_base, l_base) = (v_base + n_v, v_base + n_v + n_p);
        let t_base = l_base + n_rows;
        let layout = Layout {
            dag,
            const_reg,
            v_base,
            p_base,
            l_base,
            t_base,
        };
        let s = &c.schedules;
        let programs = [
            &s.residual,
            &s.jacobian,
            &s.hessian,
            &s.outputs,
            &s.eval,
            &s.eval_all,
            &s.param_jacobian,
            &s.mixed_hessian,
        ]
        .map(|sched| layout.program(sched));
        let n_slots = programs.iter().map(|p| p.n_slots).max().unwrap_or(0);
        let n_regs = (t_base + n_slots) as usize;
        let id = NEXT_TAPE.fetch_add(1, Ordering::Relaxed);
        let mut regs = vec![0.0; n_regs];
        regs[..consts.len()].copy_from_slice(&consts);
        let fits = programs.iter().all(|p| {
            (p.max_reg as usize) < n_regs && p.roots.iter().all(|r| (r.reg as usize) < n_regs)
        });
        let [residual, jacobian, hessian, outputs, eval, eval_all, param_jacobian, mixed_hessian] =
            programs;
        Tape {
            id,
            info: c.info.clone(),
            jac_pattern: c.jacobian_pattern(),
            hess_pattern: c.hessian_pattern(),
            pjac_pattern: c.param_jacobian_pattern(),
            mixed_pattern: c.mixed_hessian_pattern(),
            residual,
            jacobian,
            hessian,
            outputs,
            eval,
            eval_all,
            param_jacobian,
            mixed_hessian,
            fits,
            consts,
            v_base: v_base as usize,
            p_base: p_base as usize,
            l_base: l_base as usize,
            n_regs,
            workspace: Mutex::new(Workspace { owner: id, regs }),
            lanes: Mutex::new(Vec::new()),
        }
    }

    /// Compiles `ir` and builds its interpreter.
    pub fn from_ir(ir: &ModelIr) -> Result<Tape, IrError> {
        Ok(Tape::new(&ir.compile()?))
    }

    /// A fresh workspace for this tape.
    pub fn workspace(&self) -> Workspace {
        let mut regs = vec![0.0; self.n_regs];
        regs[..self.consts.len()].copy_from_slice(&self.consts);
        Workspace {
            owner: self.id,
            regs,
        }
    }

    /// Number of instructions of the combined evaluation with the Hessian.
    pub fn len(&self) -> usize {
        self.eval_all.len()
    }

    /// Whether the combined evaluation computes nothing.
    pub fn is_empty(&self) -> bool {
        self.eval_all.len() == 0
    }

    fn exec(
        &self,
        ws: &mut Workspace,
        prog: &Program,
        v: &[f64],
        p: &[f64],
        lambda: Option<&[f64]>,
    ) {
        if ws.owner != self.id || ws.regs.len() != self.n_regs {
            *ws = self.workspace();
        }
        let regs = &mut ws.regs;
        regs[self.v_base..self.p_base].copy_from_slice(v);
        regs[self.p_base..self.l_base].copy_from_slice(p);
        if let Some(l) = lambda {
            regs[self.l_base..self.l_base + l.len()].copy_from_slice(l);
        }
        if self.fits && regs.len() == self.n_regs {
            // SAFETY: every program's registers are below `n_regs` (checked in `Tape::new`) and `regs` has that length.
            unsafe { run::<1, false>(regs, prog) }
        } else {
            // SAFETY: the checked run has no precondition.
            unsafe { run::<1, true>(regs, prog) }
        }
    }

    /// Writes the results `roots` (without branching on their signs).
    fn write(ws: &Workspace, roots: &[Root], out: &mut [f64]) {
        for (o, r) in out.iter_mut().zip(roots) {
            let x = ws.regs.get(r.reg as usize).copied().unwrap_or(f64::NAN);
            *o = f64::from_bits(x.to_bits() ^ ((r.neg as u64) << 63));
        }
    }

    fn check_vp(&self, v: &[f64], p: &[f64]) -> Result<(), EvalError> {
        check_len(Arg::V, v, self.info.n_v())?;
        check_len(Arg::P, p, self.info.n_p())
    }

    /// [`Model::residual`] with the caller's workspace.
    pub fn residual_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::Residual, out, self.info.n_rows())?;
        self.exec(ws, &self.residual, v, p, None);
        Self::write(ws, &self.residual.roots, out);
        Ok(())
    }

    /// [`Model::jacobian`] with the caller's workspace.
    pub fn jacobian_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::Jacobian, values, self.jac_pattern.len())?;
        self.exec(ws, &self.jacobian, v, p, None);
        Self::write(ws, &self.jacobian.roots, values);
        Ok(())
    }

    /// [`Model::hessian`] with the caller's workspace.
    pub fn hessian_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::Lambda, lambda, self.info.n_rows())?;
        check_len(Arg::Hessian, values, self.hess_pattern.len())?;
        self.exec(ws, &self.hessian, v, p, Some(lambda));
        Self::write(ws, &self.hessian.roots, values);
        Ok(())
    }

    /// [`Model::param_jacobian`] with the caller's workspace.
    pub fn param_jacobian_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::ParamJacobian, out, self.pjac_pattern.len())?;
        self.exec(ws, &self.param_jacobian, v, p, None);
        Self::write(ws, &self.param_jacobian.roots, out);
        Ok(())
    }

    /// [`Model::mixed_hessian`] with the caller's workspace.
    pub fn mixed_hessian_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::Lambda, lambda, self.info.n_rows())?;
        check_len(Arg::MixedHessian, out, self.mixed_pattern.len())?;
        self.exec(ws, &self.mixed_hessian, v, p, Some(lambda));
        Self::write(ws, &self.mixed_hessian.roots, out);
        Ok(())
    }

    /// [`Model::outputs`] with the caller's workspace.
    pub fn outputs_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        check_len(Arg::Outputs, out, self.info.n_out())?;
        self.exec(ws, &self.outputs, v, p, None);
        Self::write(ws, &self.outputs.roots, out);
        Ok(())
    }

    /// [`Model::evaluate`] with the caller's workspace.
    pub fn evaluate_with(
        &self,
        ws: &mut Workspace,
        v: &[f64],
        p: &[f64],
        residual: &mut [f64],
        jacobian: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        self.check_vp(v, p)?;
        let n_rows = self.info.n_rows();
        check_len(Arg::Residual, residual, n_rows)?;
        check_len(Arg::Jacobian, jacobian, self.jac_pattern.len())?;
        if let Some((lambda, values)) = &hessian {
            check_len(Arg::Lambda, lambda, n_rows)?;
            check_len(Arg::Hessian, values, self.hess_pattern.len())?;
        }
        let n_jac = self.jac_pattern.len();
        match hessian {
            None => {
                self.exec(ws, &self.eval, v, p, None);
                let (r, j) = self.eval.roots.split_at(n_rows.min(self.eval.roots.len()));
                Self::write(ws, r, residual);
                Self::write(ws, j, jacobian);
            }
            Some((lambda, values)) => {
                self.exec(ws, &self.eval_all, v, p, Some(lambda));
                let roots = &self.eval_all.roots;
                let (r, rest) = roots.split_at(n_rows.min(roots.len()));
                let (j, h) = rest.split_at(n_jac.min(rest.len()));
                Self::write(ws, r, residual);
                Self::write(ws, j, jacobian);
                Self::write(ws, h, values);
            }
        }
        Ok(())
    }

    /// The registers of [`LANES`] points, the constants set.
    fn lane_registers(&self) -> Vec<f64> {
        let mut regs = vec![0.0; LANES * self.n_regs];
        for (lane, &c) in regs.chunks_exact_mut(LANES).zip(&self.consts) {
            lane.fill(c);
        }
        regs
    }

    /// [`Model::evaluate_batch`] on the lane registers `regs`: the points run
    /// [`LANES`] at a time (the lanes past the last point repeat it), each getting
    /// exactly the values of its own [`Model::evaluate`].
    fn evaluate_lanes(
        &self,
        regs: &mut Vec<f64>,
        vs: &[f64],
        p: &[f64],
        residuals: &mut [f64],
        jacobians: &mut [f64],
        mut hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        let n = check_batch(self, vs, p, residuals, jacobians, &hessian)?;
        if regs.len() != LANES * self.n_regs {
            *regs = self.lane_registers();
        }
        let (n_v, n_rows) = (self.info.n_v(), self.info.n_rows());
        let (n_jac, n_hess) = (self.jac_pattern.len(), self.hess_pattern.len());
        let prog = if hessian.is_some() {
            &self.eval_all
        } else {
            &self.eval
        };
        for (i, &x) in p.iter().enumerate() {
            regs[LANES * (self.p_base + i)..][..LANES].fill(x);
        }
        for first in (0..n).step_by(LANES) {
            let m = LANES.min(n - first);
            for lane in 0..LANES {
                let k = first + lane.min(m - 1);
                for (i, &x) in vs[k * n_v..(k + 1) * n_v].iter().enumerate() {
                    regs[LANES * (self.v_base + i) + lane] = x;
                }
                if let Some((lambdas, _)) = &hessian {
                    for (i, &x) in lambdas[k * n_rows..(k + 1) * n_rows].iter().enumerate() {
                        regs[LANES * (self.l_base + i) + lane] = x;
                    }
                }
            }
            if self.fits && regs.len() == LANES * self.n_regs {
                // SAFETY: every program's registers are below `n_regs` (checked in
                // `Tape::new`) and `regs` has `LANES * n_regs` entries.
                unsafe { run::<LANES, false>(regs, prog) }
            } else {
                // SAFETY: the checked run has no precondition.
                unsafe { run::<LANES, true>(regs, prog) }
            }
            for lane in 0..m {
                let k = first + lane;
                let mut out = prog.roots.iter().map(|r| {
                    let x = regs.get(LANES * r.reg as usize + lane).copied();
                    let x = x.unwrap_or(f64::NAN);
                    if r.neg {
                        -x
                    } else {
                        x
                    }
                });
                let mut put =
                    |dst: &mut [f64]| dst.iter_mut().zip(&mut out).for_each(|(o, x)| *o = x);
                put(&mut residuals[k * n_rows..(k + 1) * n_rows]);
                put(&mut jacobians[k * n_jac..(k + 1) * n_jac]);
                if let Some((_, values)) = &mut hessian {
                    put(&mut values[k * n_hess..(k + 1) * n_hess]);
                }
            }
        }
        Ok(())
    }

    fn with_ws<R>(&self, f: impl FnOnce(&mut Workspace) -> R) -> R {
        match self.workspace.try_lock() {
            Ok(mut ws) => f(&mut ws),
            Err(_) => f(&mut self.workspace()),
        }
    }
}

impl Model for Tape {
    fn info(&self) -> &ModelInfo {
        &self.info
    }
    fn residual(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.with_ws(|ws| self.residual_with(ws, v, p, out))
    }
    fn jacobian_pattern(&self) -> &[(u32, u32)] {
        &self.jac_pattern
    }
    fn jacobian(&self, v: &[f64], p: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.with_ws(|ws| self.jacobian_with(ws, v, p, values))
    }
    fn hessian_pattern(&self) -> &[(u32, u32)] {
        &self.hess_pattern
    }
    fn hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        self.with_ws(|ws| self.hessian_with(ws, v, p, lambda, values))
    }
    fn param_jacobian_pattern(&self) -> &[(u32, u32)] {
        &self.pjac_pattern
    }
    fn param_jacobian(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.with_ws(|ws| self.param_jacobian_with(ws, v, p, out))
    }
    fn mixed_hessian_pattern(&self) -> &[(u32, u32)] {
        &self.mixed_pattern
    }
    fn mixed_hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        out: &mut [f64],
    ) -> Result<(), EvalError> {
        self.with_ws(|ws| self.mixed_hessian_with(ws, v, p, lambda, out))
    }
    fn outputs(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError> {
        self.with_ws(|ws| self.outputs_with(ws, v, p, out))
    }
    fn evaluate(
        &self,
        v: &[f64],
        p: &[f64],
        residual: &mut [f64],
        jacobian: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        self.with_ws(|ws| self.evaluate_with(ws, v, p, residual, jacobian, hessian))
    }
    fn evaluate_batch(
        &self,
        vs: &[f64],
        p: &[f64],
        residuals: &mut [f64],
        jacobians: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        let batch =
            |regs: &mut Vec<f64>| self.evaluate_lanes(regs, vs, p, residuals, jacobians, hessian);
        match self.lanes.try_lock() {
            Ok(mut regs) => batch(&mut regs),
            Err(_) => batch(&mut Vec::new()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ir::RowIr;
    use vdm_model::{VarInfo, VarKind};

    #[test]
    fn products_fuse_with_their_single_consumer() {
        let mut ir = ModelIr::new("fuse");
        for n in ["x", "y", "z"] {
            ir.vars.push(VarInfo::new(n, VarKind::Control));
        }
        let (x, y, z) = (ir.dag.var(0), ir.dag.var(1), ir.dag.var(2));
        let xy = ir.dag.mul(x, y);
        let f = ir.dag.sub(z, xy);
        let s = ir.dag.sin(xy);
        let g = ir.dag.add(s, xy);
        ir.objectives.push(RowIr::new("f", f));
        ir.objectives.push(RowIr::new("g", g));
        let tape = Tape::from_ir(&ir).unwrap();
        let mut only_f = ir.clone();
        only_f.objectives.pop();
        let t_f = Tape::from_ir(&only_f).unwrap();
        assert_eq!(t_f.residual.len(), 1, "z - x*y is one fused instruction");
        assert_eq!(tape.residual.len(), 4, "x*y has three users: no fusion");
        let mut r = [0.0; 2];
        tape.residual(&[2.0, 3.0, 10.0], &[], &mut r).unwrap();
        assert_eq!(r, [4.0, 6f64.sin() + 6.0]);
    }
}
