//! Initialisation of the interior-point iteration: the starting point pushed
//! into the bounds, the bound multipliers, and the least-squares estimate of
//! the constraint multipliers (also used after a restoration phase).

use super::formulation::Nlp;
use super::ipm::Ipm;
use super::kkt::inf_norm;
use super::status::Status;

impl<N: Nlp> Ipm<'_, N> {
    /// Pushes `y0` into the bounds, evaluates the functions there and
    /// initialises the multipliers: `mult = (lambda, z_L, z_U)` if given
    /// (warm start), else z = bound_mult_init_val and least-squares lambda.
    pub fn initialize(
        &mut self,
        y0: &[f64],
        mult: Option<(&[f64], &[f64], &[f64])>,
    ) -> Result<(), Status> {
        let (push, frac) = if mult.is_some() {
            (
                self.settings.warm_start_bound_push,
                self.settings.warm_start_bound_frac,
            )
        } else {
            (self.settings.bound_push, self.settings.bound_frac)
        };
        for j in 0..self.n {
            let mut v = y0.get(j).copied().unwrap_or(0.0);
            let (l, u) = (self.bounds.lower[j], self.bounds.upper[j]);
            match (self.bounds.has_lower[j], self.bounds.has_upper[j]) {
                (true, true) => {
                    let pl = (push * l.abs().max(1.0)).min(frac * (u - l));
                    let pu = (push * u.abs().max(1.0)).min(frac * (u - l));
                    if l + pl <= u - pu {
                        v = v.max(l + pl).min(u - pu);
                    } else {
                        v = 0.5 * (l + u);
                    }
                }
                (true, false) => v = v.max(l + push * l.abs().max(1.0)),
                (false, true) => v = v.min(u - push * u.abs().max(1.0)),
                (false, false) => {}
            }
            self.iterate.y[j] = v;
        }
        self.nlp.set_barrier_parameter(self.barrier.mu);
        if !self.eval_point() {
            return Err(Status::EvaluationError);
        }
        match mult {
            Some((lam, zl, zu)) => {
                let p = self.settings.warm_start_mult_bound_push;
                for i in 0..self.m {
                    self.iterate.lambda[i] = lam.get(i).copied().unwrap_or(0.0);
                }
                for j in 0..self.n {
                    self.iterate.z_lower[j] = if self.bounds.has_lower[j] {
                        zl.get(j).copied().unwrap_or(0.0).max(p)
                    } else {
                        0.0
                    };
                    self.iterate.z_upper[j] = if self.bounds.has_upper[j] {
                        zu.get(j).copied().unwrap_or(0.0).max(p)
                    } else {
                        0.0
                    };
                }
            }
            None => {
                for j in 0..self.n {
                    self.iterate.z_lower[j] = if self.bounds.has_lower[j] {
                        self.settings.bound_mult_init_val
                    } else {
                        0.0
                    };
                    self.iterate.z_upper[j] = if self.bounds.has_upper[j] {
                        self.settings.bound_mult_init_val
                    } else {
                        0.0
                    };
                }
                self.least_squares_multipliers();
            }
        }
        let theta = self.theta(&self.iterate.c);
        self.search.theta_max = self.settings.theta_max_fact * theta.max(1.0);
        self.search.theta_min = self.settings.theta_min_fact * theta.max(1.0);
        Ok(())
    }

    /// Evaluates f, grad f, c and J at `self.iterate.y`.
    pub(super) fn eval_point(&mut self) -> bool {
        match self.nlp.f(&self.iterate.y) {
            Some(f) => self.iterate.f = f,
            None => return false,
        }
        self.nlp.grad(&self.iterate.y, &mut self.iterate.grad_f)
            && self.nlp.c(&self.iterate.y, &mut self.iterate.c)
            && self.nlp.jac(&self.iterate.y, &mut self.iterate.jac_c)
    }

    /// lambda from min ||grad f + J^T lambda - z_L + z_U||: solves
    /// [[I, J^T], [J, 0]] [w; lambda] = [-(grad f - z_L + z_U); 0]. Discarded
    /// (set to 0) if larger than `constr_mult_init_max`.
    pub(super) fn least_squares_multipliers(&mut self) {
        self.iterate.lambda.iter_mut().for_each(|v| *v = 0.0);
        if self.m == 0 {
            return;
        }
        self.work.hess.iter_mut().for_each(|v| *v = 0.0);
        self.work.sigma.iter_mut().for_each(|v| *v = 1.0);
        self.kkt
            .assemble(&self.work.hess, &self.work.sigma, &self.iterate.jac_c);
        if self
            .kkt
            .factorize_corrected(&self.settings, self.barrier.mu)
            .is_err()
        {
            return;
        }
        for j in 0..self.n {
            self.work.rhs[j] =
                -(self.iterate.grad_f[j] - self.iterate.z_lower[j] + self.iterate.z_upper[j]);
        }
        self.work.rhs[self.n..].iter_mut().for_each(|v| *v = 0.0);
        if self
            .kkt
            .solve(&self.work.rhs, &mut self.work.sol, &self.settings)
        {
            let lam = &self.work.sol[self.n..];
            if inf_norm(lam) <= self.settings.constr_mult_init_max {
                self.iterate.lambda.copy_from_slice(lam);
            }
        }
    }
}
