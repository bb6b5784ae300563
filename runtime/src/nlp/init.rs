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
                self.set.warm_start_bound_push,
                self.set.warm_start_bound_frac,
            )
        } else {
            (self.set.bound_push, self.set.bound_frac)
        };
        for j in 0..self.n {
            let mut v = y0.get(j).copied().unwrap_or(0.0);
            let (l, u) = (self.lo[j], self.up[j]);
            match (self.has_lo[j], self.has_up[j]) {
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
            self.y[j] = v;
        }
        self.nlp.set_barrier_parameter(self.mu);
        if !self.eval_point() {
            return Err(Status::EvaluationError);
        }
        match mult {
            Some((lam, zl, zu)) => {
                let p = self.set.warm_start_mult_bound_push;
                for i in 0..self.m {
                    self.lam[i] = lam.get(i).copied().unwrap_or(0.0);
                }
                for j in 0..self.n {
                    self.zl[j] = if self.has_lo[j] {
                        zl.get(j).copied().unwrap_or(0.0).max(p)
                    } else {
                        0.0
                    };
                    self.zu[j] = if self.has_up[j] {
                        zu.get(j).copied().unwrap_or(0.0).max(p)
                    } else {
                        0.0
                    };
                }
            }
            None => {
                for j in 0..self.n {
                    self.zl[j] = if self.has_lo[j] {
                        self.set.bound_mult_init_val
                    } else {
                        0.0
                    };
                    self.zu[j] = if self.has_up[j] {
                        self.set.bound_mult_init_val
                    } else {
                        0.0
                    };
                }
                self.least_squares_multipliers();
            }
        }
        let theta = self.theta(&self.c);
        self.theta_max = self.set.theta_max_fact * theta.max(1.0);
        self.theta_min = self.set.theta_min_fact * theta.max(1.0);
        Ok(())
    }

    /// Evaluates f, grad f, c and J at `self.y`.
    pub(super) fn eval_point(&mut self) -> bool {
        match self.nlp.f(&self.y) {
            Some(f) => self.f = f,
            None => return false,
        }
        self.nlp.grad(&self.y, &mut self.grad)
            && self.nlp.c(&self.y, &mut self.c)
            && self.nlp.jac(&self.y, &mut self.jac)
    }

    /// lambda from min ||grad f + J^T lambda - z_L + z_U||: solves
    /// [[I, J^T], [J, 0]] [w; lambda] = [-(grad f - z_L + z_U); 0]. Discarded
    /// (set to 0) if larger than `constr_mult_init_max`.
    pub(super) fn least_squares_multipliers(&mut self) {
        self.lam.iter_mut().for_each(|v| *v = 0.0);
        if self.m == 0 {
            return;
        }
        self.hess.iter_mut().for_each(|v| *v = 0.0);
        self.sigma.iter_mut().for_each(|v| *v = 1.0);
        self.kkt.assemble(&self.hess, &self.sigma, &self.jac);
        if self.kkt.factorize_corrected(&self.set, self.mu).is_err() {
            return;
        }
        for j in 0..self.n {
            self.rhs[j] = -(self.grad[j] - self.zl[j] + self.zu[j]);
        }
        self.rhs[self.n..].iter_mut().for_each(|v| *v = 0.0);
        if self.kkt.solve(&self.rhs, &mut self.sol, &self.set) {
            let lam = &self.sol[self.n..];
            if inf_norm(lam) <= self.set.constr_mult_init_max {
                self.lam.copy_from_slice(lam);
            }
        }
    }
}
