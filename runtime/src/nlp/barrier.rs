//! Barrier parameter updates: the monotone Fiacco-McCormick rule and the
//! adaptive strategy (Mehrotra probing with a KKT-error globalisation that
//! switches to the monotone rule when the error stops decreasing).

use super::formulation::Nlp;
use super::ipm::{Errors, Ipm};

/// Number of reference KKT errors kept by the adaptive globalisation.
const NUM_REFS: usize = 4;
/// Required reduction of the KKT error relative to a reference value.
const REFS_RED_FACT: f64 = 0.9999;
/// mu = this * average complementarity when switching to monotone mode.
const MONOTONE_INIT_FACTOR: f64 = 0.8;
/// Largest centring parameter sigma of the probing rule.
const SIGMA_MAX: f64 = 100.0;

impl<N: Nlp> Ipm<'_, N> {
    fn set_mu(&mut self, mu: f64) {
        self.barrier.mu = mu;
        self.barrier.tau = self.settings.tau_min.max(1.0 - mu);
        if self.nlp.set_barrier_parameter(mu) {
            // The objective changed: refresh f and its gradient (they were
            // valid at this point before, so failure is not expected).
            if let Some(f) = self.nlp.f(&self.iterate.y) {
                self.iterate.f = f;
            }
            let _ = self.nlp.grad(&self.iterate.y, &mut self.iterate.grad_f);
            self.work.dual_residual_current = false;
        }
    }

    /// Lower bound of the monotone mu: IPOPT's min(tol, compl_inf_tol) /
    /// (barrier_tol_factor + 1), and never below mu_min.
    pub(super) fn smallest_mu(&self) -> f64 {
        let s = &self.settings;
        (s.tol.min(s.compl_inf_tol) / (s.barrier_tol_factor + 1.0)).max(s.mu_min)
    }

    fn sufficient_progress(&self, err: f64) -> bool {
        self.barrier.refs.is_empty() || self.barrier.refs.iter().any(|r| err <= REFS_RED_FACT * r)
    }

    /// Called once per iteration before the step: in free (adaptive) mode,
    /// checks progress and may switch to the monotone mode; in monotone mode
    /// decreases mu while the barrier problem is solved to
    /// `barrier_tol_factor * mu` (and may switch back to free mode).
    pub(super) fn update_barrier_before_step(&mut self, e0: &Errors) {
        if self.barrier.free_mode {
            if self.sufficient_progress(e0.opt) {
                self.barrier.refs.push(e0.opt);
                if self.barrier.refs.len() > NUM_REFS {
                    self.barrier.refs.remove(0);
                }
                // mu changes every iteration: the filter of the previous
                // barrier problem does not apply.
                self.search.filter.reset();
                return;
            }
            self.switch_to_fixed_mode();
        }
        let adaptive = self.settings.mu_strategy == super::settings::MuStrategy::Adaptive;
        loop {
            // The point has not moved since `e0` (the iteration's first
            // `errors`): only the complementarity term changes with mu,
            // unless the objective does as well.
            let e_mu = if self.work.dual_residual_current {
                self.errors_with_dual_residual(self.barrier.mu).opt
            } else {
                self.errors(self.barrier.mu).opt
            };
            if !(e_mu <= self.settings.barrier_tol_factor * self.barrier.mu
                || self.barrier.force_mu_decrease)
            {
                break;
            }
            if adaptive && !self.barrier.force_mu_decrease && self.sufficient_progress(e0.opt) {
                self.barrier.free_mode = true;
                self.barrier.refs.clear();
                self.barrier.refs.push(e0.opt);
                self.search.filter.reset();
                return;
            }
            self.barrier.force_mu_decrease = false;
            let s = &self.settings;
            let new_mu = self.smallest_mu().max(
                (s.mu_linear_decrease_factor * self.barrier.mu)
                    .min(self.barrier.mu.powf(s.mu_superlinear_decrease_power)),
            );
            if new_mu >= self.barrier.mu {
                break;
            }
            self.set_mu(new_mu);
            self.search.filter.reset();
        }
    }

    /// Leaves the free mode: mu from the average complementarity, new filter.
    pub(super) fn switch_to_fixed_mode(&mut self) {
        self.barrier.free_mode = false;
        let mu = (MONOTONE_INIT_FACTOR * self.avg_compl())
            .max(self.settings.mu_min)
            .max(self.smallest_mu());
        self.set_mu(mu.min(self.settings.mu_max));
        self.search.filter.reset();
    }

    /// Mehrotra's probing rule with the current factorisation: the affine
    /// scaling step (mu = 0) predicts the complementarity reachable, and
    /// mu = sigma * average complementarity with sigma = (mu_aff / mu_avg)^3.
    pub(super) fn probing_mu(&mut self) -> bool {
        if self.bounds.count == 0 {
            self.set_mu(self.settings.mu_min);
            return true;
        }
        if !self.solve_step(0.0, None) {
            return false;
        }
        let ap = self.max_step_primal(&self.step.dy, 1.0);
        let ad = self.max_step_dual(1.0);
        let mut compl = 0.0;
        for j in 0..self.n {
            if self.bounds.has_lower[j] {
                compl += (self.iterate.y[j] - self.bounds.lower[j] + ap * self.step.dy[j])
                    * (self.iterate.z_lower[j] + ad * self.step.dz_lower[j]);
            }
            if self.bounds.has_upper[j] {
                compl += (self.bounds.upper[j] - self.iterate.y[j] - ap * self.step.dy[j])
                    * (self.iterate.z_upper[j] + ad * self.step.dz_upper[j]);
            }
        }
        let mu_aff = compl / self.bounds.count as f64;
        let mu_avg = self.avg_compl();
        let sigma = if mu_avg > 0.0 {
            (mu_aff / mu_avg).max(0.0).powi(3).min(SIGMA_MAX)
        } else {
            0.0
        };
        let mu = (sigma * mu_avg)
            .max(self.settings.mu_min)
            .min(self.settings.mu_max);
        self.set_mu(mu);
        true
    }
}
