//! The internal form of a problem, the one the interior-point iteration works
//! on: variables `y = (x, s)` with a slack `s_i` for every inequality row,
//! equality constraints `c(y) = 0`, and bounds `y_L <= y <= y_U`.
//!
//! [`Nlp`] is that interface. [`Formulation`] implements it for a user
//! [`Problem`]: it validates the input, applies user and gradient-based
//! scaling, adds the slacks, relaxes the bounds slightly (IPOPT's
//! `bound_relax_factor`), treats NaN and infinity in any returned value as an
//! evaluation error, and times the evaluations. The restoration phase wraps
//! another [`Nlp`] (see `restoration.rs`).
//!
//! A variable whose bounds are equal is *fixed*: it is not an unknown of the
//! internal problem but a constant of it (IPOPT's default
//! `fixed_variable_treatment = make_parameter`). Relaxing its bounds to a
//! tiny box instead would leave a bound multiplier of any size on it, and
//! that both ruins the KKT system's conditioning and inflates the
//! multiplier average that scales the optimality error, so that a point far
//! from optimal could pass the convergence test. The internal vector is
//! `y = (free x, slacks)`; [`Formulation::fixed_bound_multipliers`] gives the
//! fixed variables' multipliers afterwards, from the Lagrangian's gradient.

use std::time::{Duration, Instant};

use super::problem::Problem;
use super::scaling::{gradient_scaling, Scaling};
use super::settings::Settings;
use super::status::NlpError;

/// The internal problem: `min f(y)` s.t. `c(y) = 0`, `lower <= y <= upper`.
/// Evaluations return `None`/`false` on failure (including non-finite values).
pub(crate) trait Nlp {
    /// Number of variables.
    fn n(&self) -> usize;
    /// Number of equality constraints.
    fn m(&self) -> usize;
    /// Lower bounds (may be -infinity).
    fn lower(&self) -> &[f64];
    /// Upper bounds (may be +infinity).
    fn upper(&self) -> &[f64];
    /// Jacobian pattern (rows, cols).
    fn jac_pattern(&self) -> (&[usize], &[usize]);
    /// Lower-triangular Hessian pattern (rows, cols).
    fn hess_pattern(&self) -> (&[usize], &[usize]);
    /// Objective.
    fn f(&mut self, y: &[f64]) -> Option<f64>;
    /// Objective gradient.
    fn grad(&mut self, y: &[f64], out: &mut [f64]) -> bool;
    /// Constraint residuals.
    fn c(&mut self, y: &[f64], out: &mut [f64]) -> bool;
    /// Jacobian values.
    fn jac(&mut self, y: &[f64], out: &mut [f64]) -> bool;
    /// Hessian of `sigma f + lambda^T c`, lower triangle values.
    fn hess(&mut self, y: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) -> bool;
    /// Unscaled (constraint violation, dual infeasibility, complementarity)
    /// from the scaled residuals `c`, dual residual `rd` and complementarity norm.
    fn unscaled_errors(&self, c: &[f64], rd: &[f64], compl: f64) -> (f64, f64, f64) {
        (inf(c), inf(rd), compl)
    }
    /// The objective in user units.
    fn unscaled_objective(&self, f: f64) -> f64 {
        f
    }
    /// Tells the problem the barrier parameter changed; returns true if the
    /// objective depends on it (it must then be re-evaluated).
    fn set_barrier_parameter(&mut self, _mu: f64) -> bool {
        false
    }
    /// The stage of every variable for the KKT matrix's ordering (see
    /// [`Problem::variable_stages`]; `None`: AMD).
    fn stages(&self) -> Option<&[Option<u32>]> {
        None
    }
    /// The internal index of the problem's horizon variable (see
    /// [`Problem::horizon_variable`]).
    fn horizon(&self) -> Option<usize> {
        None
    }
    /// The internal indices of the problem's positive variables (see
    /// [`Problem::positive_variables`]).
    fn positives(&self) -> Vec<usize> {
        Vec::new()
    }
}

fn inf(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// A user [`Problem`] in internal form (scaled, with slacks).
pub(crate) struct Formulation<'p, P: Problem + ?Sized> {
    prob: &'p mut P,
    /// Number of user variables.
    pub nx: usize,
    /// The user index of every free (not fixed) variable, in internal order.
    free: Vec<usize>,
    /// The internal index of every user variable (`usize::MAX`: fixed).
    internal: Vec<usize>,
    /// The user Jacobian entries kept (those of free columns), in order;
    /// empty when no variable is fixed (every entry is kept).
    jac_keep: Vec<usize>,
    /// How many user Jacobian entries are kept.
    jac_kept: usize,
    /// The user Hessian entries kept (free row and column), in order; empty
    /// when no variable is fixed.
    hess_keep: Vec<usize>,
    /// Buffers for the user's full gradient, Jacobian and Hessian values
    /// when some variable is fixed (empty otherwise).
    grad_buf: Vec<f64>,
    jac_buf: Vec<f64>,
    hess_buf: Vec<f64>,
    /// Number of user constraints.
    pub m: usize,
    /// Slack index of each row (`usize::MAX` for equality rows).
    row_slack: Vec<usize>,
    /// Original (unscaled, unrelaxed) bounds.
    pub x_lower: Vec<f64>,
    /// Original upper variable bounds.
    pub x_upper: Vec<f64>,
    /// Original lower constraint bounds.
    pub g_lower: Vec<f64>,
    /// Original upper constraint bounds.
    pub g_upper: Vec<f64>,
    /// Scale factors.
    pub scaling: Scaling,
    lower: Vec<f64>,
    upper: Vec<f64>,
    jac_rows: Vec<usize>,
    jac_cols: Vec<usize>,
    user_jac_nnz: usize,
    hess_rows: Vec<usize>,
    hess_cols: Vec<usize>,
    /// Scale factor of every user Jacobian entry (`dg[row] / dx[col]`) and
    /// divisor of every Hessian entry (`dx[row] dx[col]`), fixed once the
    /// scaling is (streamed instead of gathered at every evaluation).
    jac_factor: Vec<f64>,
    hess_divisor: Vec<f64>,
    x_buf: Vec<f64>,
    lam_buf: Vec<f64>,
    /// Stages of the variables and slacks (see [`Nlp::stages`]).
    stages: Option<Vec<Option<u32>>>,
    /// Time spent in user callbacks.
    pub eval_time: Duration,
    /// Number of objective evaluations.
    pub n_f: usize,
    /// Number of constraint evaluations.
    pub n_c: usize,
}

/// The stages of the internal variables from the user variables' `var`: a
/// slack takes the latest stage of its row's variables (none if none has
/// one), as the row itself will in the KKT ordering.
fn internal_stages(
    var: Vec<Option<u32>>,
    row_slack: &[usize],
    ns: usize,
    jac: &[(usize, usize)],
) -> Vec<Option<u32>> {
    let mut slack = vec![None; ns];
    for &(r, c) in jac {
        if let Some(k) = row_slack.get(r).copied().filter(|&k| k != usize::MAX) {
            slack[k] = slack[k].max(var[c]);
        }
    }
    let mut all = var;
    all.extend(slack);
    all
}

fn check_bounds(which: &'static str, lo: &[f64], up: &[f64]) -> Result<(), NlpError> {
    for (i, (&l, &u)) in lo.iter().zip(up).enumerate() {
        if l.is_nan() || u.is_nan() || l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
            return Err(NlpError::InvalidBounds {
                which,
                index: i,
                lower: l,
                upper: u,
            });
        }
    }
    Ok(())
}

impl<'p, P: Problem + ?Sized> Formulation<'p, P> {
    /// Validates the problem and builds the internal form, with the scaling
    /// computed at the starting point `x0` (user units).
    pub fn new(prob: &'p mut P, settings: &Settings, x0: &[f64]) -> Result<Self, NlpError> {
        let nx = prob.num_variables();
        let m = prob.num_constraints();
        if nx == 0 {
            return Err(NlpError::NoVariables);
        }
        if x0.len() != nx {
            return Err(NlpError::DimensionMismatch {
                what: "x0",
                expected: nx,
                found: x0.len(),
            });
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(NlpError::InvalidStart {
                what: "x",
                index: i,
            });
        }
        let mut x_lower = vec![0.0; nx];
        let mut x_upper = vec![0.0; nx];
        prob.variable_bounds(&mut x_lower, &mut x_upper);
        check_bounds("variable", &x_lower, &x_upper)?;
        let mut g_lower = vec![0.0; m];
        let mut g_upper = vec![0.0; m];
        prob.constraint_bounds(&mut g_lower, &mut g_upper);
        check_bounds("constraint", &g_lower, &g_upper)?;
        let jp = prob.jacobian_pattern();
        for (k, &(r, c)) in jp.iter().enumerate() {
            if r >= m || c >= nx {
                return Err(NlpError::PatternOutOfRange {
                    which: "jacobian",
                    index: k,
                    row: r,
                    col: c,
                });
            }
        }
        let hp = prob.hessian_pattern();
        for (k, &(r, c)) in hp.iter().enumerate() {
            if r >= nx || c >= nx {
                return Err(NlpError::PatternOutOfRange {
                    which: "hessian",
                    index: k,
                    row: r,
                    col: c,
                });
            }
        }
        let user_dx = prob.variable_scaling();
        let user_dg = prob.constraint_scaling();
        let user_df = prob.objective_scaling();
        let check_scale =
            |which: &'static str, v: &Option<Vec<f64>>, len: usize| -> Result<(), NlpError> {
                if let Some(v) = v {
                    if v.len() != len {
                        return Err(NlpError::DimensionMismatch {
                            what: which,
                            expected: len,
                            found: v.len(),
                        });
                    }
                    if let Some(i) = v.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
                        return Err(NlpError::InvalidScaling { which, index: i });
                    }
                }
                Ok(())
            };
        check_scale("variable scaling", &user_dx, nx)?;
        check_scale("constraint scaling", &user_dg, m)?;
        if !(user_df.is_finite() && user_df > 0.0) {
            return Err(NlpError::InvalidScaling {
                which: "objective",
                index: 0,
            });
        }
        let mut internal = vec![usize::MAX; nx];
        let mut free = Vec::with_capacity(nx);
        for j in 0..nx {
            if x_lower[j] != x_upper[j] {
                internal[j] = free.len();
                free.push(j);
            }
        }
        let nf = free.len();
        let some_fixed = nf < nx;
        let mut row_slack = vec![usize::MAX; m];
        let mut ns = 0;
        for i in 0..m {
            if g_lower[i] != g_upper[i] {
                row_slack[i] = ns;
                ns += 1;
            }
        }
        let jac_keep: Vec<usize> = (0..jp.len())
            .filter(|&k| internal[jp[k].1] != usize::MAX)
            .collect();
        let mut jac_rows: Vec<usize> = jac_keep.iter().map(|&k| jp[k].0).collect();
        let mut jac_cols: Vec<usize> = jac_keep.iter().map(|&k| internal[jp[k].1]).collect();
        let user_jac_nnz = jp.len();
        for i in 0..m {
            if row_slack[i] != usize::MAX {
                jac_rows.push(i);
                jac_cols.push(nf + row_slack[i]);
            }
        }
        let stages = match prob.variable_stages() {
            Some(v) if v.len() != nx => {
                return Err(NlpError::DimensionMismatch {
                    what: "variable stages",
                    expected: nx,
                    found: v.len(),
                })
            }
            Some(v) => {
                let var = free.iter().map(|&j| v[j]).collect();
                let kept: Vec<(usize, usize)> = (jac_rows.iter().zip(&jac_cols))
                    .take(jac_keep.len())
                    .map(|(&r, &c)| (r, c))
                    .collect();
                Some(internal_stages(var, &row_slack, ns, &kept))
            }
            None => None,
        };
        let hess_keep: Vec<usize> = (0..hp.len())
            .filter(|&k| internal[hp[k].0] != usize::MAX && internal[hp[k].1] != usize::MAX)
            .collect();
        let hess_rows = hess_keep
            .iter()
            .map(|&k| internal[hp[k].0].max(internal[hp[k].1]))
            .collect();
        let hess_cols = hess_keep
            .iter()
            .map(|&k| internal[hp[k].0].min(internal[hp[k].1]))
            .collect();
        let mut x_buf = vec![0.0; nx];
        for j in 0..nx {
            if internal[j] == usize::MAX {
                x_buf[j] = x_lower[j];
            }
        }
        let buf = |len: usize| {
            if some_fixed {
                vec![0.0; len]
            } else {
                Vec::new()
            }
        };
        let mut me = Self {
            prob,
            nx,
            grad_buf: buf(nx),
            jac_buf: buf(user_jac_nnz),
            hess_buf: buf(hp.len()),
            free,
            internal,
            jac_kept: jac_keep.len(),
            jac_keep: if some_fixed { jac_keep } else { Vec::new() },
            hess_keep: if some_fixed { hess_keep } else { Vec::new() },
            m,
            row_slack,
            x_lower,
            x_upper,
            g_lower,
            g_upper,
            scaling: Scaling {
                dx: user_dx.unwrap_or_else(|| vec![1.0; nx]),
                dg: user_dg.unwrap_or_else(|| vec![1.0; m]),
                df: user_df,
            },
            lower: vec![0.0; nf + ns],
            upper: vec![0.0; nf + ns],
            jac_rows,
            jac_cols,
            user_jac_nnz,
            hess_rows,
            hess_cols,
            jac_factor: Vec::new(),
            hess_divisor: Vec::new(),
            x_buf,
            lam_buf: vec![0.0; m],
            stages,
            eval_time: Duration::ZERO,
            n_f: 0,
            n_c: 0,
        };
        if settings.nlp_scaling_method == super::settings::ScalingMethod::GradientBased {
            me.apply_gradient_scaling(settings, x0);
        }
        me.set_internal_bounds(settings);
        let sc = &me.scaling;
        me.jac_factor = (0..me.jac_kept)
            .map(|i| me.jac_entry(i))
            .map(|k| sc.dg[jp[k].0] / sc.dx[jp[k].1])
            .collect();
        me.hess_divisor = (0..me.hess_rows.len())
            .map(|i| me.hess_entry(i))
            .map(|k| sc.dx[hp[k].0] * sc.dx[hp[k].1])
            .collect();
        Ok(me)
    }

    fn apply_gradient_scaling(&mut self, settings: &Settings, x0: &[f64]) {
        let t0 = Instant::now();
        let x: Vec<f64> = x0
            .iter()
            .enumerate()
            .map(|(j, v)| v.max(self.x_lower[j]).min(self.x_upper[j]))
            .collect();
        let mut grad = vec![0.0; self.nx];
        let mut jac = vec![0.0; self.user_jac_nnz];
        let ok_g = self.prob.gradient(&x, &mut grad).is_ok() && finite(&grad);
        let ok_j = self.prob.jacobian_values(&x, &mut jac).is_ok() && finite(&jac);
        self.eval_time += t0.elapsed();
        // The scaling sees the free variables only (a fixed one is a constant).
        for j in 0..self.nx {
            if self.internal[j] == usize::MAX {
                grad[j] = 0.0;
            }
        }
        let jp = self.prob.jacobian_pattern();
        let kept: Vec<usize> = (0..self.jac_kept).map(|i| self.jac_entry(i)).collect();
        let rows: Vec<usize> = kept.iter().map(|&k| jp[k].0).collect();
        let cols: Vec<usize> = kept.iter().map(|&k| jp[k].1).collect();
        let vals: Vec<f64> = kept.iter().map(|&k| jac[k]).collect();
        gradient_scaling(
            &mut self.scaling,
            settings,
            ok_g.then_some(grad.as_slice()),
            ok_j.then_some((rows.as_slice(), cols.as_slice(), vals.as_slice())),
        );
    }

    fn set_internal_bounds(&mut self, settings: &Settings) {
        let relax = |b: f64, dir: f64| {
            if b.is_finite() {
                b + dir
                    * (settings.bound_relax_factor * b.abs().max(1.0)).min(settings.constr_viol_tol)
            } else {
                b
            }
        };
        for (i, &j) in self.free.iter().enumerate() {
            let d = self.scaling.dx[j];
            self.lower[i] = relax(self.x_lower[j] * d, -1.0);
            self.upper[i] = relax(self.x_upper[j] * d, 1.0);
        }
        let nf = self.free.len();
        for i in 0..self.m {
            let k = self.row_slack[i];
            if k != usize::MAX {
                let d = self.scaling.dg[i];
                self.lower[nf + k] = relax(self.g_lower[i] * d, -1.0);
                self.upper[nf + k] = relax(self.g_upper[i] * d, 1.0);
            }
        }
    }

    /// The user Jacobian entry of kept entry `i`.
    fn jac_entry(&self, i: usize) -> usize {
        self.jac_keep.get(i).copied().unwrap_or(i)
    }

    /// The user Hessian entry of kept entry `i`.
    fn hess_entry(&self, i: usize) -> usize {
        self.hess_keep.get(i).copied().unwrap_or(i)
    }

    /// Number of slacks.
    pub fn ns(&self) -> usize {
        self.lower.len() - self.free.len()
    }

    /// Number of free (internal) variables: the user's less the fixed ones.
    pub fn n_free(&self) -> usize {
        self.free.len()
    }

    /// The internal index of user variable `j`; `None` if it is fixed.
    pub fn internal_of(&self, j: usize) -> Option<usize> {
        self.internal.get(j).copied().filter(|&i| i != usize::MAX)
    }

    /// The internal index of the slack of row `i`, if it is an inequality.
    pub fn slack_index_of_row(&self, i: usize) -> Option<usize> {
        self.slack_of_row(i).map(|k| self.free.len() + k)
    }

    /// Sets the fixed variables of a user point to their value.
    pub fn fix(&self, x: &mut [f64]) {
        for j in 0..self.nx {
            if self.internal[j] == usize::MAX {
                x[j] = self.x_lower[j];
            }
        }
    }

    /// The bound multipliers `(z_L, z_U)` (user units) of every fixed
    /// variable at user point `x` with constraint multipliers `lambda`: the
    /// Lagrangian's gradient `grad f + J^T lambda = z_L - z_U` split by sign.
    /// `None` if the derivatives cannot be evaluated.
    pub fn fixed_bound_multipliers(
        &mut self,
        x: &[f64],
        lambda: &[f64],
    ) -> Option<Vec<(usize, f64, f64)>> {
        if self.free.len() == self.nx {
            return Some(Vec::new());
        }
        let t0 = Instant::now();
        let mut grad = vec![0.0; self.nx];
        let mut jac = vec![0.0; self.user_jac_nnz];
        let ok = self.prob.gradient(x, &mut grad).is_ok()
            && self.prob.jacobian_values(x, &mut jac).is_ok();
        self.eval_time += t0.elapsed();
        if !ok {
            return None;
        }
        for (&(r, c), v) in self.prob.jacobian_pattern().iter().zip(&jac) {
            grad[c] += v * lambda[r];
        }
        let out: Vec<(usize, f64, f64)> = (0..self.nx)
            .filter(|&j| self.internal[j] == usize::MAX)
            .map(|j| (j, grad[j].max(0.0), (-grad[j]).max(0.0)))
            .collect();
        out.iter()
            .all(|e| e.1.is_finite() && e.2.is_finite())
            .then_some(out)
    }

    /// Slack index of row `i`, if it is an inequality.
    pub fn slack_of_row(&self, i: usize) -> Option<usize> {
        self.row_slack.get(i).copied().filter(|k| *k != usize::MAX)
    }

    /// Internal point from a user point: scaled x, slacks at the scaled
    /// constraint values. `None` if g cannot be evaluated.
    /// (Fixed variables are read at their value, whatever `x` holds.)
    pub fn internal_point(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        let nf = self.free.len();
        let mut y = vec![0.0; nf + self.ns()];
        for (i, &j) in self.free.iter().enumerate() {
            y[i] = x[j] * self.scaling.dx[j];
        }
        let mut x = x.to_vec();
        self.fix(&mut x);
        let mut g = vec![0.0; self.m];
        if !self.user_g(&x, &mut g) {
            return None;
        }
        for i in 0..self.m {
            if let Some(k) = self.slack_of_row(i) {
                y[nf + k] = g[i] * self.scaling.dg[i];
            }
        }
        Some(y)
    }

    /// User x from internal y (fixed variables at their value).
    pub fn user_x(&self, y: &[f64], x: &mut [f64]) {
        for j in 0..self.nx {
            x[j] = match self.internal[j] {
                usize::MAX => self.x_lower[j],
                i => y[i] / self.scaling.dx[j],
            };
        }
    }

    /// Evaluates the user constraints at a user point.
    pub fn user_g(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        let t0 = Instant::now();
        self.n_c += 1;
        let ok = self.prob.constraints(x, g).is_ok() && finite(g);
        self.eval_time += t0.elapsed();
        ok
    }

    /// Evaluates the user objective at a user point.
    pub fn user_f(&mut self, x: &[f64]) -> Option<f64> {
        let t0 = Instant::now();
        self.n_f += 1;
        let r = self.prob.objective(x).ok().filter(|v| v.is_finite());
        self.eval_time += t0.elapsed();
        r
    }

    fn load_x(&mut self, y: &[f64]) {
        for (i, &j) in self.free.iter().enumerate() {
            self.x_buf[j] = y[i] / self.scaling.dx[j];
        }
    }
}

impl<P: Problem + ?Sized> Nlp for Formulation<'_, P> {
    fn n(&self) -> usize {
        self.lower.len()
    }
    fn m(&self) -> usize {
        self.m
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn jac_pattern(&self) -> (&[usize], &[usize]) {
        (&self.jac_rows, &self.jac_cols)
    }
    fn hess_pattern(&self) -> (&[usize], &[usize]) {
        (&self.hess_rows, &self.hess_cols)
    }
    fn f(&mut self, y: &[f64]) -> Option<f64> {
        self.load_x(y);
        let x = std::mem::take(&mut self.x_buf);
        let r = self.user_f(&x).map(|v| v * self.scaling.df);
        self.x_buf = x;
        r
    }
    fn grad(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        self.load_x(y);
        let (nx, nf) = (self.nx, self.free.len());
        let t0 = Instant::now();
        let ok = if nf == nx {
            self.prob.gradient(&self.x_buf, &mut out[..nx]).is_ok()
        } else {
            let ok = self.prob.gradient(&self.x_buf, &mut self.grad_buf).is_ok();
            for (i, &j) in self.free.iter().enumerate() {
                out[i] = self.grad_buf[j];
            }
            ok
        };
        self.eval_time += t0.elapsed();
        for (i, &j) in self.free.iter().enumerate() {
            out[i] *= self.scaling.df / self.scaling.dx[j];
        }
        out[nf..].iter_mut().for_each(|v| *v = 0.0);
        ok && finite(out)
    }
    fn c(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        self.load_x(y);
        let x = std::mem::take(&mut self.x_buf);
        let ok = self.user_g(&x, out);
        self.x_buf = x;
        for i in 0..self.m {
            let d = self.scaling.dg[i];
            out[i] *= d;
            match self.slack_index_of_row(i) {
                Some(k) => out[i] -= y[k],
                None => out[i] -= self.g_lower[i] * d,
            }
        }
        ok && finite(out)
    }
    fn jac(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        self.load_x(y);
        let nnz = self.jac_kept;
        let t0 = Instant::now();
        let ok = if nnz == self.user_jac_nnz {
            self.prob
                .jacobian_values(&self.x_buf, &mut out[..nnz])
                .is_ok()
        } else {
            let ok = self
                .prob
                .jacobian_values(&self.x_buf, &mut self.jac_buf)
                .is_ok();
            for (v, &k) in out.iter_mut().zip(&self.jac_keep) {
                *v = self.jac_buf[k];
            }
            ok
        };
        self.eval_time += t0.elapsed();
        let mut fin = true;
        for (v, f) in out[..nnz].iter_mut().zip(&self.jac_factor) {
            *v *= f;
            fin &= v.is_finite();
        }
        out[nnz..].iter_mut().for_each(|v| *v = -1.0);
        ok && fin
    }
    fn hess(&mut self, y: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) -> bool {
        self.load_x(y);
        for i in 0..self.m {
            self.lam_buf[i] = lambda[i] * self.scaling.dg[i];
        }
        let t0 = Instant::now();
        let sigma = sigma * self.scaling.df;
        let ok = if self.hess_buf.is_empty() {
            self.prob
                .hessian_values(&self.x_buf, sigma, &self.lam_buf, out)
                .is_ok()
        } else {
            let ok = self
                .prob
                .hessian_values(&self.x_buf, sigma, &self.lam_buf, &mut self.hess_buf)
                .is_ok();
            for (v, &k) in out.iter_mut().zip(&self.hess_keep) {
                *v = self.hess_buf[k];
            }
            ok
        };
        self.eval_time += t0.elapsed();
        let mut fin = true;
        for (v, d) in out.iter_mut().zip(&self.hess_divisor) {
            *v /= d;
            fin &= v.is_finite();
        }
        ok && fin
    }
    fn unscaled_errors(&self, c: &[f64], rd: &[f64], compl: f64) -> (f64, f64, f64) {
        let s = &self.scaling;
        let viol = c
            .iter()
            .enumerate()
            .fold(0.0f64, |a, (i, v)| a.max((v / s.dg[i]).abs()));
        let mut dual = 0.0f64;
        for (i, &j) in self.free.iter().enumerate() {
            dual = dual.max((rd[i] * s.dx[j] / s.df).abs());
        }
        for i in 0..self.m {
            if let Some(k) = self.slack_index_of_row(i) {
                dual = dual.max((rd[k] * s.dg[i] / s.df).abs());
            }
        }
        (viol, dual, compl / s.df)
    }
    fn stages(&self) -> Option<&[Option<u32>]> {
        self.stages.as_deref()
    }
    fn horizon(&self) -> Option<usize> {
        self.prob
            .horizon_variable()
            .and_then(|j| self.internal_of(j))
    }
    fn positives(&self) -> Vec<usize> {
        self.prob
            .positive_variables()
            .into_iter()
            .filter_map(|j| self.internal_of(j))
            .collect()
    }
    fn unscaled_objective(&self, f: f64) -> f64 {
        f / self.scaling.df
    }
}
