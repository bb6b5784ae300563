//! IPOPT as a second solver of the same [`Problem`] (cargo feature `ipopt`).
//!
//! [`solve_with`] hands a [`Problem`] (the very variables, bounds, constraint
//! functions and exact sparse Jacobian and Hessian of the Lagrangian that
//! [`super::solve_with`] consumes) to the system IPOPT library through its C
//! interface (`IpStdCInterface.h`, IPOPT 3.11 or later; Debian's
//! `coinor-libipopt-dev`), and returns vdm's own [`Solution`], so that the
//! collocation extraction and the result files work unchanged. It exists to
//! separate solver quality (iterations, time per iteration) from evaluation
//! speed in benchmarks.
//!
//! - **Scaling.** The problem is scaled exactly as vdm's own solver scales it:
//!   the user factors of [`Problem::variable_scaling`],
//!   [`Problem::constraint_scaling`] and [`Problem::objective_scaling`] times
//!   vdm's gradient-based factors at the starting point, computed by the same
//!   code, are handed to IPOPT as its user scaling
//!   (`nlp_scaling_method = user-scaling`, `SetIpoptProblemScaling`). IPOPT
//!   therefore iterates on the same scaled NLP.
//! - **Options.** The [`Settings`] are translated to IPOPT's options of the
//!   same names (vdm's defaults are IPOPT's: `tol` 1e-8, `acceptable_tol`
//!   1e-6, `acceptable_iter` 15, `mu_strategy monotone`, `max_iter`, ...),
//!   with `linear_solver mumps` (AMD ordering, for reproducible runs: see
//!   [`Options::mumps_pivot_order`]) and the exact Hessian. `max_wall_time` is
//!   enforced from the intermediate callback (status [`Status::MaxTime`]);
//!   `restoration = false` has no IPOPT equivalent and is ignored, and so
//!   are the settings of vdm's own linear algebra (`static_delta_c`,
//!   `delta_c_shrink_above`, `pivot_tol`, `pivot_delta`, the GMRES
//!   `max_refinement_steps`): IPOPT
//!   keeps its own (MUMPS pivoting, iterative refinement 1 to 10 steps).
//! - **Timing.** Every callback is timed: `timings.function_evaluations` is
//!   the time spent in the problem's functions, `timings.other` everything
//!   else IPOPT did (its KKT assembly, MUMPS, line search, ...); the KKT,
//!   factorisation and solve fields stay zero.
//! - **Log.** IPOPT itself is silent by default (`print_level 0`, no banner);
//!   with [`PrintLevel::Iterations`] one line per iteration in IPOPT's
//!   columns is written to the log sink from the intermediate callback, and
//!   with [`PrintLevel::Summary`] or more the usual summary.
//!   [`Options::print_level`] turns on IPOPT's own output (to standard output).
//! - **Extra options.** [`solve_with`] also reads `VDM_IPOPT_OPTIONS`
//!   (see [`Options::from_env`]), so a benchmark can try other IPOPT options
//!   without a rebuild.
//!
//! The library is linked with `-l ipopt` (found in the default library path,
//! `/usr/lib` on Debian; elsewhere add `-L` through `RUSTFLAGS`). Solves are
//! serialised by a global lock: IPOPT 3.11 with MUMPS is not reentrant.

use std::ffi::{c_char, c_int, c_void, CString};
use std::io::Write;
use std::sync::Mutex;
use std::time::Instant;

use super::formulation::Formulation;
use super::log::write_summary;
use super::problem::Problem;
use super::settings::{AlphaForY, MuStrategy, PrintLevel, Settings};
use super::status::{NlpError, Solution, Status, Timings, WarmStart};

/// The C interface of IPOPT (`IpStdCInterface.h`, `IpReturnCodes_inc.h`).
#[allow(non_snake_case, non_camel_case_types, dead_code)]
mod ffi;

mod callbacks;
use callbacks::{
    eval_f, eval_g, eval_grad_f, eval_h, eval_jac_g, finite, intermediate, Ctx, IterInfo,
};

/// The value of an extra IPOPT option.
#[derive(Debug, Clone, PartialEq)]
pub enum OptionValue {
    /// A string option (`AddIpoptStrOption`).
    Str(String),
    /// A numeric option (`AddIpoptNumOption`).
    Num(f64),
    /// An integer option (`AddIpoptIntOption`).
    Int(i32),
}

/// IPOPT-specific choices beyond the [`Settings`].
#[derive(Debug, Clone)]
pub struct Options {
    /// IPOPT's linear solver (`linear_solver`; Debian's build has `mumps`).
    pub linear_solver: String,
    /// MUMPS's fill-reducing ordering (`mumps_pivot_order`; 0 = AMD).
    /// IPOPT's default 7 ("automatic") picks SCOTCH with this library, whose
    /// threads make the pivot order, and so the iterates, vary from run to
    /// run; AMD keeps a solve reproducible. `None` leaves IPOPT's default.
    pub mumps_pivot_order: Option<i32>,
    /// IPOPT's own `print_level` (its log goes to standard output); `None`
    /// keeps IPOPT silent and writes vdm's iteration lines instead.
    pub print_level: Option<i32>,
    /// Further options, set last (they override the translated settings).
    pub extra: Vec<(String, OptionValue)>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            linear_solver: "mumps".into(),
            mumps_pivot_order: Some(0),
            print_level: None,
            extra: Vec::new(),
        }
    }
}

/// IPOPT 3.11 with MUMPS keeps global state: one solve at a time.
static IPOPT_LOCK: Mutex<()> = Mutex::new(());

impl Options {
    /// The defaults plus the options of the environment variable
    /// `VDM_IPOPT_OPTIONS`: whitespace-separated `name=value` pairs, set
    /// after the translated settings (e.g. `print_level=5
    /// print_timing_statistics=yes mu_strategy=adaptive`). A value that
    /// parses as an integer is tried as an integer option and then as a
    /// number, one that parses as a float as a number, anything else as a
    /// string. `print_level` there sets [`Options::print_level`].
    pub fn from_env() -> Self {
        let mut o = Self::default();
        if let Ok(v) = std::env::var("VDM_IPOPT_OPTIONS") {
            for pair in v.split_whitespace() {
                let Some((k, val)) = pair.split_once('=') else {
                    continue;
                };
                if k == "print_level" {
                    o.print_level = val.parse().ok();
                    continue;
                }
                let value = if let Ok(i) = val.parse::<i32>() {
                    OptionValue::Int(i)
                } else if let Ok(x) = val.parse::<f64>() {
                    OptionValue::Num(x)
                } else {
                    OptionValue::Str(val.to_string())
                };
                o.extra.push((k.to_string(), value));
            }
        }
        o
    }
}

/// Solves `problem` with IPOPT and [`Options::from_env`] (the defaults
/// unless `VDM_IPOPT_OPTIONS` is set); see [`solve_with_options`].
pub fn solve_with<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
) -> Result<Solution, NlpError> {
    solve_with_options(problem, settings, warm, log, &Options::from_env())
}

/// An option setter's failure as the error of the named option.
fn check(ok: ffi::Bool, name: &'static str) -> Result<(), NlpError> {
    if ok != 0 {
        Ok(())
    } else {
        Err(NlpError::InvalidSetting(name))
    }
}

fn cstr(s: &str) -> Result<CString, NlpError> {
    CString::new(s).map_err(|_| NlpError::InvalidSetting("IPOPT option with a NUL byte"))
}

/// Owns an `IpoptProblem` and frees it on drop.
struct Handle(ffi::IpoptProblem);

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: created by CreateIpoptProblem, freed once.
        unsafe { ffi::FreeIpoptProblem(self.0) }
    }
}

impl Handle {
    fn num(&self, name: &'static str, v: f64) -> Result<(), NlpError> {
        let k = cstr(name)?;
        // SAFETY: valid problem and NUL-terminated key; IPOPT copies it.
        check(
            unsafe { ffi::AddIpoptNumOption(self.0, k.as_ptr() as *mut c_char, v) },
            name,
        )
    }
    fn int(&self, name: &'static str, v: i64) -> Result<(), NlpError> {
        let k = cstr(name)?;
        let v = v.clamp(0, c_int::MAX as i64) as c_int;
        // SAFETY: as in `num`.
        check(
            unsafe { ffi::AddIpoptIntOption(self.0, k.as_ptr() as *mut c_char, v) },
            name,
        )
    }
    fn str(&self, name: &'static str, v: &str) -> Result<(), NlpError> {
        let k = cstr(name)?;
        let v = cstr(v)?;
        // SAFETY: as in `num`.
        check(
            unsafe {
                ffi::AddIpoptStrOption(self.0, k.as_ptr() as *mut c_char, v.as_ptr() as *mut c_char)
            },
            name,
        )
    }
    fn extra(&self, name: &str, v: &OptionValue) -> Result<(), NlpError> {
        let k = cstr(name)?;
        let kp = k.as_ptr() as *mut c_char;
        // SAFETY: as in `num`.
        let ok = unsafe {
            match v {
                OptionValue::Num(x) => ffi::AddIpoptNumOption(self.0, kp, *x),
                OptionValue::Int(i) => {
                    // An integer literal may be meant for a numeric option.
                    match ffi::AddIpoptIntOption(self.0, kp, *i) {
                        0 => ffi::AddIpoptNumOption(self.0, kp, *i as f64),
                        ok => ok,
                    }
                }
                OptionValue::Str(s) => {
                    let s = cstr(s)?;
                    ffi::AddIpoptStrOption(self.0, kp, s.as_ptr() as *mut c_char)
                }
            }
        };
        check(ok, "an extra IPOPT option (unknown name or bad value)")
    }
}

/// The [`Settings`] as IPOPT options of the same names.
fn set_options(h: &Handle, s: &Settings, o: &Options, warm: bool) -> Result<(), NlpError> {
    let nums: [(&'static str, f64); 47] = [
        ("tol", s.tol),
        ("dual_inf_tol", s.dual_inf_tol),
        ("constr_viol_tol", s.constr_viol_tol),
        ("compl_inf_tol", s.compl_inf_tol),
        ("acceptable_tol", s.acceptable_tol),
        ("acceptable_constr_viol_tol", s.acceptable_constr_viol_tol),
        ("acceptable_dual_inf_tol", s.acceptable_dual_inf_tol),
        ("acceptable_compl_inf_tol", s.acceptable_compl_inf_tol),
        ("diverging_iterates_tol", s.diverging_iterates_tol),
        ("mu_init", s.mu_init),
        ("mu_min", s.mu_min),
        ("mu_max", s.mu_max),
        ("barrier_tol_factor", s.barrier_tol_factor),
        ("mu_linear_decrease_factor", s.mu_linear_decrease_factor),
        (
            "mu_superlinear_decrease_power",
            s.mu_superlinear_decrease_power,
        ),
        ("tau_min", s.tau_min),
        ("bound_push", s.bound_push),
        ("bound_frac", s.bound_frac),
        ("bound_relax_factor", s.bound_relax_factor),
        ("bound_mult_init_val", s.bound_mult_init_val),
        ("constr_mult_init_max", s.constr_mult_init_max),
        ("bound_mult_reset_threshold", s.bound_mult_reset_threshold),
        ("kappa_d", s.kappa_d),
        ("kappa_sigma", s.kappa_sigma),
        ("s_max", s.s_max),
        ("kappa_soc", s.kappa_soc),
        ("alpha_red_factor", s.alpha_red_factor),
        ("theta_max_fact", s.theta_max_fact),
        ("theta_min_fact", s.theta_min_fact),
        ("gamma_theta", s.gamma_theta),
        ("gamma_phi", s.gamma_phi),
        ("delta", s.delta),
        ("s_theta", s.s_theta),
        ("s_phi", s.s_phi),
        ("eta_phi", s.eta_phi),
        ("alpha_min_frac", s.alpha_min_frac),
        ("first_hessian_perturbation", s.first_hessian_perturbation),
        ("min_hessian_perturbation", s.min_hessian_perturbation),
        ("max_hessian_perturbation", s.max_hessian_perturbation),
        ("perturb_inc_fact_first", s.perturb_inc_fact_first),
        ("perturb_inc_fact", s.perturb_inc_fact),
        ("perturb_dec_fact", s.perturb_dec_fact),
        (
            "jacobian_regularization_value",
            s.jacobian_regularization_value,
        ),
        (
            "jacobian_regularization_exponent",
            s.jacobian_regularization_exponent,
        ),
        ("residual_ratio_max", s.residual_ratio_max),
        (
            "required_infeasibility_reduction",
            s.required_infeasibility_reduction,
        ),
        (
            "soft_resto_pderror_reduction_factor",
            s.soft_resto_pderror_reduction_factor,
        ),
    ];
    for (k, v) in nums {
        h.num(k, v)?;
    }
    h.num("resto_penalty_parameter", s.resto_penalty_parameter)?;
    if warm {
        h.num("warm_start_bound_push", s.warm_start_bound_push)?;
        h.num("warm_start_bound_frac", s.warm_start_bound_frac)?;
        h.num("warm_start_mult_bound_push", s.warm_start_mult_bound_push)?;
        h.str("warm_start_init_point", "yes")?;
    }
    let ints: [(&'static str, usize); 6] = [
        ("max_iter", s.max_iter),
        ("max_soft_resto_iters", s.max_soft_resto_iters),
        ("acceptable_iter", s.acceptable_iter),
        ("max_soc", s.max_soc),
        (
            "watchdog_shortened_iter_trigger",
            s.watchdog_shortened_iter_trigger,
        ),
        ("watchdog_trial_iter_max", s.watchdog_trial_iter_max),
    ];
    for (k, v) in ints {
        h.int(k, v.min(i64::MAX as usize) as i64)?;
    }
    match s.mu_strategy {
        MuStrategy::Monotone => h.str("mu_strategy", "monotone")?,
        MuStrategy::Adaptive => {
            h.str("mu_strategy", "adaptive")?;
            h.str("mu_oracle", "probing")?;
        }
    }
    match s.alpha_for_y {
        AlphaForY::Primal => h.str("alpha_for_y", "primal")?,
        AlphaForY::Min => h.str("alpha_for_y", "min")?,
    }
    h.str("nlp_scaling_method", "user-scaling")?;
    h.str("hessian_approximation", "exact")?;
    h.str("linear_solver", &o.linear_solver)
        .map_err(|_| NlpError::InvalidSetting("linear_solver (IPOPT)"))?;
    if let Some(k) = o.mumps_pivot_order {
        h.int("mumps_pivot_order", k as i64)?;
    }
    h.str("sb", "yes")?;
    h.int("print_level", o.print_level.unwrap_or(0).max(0) as i64)?;
    for (k, v) in &o.extra {
        h.extra(k, v)?;
    }
    Ok(())
}

/// IPOPT's return code as a [`Status`]; input errors as [`NlpError`].
fn map_status(code: c_int, timed_out: bool) -> Result<Status, NlpError> {
    use ffi::*;
    Ok(match code {
        SOLVE_SUCCEEDED | FEASIBLE_POINT_FOUND => Status::Solved,
        SOLVED_TO_ACCEPTABLE_LEVEL => Status::Acceptable,
        INFEASIBLE_PROBLEM_DETECTED => Status::Infeasible,
        SEARCH_DIRECTION_BECOMES_TOO_SMALL => Status::StepTooSmall,
        DIVERGING_ITERATES => Status::Diverging,
        USER_REQUESTED_STOP if timed_out => Status::MaxTime,
        MAXIMUM_CPUTIME_EXCEEDED => Status::MaxTime,
        MAXIMUM_ITERATIONS_EXCEEDED => Status::MaxIterations,
        RESTORATION_FAILED => Status::RestorationFailed,
        INVALID_NUMBER_DETECTED => Status::EvaluationError,
        NOT_ENOUGH_DEGREES_OF_FREEDOM => {
            return Err(NlpError::InvalidSetting(
                "problem (IPOPT: not enough degrees of freedom)",
            ))
        }
        INVALID_PROBLEM_DEFINITION => {
            return Err(NlpError::InvalidSetting(
                "problem (IPOPT: invalid problem definition)",
            ))
        }
        INVALID_OPTION => return Err(NlpError::InvalidSetting("an IPOPT option")),
        // Error_In_Step_Computation, a user stop we did not ask for, an
        // exception, insufficient memory, internal errors.
        _ => Status::NumericalError,
    })
}

fn to_index(v: usize, what: &'static str) -> Result<c_int, NlpError> {
    c_int::try_from(v).map_err(|_| NlpError::DimensionMismatch {
        what,
        expected: c_int::MAX as usize,
        found: v,
    })
}

/// Solves `problem` with IPOPT, optionally warm-started, with the
/// [`Settings`] translated to IPOPT's options and the scaling vdm's solver
/// would use; the log (per `settings.print_level`) goes to `log`.
///
/// Errors for bad input (the same checks as vdm's solver) and for options
/// IPOPT rejects; every outcome of the algorithm is a [`Status`].
pub fn solve_with_options<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
    options: &Options,
) -> Result<Solution, NlpError> {
    let start = Instant::now();
    settings.validate().map_err(NlpError::InvalidSetting)?;
    let n = problem.num_variables();
    let m = problem.num_constraints();
    let mut x = match warm {
        Some(w) => {
            for (what, found, expected) in [
                ("warm x", w.x.len(), n),
                ("warm lambda", w.lambda.len(), m),
                ("warm z_lower", w.z_lower.len(), n),
                ("warm z_upper", w.z_upper.len(), n),
            ] {
                if found != expected {
                    return Err(NlpError::DimensionMismatch {
                        what,
                        expected,
                        found,
                    });
                }
            }
            w.x.clone()
        }
        None => {
            let mut x0 = vec![0.0; n];
            problem.initial_point(&mut x0);
            x0
        }
    };
    // vdm's own validation and scaling (user factors times gradient-based ones).
    let (scaling, x_lower, x_upper, g_lower, g_upper, setup_eval) = {
        let form = Formulation::new(&mut *problem, settings, &x)?;
        (
            form.scaling.clone(),
            form.x_lower.clone(),
            form.x_upper.clone(),
            form.g_lower.clone(),
            form.g_upper.clone(),
            form.eval_time,
        )
    };
    let jp = problem.jacobian_pattern();
    let hp = problem.hessian_pattern();
    let mut ctx = Ctx {
        prob: &mut *problem,
        jac_rows: jp
            .iter()
            .map(|e| to_index(e.0, "jacobian row"))
            .collect::<Result<_, _>>()?,
        jac_cols: jp
            .iter()
            .map(|e| to_index(e.1, "jacobian column"))
            .collect::<Result<_, _>>()?,
        hess_rows: hp
            .iter()
            .map(|e| to_index(e.0.max(e.1), "hessian row"))
            .collect::<Result<_, _>>()?,
        hess_cols: hp
            .iter()
            .map(|e| to_index(e.0.min(e.1), "hessian column"))
            .collect::<Result<_, _>>()?,
        eval_time: setup_eval,
        n_f: 0,
        n_c: 0,
        info: IterInfo::default(),
        start,
        max_wall_time: settings.max_wall_time,
        timed_out: false,
        log: (settings.print_level >= PrintLevel::Iterations && options.print_level.is_none())
            .then_some(&mut *log),
        panic: None,
    };
    let nele_jac = to_index(ctx.jac_rows.len(), "jacobian nonzeros")?;
    let nele_hess = to_index(ctx.hess_rows.len(), "hessian nonzeros")?;
    let (mut xl, mut xu, mut gl, mut gu) = (
        x_lower.clone(),
        x_upper.clone(),
        g_lower.clone(),
        g_upper.clone(),
    );
    let mut g = vec![0.0; m];
    let mut obj = f64::NAN;
    let (mut lambda, mut z_lower, mut z_upper) = match warm {
        Some(w) => (w.lambda.clone(), w.z_lower.clone(), w.z_upper.clone()),
        None => (vec![0.0; m], vec![0.0; n], vec![0.0; n]),
    };
    let code = {
        let _guard = IPOPT_LOCK.lock().unwrap_or_else(|e| e.into_inner());
        // SAFETY: the bound arrays have lengths n and m and are copied by IPOPT.
        let raw = unsafe {
            ffi::CreateIpoptProblem(
                to_index(n, "variables")?,
                xl.as_mut_ptr(),
                xu.as_mut_ptr(),
                to_index(m, "constraints")?,
                gl.as_mut_ptr(),
                gu.as_mut_ptr(),
                nele_jac,
                nele_hess,
                0,
                eval_f::<P>,
                eval_g::<P>,
                eval_grad_f::<P>,
                eval_jac_g::<P>,
                eval_h::<P>,
            )
        };
        if raw.is_null() {
            return Err(NlpError::InvalidSetting(
                "problem (IPOPT refused to create it)",
            ));
        }
        let h = Handle(raw);
        set_options(&h, settings, options, warm.is_some())?;
        let (mut dx, mut dg) = (scaling.dx.clone(), scaling.dg.clone());
        // SAFETY: dx has length n, dg length m; IPOPT copies them.
        let ok = unsafe {
            ffi::SetIpoptProblemScaling(
                h.0,
                scaling.df,
                dx.as_mut_ptr(),
                if m > 0 {
                    dg.as_mut_ptr()
                } else {
                    std::ptr::null_mut()
                },
            )
        };
        check(ok, "problem scaling (IPOPT)")?;
        // SAFETY: valid problem, callback of the right type.
        check(
            unsafe { ffi::SetIntermediateCallback(h.0, intermediate::<P>) },
            "intermediate callback (IPOPT)",
        )?;
        // SAFETY: x has length n, g, lambda length m, z_* length n; `ctx`
        // outlives the call and is only touched through the callbacks.
        unsafe {
            ffi::IpoptSolve(
                h.0,
                x.as_mut_ptr(),
                g.as_mut_ptr(),
                &mut obj,
                lambda.as_mut_ptr(),
                z_lower.as_mut_ptr(),
                z_upper.as_mut_ptr(),
                &mut ctx as *mut Ctx<'_, P> as *mut c_void,
            )
        }
    };
    if let Some(p) = ctx.panic.take() {
        std::panic::resume_unwind(p);
    }
    let status = map_status(code, ctx.timed_out)?;
    let info = ctx.info;
    let (n_f, n_c) = (ctx.n_f, ctx.n_c);
    let mut eval_time = ctx.eval_time;
    drop(ctx);

    // Unscaled errors at the returned point, as vdm's solver reports them.
    let t0 = Instant::now();
    let ok_g = problem.constraints(&x, &mut g).is_ok() && finite(&g);
    if !ok_g {
        g.iter_mut().for_each(|v| *v = f64::NAN);
    }
    let objective = problem.objective(&x).unwrap_or(f64::NAN);
    let mut grad = vec![0.0; n];
    let mut jac = vec![0.0; jp.len()];
    let ok_d =
        problem.gradient(&x, &mut grad).is_ok() && problem.jacobian_values(&x, &mut jac).is_ok();
    eval_time += t0.elapsed();
    let mut viol = 0.0f64;
    let mut compl = 0.0f64;
    for i in 0..m {
        let v = (g_lower[i] - g[i]).max(g[i] - g_upper[i]);
        viol = if v.is_nan() {
            f64::INFINITY
        } else {
            viol.max(v)
        };
        if g_lower[i] != g_upper[i] {
            if g_lower[i].is_finite() {
                compl = compl.max(((g[i] - g_lower[i]) * (-lambda[i]).max(0.0)).abs());
            }
            if g_upper[i].is_finite() {
                compl = compl.max(((g_upper[i] - g[i]) * lambda[i].max(0.0)).abs());
            }
        }
    }
    for j in 0..n {
        viol = viol.max(x_lower[j] - x[j]).max(x[j] - x_upper[j]);
        if x_lower[j].is_finite() {
            compl = compl.max(((x[j] - x_lower[j]) * z_lower[j]).abs());
        } else {
            z_lower[j] = 0.0;
        }
        if x_upper[j].is_finite() {
            compl = compl.max(((x_upper[j] - x[j]) * z_upper[j]).abs());
        } else {
            z_upper[j] = 0.0;
        }
    }
    let dual = if ok_d {
        let mut rd: Vec<f64> = (0..n).map(|j| grad[j] - z_lower[j] + z_upper[j]).collect();
        for (k, &(r, c)) in jp.iter().enumerate() {
            rd[c] += jac[k] * lambda[r];
        }
        rd.iter().fold(0.0f64, |a, v| a.max(v.abs()))
    } else {
        f64::INFINITY
    };
    let total = start.elapsed();
    let sol = Solution {
        status,
        x,
        lambda,
        z_lower,
        z_upper,
        g,
        objective,
        constraint_violation: viol,
        dual_infeasibility: dual,
        complementarity: compl,
        optimality_error: if info.calls > 0 {
            info.inf_pr.max(info.inf_du)
        } else {
            f64::INFINITY
        },
        iterations: info.iter,
        profile: super::status::IterationProfile::default(),
        mu: info.mu,
        objective_evaluations: n_f,
        constraint_evaluations: n_c,
        timings: Timings {
            total,
            function_evaluations: eval_time,
            other: total.saturating_sub(eval_time),
            ..Timings::default()
        },
    };
    if settings.print_level >= PrintLevel::Summary {
        let _ = writeln!(
            log,
            "\nIPOPT: {} variables, {} constraints; KKT assembly, factorization and solves are in `other`",
            n, m
        );
        write_summary(log, &sol);
    }
    Ok(sol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::ClosureProblem;

    /// min (x - 1)^2 subject to x >= 2.
    #[test]
    fn bound_constrained_quadratic() {
        let mut p = ClosureProblem::new(1, 0)
            .with_bounds(vec![2.0], vec![f64::INFINITY])
            .with_objective(|x| (x[0] - 1.0).powi(2), |x, g| g[0] = 2.0 * (x[0] - 1.0))
            .with_hessian(vec![(0, 0)], |_, sigma, _, h| h[0] = 2.0 * sigma);
        let sol = solve_with(&mut p, &Settings::default(), None, &mut std::io::sink()).unwrap();
        assert_eq!(sol.status, Status::Solved);
        assert!((sol.x[0] - 2.0).abs() < 1e-7);
        assert!((sol.z_lower[0] - 2.0).abs() < 1e-6);
        assert!(sol.iterations > 0);
    }

    #[test]
    fn statuses_map() {
        assert_eq!(map_status(0, false), Ok(Status::Solved));
        assert_eq!(map_status(1, false), Ok(Status::Acceptable));
        assert_eq!(map_status(-1, false), Ok(Status::MaxIterations));
        assert_eq!(map_status(5, true), Ok(Status::MaxTime));
        assert_eq!(map_status(-3, false), Ok(Status::NumericalError));
        assert!(map_status(-12, false).is_err());
    }
}
