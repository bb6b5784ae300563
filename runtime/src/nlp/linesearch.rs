//! Filter line search (Waechter & Biegler 2006, section 2.3 and 3): the
//! switching condition, Armijo and sufficient-decrease tests, second-order
//! corrections, a tiny-step rule, evaluation-error backtracking, and a
//! watchdog against the Maratos effect (IPOPT's
//! `watchdog_shortened_iter_trigger`).

use super::formulation::Nlp;
use super::ipm::Ipm;

/// The filter (Waechter & Biegler 2006, section 2.3): (theta, phi) pairs,
/// constraint violation and barrier objective, that trial points must not be
/// dominated by.
#[derive(Debug, Clone, Default)]
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
}

impl Filter {
    /// An empty filter.
    pub fn new() -> Self {
        Self::default()
    }

    /// Removes all entries (done whenever mu changes).
    pub fn reset(&mut self) {
        self.entries.clear();
    }

    /// Whether (theta, phi) is acceptable: for every entry it improves
    /// theta or phi.
    pub fn acceptable(&self, theta: f64, phi: f64) -> bool {
        self.entries.iter().all(|&(t, p)| theta < t || phi < p)
    }

    /// Adds an entry and drops the entries it dominates.
    pub fn add(&mut self, theta: f64, phi: f64) {
        self.entries.retain(|&(t, p)| !(t >= theta && p >= phi));
        self.entries.push((theta, phi));
    }

    /// Number of entries.
    #[allow(dead_code)]
    pub fn len(&self) -> usize {
        self.entries.len()
    }
}

/// Saved state of the watchdog procedure: the iterate and search direction
/// from which the unconditional trial steps started.
pub(crate) struct Watchdog {
    y: Vec<f64>,
    lam: Vec<f64>,
    zl: Vec<f64>,
    zu: Vec<f64>,
    f: f64,
    grad: Vec<f64>,
    c: Vec<f64>,
    jac: Vec<f64>,
    dy: Vec<f64>,
    dlam: Vec<f64>,
    dzl: Vec<f64>,
    dzu: Vec<f64>,
    theta: f64,
    phi: f64,
    gphid: f64,
    alpha_max: f64,
    mu: f64,
    trials: usize,
}

/// Reference values of the point a trial is compared with.
#[derive(Clone, Copy)]
struct Reference {
    theta: f64,
    phi: f64,
    gphid: f64,
}

impl<N: Nlp> Ipm<'_, N> {
    /// Directional derivative of the barrier function along dy.
    fn barrier_slope(&self) -> f64 {
        (0..self.n).map(|j| self.barrier_grad(j) * self.dy[j]).sum()
    }

    /// Evaluates f and c at y + alpha d into the trial buffers.
    fn eval_trial(&mut self, alpha: f64) -> bool {
        for j in 0..self.n {
            self.y_t[j] = self.y[j] + alpha * self.dy[j];
        }
        match self.nlp.f(&self.y_t) {
            Some(f) => self.f_t = f,
            None => return false,
        }
        self.nlp.c(&self.y_t, &mut self.c_t)
    }

    /// Evaluates the derivatives at the trial point.
    fn eval_trial_derivatives(&mut self) -> bool {
        self.nlp.grad(&self.y_t, &mut self.grad_t) && self.nlp.jac(&self.y_t, &mut self.jac_t)
    }

    /// Filter acceptance test of a trial point against `r`; `Some(true)` if
    /// accepted by the Armijo condition (f-type), `Some(false)` if by
    /// sufficient decrease (h-type, the filter is then augmented).
    fn acceptable_trial(&self, r: Reference, alpha: f64, theta_t: f64, phi_t: f64) -> Option<bool> {
        let s = &self.set;
        if !(theta_t <= self.theta_max) || !phi_t.is_finite() {
            return None;
        }
        let switching =
            r.gphid < 0.0 && alpha * (-r.gphid).powf(s.s_phi) > s.delta * r.theta.powf(s.s_theta);
        let eps = 10.0 * f64::EPSILON * r.phi.abs().max(1.0);
        let armijo_case = switching && r.theta <= self.theta_min;
        let accept = if armijo_case {
            phi_t - r.phi <= s.eta_phi * alpha * r.gphid + eps
        } else {
            theta_t <= (1.0 - s.gamma_theta) * r.theta
                || phi_t <= r.phi - s.gamma_phi * r.theta + eps
        };
        if !accept || !self.filter.acceptable(theta_t, phi_t) {
            return None;
        }
        Some(armijo_case)
    }

    /// Moves to the trial point: primal step `alpha`, multipliers, z safeguard.
    fn accept_trial(&mut self, alpha: f64, tag: char, ls: usize) {
        self.accept_trial_with(alpha, None, tag, ls);
    }

    /// As `accept_trial`, the bound multipliers' step `alpha_z` (the
    /// fraction to the boundary of their own direction when `None`).
    fn accept_trial_with(&mut self, alpha: f64, alpha_z: Option<f64>, tag: char, ls: usize) {
        std::mem::swap(&mut self.y, &mut self.y_t);
        std::mem::swap(&mut self.c, &mut self.c_t);
        std::mem::swap(&mut self.grad, &mut self.grad_t);
        std::mem::swap(&mut self.jac, &mut self.jac_t);
        self.f = self.f_t;
        // A slack lost to rounding (y equal to its bound in floating point)
        // is restored by moving the bound by IPOPT's slack_move =
        // eps^0.75 * max(1, |bound|).
        let s_min = f64::MIN_POSITIVE;
        let s_move = f64::EPSILON.powf(0.75);
        for j in 0..self.n {
            if self.has_lo[j] && self.y[j] - self.lo[j] < s_min {
                self.lo[j] = self.y[j] - s_move * self.lo[j].abs().max(1.0);
            }
            if self.has_up[j] && self.up[j] - self.y[j] < s_min {
                self.up[j] = self.y[j] + s_move * self.up[j].abs().max(1.0);
            }
        }
        let alpha_z = alpha_z.unwrap_or_else(|| self.max_step_dual(self.tau));
        for i in 0..self.m {
            self.lam[i] += alpha * self.dlam[i];
        }
        let ks = self.set.kappa_sigma;
        for j in 0..self.n {
            if self.has_lo[j] {
                let s = self.y[j] - self.lo[j];
                let z = self.zl[j] + alpha_z * self.dzl[j];
                self.zl[j] = z.min(ks * self.mu / s).max(self.mu / (ks * s));
            }
            if self.has_up[j] {
                let s = self.up[j] - self.y[j];
                let z = self.zu[j] + alpha_z * self.dzu[j];
                self.zu[j] = z.min(ks * self.mu / s).max(self.mu / (ks * s));
            }
        }
        self.info.alpha_pr = alpha;
        self.info.alpha_du = alpha_z;
        self.info.tag = tag;
        self.info.ls = ls;
    }

    /// Performs the line search along the current direction and takes the
    /// step. Returns false when no acceptable step was found (restoration).
    pub(super) fn line_search(&mut self) -> bool {
        let r = Reference {
            theta: self.theta(&self.c),
            phi: self.barrier(self.f, &self.y),
            gphid: self.barrier_slope(),
        };
        let alpha_max = self.max_step_primal(&self.dy, self.tau);
        // Tiny step: the direction is below rounding; take it without tests.
        let tiny =
            (0..self.n).all(|j| self.dy[j].abs() <= 10.0 * f64::EPSILON * (1.0 + self.y[j].abs()));
        if tiny
            && r.theta <= self.set.constr_viol_tol
            && self.eval_trial(alpha_max)
            && self.eval_trial_derivatives()
        {
            self.accept_trial(alpha_max, 'T', 1);
            self.tiny_steps += 1;
            self.force_mu_decrease = true;
            return true;
        }
        if let Some(k) = self.soft_resto {
            // In the soft restoration phase: its step again, until one is
            // acceptable to the filter, at most `max_soft_resto_iters`.
            self.soft_resto = None;
            if k < self.set.max_soft_resto_iters {
                match self.soft_resto_step(r) {
                    Some(true) => return true,
                    Some(false) => {
                        self.soft_resto = Some(k + 1);
                        return true;
                    }
                    None => {}
                }
            }
            return false;
        }
        if let Some(wd) = self.watchdog.take() {
            return self.watchdog_step(wd, r, alpha_max);
        }
        if self.set.watchdog_shortened_iter_trigger > 0
            && self.shortened >= self.set.watchdog_shortened_iter_trigger
            && !self.free_mode
        {
            self.shortened = 0;
            if self.eval_trial(alpha_max)
                && self.theta(&self.c_t) <= self.theta_max
                && self.eval_trial_derivatives()
            {
                let wd = self.snapshot(r, alpha_max);
                self.accept_trial(alpha_max, 'w', 1);
                self.watchdog = Some(wd);
                return true;
            }
        }
        if self.backtrack(r, alpha_max, alpha_max, true) {
            return true;
        }
        if self.is_resto || self.set.max_soft_resto_iters == 0 {
            return false;
        }
        match self.soft_resto_step(r) {
            Some(filter) => {
                if !filter {
                    self.soft_resto = Some(1);
                }
                true
            }
            None => false,
        }
    }

    /// IPOPT's soft restoration step: the full step (primal and dual of the
    /// same length, the largest the bounds allow), taken if the filter
    /// accepts it (`Some(true)`, the phase ends) or if it reduces the
    /// primal-dual error of the barrier problem by
    /// `soft_resto_pderror_reduction_factor` (`Some(false)`); `None` if
    /// neither (the feasibility restoration follows).
    fn soft_resto_step(&mut self, r: Reference) -> Option<bool> {
        let alpha = self
            .max_step_primal(&self.dy, self.tau)
            .min(self.max_step_dual(self.tau));
        if !(self.eval_trial(alpha) && self.eval_trial_derivatives()) {
            return None;
        }
        let theta_t = self.theta(&self.c_t);
        let phi_t = self.barrier(self.f_t, &self.y_t);
        if self.acceptable_trial(r, alpha, theta_t, phi_t).is_some() {
            self.accept_trial_soft(alpha, 'S');
            return Some(true);
        }
        let current = self.pd_error(false, 0.0);
        let trial = self.pd_error(true, alpha);
        if trial <= self.set.soft_resto_pderror_reduction_factor * current {
            self.accept_trial_soft(alpha, 's');
            return Some(false);
        }
        None
    }

    /// The primal-dual error of the barrier problem (1-norms of the dual
    /// residual, the constraints and the complementarity minus mu) at the
    /// current point, or at the trial point with multipliers moved by
    /// `alpha` along the direction.
    fn pd_error(&self, trial: bool, alpha: f64) -> f64 {
        let (y, grad, jac, c) = if trial {
            (&self.y_t, &self.grad_t, &self.jac_t, &self.c_t)
        } else {
            (&self.y, &self.grad, &self.jac, &self.c)
        };
        let a = if trial { alpha } else { 0.0 };
        let lam: Vec<f64> = (0..self.m)
            .map(|i| self.lam[i] + a * self.dlam[i])
            .collect();
        let mut rd = vec![0.0; self.n];
        self.jt_mult(jac, &lam, &mut rd);
        let (mut dual, mut compl) = (0.0, 0.0);
        for j in 0..self.n {
            let (zl, zu) = (self.zl[j] + a * self.dzl[j], self.zu[j] + a * self.dzu[j]);
            let mut d = rd[j] + grad[j];
            if self.has_lo[j] {
                d -= zl;
                compl += ((y[j] - self.lo[j]) * zl - self.mu).abs();
            }
            if self.has_up[j] {
                d += zu;
                compl += ((self.up[j] - y[j]) * zu - self.mu).abs();
            }
            dual += d.abs();
        }
        dual + self.theta(c) + compl
    }

    /// Accepts the trial point of a soft restoration step: primal and dual
    /// step of the same length `alpha`.
    fn accept_trial_soft(&mut self, alpha: f64, tag: char) {
        self.accept_trial_with(alpha, Some(alpha), tag, 1);
    }

    /// Backtracking from `alpha_start` (alpha_max is the fraction-to-the-boundary
    /// step); second-order corrections only if `allow_soc`.
    fn backtrack(
        &mut self,
        r: Reference,
        alpha_start: f64,
        alpha_max: f64,
        allow_soc: bool,
    ) -> bool {
        let s = &self.set;
        let mut alpha_min = s.gamma_theta;
        if r.gphid < 0.0 {
            alpha_min = alpha_min.min(s.gamma_phi * r.theta / -r.gphid);
            if r.theta <= self.theta_min {
                alpha_min =
                    alpha_min.min(s.delta * r.theta.powf(s.s_theta) / (-r.gphid).powf(s.s_phi));
            }
        }
        // Floor: with theta = 0 the formula gives 0, and halving must end.
        alpha_min = (alpha_min * s.alpha_min_frac).max(1e-20);
        let red = s.alpha_red_factor;
        let mut alpha = alpha_start;
        let mut ls = 0;
        loop {
            ls += 1;
            if self.eval_trial(alpha) {
                let theta_t = self.theta(&self.c_t);
                let phi_t = self.barrier(self.f_t, &self.y_t);
                if let Some(armijo) = self.acceptable_trial(r, alpha, theta_t, phi_t) {
                    if self.eval_trial_derivatives() {
                        if !armijo {
                            self.filter.add(
                                (1.0 - self.set.gamma_theta) * r.theta,
                                r.phi - self.set.gamma_phi * r.theta,
                            );
                        }
                        self.accept_trial(alpha, if armijo { 'f' } else { 'h' }, ls);
                        self.count_shortened(alpha, alpha_max);
                        return true;
                    }
                } else if allow_soc
                    && ls == 1
                    && theta_t >= r.theta
                    && self.set.max_soc > 0
                    && self.second_order_correction(r, alpha, ls)
                {
                    self.count_shortened(alpha_max, alpha_max);
                    return true;
                }
            }
            alpha *= red;
            if alpha < alpha_min {
                return false;
            }
        }
    }

    fn count_shortened(&mut self, alpha: f64, alpha_max: f64) {
        if alpha < alpha_max {
            self.shortened += 1;
        } else {
            self.shortened = 0;
        }
    }

    /// Second-order corrections after the rejected full step `alpha0`.
    fn second_order_correction(&mut self, r: Reference, alpha0: f64, ls: usize) -> bool {
        // Save the original direction in the preallocated buffers.
        let (n, m) = (self.n, self.m);
        let mut save = std::mem::take(&mut self.soc_save);
        save[..n].copy_from_slice(&self.dy);
        save[n..n + m].copy_from_slice(&self.dlam);
        save[n + m..2 * n + m].copy_from_slice(&self.dzl);
        save[2 * n + m..].copy_from_slice(&self.dzu);
        let mut c_soc = std::mem::take(&mut self.c_soc);
        for i in 0..m {
            c_soc[i] = alpha0 * self.c[i] + self.c_t[i];
        }
        let accepted = self.soc_loop(r, alpha0, ls, &mut c_soc);
        if !accepted {
            self.dy.copy_from_slice(&save[..n]);
            self.dlam.copy_from_slice(&save[n..n + m]);
            self.dzl.copy_from_slice(&save[n + m..2 * n + m]);
            self.dzu.copy_from_slice(&save[2 * n + m..]);
        }
        self.soc_save = save;
        self.c_soc = c_soc;
        accepted
    }

    /// Up to `max_soc` corrected steps with constraint right-hand side `c_soc`.
    fn soc_loop(&mut self, r: Reference, alpha0: f64, ls: usize, c_soc: &mut [f64]) -> bool {
        let mut theta_old = self.theta(&self.c_t);
        for _ in 0..self.set.max_soc {
            if !self.solve_step(self.mu, Some(c_soc)) {
                break;
            }
            let a = self.max_step_primal(&self.dy, self.tau);
            // The corrected point is judged by the tests of the step alpha0
            // it corrects. A correction that the fraction-to-the-boundary
            // rule cuts to a small part of alpha0 is larger than the step
            // itself along a bounded variable: the constraints' second-order
            // terms are not small, the case the correction is not for, and
            // its point is a short step in another direction (a free final
            // time sent from 2 s to 0.02 s in one such step). The line
            // search then backtracks along the original direction.
            if a < self.set.soc_min_step_ratio * alpha0 {
                break;
            }
            if !self.eval_trial(a) {
                break;
            }
            let theta_t = self.theta(&self.c_t);
            let phi_t = self.barrier(self.f_t, &self.y_t);
            if let Some(armijo) = self.acceptable_trial(r, alpha0, theta_t, phi_t) {
                if self.eval_trial_derivatives() {
                    if !armijo {
                        self.filter.add(
                            (1.0 - self.set.gamma_theta) * r.theta,
                            r.phi - self.set.gamma_phi * r.theta,
                        );
                    }
                    self.accept_trial(a, if armijo { 'F' } else { 'H' }, ls);
                    return true;
                }
                break;
            }
            if theta_t > self.set.kappa_soc * theta_old {
                break;
            }
            theta_old = theta_t;
            for i in 0..self.m {
                c_soc[i] = a * c_soc[i] + self.c_t[i];
            }
        }
        false
    }

    fn snapshot(&self, r: Reference, alpha_max: f64) -> Watchdog {
        Watchdog {
            y: self.y.clone(),
            lam: self.lam.clone(),
            zl: self.zl.clone(),
            zu: self.zu.clone(),
            f: self.f,
            grad: self.grad.clone(),
            c: self.c.clone(),
            jac: self.jac.clone(),
            dy: self.dy.clone(),
            dlam: self.dlam.clone(),
            dzl: self.dzl.clone(),
            dzu: self.dzu.clone(),
            theta: r.theta,
            phi: r.phi,
            gphid: r.gphid,
            alpha_max,
            mu: self.mu,
            trials: 1,
        }
    }

    /// A step while the watchdog is active: accept if the full step is
    /// acceptable with respect to the saved point; else take further trial
    /// steps; after `watchdog_trial_iter_max` of them go back to the saved
    /// point and backtrack from there.
    fn watchdog_step(&mut self, mut wd: Watchdog, r: Reference, alpha_max: f64) -> bool {
        if wd.mu != self.mu {
            // The barrier problem changed: the reference values mean nothing.
            return self.backtrack(r, alpha_max, alpha_max, true);
        }
        let wr = Reference {
            theta: wd.theta,
            phi: wd.phi,
            gphid: wd.gphid,
        };
        if self.eval_trial(alpha_max) {
            let theta_t = self.theta(&self.c_t);
            let phi_t = self.barrier(self.f_t, &self.y_t);
            if let Some(armijo) = self.acceptable_trial(wr, wd.alpha_max, theta_t, phi_t) {
                if self.eval_trial_derivatives() {
                    if !armijo {
                        self.filter.add(
                            (1.0 - self.set.gamma_theta) * wr.theta,
                            wr.phi - self.set.gamma_phi * wr.theta,
                        );
                    }
                    self.accept_trial(alpha_max, 'W', 1);
                    return true;
                }
            } else if wd.trials < self.set.watchdog_trial_iter_max
                && theta_t <= self.theta_max
                && self.eval_trial_derivatives()
            {
                self.accept_trial(alpha_max, 'w', 1);
                wd.trials += 1;
                self.watchdog = Some(wd);
                return true;
            }
        }
        // Give up: restore the saved point and direction, backtrack from there.
        self.y = wd.y;
        self.lam = wd.lam;
        self.zl = wd.zl;
        self.zu = wd.zu;
        self.f = wd.f;
        self.grad = wd.grad;
        self.c = wd.c;
        self.jac = wd.jac;
        self.dy = wd.dy;
        self.dlam = wd.dlam;
        self.dzl = wd.dzl;
        self.dzu = wd.dzu;
        let a0 = wd.alpha_max * self.set.alpha_red_factor;
        // The factorisation belongs to another point: no second-order correction.
        self.backtrack(wr, a0, wd.alpha_max, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_rejected_and_pruned() {
        let mut f = Filter::new();
        assert!(f.acceptable(1.0, 1.0));
        f.add(1.0, 1.0);
        assert!(!f.acceptable(1.0, 1.0));
        assert!(!f.acceptable(2.0, 3.0));
        assert!(f.acceptable(0.5, 3.0));
        assert!(f.acceptable(3.0, 0.5));
        f.add(2.0, 0.5);
        assert_eq!(f.len(), 2);
        // (0.5, 0.1) dominates both entries.
        f.add(0.5, 0.1);
        assert_eq!(f.len(), 1);
        f.reset();
        assert!(f.acceptable(10.0, 10.0));
    }
}
