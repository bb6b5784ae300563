//! The primal-dual interior-point iteration (Waechter & Biegler 2006): state,
//! optimality errors, the Newton step and the main loop.
//! Initialisation, the line search, the barrier update and the restoration
//! phase are further `impl` blocks in `init.rs`, `linesearch.rs`, `barrier.rs`
//! and `restoration.rs`.

use std::io::Write;
use std::time::Instant;

use super::formulation::Nlp;
use super::kkt::{inf_norm, KktError, KktSystem};
use super::linesearch::Filter;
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
    pub alpha_pr: f64,
    pub alpha_du: f64,
    pub ls: usize,
    pub tag: char,
    pub dnorm: f64,
    pub reg: f64,
}

/// Interior-point solver state for one [`Nlp`].
pub(crate) struct Ipm<'a, N: Nlp> {
    pub(super) nlp: &'a mut N,
    pub(super) set: Settings,
    pub(super) log: Option<&'a mut dyn Write>,
    pub(super) start: Instant,
    pub(super) is_resto: bool,
    pub(super) n: usize,
    pub(super) m: usize,
    pub(super) lo: Vec<f64>,
    pub(super) up: Vec<f64>,
    pub(super) has_lo: Vec<bool>,
    pub(super) has_up: Vec<bool>,
    pub(super) n_bounds: usize,
    pub(super) jr: Vec<u32>,
    pub(super) jc: Vec<u32>,
    pub(super) y: Vec<f64>,
    pub(super) lam: Vec<f64>,
    pub(super) zl: Vec<f64>,
    pub(super) zu: Vec<f64>,
    pub(super) f: f64,
    pub(super) grad: Vec<f64>,
    pub(super) c: Vec<f64>,
    pub(super) jac: Vec<f64>,
    pub(super) hess: Vec<f64>,
    pub(super) rd: Vec<f64>,
    /// `rd` is the dual residual of the objective in use (set by `errors`,
    /// cleared when the objective changes with mu). Only the barrier update
    /// reads it, right after the iteration's first `errors`, before the
    /// point moves.
    pub(super) rd_current: bool,
    pub(super) dy: Vec<f64>,
    pub(super) dlam: Vec<f64>,
    pub(super) dzl: Vec<f64>,
    pub(super) dzu: Vec<f64>,
    pub(super) y_t: Vec<f64>,
    pub(super) c_t: Vec<f64>,
    pub(super) grad_t: Vec<f64>,
    pub(super) jac_t: Vec<f64>,
    pub(super) f_t: f64,
    pub(super) rhs: Vec<f64>,
    pub(super) sol: Vec<f64>,
    pub(super) sigma: Vec<f64>,
    pub(super) soc_save: Vec<f64>,
    pub(super) c_soc: Vec<f64>,
    pub(super) kkt: KktSystem,
    pub(super) resto_kkt: Option<KktSystem>,
    pub(super) mu: f64,
    pub(super) tau: f64,
    pub(super) filter: Filter,
    pub(super) theta_max: f64,
    pub(super) theta_min: f64,
    pub(super) iter: usize,
    pub(super) acceptable_count: usize,
    /// The last iterate that met the acceptable tolerances (IPOPT keeps one
    /// too): returned when the line search and restoration later fail.
    pub(super) acceptable_point: Option<Snapshot>,
    pub(super) free_mode: bool,
    pub(super) refs: Vec<f64>,
    pub(super) force_mu_decrease: bool,
    pub(super) tiny_steps: usize,
    pub(super) shortened: usize,
    pub(super) watchdog: Option<super::linesearch::Watchdog>,
    /// Soft restoration steps taken in a row (`None`: not in the phase).
    pub(super) soft_resto: Option<usize>,
    pub(super) info: StepInfo,
    pub(super) last_errors: Errors,
    /// Iterations spent in restoration phases.
    pub(super) resto_iters: usize,
}

impl<'a, N: Nlp> Ipm<'a, N> {
    /// Sets up the solver: copies bounds and patterns and builds the KKT
    /// system (or reuses `kkt` if given).
    pub fn new(
        nlp: &'a mut N,
        set: Settings,
        log: Option<&'a mut dyn Write>,
        start: Instant,
        is_resto: bool,
        kkt: Option<KktSystem>,
    ) -> Result<Self, KktError> {
        let n = nlp.n();
        let m = nlp.m();
        let lo = nlp.lower().to_vec();
        let up = nlp.upper().to_vec();
        let has_lo: Vec<bool> = lo.iter().map(|v| v.is_finite()).collect();
        let has_up: Vec<bool> = up.iter().map(|v| v.is_finite()).collect();
        let n_bounds =
            has_lo.iter().filter(|b| **b).count() + has_up.iter().filter(|b| **b).count();
        let (jr, jc) = nlp.jac_pattern();
        let (jr, jc) = (jr.to_vec(), jc.to_vec());
        let (hr, hc) = nlp.hess_pattern();
        let nh = hr.len();
        let kkt = match kkt {
            Some(k) if k.dim() == n + m => k,
            _ => {
                let bounded: Vec<bool> =
                    has_lo.iter().zip(&has_up).map(|(a, b)| *a || *b).collect();
                KktSystem::new(n, m, hr, hc, &jr, &jc, &bounded, nlp.stages())?
            }
        };
        // 32-bit copies for J^T products (the KKT system's indices fit).
        let to_u32 = |v: &[usize]| v.iter().map(|&i| i as u32).collect::<Vec<u32>>();
        let (jr, jc) = (to_u32(&jr), to_u32(&jc));
        let nj = jr.len();
        let mu = set.mu_init;
        let free_mode = set.mu_strategy == MuStrategy::Adaptive;
        Ok(Self {
            nlp,
            tau: set.tau_min.max(1.0 - mu),
            set,
            log,
            start,
            is_resto,
            n,
            m,
            lo,
            up,
            has_lo,
            has_up,
            n_bounds,
            jr,
            jc,
            y: vec![0.0; n],
            lam: vec![0.0; m],
            zl: vec![0.0; n],
            zu: vec![0.0; n],
            f: 0.0,
            grad: vec![0.0; n],
            c: vec![0.0; m],
            jac: vec![0.0; nj],
            hess: vec![0.0; nh],
            rd: vec![0.0; n],
            rd_current: false,
            dy: vec![0.0; n],
            dlam: vec![0.0; m],
            dzl: vec![0.0; n],
            dzu: vec![0.0; n],
            y_t: vec![0.0; n],
            c_t: vec![0.0; m],
            grad_t: vec![0.0; n],
            jac_t: vec![0.0; nj],
            f_t: 0.0,
            rhs: vec![0.0; n + m],
            sol: vec![0.0; n + m],
            sigma: vec![0.0; n],
            soc_save: vec![0.0; 3 * n + m],
            c_soc: vec![0.0; m],
            kkt,
            resto_kkt: None,
            mu,
            filter: Filter::new(),
            theta_max: 0.0,
            theta_min: 0.0,
            iter: 0,
            acceptable_count: 0,
            acceptable_point: None,
            free_mode,
            refs: Vec::new(),
            force_mu_decrease: false,
            tiny_steps: 0,
            shortened: 0,
            watchdog: None,
            soft_resto: None,
            info: StepInfo {
                tag: ' ',
                ..Default::default()
            },
            last_errors: Errors::default(),
            resto_iters: 0,
        })
    }

    /// 1-norm of c (the filter's constraint violation).
    pub(super) fn theta(&self, c: &[f64]) -> f64 {
        c.iter().map(|v| v.abs()).sum()
    }

    /// out = J^T v for the Jacobian values `jac`.
    pub(super) fn jt_mult(&self, jac: &[f64], v: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|o| *o = 0.0);
        for ((&a, &r), &c) in jac.iter().zip(&self.jr).zip(&self.jc) {
            out[c as usize] += a * v[r as usize];
        }
    }

    /// Barrier function at point y with objective f (infinity outside the bounds).
    pub(super) fn barrier(&self, f: f64, y: &[f64]) -> f64 {
        super::restoration::barrier_value(
            f,
            y,
            &self.lo,
            &self.up,
            &self.has_lo,
            &self.has_up,
            self.mu,
            self.set.kappa_d * self.mu,
        )
    }

    /// Gradient of the barrier function at the current point, component j.
    pub(super) fn barrier_grad(&self, j: usize) -> f64 {
        let kd = self.set.kappa_d * self.mu;
        let mut g = self.grad[j];
        if self.has_lo[j] {
            g -= self.mu / (self.y[j] - self.lo[j]);
            if !self.has_up[j] {
                g += kd;
            }
        }
        if self.has_up[j] {
            g += self.mu / (self.up[j] - self.y[j]);
            if !self.has_lo[j] {
                g -= kd;
            }
        }
        g
    }

    /// Optimality errors at the current iterate for barrier parameter `mu`.
    pub(super) fn errors(&mut self, mu: f64) -> Errors {
        let mut rd = std::mem::take(&mut self.rd);
        self.jt_mult(&self.jac, &self.lam, &mut rd);
        for j in 0..self.n {
            rd[j] += self.grad[j] - self.zl[j] + self.zu[j];
        }
        self.rd = rd;
        self.rd_current = true;
        self.errors_with_dual_residual(mu)
    }

    /// As [`Ipm::errors`] with the dual residual `rd` that the last call of
    /// `errors` left, for another `mu` at the same point (the barrier
    /// update's loop: J^T lambda, the costly part, is the same).
    pub(super) fn errors_with_dual_residual(&mut self, mu: f64) -> Errors {
        let rd = std::mem::take(&mut self.rd);
        let mut compl = 0.0f64;
        let mut compl0 = 0.0f64;
        let mut z1 = 0.0;
        for j in 0..self.n {
            if self.has_lo[j] {
                let p = (self.y[j] - self.lo[j]) * self.zl[j];
                compl = compl.max((p - mu).abs());
                compl0 = compl0.max(p.abs());
                z1 += self.zl[j].abs();
            }
            if self.has_up[j] {
                let p = (self.up[j] - self.y[j]) * self.zu[j];
                compl = compl.max((p - mu).abs());
                compl0 = compl0.max(p.abs());
                z1 += self.zu[j].abs();
            }
        }
        let lam1: f64 = self.lam.iter().map(|v| v.abs()).sum();
        let smax = self.set.s_max;
        let s_d = smax.max((lam1 + z1) / ((self.m + self.n_bounds).max(1) as f64)) / smax;
        let s_c = smax.max(z1 / (self.n_bounds.max(1) as f64)) / smax;
        let primal = inf_norm(&self.c);
        let dual = inf_norm(&rd);
        let opt = (dual / s_d).max(primal).max(compl / s_c);
        let unscaled = self.nlp.unscaled_errors(&self.c, &rd, compl0);
        self.rd = rd;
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
            if self.has_lo[j] {
                s += self.zl[j] / (self.y[j] - self.lo[j]);
            }
            if self.has_up[j] {
                s += self.zu[j] / (self.up[j] - self.y[j]);
            }
            self.sigma[j] = s;
        }
    }

    /// Newton step for barrier parameter `mu` with the current factorisation;
    /// the constraint part of the right-hand side is `-c_rhs`.
    pub(super) fn solve_step(&mut self, mu: f64, c_rhs: Option<&[f64]>) -> bool {
        let mut jtl = std::mem::take(&mut self.dy);
        self.jt_mult(&self.jac, &self.lam, &mut jtl);
        let saved_mu = self.mu;
        self.mu = mu;
        for j in 0..self.n {
            self.rhs[j] = -(self.barrier_grad(j) + jtl[j]);
        }
        self.mu = saved_mu;
        self.dy = jtl;
        let c = c_rhs.unwrap_or(&self.c);
        for i in 0..self.m {
            self.rhs[self.n + i] = -c[i];
        }
        if !self.kkt.solve(&self.rhs, &mut self.sol, &self.set) {
            return false;
        }
        self.dy.copy_from_slice(&self.sol[..self.n]);
        self.dlam.copy_from_slice(&self.sol[self.n..]);
        for j in 0..self.n {
            self.dzl[j] = if self.has_lo[j] {
                let s = self.y[j] - self.lo[j];
                mu / s - self.zl[j] - self.zl[j] / s * self.dy[j]
            } else {
                0.0
            };
            self.dzu[j] = if self.has_up[j] {
                let s = self.up[j] - self.y[j];
                mu / s - self.zu[j] + self.zu[j] / s * self.dy[j]
            } else {
                0.0
            };
        }
        true
    }

    /// Largest step in (0, 1] keeping y + alpha d at least (1 - tau) of its
    /// distance to the bounds.
    pub(super) fn max_step_primal(&self, d: &[f64], tau: f64) -> f64 {
        let mut a = 1.0f64;
        for j in 0..self.n {
            if self.has_lo[j] && d[j] < 0.0 {
                a = a.min(-tau * (self.y[j] - self.lo[j]) / d[j]);
            }
            if self.has_up[j] && d[j] > 0.0 {
                a = a.min(tau * (self.up[j] - self.y[j]) / d[j]);
            }
        }
        a
    }

    /// Largest step in (0, 1] keeping the bound multipliers positive.
    pub(super) fn max_step_dual(&self, tau: f64) -> f64 {
        let mut a = 1.0f64;
        for j in 0..self.n {
            if self.has_lo[j] && self.dzl[j] < 0.0 {
                a = a.min(-tau * self.zl[j] / self.dzl[j]);
            }
            if self.has_up[j] && self.dzu[j] < 0.0 {
                a = a.min(-tau * self.zu[j] / self.dzu[j]);
            }
        }
        a
    }

    /// Average complementarity.
    pub(super) fn avg_compl(&self) -> f64 {
        if self.n_bounds == 0 {
            return 0.0;
        }
        let mut s = 0.0;
        for j in 0..self.n {
            if self.has_lo[j] {
                s += (self.y[j] - self.lo[j]) * self.zl[j];
            }
            if self.has_up[j] {
                s += (self.up[j] - self.y[j]) * self.zu[j];
            }
        }
        s / self.n_bounds as f64
    }

    fn converged(&self, e: &Errors) -> bool {
        let (v, d, c) = e.unscaled;
        e.opt <= self.set.tol
            && v <= self.set.constr_viol_tol
            && d <= self.set.dual_inf_tol
            && c <= self.set.compl_inf_tol
    }

    fn acceptable(&self, e: &Errors) -> bool {
        let (v, d, c) = e.unscaled;
        e.opt <= self.set.acceptable_tol
            && v <= self.set.acceptable_constr_viol_tol
            && d <= self.set.acceptable_dual_inf_tol
            && c <= self.set.acceptable_compl_inf_tol
    }

    /// Total iterations including restoration phases.
    pub fn iterations(&self) -> usize {
        self.iter + self.resto_iters
    }

    /// The main loop. Returns how it ended; the iterate stays in `self`.
    /// When the line search, restoration or the factorisation fail after an
    /// acceptable iterate was seen, that iterate is restored and the status is
    /// `Acceptable`, as IPOPT does.
    pub fn run(&mut self, hook: Option<Hook<'_, N>>) -> Status {
        let status = self.iterate(hook);
        let failed = matches!(
            status,
            Status::RestorationFailed | Status::StepTooSmall | Status::NumericalError
        );
        if failed && !self.is_resto {
            if let Some(p) = self.acceptable_point.take() {
                p.restore(self);
                if let Some(log) = self.log.as_mut() {
                    let _ = writeln!(log, "{status:?} after iteration {}: restoring the acceptable point of iteration {}", self.iter, p.iter);
                }
                return Status::Acceptable;
            }
        }
        status
    }

    fn iterate(&mut self, mut hook: Option<Hook<'_, N>>) -> Status {
        loop {
            let e0 = self.errors(0.0);
            self.last_errors = e0;
            self.log_iteration(&e0);
            self.info = StepInfo {
                tag: ' ',
                ..Default::default()
            };
            if let Some(h) = hook.as_mut() {
                if h(self.nlp, &self.y, &self.c) {
                    return Status::Solved;
                }
            }
            if self.converged(&e0) {
                return Status::Solved;
            }
            if self.acceptable(&e0) {
                if !self.is_resto {
                    let mut p = self.acceptable_point.take().unwrap_or_else(Snapshot::empty);
                    p.save(self);
                    self.acceptable_point = Some(p);
                }
                self.acceptable_count += 1;
                if self.acceptable_count >= self.set.acceptable_iter {
                    return Status::Acceptable;
                }
            } else {
                self.acceptable_count = 0;
            }
            if self.iterations() >= self.set.max_iter {
                return Status::MaxIterations;
            }
            if self.start.elapsed().as_secs_f64() >= self.set.max_wall_time {
                return Status::MaxTime;
            }
            if let Some(stop) = &self.set.stop {
                if stop.load(std::sync::atomic::Ordering::Relaxed) {
                    return Status::Interrupted;
                }
            }
            if self.nlp.unscaled_objective(self.f) < -1e20
                && e0.unscaled.0 <= self.set.constr_viol_tol
            {
                return Status::Unbounded;
            }
            if inf_norm(&self.y) > self.set.diverging_iterates_tol {
                return Status::Diverging;
            }
            self.update_barrier_before_step(&e0);
            if !self.nlp.hess(&self.y, 1.0, &self.lam, &mut self.hess) {
                return Status::EvaluationError;
            }
            self.compute_sigma();
            self.kkt.assemble(&self.hess, &self.sigma, &self.jac);
            if self.kkt.factorize_corrected(&self.set, self.mu).is_err() {
                return Status::NumericalError;
            }
            self.info.reg = self.kkt.delta_w;
            if self.free_mode && !self.probing_mu() {
                return Status::NumericalError;
            }
            if !self.solve_step(self.mu, None) {
                return Status::NumericalError;
            }
            self.info.dnorm = inf_norm(&self.dy);
            let tiny_before = self.tiny_steps;
            let searched = self.line_search();
            if self.tiny_steps == tiny_before {
                self.tiny_steps = 0;
            } else if self.tiny_steps >= 2 && self.mu <= self.smallest_mu() * (1.0 + 1e-12) {
                // Repeated tiny steps with mu at its smallest: nothing more to
                // gain. Report Acceptable if the acceptable tolerances hold
                // (e.g. the scaled error is met but an unscaled one is not).
                self.iter += 1;
                let e = self.errors(0.0);
                return if self.acceptable(&e) {
                    Status::Acceptable
                } else {
                    Status::StepTooSmall
                };
            }
            if !searched {
                if self.free_mode {
                    self.switch_to_fixed_mode();
                    self.iter += 1;
                    continue;
                }
                if self.is_resto || !self.set.restoration {
                    return Status::RestorationFailed;
                }
                if let Some(status) = self.restoration() {
                    return status;
                }
            }
            self.iter += 1;
        }
    }
}

/// A copy of an iterate and the values evaluated at it.
pub(super) struct Snapshot {
    iter: usize,
    f: f64,
    vectors: [Vec<f64>; 8],
}

impl Snapshot {
    fn empty() -> Snapshot {
        Snapshot {
            iter: 0,
            f: 0.0,
            vectors: Default::default(),
        }
    }

    fn save<N: Nlp>(&mut self, ipm: &Ipm<'_, N>) {
        self.iter = ipm.iter;
        self.f = ipm.f;
        let from = [
            &ipm.y, &ipm.lam, &ipm.zl, &ipm.zu, &ipm.grad, &ipm.c, &ipm.jac, &ipm.hess,
        ];
        for (dst, src) in self.vectors.iter_mut().zip(from) {
            dst.clear();
            dst.extend_from_slice(src);
        }
    }

    fn restore<N: Nlp>(&self, ipm: &mut Ipm<'_, N>) {
        ipm.f = self.f;
        let [y, lam, zl, zu, grad, c, jac, hess] = &self.vectors;
        ipm.y.clone_from(y);
        ipm.lam.clone_from(lam);
        ipm.zl.clone_from(zl);
        ipm.zu.clone_from(zu);
        ipm.grad.clone_from(grad);
        ipm.c.clone_from(c);
        ipm.jac.clone_from(jac);
        ipm.hess.clone_from(hess);
    }
}
