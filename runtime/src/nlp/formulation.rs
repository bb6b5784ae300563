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
        let mut row_slack = vec![usize::MAX; m];
        let mut ns = 0;
        for i in 0..m {
            if g_lower[i] != g_upper[i] {
                row_slack[i] = ns;
                ns += 1;
            }
        }
        let mut jac_rows: Vec<usize> = jp.iter().map(|e| e.0).collect();
        let mut jac_cols: Vec<usize> = jp.iter().map(|e| e.1).collect();
        let user_jac_nnz = jp.len();
        for i in 0..m {
            if row_slack[i] != usize::MAX {
                jac_rows.push(i);
                jac_cols.push(nx + row_slack[i]);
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
            Some(v) => Some(internal_stages(v, &row_slack, ns, &jp)),
            None => None,
        };
        let hess_rows = hp.iter().map(|e| e.0.max(e.1)).collect();
        let hess_cols = hp.iter().map(|e| e.0.min(e.1)).collect();
        let mut me = Self {
            prob,
            nx,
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
            lower: vec![0.0; nx + ns],
            upper: vec![0.0; nx + ns],
            jac_rows,
            jac_cols,
            user_jac_nnz,
            hess_rows,
            hess_cols,
            jac_factor: Vec::new(),
            hess_divisor: Vec::new(),
            x_buf: vec![0.0; nx],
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
        me.jac_factor = (0..me.user_jac_nnz)
            .map(|k| sc.dg[me.jac_rows[k]] / sc.dx[me.jac_cols[k]])
            .collect();
        me.hess_divisor = (me.hess_rows.iter().zip(&me.hess_cols))
            .map(|(&r, &c)| sc.dx[r] * sc.dx[c])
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
        gradient_scaling(
            &mut self.scaling,
            settings,
            ok_g.then_some(grad.as_slice()),
            ok_j.then_some((
                &self.jac_rows[..self.user_jac_nnz],
                &self.jac_cols[..self.user_jac_nnz],
                jac.as_slice(),
            )),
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
        for j in 0..self.nx {
            let d = self.scaling.dx[j];
            self.lower[j] = relax(self.x_lower[j] * d, -1.0);
            self.upper[j] = relax(self.x_upper[j] * d, 1.0);
            if self.lower[j] == self.upper[j] {
                // A fixed variable needs an interior: relax it even when
                // bound_relax_factor is 0.
                let w = 1e-8 * self.lower[j].abs().max(1.0);
                self.lower[j] -= w;
                self.upper[j] += w;
            }
        }
        for i in 0..self.m {
            let k = self.row_slack[i];
            if k != usize::MAX {
                let d = self.scaling.dg[i];
                self.lower[self.nx + k] = relax(self.g_lower[i] * d, -1.0);
                self.upper[self.nx + k] = relax(self.g_upper[i] * d, 1.0);
            }
        }
    }

    /// Number of slacks.
    pub fn ns(&self) -> usize {
        self.lower.len() - self.nx
    }

    /// Slack index of row `i`, if it is an inequality.
    pub fn slack_of_row(&self, i: usize) -> Option<usize> {
        self.row_slack.get(i).copied().filter(|k| *k != usize::MAX)
    }

    /// Internal point from a user point: scaled x, slacks at the scaled
    /// constraint values. `None` if g cannot be evaluated.
    pub fn internal_point(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        let mut y = vec![0.0; self.nx + self.ns()];
        for j in 0..self.nx {
            y[j] = x[j] * self.scaling.dx[j];
        }
        let mut g = vec![0.0; self.m];
        if !self.user_g(x, &mut g) {
            return None;
        }
        for i in 0..self.m {
            if let Some(k) = self.slack_of_row(i) {
                y[self.nx + k] = g[i] * self.scaling.dg[i];
            }
        }
        Some(y)
    }

    /// User x from internal y.
    pub fn user_x(&self, y: &[f64], x: &mut [f64]) {
        for j in 0..self.nx {
            x[j] = y[j] / self.scaling.dx[j];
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
        for j in 0..self.nx {
            self.x_buf[j] = y[j] / self.scaling.dx[j];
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
        let t0 = Instant::now();
        let ok = self.prob.gradient(&self.x_buf, &mut out[..self.nx]).is_ok();
        self.eval_time += t0.elapsed();
        for j in 0..self.nx {
            out[j] *= self.scaling.df / self.scaling.dx[j];
        }
        out[self.nx..].iter_mut().for_each(|v| *v = 0.0);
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
            match self.slack_of_row(i) {
                Some(k) => out[i] -= y[self.nx + k],
                None => out[i] -= self.g_lower[i] * d,
            }
        }
        ok && finite(out)
    }
    fn jac(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        self.load_x(y);
        let nnz = self.user_jac_nnz;
        let t0 = Instant::now();
        let ok = self
            .prob
            .jacobian_values(&self.x_buf, &mut out[..nnz])
            .is_ok();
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
        let ok = self
            .prob
            .hessian_values(&self.x_buf, sigma * self.scaling.df, &self.lam_buf, out)
            .is_ok();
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
        for j in 0..self.nx {
            dual = dual.max((rd[j] * s.dx[j] / s.df).abs());
        }
        for i in 0..self.m {
            if let Some(k) = self.slack_of_row(i) {
                dual = dual.max((rd[self.nx + k] * s.dg[i] / s.df).abs());
            }
        }
        (viol, dual, compl / s.df)
    }
    fn stages(&self) -> Option<&[Option<u32>]> {
        self.stages.as_deref()
    }
    fn unscaled_objective(&self, f: f64) -> f64 {
        f / self.scaling.df
    }
}
