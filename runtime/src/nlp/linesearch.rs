//! Filter line search (Waechter & Biegler 2006, section 2.3 and 3): the
//! switching condition, Armijo and sufficient-decrease tests, second-order
//! corrections, a tiny-step rule, evaluation-error backtracking, and a
//! watchdog against the Maratos effect (IPOPT's
//! `watchdog_shortened_iter_trigger`).

use super::formulation::Nlp;
use super::ipm::Ipm;
use super::iterate::{Iterate, Step};
use super::settings::AlphaForY;

/// The filter (Waechter & Biegler 2006, section 2.3): (theta, phi) pairs,
/// constraint violation and barrier objective, that trial points must not be
/// dominated by.
#[derive(Debug, Clone, Default)]
pub(crate) struct Filter {
    entries: Vec<(f64, f64)>,
}

impl Filter {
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

/// The line search's state between iterations.
#[derive(Default)]
pub(crate) struct LineSearch {
    /// The filter of the current barrier problem.
    pub filter: Filter,
    /// Largest constraint violation a trial point may have (IPOPT's
    /// `theta_max`, from the starting point's).
    pub theta_max: f64,
    /// Constraint violation below which the Armijo condition on the barrier
    /// objective decides (IPOPT's `theta_min`).
    pub theta_min: f64,
    /// Consecutive tiny steps (the direction below rounding).
    pub tiny_steps: usize,
    /// Consecutive iterations whose step was shorter than the largest the
    /// bounds allow (the watchdog's trigger).
    pub shortened: usize,
    /// The point the watchdog started from, while it is active.
    pub watchdog: Option<Watchdog>,
    /// Soft restoration steps taken in a row (`None`: not in the phase).
    pub soft_resto: Option<usize>,
}

/// Saved state of the watchdog procedure: the iterate and search direction
/// from which the unconditional trial steps started.
pub(crate) struct Watchdog {
    /// The iterate the watchdog started from.
    start: Iterate,
    /// The direction from `start`.
    step: Step,
    /// The reference values at `start` that later trial points are
    /// compared with.
    reference: Reference,
    /// The largest step along `step` the bounds allowed.
    alpha_max: f64,
    /// The barrier parameter then (the reference values hold only for it).
    mu: f64,
    /// Trial steps taken since `start`.
    trials: usize,
}

/// Reference values of the point a trial is compared with.
#[derive(Clone, Copy)]
struct Reference {
    /// Constraint violation theta (1-norm of c).
    theta: f64,
    /// Barrier objective phi_mu.
    phi: f64,
    /// Directional derivative of phi_mu along the step.
    gphid: f64,
}

impl<N: Nlp> Ipm<'_, N> {
    /// Directional derivative of the barrier function along dy.
    fn barrier_slope(&self) -> f64 {
        (0..self.n)
            .map(|j| self.barrier_grad(j) * self.step.dy[j])
            .sum()
    }

    /// Evaluates f and c at y + alpha dy into the trial point.
    fn eval_trial(&mut self, alpha: f64) -> bool {
        for j in 0..self.n {
            self.trial.y[j] = self.iterate.y[j] + alpha * self.step.dy[j];
        }
        match self.nlp.f(&self.trial.y) {
            Some(f) => self.trial.f = f,
            None => return false,
        }
        self.nlp.c(&self.trial.y, &mut self.trial.c)
    }

    /// Evaluates the derivatives at the trial point.
    fn eval_trial_derivatives(&mut self) -> bool {
        self.nlp.grad(&self.trial.y, &mut self.trial.grad_f)
            && self.nlp.jac(&self.trial.y, &mut self.trial.jac_c)
    }

    /// Filter acceptance test of a trial point against `r`; `Some(true)` if
    /// accepted by the Armijo condition (f-type), `Some(false)` if by
    /// sufficient decrease (h-type, the filter is then augmented).
    fn acceptable_trial(&self, r: Reference, alpha: f64, theta_t: f64, phi_t: f64) -> Option<bool> {
        let s = &self.settings;
        if !(theta_t <= self.search.theta_max) || !phi_t.is_finite() {
            return None;
        }
        let switching =
            r.gphid < 0.0 && alpha * (-r.gphid).powf(s.s_phi) > s.delta * r.theta.powf(s.s_theta);
        let eps = 10.0 * f64::EPSILON * r.phi.abs().max(1.0);
        let armijo_case = switching && r.theta <= self.search.theta_min;
        let accept = if armijo_case {
            phi_t - r.phi <= s.eta_phi * alpha * r.gphid + eps
        } else {
            theta_t <= (1.0 - s.gamma_theta) * r.theta
                || phi_t <= r.phi - s.gamma_phi * r.theta + eps
        };
        if !accept || !self.search.filter.acceptable(theta_t, phi_t) {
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
        // A slack lost to rounding (y equal to its bound in floating point)
        // is restored by moving the bound by IPOPT's slack_move =
        // eps^0.75 * max(1, |bound|).
        let s_min = f64::MIN_POSITIVE;
        let s_move = f64::EPSILON.powf(0.75);
        let (b, y) = (&mut self.bounds, &self.trial.y);
        for j in 0..self.n {
            if b.has_lower[j] && y[j] - b.lower[j] < s_min {
                b.lower[j] = y[j] - s_move * b.lower[j].abs().max(1.0);
            }
            if b.has_upper[j] && b.upper[j] - y[j] < s_min {
                b.upper[j] = y[j] + s_move * b.upper[j].abs().max(1.0);
            }
        }
        let alpha_z = alpha_z.unwrap_or_else(|| self.max_step_dual(self.barrier.tau));
        let alpha_y = match self.settings.alpha_for_y {
            AlphaForY::Primal => alpha,
            AlphaForY::Min => alpha.min(alpha_z),
        };
        let (cur, trial, d, b) = (&self.iterate, &mut self.trial, &self.step, &self.bounds);
        for i in 0..self.m {
            trial.lambda[i] = cur.lambda[i] + alpha_y * d.dlambda[i];
        }
        // The bound multipliers, kept within kappa_sigma of mu / slack
        // (Waechter & Biegler 2006, eq. 16); unchanged where there is no bound.
        let (ks, mu) = (self.settings.kappa_sigma, self.barrier.mu);
        for j in 0..self.n {
            trial.z_lower[j] = if b.has_lower[j] {
                let s = trial.y[j] - b.lower[j];
                let z = cur.z_lower[j] + alpha_z * d.dz_lower[j];
                z.min(ks * mu / s).max(mu / (ks * s))
            } else {
                cur.z_lower[j]
            };
            trial.z_upper[j] = if b.has_upper[j] {
                let s = b.upper[j] - trial.y[j];
                let z = cur.z_upper[j] + alpha_z * d.dz_upper[j];
                z.min(ks * mu / s).max(mu / (ks * s))
            } else {
                cur.z_upper[j]
            };
        }
        std::mem::swap(&mut self.iterate, &mut self.trial);
        self.info.alpha_pr = alpha;
        self.info.alpha_du = alpha_z;
        self.info.tag = tag;
        self.info.ls = ls;
    }

    /// Performs the line search along the current direction and takes the
    /// step. Returns false when no acceptable step was found (restoration).
    pub(super) fn line_search(&mut self) -> bool {
        let r = Reference {
            theta: self.theta(&self.iterate.c),
            phi: self.barrier_objective(self.iterate.f, &self.iterate.y),
            gphid: self.barrier_slope(),
        };
        let alpha_max = self.max_step_primal(&self.step.dy, self.barrier.tau);
        // Tiny step: the direction is below rounding; take it without tests.
        let tiny = (0..self.n).all(|j| {
            self.step.dy[j].abs() <= 10.0 * f64::EPSILON * (1.0 + self.iterate.y[j].abs())
        });
        if tiny
            && r.theta <= self.settings.constr_viol_tol
            && self.eval_trial(alpha_max)
            && self.eval_trial_derivatives()
        {
            self.accept_trial(alpha_max, 'T', 1);
            self.search.tiny_steps += 1;
            self.barrier.force_mu_decrease = true;
            return true;
        }
        if let Some(k) = self.search.soft_resto {
            // In the soft restoration phase: its step again, until one is
            // acceptable to the filter, at most `max_soft_resto_iters`.
            self.search.soft_resto = None;
            if k < self.settings.max_soft_resto_iters {
                match self.soft_resto_step(r) {
                    Some(true) => return true,
                    Some(false) => {
                        self.search.soft_resto = Some(k + 1);
                        return true;
                    }
                    None => {}
                }
            }
            return false;
        }
        if let Some(wd) = self.search.watchdog.take() {
            return self.watchdog_step(wd, r, alpha_max);
        }
        if self.settings.watchdog_shortened_iter_trigger > 0
            && self.search.shortened >= self.settings.watchdog_shortened_iter_trigger
            && !self.barrier.free_mode
        {
            self.search.shortened = 0;
            if self.eval_trial(alpha_max)
                && self.theta(&self.trial.c) <= self.search.theta_max
                && self.eval_trial_derivatives()
            {
                let wd = self.snapshot(r, alpha_max);
                self.accept_trial(alpha_max, 'w', 1);
                self.search.watchdog = Some(wd);
                return true;
            }
        }
        if self.backtrack(r, alpha_max, alpha_max, true) {
            return true;
        }
        if self.is_resto || self.settings.max_soft_resto_iters == 0 {
            return false;
        }
        match self.soft_resto_step(r) {
            Some(filter) => {
                if !filter {
                    self.search.soft_resto = Some(1);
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
            .max_step_primal(&self.step.dy, self.barrier.tau)
            .min(self.max_step_dual(self.barrier.tau));
        if !(self.eval_trial(alpha) && self.eval_trial_derivatives()) {
            return None;
        }
        let theta_t = self.theta(&self.trial.c);
        let phi_t = self.barrier_objective(self.trial.f, &self.trial.y);
        if self.acceptable_trial(r, alpha, theta_t, phi_t).is_some() {
            self.accept_trial_soft(alpha, 'S');
            return Some(true);
        }
        let current = self.pd_error(false, 0.0);
        let trial = self.pd_error(true, alpha);
        if trial <= self.settings.soft_resto_pderror_reduction_factor * current {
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
            (
                &self.trial.y,
                &self.trial.grad_f,
                &self.trial.jac_c,
                &self.trial.c,
            )
        } else {
            (
                &self.iterate.y,
                &self.iterate.grad_f,
                &self.iterate.jac_c,
                &self.iterate.c,
            )
        };
        let a = if trial { alpha } else { 0.0 };
        let lam: Vec<f64> = (0..self.m)
            .map(|i| self.iterate.lambda[i] + a * self.step.dlambda[i])
            .collect();
        let mut rd = vec![0.0; self.n];
        self.jt_mult(jac, &lam, &mut rd);
        let (mut dual, mut compl) = (0.0, 0.0);
        for j in 0..self.n {
            let (zl, zu) = (
                self.iterate.z_lower[j] + a * self.step.dz_lower[j],
                self.iterate.z_upper[j] + a * self.step.dz_upper[j],
            );
            let mut d = rd[j] + grad[j];
            if self.bounds.has_lower[j] {
                d -= zl;
                compl += ((y[j] - self.bounds.lower[j]) * zl - self.barrier.mu).abs();
            }
            if self.bounds.has_upper[j] {
                d += zu;
                compl += ((self.bounds.upper[j] - y[j]) * zu - self.barrier.mu).abs();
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
        let s = &self.settings;
        let mut alpha_min = s.gamma_theta;
        if r.gphid < 0.0 {
            alpha_min = alpha_min.min(s.gamma_phi * r.theta / -r.gphid);
            if r.theta <= self.search.theta_min {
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
                let theta_t = self.theta(&self.trial.c);
                let phi_t = self.barrier_objective(self.trial.f, &self.trial.y);
                if let Some(armijo) = self.acceptable_trial(r, alpha, theta_t, phi_t) {
                    if self.eval_trial_derivatives() {
                        if !armijo {
                            self.search.filter.add(
                                (1.0 - self.settings.gamma_theta) * r.theta,
                                r.phi - self.settings.gamma_phi * r.theta,
                            );
                        }
                        self.accept_trial(alpha, if armijo { 'f' } else { 'h' }, ls);
                        self.count_shortened(alpha, alpha_max);
                        return true;
                    }
                } else if allow_soc
                    && ls == 1
                    && theta_t >= r.theta
                    && self.settings.max_soc > 0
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
            self.search.shortened += 1;
        } else {
            self.search.shortened = 0;
        }
    }

    /// Second-order corrections after the rejected full step `alpha0`.
    fn second_order_correction(&mut self, r: Reference, alpha0: f64, ls: usize) -> bool {
        // Keep the original direction to restore it if no correction is taken.
        self.work.soc_saved_step.clone_from(&self.step);
        let mut c_soc = std::mem::take(&mut self.work.c_soc);
        for i in 0..self.m {
            c_soc[i] = alpha0 * self.iterate.c[i] + self.trial.c[i];
        }
        let accepted = self.soc_loop(r, alpha0, ls, &mut c_soc);
        if !accepted {
            self.step.clone_from(&self.work.soc_saved_step);
        }
        self.work.c_soc = c_soc;
        accepted
    }

    /// Up to `max_soc` corrected steps with constraint right-hand side `c_soc`.
    fn soc_loop(&mut self, r: Reference, alpha0: f64, ls: usize, c_soc: &mut [f64]) -> bool {
        let mut theta_old = self.theta(&self.trial.c);
        for _ in 0..self.settings.max_soc {
            if !self.solve_step(self.barrier.mu, Some(c_soc)) {
                break;
            }
            let a = self.max_step_primal(&self.step.dy, self.barrier.tau);
            // The corrected point is judged by the tests of the step alpha0
            // it corrects. A correction that the fraction-to-the-boundary
            // rule cuts to a small part of alpha0 is larger than the step
            // itself along a bounded variable: the constraints' second-order
            // terms are not small, the case the correction is not for, and
            // its point is a short step in another direction (a free final
            // time sent from 2 s to 0.02 s in one such step). The line
            // search then backtracks along the original direction.
            if a < self.settings.soc_min_step_ratio * alpha0 {
                break;
            }
            if !self.eval_trial(a) {
                break;
            }
            let theta_t = self.theta(&self.trial.c);
            let phi_t = self.barrier_objective(self.trial.f, &self.trial.y);
            if let Some(armijo) = self.acceptable_trial(r, alpha0, theta_t, phi_t) {
                if self.eval_trial_derivatives() {
                    if !armijo {
                        self.search.filter.add(
                            (1.0 - self.settings.gamma_theta) * r.theta,
                            r.phi - self.settings.gamma_phi * r.theta,
                        );
                    }
                    self.accept_trial(a, if armijo { 'F' } else { 'H' }, ls);
                    return true;
                }
                break;
            }
            if theta_t > self.settings.kappa_soc * theta_old {
                break;
            }
            theta_old = theta_t;
            for i in 0..self.m {
                c_soc[i] = a * c_soc[i] + self.trial.c[i];
            }
        }
        false
    }

    /// The watchdog's saved state: the current iterate and direction.
    fn snapshot(&self, r: Reference, alpha_max: f64) -> Watchdog {
        Watchdog {
            start: self.iterate.clone(),
            step: self.step.clone(),
            reference: r,
            alpha_max,
            mu: self.barrier.mu,
            trials: 1,
        }
    }

    /// A step while the watchdog is active: accept if the full step is
    /// acceptable with respect to the saved point; else take further trial
    /// steps; after `watchdog_trial_iter_max` of them go back to the saved
    /// point and backtrack from there.
    fn watchdog_step(&mut self, mut wd: Watchdog, r: Reference, alpha_max: f64) -> bool {
        if wd.mu != self.barrier.mu {
            // The barrier problem changed: the reference values mean nothing.
            return self.backtrack(r, alpha_max, alpha_max, true);
        }
        let wr = wd.reference;
        if self.eval_trial(alpha_max) {
            let theta_t = self.theta(&self.trial.c);
            let phi_t = self.barrier_objective(self.trial.f, &self.trial.y);
            if let Some(armijo) = self.acceptable_trial(wr, wd.alpha_max, theta_t, phi_t) {
                if self.eval_trial_derivatives() {
                    if !armijo {
                        self.search.filter.add(
                            (1.0 - self.settings.gamma_theta) * wr.theta,
                            wr.phi - self.settings.gamma_phi * wr.theta,
                        );
                    }
                    self.accept_trial(alpha_max, 'W', 1);
                    return true;
                }
            } else if wd.trials < self.settings.watchdog_trial_iter_max
                && theta_t <= self.search.theta_max
                && self.eval_trial_derivatives()
            {
                self.accept_trial(alpha_max, 'w', 1);
                wd.trials += 1;
                self.search.watchdog = Some(wd);
                return true;
            }
        }
        // Give up: restore the saved point and direction, backtrack from there.
        self.iterate = wd.start;
        self.step = wd.step;
        let a0 = wd.alpha_max * self.settings.alpha_red_factor;
        // The factorisation belongs to another point: no second-order correction.
        self.backtrack(wr, a0, wd.alpha_max, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominated_points_are_rejected_and_pruned() {
        let mut f = Filter::default();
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
