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
        self.mu = mu;
        self.tau = self.set.tau_min.max(1.0 - mu);
        if self.nlp.set_barrier_parameter(mu) {
            // The objective changed: refresh f and its gradient (they were
            // valid at this point before, so failure is not expected).
            if let Some(f) = self.nlp.f(&self.y) {
                self.f = f;
            }
            let _ = self.nlp.grad(&self.y, &mut self.grad);
            self.rd_current = false;
        }
    }

    /// Lower bound of the monotone mu: IPOPT's min(tol, compl_inf_tol) /
    /// (barrier_tol_factor + 1), and never below mu_min.
    pub(super) fn smallest_mu(&self) -> f64 {
        let s = &self.set;
        (s.tol.min(s.compl_inf_tol) / (s.barrier_tol_factor + 1.0)).max(s.mu_min)
    }

    fn sufficient_progress(&self, err: f64) -> bool {
        self.refs.is_empty() || self.refs.iter().any(|r| err <= REFS_RED_FACT * r)
    }

    /// Called once per iteration before the step: in free (adaptive) mode,
    /// checks progress and may switch to the monotone mode; in monotone mode
    /// decreases mu while the barrier problem is solved to
    /// `barrier_tol_factor * mu` (and may switch back to free mode).
    pub(super) fn update_barrier_before_step(&mut self, e0: &Errors) {
        if self.free_mode {
            if self.sufficient_progress(e0.opt) {
                self.refs.push(e0.opt);
                if self.refs.len() > NUM_REFS {
                    self.refs.remove(0);
                }
                // mu changes every iteration: the filter of the previous
                // barrier problem does not apply.
                self.filter.reset();
                return;
            }
            self.switch_to_fixed_mode();
        }
        let adaptive = self.set.mu_strategy == super::settings::MuStrategy::Adaptive;
        loop {
            // The point has not moved since `e0` (the iteration's first
            // `errors`): only the complementarity term changes with mu,
            // unless the objective does as well.
            let e_mu = if self.rd_current {
                self.errors_with_dual_residual(self.mu).opt
            } else {
                self.errors(self.mu).opt
            };
            if !(e_mu <= self.set.barrier_tol_factor * self.mu || self.force_mu_decrease) {
                break;
            }
            if adaptive && !self.force_mu_decrease && self.sufficient_progress(e0.opt) {
                self.free_mode = true;
                self.refs.clear();
                self.refs.push(e0.opt);
                self.filter.reset();
                return;
            }
            self.force_mu_decrease = false;
            let s = &self.set;
            let new_mu = self.smallest_mu().max(
                (s.mu_linear_decrease_factor * self.mu)
                    .min(self.mu.powf(s.mu_superlinear_decrease_power)),
            );
            if new_mu >= self.mu {
                break;
            }
            self.set_mu(new_mu);
            self.filter.reset();
        }
    }

    /// Leaves the free mode: mu from the average complementarity, new filter.
    pub(super) fn switch_to_fixed_mode(&mut self) {
        self.free_mode = false;
        let mu = (MONOTONE_INIT_FACTOR * self.avg_compl())
            .max(self.set.mu_min)
            .max(self.smallest_mu());
        self.set_mu(mu.min(self.set.mu_max));
        self.filter.reset();
    }

    /// Mehrotra's probing rule with the current factorisation: the affine
    /// scaling step (mu = 0) predicts the complementarity reachable, and
    /// mu = sigma * average complementarity with sigma = (mu_aff / mu_avg)^3.
    pub(super) fn probing_mu(&mut self) -> bool {
        if self.n_bounds == 0 {
            self.set_mu(self.set.mu_min);
            return true;
        }
        if !self.solve_step(0.0, None) {
            return false;
        }
        let ap = self.max_step_primal(&self.dy, 1.0);
        let ad = self.max_step_dual(1.0);
        let mut compl = 0.0;
        for j in 0..self.n {
            if self.has_lo[j] {
                compl +=
                    (self.y[j] - self.lo[j] + ap * self.dy[j]) * (self.zl[j] + ad * self.dzl[j]);
            }
            if self.has_up[j] {
                compl +=
                    (self.up[j] - self.y[j] - ap * self.dy[j]) * (self.zu[j] + ad * self.dzu[j]);
            }
        }
        let mu_aff = compl / self.n_bounds as f64;
        let mu_avg = self.avg_compl();
        let sigma = if mu_avg > 0.0 {
            (mu_aff / mu_avg).max(0.0).powi(3).min(SIGMA_MAX)
        } else {
            0.0
        };
        let mu = (sigma * mu_avg).max(self.set.mu_min).min(self.set.mu_max);
        self.set_mu(mu);
        true
    }
}
