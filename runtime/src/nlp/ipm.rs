//! The primal-dual interior-point iteration (Waechter & Biegler 2006): the
//! solver state (its parts are the types of `iterate.rs`), optimality
//! errors, the Newton step and the main loop.
//! Initialisation, the line search, the barrier update and the restoration
//! phase are further `impl` blocks in `init.rs`, `linesearch.rs`, `barrier.rs`
//! and `restoration.rs`.

use std::io::Write;
use std::time::Instant;

use super::formulation::Nlp;
use super::iterate::{BarrierState, Bounds, Counters, Iterate, SavedIterate, Step, Workspace};
use super::kkt::{inf_norm, KktError, KktSystem};
use super::linesearch::LineSearch;
use super::settings::{MuStrategy, Settings};
use super::status::Status;

/// Optimality measures of the current iterate.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Errors {
    /// Scaled optimality error (IPOPT's E_mu).
    pub opt: f64,
    /// Infinity norm of the Lagrangian gradient.
    pub dual: f64,
    /// Unscaled constraint violation, dual infeasibility and complementarity.
    pub unscaled: (f64, f64, f64),
}

/// Called at every iterate with the problem, y and c; returning true stops
/// the iteration (used by the restoration phase).
pub(crate) type Hook<'h, N> = &'h mut dyn FnMut(&mut N, &[f64], &[f64]) -> bool;

/// Per-iteration values for the log.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct StepInfo {
    /// Step length of the primal variables and `lambda`.
    pub alpha_pr: f64,
    /// Step length of the bound multipliers.
    pub alpha_du: f64,
    /// Number of trial points of the line search.
    pub ls: usize,
    /// How the step was accepted: `f`/`h` (Armijo / sufficient decrease),
    /// `F`/`H` (the same after a second-order correction), `T` (tiny step),
    /// `w`/`W` (watchdog trial / accepted), `s`/`S` (soft restoration),
    /// `r` (restoration phase), blank before the first step.
    pub tag: char,
    /// Infinity norm of the primal direction `dy`.
    pub dnorm: f64,
    /// Hessian regularisation `delta_w` of the factorisation (0: none).
    pub reg: f64,
}

/// Interior-point solver state for one [`Nlp`].
pub(crate) struct Ipm<'a, N: Nlp> {
    /// The problem in internal form.
    pub(super) nlp: &'a mut N,
    /// The solver options.
    pub(super) settings: Settings,
    /// Where the iteration log goes (`None`: no log).
    pub(super) log: Option<&'a mut dyn Write>,
    /// When the whole solve started (for `max_wall_time`; the restoration
    /// phase's inner solver shares it).
    pub(super) start: Instant,
    /// Whether this solver runs the restoration problem of an outer one.
    pub(super) is_resto: bool,
    /// Number of variables `y`.
    pub(super) n: usize,
    /// Number of constraints `c(y) = 0`.
    pub(super) m: usize,
    /// The variable bounds.
    pub(super) bounds: Bounds,
    /// The horizon variable's internal index (see [`Nlp::horizon`]).
    pub(super) horizon: Option<usize>,
    /// The positive variables' internal indices (see [`Nlp::positives`]).
    pub(super) positives: Vec<usize>,
    /// Row of each Jacobian entry (32-bit copies for the `J^T v` products).
    pub(super) jac_rows: Vec<u32>,
    /// Column of each Jacobian entry.
    pub(super) jac_cols: Vec<u32>,
    /// The current iterate, always evaluated.
    pub(super) iterate: Iterate,
    /// The trial point of the line search; swapped with `iterate` when
    /// accepted.
    pub(super) trial: Iterate,
    /// The Newton direction from `iterate`.
    pub(super) step: Step,
    /// Buffers for the KKT system, the dual residual and the second-order
    /// correction.
    pub(super) work: Workspace,
    /// The KKT system and its factorisation.
    pub(super) kkt: KktSystem,
    /// The KKT system of the restoration problem, kept between restoration
    /// phases (its pattern does not change).
    pub(super) resto_kkt: Option<KktSystem>,
    /// The barrier parameter and its update rule's state.
    pub(super) barrier: BarrierState,
    /// The filter, its bounds on theta and the line search's other state.
    pub(super) search: LineSearch,
    /// Iteration counts.
    pub(super) counters: Counters,
    /// The last iterate that met the acceptable tolerances (IPOPT keeps one
    /// too): returned when the line search and restoration later fail.
    pub(super) acceptable_point: Option<SavedIterate>,
    /// What the last step did, for the log line of the iterate it led to.
    pub(super) info: StepInfo,
}

impl<'a, N: Nlp> Ipm<'a, N> {
    /// Sets up the solver: copies bounds and patterns and builds the KKT
    /// system (or reuses `kkt` if given).
    pub fn new(
        nlp: &'a mut N,
        settings: Settings,
        log: Option<&'a mut dyn Write>,
        start: Instant,
        is_resto: bool,
        kkt: Option<KktSystem>,
    ) -> Result<Self, KktError> {
        let n = nlp.n();
        let m = nlp.m();
        let bounds = Bounds::new(nlp.lower(), nlp.upper());
        let horizon = nlp.horizon().filter(|&h| h < nlp.n());
        let positives: Vec<usize> = nlp.positives().into_iter().filter(|&j| j < n).collect();
        let (jr, jc) = nlp.jac_pattern();
        let (jr, jc) = (jr.to_vec(), jc.to_vec());
        let (hr, hc) = nlp.hess_pattern();
        let nh = hr.len();
        let kkt = match kkt {
            Some(k) if k.dim() == n + m => k,
            _ => {
                let bounded: Vec<bool> = bounds
                    .has_lower
                    .iter()
                    .zip(&bounds.has_upper)
                    .map(|(a, b)| *a || *b)
                    .collect();
                KktSystem::new(n, m, hr, hc, &jr, &jc, &bounded, nlp.stages())?
            }
        };
        // 32-bit copies for J^T products (the KKT system's indices fit).
        let to_u32 = |v: &[usize]| v.iter().map(|&i| i as u32).collect::<Vec<u32>>();
        let (jac_rows, jac_cols) = (to_u32(&jr), to_u32(&jc));
        let nj = jac_rows.len();
        let mu = settings.mu_init;
        let stall_window = settings.stall_window;
        let barrier = BarrierState {
            mu,
            tau: settings.tau_min.max(1.0 - mu),
            free_mode: settings.mu_strategy == MuStrategy::Adaptive,
            refs: Vec::new(),
            force_mu_decrease: false,
        };
        Ok(Self {
            nlp,
            settings,
            log,
            start,
            is_resto,
            n,
            m,
            bounds,
            horizon,
            positives,
            jac_rows,
            jac_cols,
            iterate: Iterate::zeros(n, m, nj),
            trial: Iterate::zeros(n, m, nj),
            step: Step::zeros(n, m),
            work: Workspace {
                hess: vec![0.0; nh],
                sigma: vec![0.0; n],
                rhs: vec![0.0; n + m],
                sol: vec![0.0; n + m],
                dual_residual: vec![0.0; n],
                dual_residual_current: false,
                soc_saved_step: Step::zeros(n, m),
                c_soc: vec![0.0; m],
                stall_steps: std::collections::VecDeque::with_capacity(stall_window + 1),
            },
            kkt,
            resto_kkt: None,
            barrier,
            search: LineSearch::default(),
            counters: Counters::default(),
            acceptable_point: None,
            info: StepInfo {
                tag: ' ',
                ..Default::default()
            },
        })
    }

    /// 1-norm of c (the filter's constraint violation).
    pub(super) fn theta(&self, c: &[f64]) -> f64 {
        c.iter().map(|v| v.abs()).sum()
    }

    /// out = J^T v for the Jacobian values `jac`.
    pub(super) fn jt_mult(&self, jac: &[f64], v: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for ((&a, &r), &c) in jac.iter().zip(&self.jac_rows).zip(&self.jac_cols) {
            out[c as usize] += a * v[r as usize];
        }
    }

    /// Barrier objective phi_mu at point y with objective f (infinity
    /// outside the bounds).
    pub(super) fn barrier_objective(&self, f: f64, y: &[f64]) -> f64 {
        super::restoration::barrier_value(
            f,
            y,
            &self.bounds,
            self.barrier.mu,
            self.settings.kappa_d * self.barrier.mu,
        )
    }

    /// Gradient of the barrier function at the current point, component j.
    pub(super) fn barrier_grad(&self, j: usize) -> f64 {
        let kd = self.settings.kappa_d * self.barrier.mu;
        let mut g = self.iterate.grad_f[j];
        if self.bounds.has_lower[j] {
            g -= self.barrier.mu / (self.iterate.y[j] - self.bounds.lower[j]);
            if !self.bounds.has_upper[j] {
                g += kd;
            }
        }
        if self.bounds.has_upper[j] {
            g += self.barrier.mu / (self.bounds.upper[j] - self.iterate.y[j]);
            if !self.bounds.has_lower[j] {
                g -= kd;
            }
        }
        g
    }

    /// Optimality errors at the current iterate for barrier parameter `mu`.
    pub(super) fn errors(&mut self, mu: f64) -> Errors {
        let mut rd = std::mem::take(&mut self.work.dual_residual);
        self.jt_mult(&self.iterate.jac_c, &self.iterate.lambda, &mut rd);
        for j in 0..self.n {
            rd[j] += self.iterate.grad_f[j] - self.iterate.z_lower[j] + self.iterate.z_upper[j];
        }
        self.work.dual_residual = rd;
        self.work.dual_residual_current = true;
        self.errors_with_dual_residual(mu)
    }

    /// As [`Ipm::errors`] with the dual residual that the last call of
    /// `errors` left, for another `mu` at the same point (the barrier
    /// update's loop: J^T lambda, the costly part, is the same).
    pub(super) fn errors_with_dual_residual(&mut self, mu: f64) -> Errors {
        let rd = std::mem::take(&mut self.work.dual_residual);
        let mut compl = 0.0f64;
        let mut compl0 = 0.0f64;
        let mut z1 = 0.0;
        for j in 0..self.n {
            if self.bounds.has_lower[j] {
                let p = (self.iterate.y[j] - self.bounds.lower[j]) * self.iterate.z_lower[j];
                compl = compl.max((p - mu).abs());
                compl0 = compl0.max(p.abs());
                z1 += self.iterate.z_lower[j].abs();
            }
            if self.bounds.has_upper[j] {
                let p = (self.bounds.upper[j] - self.iterate.y[j]) * self.iterate.z_upper[j];
                compl = compl.max((p - mu).abs());
                compl0 = compl0.max(p.abs());
                z1 += self.iterate.z_upper[j].abs();
            }
        }
        let lam1: f64 = self.iterate.lambda.iter().map(|v| v.abs()).sum();
        let smax = self.settings.s_max;
        let s_d = smax.max((lam1 + z1) / ((self.m + self.bounds.count).max(1) as f64)) / smax;
        let s_c = smax.max(z1 / (self.bounds.count.max(1) as f64)) / smax;
        let primal = inf_norm(&self.iterate.c);
        let dual = inf_norm(&rd);
        let opt = (dual / s_d).max(primal).max(compl / s_c);
        let unscaled = self.nlp.unscaled_errors(&self.iterate.c, &rd, compl0);
        self.work.dual_residual = rd;
        Errors {
            opt,
            dual,
            unscaled,
        }
    }

    /// Sigma = Z_L / (y - y_L) + Z_U / (y_U - y).
    pub(super) fn compute_sigma(&mut self) {
        for j in 0..self.n {
            let mut s = 0.0;
            if self.bounds.has_lower[j] {
                s += self.iterate.z_lower[j] / (self.iterate.y[j] - self.bounds.lower[j]);
            }
            if self.bounds.has_upper[j] {
                s += self.iterate.z_upper[j] / (self.bounds.upper[j] - self.iterate.y[j]);
            }
            self.work.sigma[j] = s;
        }
    }

    /// Newton step for barrier parameter `mu` with the current factorisation;
    /// the constraint part of the right-hand side is `-c_rhs`.
    pub(super) fn solve_step(&mut self, mu: f64, c_rhs: Option<&[f64]>) -> bool {
        let mut jtl = std::mem::take(&mut self.step.dy);
        self.jt_mult(&self.iterate.jac_c, &self.iterate.lambda, &mut jtl);
        let saved_mu = self.barrier.mu;
        self.barrier.mu = mu;
        for j in 0..self.n {
            self.work.rhs[j] = -(self.barrier_grad(j) + jtl[j]);
        }
        self.barrier.mu = saved_mu;
        self.step.dy = jtl;
        let c = c_rhs.unwrap_or(&self.iterate.c);
        for i in 0..self.m {
            self.work.rhs[self.n + i] = -c[i];
        }
        if !self
            .kkt
            .solve(&self.work.rhs, &mut self.work.sol, &self.settings)
        {
            return false;
        }
        self.step.dy.copy_from_slice(&self.work.sol[..self.n]);
        self.step.dlambda.copy_from_slice(&self.work.sol[self.n..]);
        for j in 0..self.n {
            self.step.dz_lower[j] = if self.bounds.has_lower[j] {
                let s = self.iterate.y[j] - self.bounds.lower[j];
                mu / s - self.iterate.z_lower[j] - self.iterate.z_lower[j] / s * self.step.dy[j]
            } else {
                0.0
            };
            self.step.dz_upper[j] = if self.bounds.has_upper[j] {
                let s = self.bounds.upper[j] - self.iterate.y[j];
                mu / s - self.iterate.z_upper[j] + self.iterate.z_upper[j] / s * self.step.dy[j]
            } else {
                0.0
            };
        }
        true
    }

    /// Records whether this iteration's line search `cut` the step, and its
    /// primal step length, and says whether the last `stall_window`
    /// iterations stalled: half of them cut, or their steps together less
    /// than [`STALL_STEP_SUM`] of one full step (see [`Status::Stalled`]).
    fn stalled(&mut self, cut: bool) -> bool {
        let w = self.settings.stall_window;
        if w == 0 {
            return false;
        }
        let jammed = steps_window_push(&mut self.work.stall_steps, self.info.alpha_pr, w);
        let c = &mut self.counters;
        let stalled;
        (c.stall_bits, stalled) = stall_window_push(c.stall_bits, cut, w);
        c.iter >= w && (stalled || jammed)
    }

    /// Largest step in (0, 1] keeping y + alpha d at least (1 - tau) of its
    /// distance to the bounds; the horizon variable ([`Nlp::horizon`]) at
    /// least `1 - horizon_step_fraction` of its own, and each positive
    /// variable ([`Nlp::positives`]) at least `1 - tau` of its own.
    pub(super) fn max_step_primal(&self, d: &[f64], tau: f64) -> f64 {
        let mut a = 1.0f64;
        for j in 0..self.n {
            if self.bounds.has_lower[j] && d[j] < 0.0 {
                a = a.min(-tau * (self.iterate.y[j] - self.bounds.lower[j]) / d[j]);
            }
            if self.bounds.has_upper[j] && d[j] > 0.0 {
                a = a.min(tau * (self.bounds.upper[j] - self.iterate.y[j]) / d[j]);
            }
        }
        if let Some(h) = self
            .horizon
            .filter(|&h| d[h] < 0.0 && self.iterate.y[h] > 0.0)
        {
            let fraction = self.settings.horizon_step_fraction.min(tau);
            a = a.min(-fraction * self.iterate.y[h] / d[h]);
        }
        for &j in &self.positives {
            if d[j] < 0.0 && self.iterate.y[j] > 0.0 {
                a = a.min(-tau * self.iterate.y[j] / d[j]);
            }
        }
        a
    }

    /// Largest step in (0, 1] keeping the bound multipliers positive.
    pub(super) fn max_step_dual(&self, tau: f64) -> f64 {
        let mut a = 1.0f64;
        for j in 0..self.n {
            if self.bounds.has_lower[j] && self.step.dz_lower[j] < 0.0 {
                a = a.min(-tau * self.iterate.z_lower[j] / self.step.dz_lower[j]);
            }
            if self.bounds.has_upper[j] && self.step.dz_upper[j] < 0.0 {
                a = a.min(-tau * self.iterate.z_upper[j] / self.step.dz_upper[j]);
            }
        }
        a
    }

    /// Average complementarity.
    pub(super) fn avg_compl(&self) -> f64 {
        if self.bounds.count == 0 {
            return 0.0;
        }
        let mut s = 0.0;
        for j in 0..self.n {
            if self.bounds.has_lower[j] {
                s += (self.iterate.y[j] - self.bounds.lower[j]) * self.iterate.z_lower[j];
            }
            if self.bounds.has_upper[j] {
                s += (self.bounds.upper[j] - self.iterate.y[j]) * self.iterate.z_upper[j];
            }
        }
        s / self.bounds.count as f64
    }

    fn converged(&self, e: &Errors) -> bool {
        let (v, d, c) = e.unscaled;
        e.opt <= self.settings.tol
            && v <= self.settings.constr_viol_tol
            && d <= self.settings.dual_inf_tol
            && c <= self.settings.compl_inf_tol
    }

    fn acceptable(&self, e: &Errors) -> bool {
        let (v, d, c) = e.unscaled;
        e.opt <= self.settings.acceptable_tol
            && v <= self.settings.acceptable_constr_viol_tol
            && d <= self.settings.acceptable_dual_inf_tol
            && c <= self.settings.acceptable_compl_inf_tol
    }

    /// Total iterations including restoration phases.
    pub fn iterations(&self) -> usize {
        self.counters.iter + self.counters.resto_iters
    }

    /// The main loop. Returns how it ended; the iterate stays in `self`.
    /// When the line search, restoration or the factorisation fail (or the
    /// iterates stall) after an acceptable iterate was seen, that iterate is
    /// restored and the status is `Acceptable`, as IPOPT does.
    pub fn run(&mut self, hook: Option<Hook<'_, N>>) -> Status {
        let status = self.iterate_until_done(hook);
        let failed = matches!(
            status,
            Status::RestorationFailed
                | Status::StepTooSmall
                | Status::Stalled
                | Status::NumericalError
        );
        if failed && !self.is_resto {
            if let Some(p) = self.acceptable_point.take() {
                if let Some(log) = self.log.as_mut() {
                    let _ = writeln!(log, "{status:?} after iteration {}: restoring the acceptable point of iteration {}", self.counters.iter, p.iter);
                }
                self.iterate = p.iterate;
                return Status::Acceptable;
            }
        }
        status
    }

    /// The iterations: test the current iterate, compute the step, search
    /// along it; until a stopping test holds.
    fn iterate_until_done(&mut self, mut hook: Option<Hook<'_, N>>) -> Status {
        loop {
            let e0 = self.errors(0.0);
            self.log_iteration(&e0);
            self.info = StepInfo {
                tag: ' ',
                ..Default::default()
            };
            if let Some(h) = hook.as_mut() {
                if h(self.nlp, &self.iterate.y, &self.iterate.c) {
                    return Status::Solved;
                }
            }
            if self.converged(&e0) {
                return Status::Solved;
            }
            if self.acceptable(&e0) {
                if !self.is_resto {
                    let iter = self.counters.iter;
                    match &mut self.acceptable_point {
                        Some(p) => {
                            p.iter = iter;
                            p.iterate.clone_from(&self.iterate);
                        }
                        None => {
                            self.acceptable_point = Some(SavedIterate {
                                iter,
                                iterate: self.iterate.clone(),
                            })
                        }
                    }
                }
                self.counters.acceptable += 1;
                if self.counters.acceptable >= self.settings.acceptable_iter {
                    return Status::Acceptable;
                }
            } else {
                self.counters.acceptable = 0;
            }
            if self.iterations() >= self.settings.max_iter {
                return Status::MaxIterations;
            }
            if self.start.elapsed().as_secs_f64() >= self.settings.max_wall_time {
                return Status::MaxTime;
            }
            if let Some(stop) = &self.settings.stop {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Status::Interrupted;
                }
            }
            if self.nlp.unscaled_objective(self.iterate.f) < -1e20
                && e0.unscaled.0 <= self.settings.constr_viol_tol
            {
                return Status::Unbounded;
            }
            if inf_norm(&self.iterate.y) > self.settings.diverging_iterates_tol {
                return Status::Diverging;
            }
            self.update_barrier_before_step(&e0);
            if !self.nlp.hess(
                &self.iterate.y,
                1.0,
                &self.iterate.lambda,
                &mut self.work.hess,
            ) {
                return Status::EvaluationError;
            }
            self.compute_sigma();
            self.kkt
                .assemble(&self.work.hess, &self.work.sigma, &self.iterate.jac_c);
            if self
                .kkt
                .factorize_corrected(&self.settings, self.barrier.mu)
                .is_err()
            {
                return Status::NumericalError;
            }
            self.info.reg = self.kkt.delta_w;
            if self.kkt.delta_w > 0.0 {
                self.counters.profile.regularised += 1;
            }
            if self.barrier.free_mode && !self.probing_mu() {
                return Status::NumericalError;
            }
            if !self.solve_step(self.barrier.mu, None) {
                return Status::NumericalError;
            }
            self.info.dnorm = inf_norm(&self.step.dy);
            let tiny_before = self.search.tiny_steps;
            let searched = self.line_search();
            let cut = self.info.ls >= super::status::CUT_STEP_TRIALS;
            if cut {
                self.counters.profile.cut_steps += 1;
            }
            if self.search.tiny_steps == tiny_before {
                self.search.tiny_steps = 0;
            } else if self.search.tiny_steps >= 2
                && self.barrier.mu <= self.smallest_mu() * (1.0 + 1e-12)
            {
                // Repeated tiny steps with mu at its smallest: nothing more to
                // gain. Report Acceptable if the acceptable tolerances hold
                // (e.g. the scaled error is met but an unscaled one is not).
                self.counters.iter += 1;
                let e = self.errors(0.0);
                return if self.acceptable(&e) {
                    Status::Acceptable
                } else {
                    Status::StepTooSmall
                };
            }
            if !searched {
                if self.barrier.free_mode {
                    self.switch_to_fixed_mode();
                    self.counters.iter += 1;
                    continue;
                }
                if self.is_resto || !self.settings.restoration {
                    return Status::RestorationFailed;
                }
                if let Some(status) = self.restoration() {
                    return status;
                }
            }
            self.counters.iter += 1;
            // After the tests that end next to a solution and after a
            // restoration phase the failed line search asked for.
            if self.stalled(cut) {
                return Status::Stalled;
            }
        }
    }
}

/// The primal steps of a stall window that add up to less than this are a
/// stall: the fraction to the boundary holds every step to a small part of
/// its length. On corner90_lsd from the kinematic solution on 200 intervals
/// (`mu_init` 2e-5) the steps were held at 1.1e-3 from iteration 94 to the
/// iteration limit of 1000, the same variable blocking each one; the
/// slowest lap refinement that converged took steps of 0.02-0.2 for 100
/// iterations.
const STALL_STEP_SUM: f64 = 0.5;

/// The stall test's window of primal step lengths `steps` after one more
/// iteration's `alpha`, and whether the last `w` add up to less than
/// [`STALL_STEP_SUM`] (only once there are `w`).
fn steps_window_push(steps: &mut std::collections::VecDeque<f64>, alpha: f64, w: usize) -> bool {
    steps.push_back(alpha);
    if steps.len() > w {
        steps.pop_front();
    }
    w > 0 && steps.len() == w && steps.iter().sum::<f64>() < STALL_STEP_SUM
}

/// The stall test's window `bits` (bit k: the iteration k back cut its
/// step) after one more iteration, and whether half of the last `w` cut (a
/// window that is not full yet counts its missing iterations as not cut;
/// the solver asks only once `w` iterations are done).
fn stall_window_push(bits: u128, cut: bool, w: usize) -> (u128, bool) {
    let mask = if w >= 128 {
        u128::MAX
    } else {
        (1u128 << w) - 1
    };
    let bits = ((bits << 1) | u128::from(cut)) & mask;
    (bits, w > 0 && 2 * bits.count_ones() as usize >= w)
}

#[cfg(test)]
mod tests {
    use super::{stall_window_push, steps_window_push};

    /// Feeds `steps` through a window of `w` and returns the first
    /// iteration (0-based) at which their sum reports a stall.
    fn first_jam(steps: impl Iterator<Item = f64>, w: usize) -> Option<usize> {
        let mut window = std::collections::VecDeque::new();
        steps
            .enumerate()
            .find(|&(_, a)| steps_window_push(&mut window, a, w))
            .map(|(k, _)| k)
    }

    #[test]
    fn a_stall_is_also_a_window_of_steps_held_short() {
        // Every step held at 1.1e-3 (the jammed corner90_lsd start): as
        // soon as the window is full.
        assert_eq!(first_jam(std::iter::repeat_n(1.1e-3, 300), 100), Some(99));
        // Steps of 0.02-0.2 (a slow lap refinement that converged): never.
        let slow = (0..1000).map(|k| 0.02 + 0.18 * ((k % 7) as f64 / 6.0));
        assert_eq!(first_jam(slow, 100), None);
        // Short steps after full ones: only once the full ones have left
        // the window.
        let after = (0..400).map(|k| if k < 50 { 1.0 } else { 1e-3 });
        assert_eq!(first_jam(after, 100), Some(149));
        // Off.
        assert_eq!(first_jam(std::iter::repeat_n(0.0, 300), 0), None);
    }

    /// Feeds `cuts` through a window of `w` and returns the first iteration
    /// (0-based) at which it reports a stall.
    fn first_stall(cuts: impl Iterator<Item = bool>, w: usize) -> Option<usize> {
        let mut bits = 0;
        for (k, cut) in cuts.enumerate() {
            let stalled;
            (bits, stalled) = stall_window_push(bits, cut, w);
            if stalled {
                return Some(k);
            }
        }
        None
    }

    #[test]
    fn a_stall_is_half_the_window_cut() {
        // Every step cut: the 50th of a window of 100.
        assert_eq!(first_stall(std::iter::repeat_n(true, 300), 100), Some(49));
        // Ten cut, then three watchdog trials not (the crawl of a lap's
        // refinement): a stall.
        let crawl = (0..300).map(|k| k % 13 < 10);
        assert!(first_stall(crawl, 100).is_some());
        // Two in five cut: never; nor a few scattered cuts.
        assert_eq!(first_stall((0..1000).map(|k| k % 5 < 2), 100), None);
        assert_eq!(first_stall((0..1000).map(|k| k % 37 == 0), 100), None);
        // The whole width of the ring, and off.
        assert_eq!(first_stall(std::iter::repeat_n(true, 300), 128), Some(63));
        assert_eq!(first_stall(std::iter::repeat_n(true, 300), 0), None);
    }
}
