//! Entry points: [`solve`] and [`solve_with`] validate the input, build the
//! internal form, run the interior-point iteration and turn its final
//! iterate into a [`Solution`] in user units.

use std::io::Write;
use std::time::Instant;

use super::formulation::{Formulation, Nlp};
use super::ipm::Ipm;
use super::kkt::KktWork;
use super::log::write_summary;
use super::problem::Problem;
use super::reuse::{KktKey, KktReuse};
use super::sensitivity::{KktAt, KktAtError};
use super::settings::{PrintLevel, Settings};
use super::status::{IterationProfile, NlpError, Solution, Status, Timings, WarmStart};

/// Solves `problem` from its initial point, logging to standard output
/// according to `settings.print_level`.
///
/// Errors only for bad input; every outcome of the algorithm is a
/// [`Status`] in the returned [`Solution`].
pub fn solve<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
) -> Result<Solution, NlpError> {
    let mut out = std::io::stdout();
    solve_with(problem, settings, None, &mut out)
}

/// Solves `problem`, optionally warm-started, writing the log (as selected by
/// `settings.print_level`) to `log`.
pub fn solve_with<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
) -> Result<Solution, NlpError> {
    solve_impl(problem, settings, warm, log, None, false).map(|(s, _)| s)
}

/// As [`solve_with`], starting from the KKT system `reuse` kept from the
/// previous solve when its pattern is this problem's (the symbolic analysis
/// is then skipped; the iterates are the same), and keeping this solve's
/// system in `reuse` for the next one.
pub fn solve_reusing<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
    reuse: &mut KktReuse,
) -> Result<Solution, NlpError> {
    solve_impl(problem, settings, warm, log, Some(reuse), false).map(|(s, _)| s)
}

/// As [`solve_reusing`], and for a successful solve the KKT matrix of the
/// barrier problem at the solution, factorised ([`KktAt`], as
/// [`KktAt::new`] gives it) on the solver's own internal form and analysed
/// system: no second set-up. Give the system back to `reuse` with
/// [`KktAt::give_back`] when done. `None` when the solve did not succeed.
pub fn solve_with_kkt<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
    reuse: &mut KktReuse,
) -> Result<(Solution, Option<Result<KktAt, KktAtError>>), NlpError> {
    solve_impl(problem, settings, warm, log, Some(reuse), true)
}

/// What [`solve_impl`] returns: the solution, and with `want_kkt` the KKT
/// matrix at a successful solution.
type Solved = (Solution, Option<Result<KktAt, KktAtError>>);

/// The solve; the pattern is compared and kept only when there is a `reuse`;
/// with `want_kkt`, the KKT matrix at a successful solution.
fn solve_impl<P: Problem + ?Sized>(
    problem: &mut P,
    settings: &Settings,
    warm: Option<&WarmStart>,
    log: &mut dyn Write,
    mut reuse: Option<&mut KktReuse>,
    want_kkt: bool,
) -> Result<Solved, NlpError> {
    let start = Instant::now();
    settings.validate().map_err(NlpError::InvalidSetting)?;
    let n = problem.num_variables();
    let m = problem.num_constraints();
    let x0 = match warm {
        Some(w) => {
            let checks = [
                ("warm x", w.x.len(), n),
                ("warm lambda", w.lambda.len(), m),
                ("warm z_lower", w.z_lower.len(), n),
                ("warm z_upper", w.z_upper.len(), n),
            ];
            for (what, found, expected) in checks {
                if found != expected {
                    return Err(NlpError::DimensionMismatch {
                        what,
                        expected,
                        found,
                    });
                }
            }
            for (what, v) in [
                ("lambda", &w.lambda),
                ("z_lower", &w.z_lower),
                ("z_upper", &w.z_upper),
            ] {
                if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                    return Err(NlpError::InvalidStart { what, index: i });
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
    let mut form = Formulation::new(problem, settings, &x0)?;
    let mut x0 = x0;
    form.fix(&mut x0);
    let print = settings.print_level;
    if print >= PrintLevel::Iterations {
        let fixed = form.nx - form.n_free();
        let _ = writeln!(
            log,
            "vdm interior-point solver: {} variables{}, {} constraints ({} inequalities)",
            form.nx,
            if fixed > 0 {
                format!(" ({fixed} fixed by equal bounds: constants of the iteration)")
            } else {
                String::new()
            },
            form.m,
            form.ns()
        );
    }
    if form.n_free() == 0 {
        // Nothing to optimise: the point is the bounds' and only its
        // feasibility is a question (IPOPT does the same).
        let mut g = vec![0.0; m];
        let feasible = form.user_g(&x0, &mut g)
            && (0..m).all(|i| {
                g[i] >= form.g_lower[i] - settings.constr_viol_tol
                    && g[i] <= form.g_upper[i] + settings.constr_viol_tol
            });
        let status = if feasible {
            Status::Solved
        } else {
            Status::Infeasible
        };
        return Ok((
            finish(&mut form, &x0, None, status, start, log, print),
            None,
        ));
    }
    let Some(y0) = form.internal_point(&x0) else {
        let sol = finish(
            &mut form,
            &x0,
            None,
            Status::EvaluationError,
            start,
            log,
            print,
        );
        return Ok((sol, None));
    };
    // Multipliers in internal units: lambda~ = lambda * df / dg, z~ = z * df / dx.
    let warm_mult = warm.map(|w| {
        let s = &form.scaling;
        let lam: Vec<f64> = (0..m).map(|i| w.lambda[i] * s.df / s.dg[i]).collect();
        let ny = form.n();
        let mut zl = vec![0.0; ny];
        let mut zu = vec![0.0; ny];
        for j in 0..n {
            if let Some(i) = form.internal_of(j) {
                zl[i] = w.z_lower[j] * s.df / s.dx[j];
                zu[i] = w.z_upper[j] * s.df / s.dx[j];
            }
        }
        for i in 0..m {
            if let Some(k) = form.slack_index_of_row(i) {
                zl[k] = (-lam[i]).max(0.0);
                zu[k] = lam[i].max(0.0);
            }
        }
        (lam, zl, zu)
    });
    let log_opt: Option<&mut dyn Write> = if print >= PrintLevel::Iterations {
        Some(log)
    } else {
        None
    };
    let result = {
        let key = reuse.as_ref().and_then(|_| KktKey::of(&form));
        let kept = match (reuse.as_deref_mut(), &key) {
            (Some(r), Some(k)) => r.take(k),
            _ => None,
        };
        let mut ipm = match Ipm::new(&mut form, settings.clone(), log_opt, start, false, kept) {
            Ok(ipm) => ipm,
            Err(_) => {
                let sol = finish(
                    &mut form,
                    &x0,
                    None,
                    Status::NumericalError,
                    start,
                    log,
                    print,
                );
                return Ok((sol, None));
            }
        };
        let status = match ipm.initialize(
            &y0,
            warm_mult
                .as_ref()
                .map(|(l, a, b)| (l.as_slice(), a.as_slice(), b.as_slice())),
        ) {
            Ok(()) => ipm.run(None),
            Err(s) => s,
        };
        let e = ipm.errors(0.0);
        let mut work = ipm.kkt.work();
        if let Some(k) = &ipm.resto_kkt {
            work = work + k.work();
        }
        let r = IpmResult {
            status,
            y: ipm.iterate.y.clone(),
            lam: ipm.iterate.lambda.clone(),
            zl: ipm.iterate.z_lower.clone(),
            zu: ipm.iterate.z_upper.clone(),
            iterations: ipm.iterations(),
            profile: ipm.counters.profile,
            mu: ipm.barrier.mu,
            opt: e.opt,
            dual: e.unscaled.1,
            compl: e.unscaled.2,
            work,
        };
        let kkt = ipm.kkt;
        (r, kkt, key)
    };
    let (result, kkt, key) = result;
    let status = result.status;
    let sol = finish(&mut form, &x0, Some(result), status, start, log, print);
    if want_kkt && status.is_success() {
        let mut kkt = kkt;
        kkt.reset();
        let at = KktAt::of_formulation(&mut form, settings, &sol, Some(kkt), key);
        return Ok((sol, Some(at)));
    }
    if let (Some(r), Some(key)) = (reuse, key) {
        r.keep(key, kkt);
    }
    Ok((sol, None))
}

/// What the iteration hands back.
struct IpmResult {
    status: Status,
    y: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    iterations: usize,
    profile: IterationProfile,
    mu: f64,
    opt: f64,
    dual: f64,
    compl: f64,
    /// The KKT systems' work (the restoration phase's included).
    work: KktWork,
}

/// Builds the [`Solution`] in user units (from `x0` if the iteration never
/// started) and writes the summary.
fn finish<P: Problem + ?Sized>(
    form: &mut Formulation<'_, P>,
    x0: &[f64],
    r: Option<IpmResult>,
    status: Status,
    start: Instant,
    log: &mut dyn Write,
    print: PrintLevel,
) -> Solution {
    let n = form.nx;
    let m = form.m;
    let mut x = x0.to_vec();
    let mut lambda = vec![0.0; m];
    let mut z_lower = vec![0.0; n];
    let mut z_upper = vec![0.0; n];
    let (mut iterations, mut mu, mut opt, mut dual, mut compl) =
        (0, 0.0, f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let mut profile = IterationProfile::default();
    let mut w = KktWork::default();
    if let Some(r) = &r {
        form.user_x(&r.y, &mut x);
        let s = &form.scaling;
        for i in 0..m {
            lambda[i] = r.lam[i] * s.dg[i] / s.df;
        }
        for j in 0..n {
            if let Some(i) = form.internal_of(j) {
                z_lower[j] = r.zl[i] * s.dx[j] / s.df;
                z_upper[j] = r.zu[i] * s.dx[j] / s.df;
            }
        }
        iterations = r.iterations;
        profile = r.profile;
        mu = r.mu;
        opt = r.opt;
        dual = r.dual;
        compl = r.compl;
        w = r.work;
    }
    // The fixed variables' multipliers, from the Lagrangian's gradient
    // (zero where it cannot be evaluated: the status says why).
    for (j, zl, zu) in form
        .fixed_bound_multipliers(&x, &lambda)
        .unwrap_or_default()
    {
        z_lower[j] = zl;
        z_upper[j] = zu;
    }
    let mut g = vec![f64::NAN; m];
    if !form.user_g(&x, &mut g) {
        g.iter_mut().for_each(|v| *v = f64::NAN);
    }
    let objective = form.user_f(&x).unwrap_or(f64::NAN);
    let mut viol = 0.0f64;
    for i in 0..m {
        let v = (form.g_lower[i] - g[i]).max(g[i] - form.g_upper[i]);
        viol = if v.is_nan() {
            f64::INFINITY
        } else {
            viol.max(v)
        };
    }
    for j in 0..n {
        viol = viol.max(form.x_lower[j] - x[j]).max(x[j] - form.x_upper[j]);
    }
    let total = start.elapsed();
    let used = form.eval_time + w.assembly + w.analysis + w.factorization + w.solves;
    let timings = Timings {
        total,
        function_evaluations: form.eval_time,
        kkt_assembly: w.assembly,
        analysis: w.analysis,
        factorization: w.factorization,
        solves: w.solves,
        other: total.saturating_sub(used),
        factorizations: w.factorizations,
        kkt_solves: w.kkt_solves,
        refinement_products: w.products,
        inaccurate_solves: w.inaccurate,
    };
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
        optimality_error: opt,
        iterations,
        profile,
        mu,
        objective_evaluations: form.n_f,
        constraint_evaluations: form.n_c,
        timings,
    };
    if print >= PrintLevel::Summary {
        write_summary(log, &sol);
    }
    sol
}
