//! The C callbacks handed to IPOPT: each runs the [`Problem`]'s function on
//! the context behind IPOPT's user-data pointer, timed as an evaluation, with
//! a panic caught and stored (re-raised by the caller after `IpoptSolve`);
//! `intermediate` writes the iteration log and enforces the wall-time limit.
//! The only `unsafe` here turns IPOPT's raw arrays into slices.

use std::ffi::{c_int, c_void};
use std::io::Write;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::{Duration, Instant};

use super::super::log::{sci, HEADER};
use super::super::problem::Problem;
use super::ffi;

/// What the intermediate callback saw last.
#[derive(Default, Clone, Copy)]
pub(super) struct IterInfo {
    pub calls: usize,
    pub iter: usize,
    pub inf_pr: f64,
    pub inf_du: f64,
    pub mu: f64,
}

/// The user data of the callbacks.
pub(super) struct Ctx<'a, P: ?Sized> {
    pub prob: &'a mut P,
    pub jac_rows: Vec<c_int>,
    pub jac_cols: Vec<c_int>,
    pub hess_rows: Vec<c_int>,
    pub hess_cols: Vec<c_int>,
    pub eval_time: Duration,
    pub n_f: usize,
    pub n_c: usize,
    pub info: IterInfo,
    pub start: Instant,
    pub max_wall_time: f64,
    pub timed_out: bool,
    pub log: Option<&'a mut dyn Write>,
    pub panic: Option<Box<dyn std::any::Any + Send>>,
}

pub(super) fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `from_raw_parts` that accepts a null pointer for an empty slice.
unsafe fn slice<'s>(p: *const f64, len: usize) -> &'s [f64] {
    if len == 0 || p.is_null() {
        &[]
    } else {
        std::slice::from_raw_parts(p, len)
    }
}

unsafe fn slice_mut<'s>(p: *mut f64, len: usize) -> &'s mut [f64] {
    if len == 0 || p.is_null() {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, len)
    }
}

/// Runs `f` on the context behind `ud`, timed as an evaluation, catching a
/// panic (stored, re-raised after `IpoptSolve`) as a failed evaluation.
fn with_ctx<P: Problem + ?Sized>(
    ud: *mut c_void,
    timed: bool,
    f: impl FnOnce(&mut Ctx<'_, P>) -> bool,
) -> ffi::Bool {
    // SAFETY: `ud` is the `&mut Ctx<P>` handed to `IpoptSolve`, alive for its call.
    let ctx = unsafe { &mut *(ud as *mut Ctx<'_, P>) };
    if ctx.panic.is_some() {
        return 0;
    }
    let t0 = Instant::now();
    let r = catch_unwind(AssertUnwindSafe(|| f(&mut *ctx)));
    if timed {
        ctx.eval_time += t0.elapsed();
    }
    match r {
        Ok(ok) => ok as ffi::Bool,
        Err(e) => {
            ctx.panic = Some(e);
            0
        }
    }
}

pub(super) extern "C" fn eval_f<P: Problem + ?Sized>(
    n: ffi::Index,
    x: *mut f64,
    _new_x: ffi::Bool,
    obj: *mut f64,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    with_ctx::<P>(ud, true, |c| {
        let x = unsafe { slice(x, n as usize) };
        c.n_f += 1;
        match c.prob.objective(x) {
            Ok(v) if v.is_finite() => {
                unsafe { *obj = v };
                true
            }
            _ => false,
        }
    })
}

pub(super) extern "C" fn eval_grad_f<P: Problem + ?Sized>(
    n: ffi::Index,
    x: *mut f64,
    _new_x: ffi::Bool,
    grad: *mut f64,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    with_ctx::<P>(ud, true, |c| {
        let x = unsafe { slice(x, n as usize) };
        let g = unsafe { slice_mut(grad, n as usize) };
        c.prob.gradient(x, g).is_ok() && finite(g)
    })
}

pub(super) extern "C" fn eval_g<P: Problem + ?Sized>(
    n: ffi::Index,
    x: *mut f64,
    _new_x: ffi::Bool,
    m: ffi::Index,
    g: *mut f64,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    with_ctx::<P>(ud, true, |c| {
        let x = unsafe { slice(x, n as usize) };
        let g = unsafe { slice_mut(g, m as usize) };
        c.n_c += 1;
        c.prob.constraints(x, g).is_ok() && finite(g)
    })
}

/// Writes a sparsity pattern into IPOPT's arrays (false if they do not fit).
fn copy_pattern(
    src_rows: &[ffi::Index],
    src_cols: &[ffi::Index],
    nele: usize,
    rows: *mut ffi::Index,
    cols: *mut ffi::Index,
) -> bool {
    if nele != src_rows.len() || nele != src_cols.len() || rows.is_null() || cols.is_null() {
        return false;
    }
    // SAFETY: IPOPT passes arrays of `nele` entries for the pattern.
    unsafe {
        std::ptr::copy_nonoverlapping(src_rows.as_ptr(), rows, nele);
        std::ptr::copy_nonoverlapping(src_cols.as_ptr(), cols, nele);
    }
    true
}

#[allow(clippy::too_many_arguments)]
pub(super) extern "C" fn eval_jac_g<P: Problem + ?Sized>(
    n: ffi::Index,
    x: *mut f64,
    _new_x: ffi::Bool,
    _m: ffi::Index,
    nele: ffi::Index,
    rows: *mut ffi::Index,
    cols: *mut ffi::Index,
    values: *mut f64,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    let structure = values.is_null();
    with_ctx::<P>(ud, !structure, |c| {
        let nele = nele as usize;
        if structure {
            return copy_pattern(&c.jac_rows, &c.jac_cols, nele, rows, cols);
        }
        let x = unsafe { slice(x, n as usize) };
        let v = unsafe { slice_mut(values, nele) };
        c.prob.jacobian_values(x, v).is_ok() && finite(v)
    })
}

#[allow(clippy::too_many_arguments)]
pub(super) extern "C" fn eval_h<P: Problem + ?Sized>(
    n: ffi::Index,
    x: *mut f64,
    _new_x: ffi::Bool,
    obj_factor: f64,
    m: ffi::Index,
    lambda: *mut f64,
    _new_lambda: ffi::Bool,
    nele: ffi::Index,
    rows: *mut ffi::Index,
    cols: *mut ffi::Index,
    values: *mut f64,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    let structure = values.is_null();
    with_ctx::<P>(ud, !structure, |c| {
        let nele = nele as usize;
        if structure {
            return copy_pattern(&c.hess_rows, &c.hess_cols, nele, rows, cols);
        }
        let x = unsafe { slice(x, n as usize) };
        let lam = unsafe { slice(lambda, m as usize) };
        let v = unsafe { slice_mut(values, nele) };
        c.prob.hessian_values(x, obj_factor, lam, v).is_ok() && finite(v)
    })
}

#[allow(clippy::too_many_arguments)]
pub(super) extern "C" fn intermediate<P: Problem + ?Sized>(
    alg_mod: ffi::Index,
    iter: ffi::Index,
    obj: f64,
    inf_pr: f64,
    inf_du: f64,
    mu: f64,
    d_norm: f64,
    reg: f64,
    alpha_du: f64,
    alpha_pr: f64,
    ls: ffi::Index,
    ud: ffi::UserDataPtr,
) -> ffi::Bool {
    with_ctx::<P>(ud, false, |c| {
        c.info = IterInfo {
            calls: c.info.calls + 1,
            iter: iter.max(0) as usize,
            inf_pr,
            inf_du,
            mu,
        };
        if let Some(out) = c.log.as_mut() {
            if c.info.calls % 10 == 1 {
                let _ = writeln!(out, "{HEADER}");
            }
            let rg = if reg > 0.0 {
                format!("{:5.1}", reg.log10())
            } else {
                "    -".to_string()
            };
            let _ = writeln!(
                out,
                "{:4}{} {} {} {} {:5.1} {} {} {} {}  {:3}",
                iter,
                if alg_mod == 1 { 'r' } else { ' ' },
                sci(obj, 7),
                sci(inf_pr, 2),
                sci(inf_du, 2),
                mu.log10(),
                sci(d_norm, 2),
                rg,
                sci(alpha_du, 2),
                sci(alpha_pr, 2),
                ls
            );
        }
        if c.start.elapsed().as_secs_f64() > c.max_wall_time {
            c.timed_out = true;
            return false;
        }
        true
    })
}
