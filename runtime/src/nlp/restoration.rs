//! Feasibility restoration phase (Waechter & Biegler 2006, section 3.3).
//!
//! When the filter line search cannot find an acceptable step, the solver
//! minimises the constraint violation instead: with p, n >= 0,
//!
//! ```text
//! min  rho * sum(p + n) + zeta/2 * ||D_R (x - x_R)||^2   s.t.  c(x) - p + n = 0,  x_L <= x <= x_U
//! ```
//!
//! solved by a nested run of the same interior-point method. The phase ends
//! as soon as a point reduces theta by `required_infeasibility_reduction` and
//! is acceptable to the outer filter; if the restoration problem converges
//! instead, the problem is locally infeasible.

use super::formulation::Nlp;
use super::ipm::Ipm;
use super::iterate::Bounds;
use super::kkt::inf_norm;
use super::settings::MuStrategy;
use super::status::Status;

/// The restoration problem built on an [`Nlp`]; variables (x, p, n).
pub(crate) struct RestoNlp<'r> {
    orig: &'r mut dyn Nlp,
    n0: usize,
    m: usize,
    rho: f64,
    zeta: f64,
    dr2: Vec<f64>,
    x_ref: Vec<f64>,
    lower: Vec<f64>,
    upper: Vec<f64>,
    jr: Vec<usize>,
    jc: Vec<usize>,
    orig_nj: usize,
    hr: Vec<usize>,
    hc: Vec<usize>,
    orig_nh: usize,
}

impl<'r> RestoNlp<'r> {
    /// Restoration problem around the reference point `x_ref`.
    pub fn new(orig: &'r mut dyn Nlp, x_ref: &[f64], rho: f64, zeta: f64) -> Self {
        let n0 = orig.n();
        let m = orig.m();
        let mut lower = orig.lower().to_vec();
        let mut upper = orig.upper().to_vec();
        lower.extend(std::iter::repeat_n(0.0, 2 * m));
        upper.extend(std::iter::repeat_n(f64::INFINITY, 2 * m));
        let (ojr, ojc) = orig.jac_pattern();
        let orig_nj = ojr.len();
        let mut jr = ojr.to_vec();
        let mut jc = ojc.to_vec();
        for i in 0..m {
            jr.push(i);
            jc.push(n0 + i);
        }
        for i in 0..m {
            jr.push(i);
            jc.push(n0 + m + i);
        }
        let (ohr, ohc) = orig.hess_pattern();
        let orig_nh = ohr.len();
        let mut hr = ohr.to_vec();
        let mut hc = ohc.to_vec();
        for j in 0..n0 {
            hr.push(j);
            hc.push(j);
        }
        let dr2 = x_ref
            .iter()
            .map(|v| (1.0f64).min(1.0 / v.abs()).powi(2))
            .collect();
        Self {
            orig,
            n0,
            m,
            rho,
            zeta,
            dr2,
            x_ref: x_ref.to_vec(),
            lower,
            upper,
            jr,
            jc,
            orig_nj,
            hr,
            hc,
            orig_nh,
        }
    }
}

impl Nlp for RestoNlp<'_> {
    fn set_barrier_parameter(&mut self, mu: f64) -> bool {
        // IPOPT's proximity weight zeta = sqrt(mu) follows the restoration
        // phase's own barrier parameter, so that it vanishes at convergence.
        self.zeta = mu.sqrt();
        true
    }
    fn n(&self) -> usize {
        self.n0 + 2 * self.m
    }
    /// The original problem's: the restoration phase leaves its domain no more than its steps do.
    fn positives(&self) -> Vec<usize> {
        self.orig.positives()
    }
    fn m(&self) -> usize {
        self.m
    }
    fn lower(&self) -> &[f64] {
        &self.lower
    }
    fn upper(&self) -> &[f64] {
        &self.upper
    }
    fn jac_pattern(&self) -> (&[usize], &[usize]) {
        (&self.jr, &self.jc)
    }
    fn hess_pattern(&self) -> (&[usize], &[usize]) {
        (&self.hr, &self.hc)
    }
    fn f(&mut self, y: &[f64]) -> Option<f64> {
        let pn: f64 = y[self.n0..].iter().sum();
        let prox: f64 = (0..self.n0)
            .map(|j| self.dr2[j] * (y[j] - self.x_ref[j]).powi(2))
            .sum();
        let v = self.rho * pn + 0.5 * self.zeta * prox;
        v.is_finite().then_some(v)
    }
    fn grad(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        for j in 0..self.n0 {
            out[j] = self.zeta * self.dr2[j] * (y[j] - self.x_ref[j]);
        }
        out[self.n0..].iter_mut().for_each(|v| *v = self.rho);
        true
    }
    fn c(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        if !self.orig.c(&y[..self.n0], out) {
            return false;
        }
        for i in 0..self.m {
            out[i] += y[self.n0 + self.m + i] - y[self.n0 + i];
        }
        true
    }
    fn jac(&mut self, y: &[f64], out: &mut [f64]) -> bool {
        if !self.orig.jac(&y[..self.n0], &mut out[..self.orig_nj]) {
            return false;
        }
        let (p, n) = out[self.orig_nj..].split_at_mut(self.m);
        p.iter_mut().for_each(|v| *v = -1.0);
        n.iter_mut().for_each(|v| *v = 1.0);
        true
    }
    fn hess(&mut self, y: &[f64], sigma: f64, lambda: &[f64], out: &mut [f64]) -> bool {
        if !self
            .orig
            .hess(&y[..self.n0], 0.0, lambda, &mut out[..self.orig_nh])
        {
            return false;
        }
        for j in 0..self.n0 {
            out[self.orig_nh + j] = sigma * self.zeta * self.dr2[j];
        }
        true
    }
}

/// Barrier objective `f - mu sum ln(slack) + kd sum(slack of a one-sided
/// bound)` for the bounds `bounds` (infinity outside them).
pub(crate) fn barrier_value(f: f64, y: &[f64], bounds: &Bounds, mu: f64, kd: f64) -> f64 {
    let (lo, up) = (&bounds.lower, &bounds.upper);
    let (has_lo, has_up) = (&bounds.has_lower, &bounds.has_upper);
    let mut phi = f;
    for j in 0..y.len() {
        if has_lo[j] {
            let s = y[j] - lo[j];
            if !(s > 0.0) {
                return f64::INFINITY;
            }
            phi -= mu * s.ln();
            if !has_up[j] {
                phi += kd * s;
            }
        }
        if has_up[j] {
            let s = up[j] - y[j];
            if !(s > 0.0) {
                return f64::INFINITY;
            }
            phi -= mu * s.ln();
            if !has_lo[j] {
                phi += kd * s;
            }
        }
    }
    phi
}

impl<N: Nlp> Ipm<'_, N> {
    /// Runs the restoration phase from the current iterate. `None` if it
    /// found an acceptable point (now the current iterate), else the status
    /// the whole solve ends with.
    pub(super) fn restoration(&mut self) -> Option<Status> {
        self.counters.profile.restorations += 1;
        let n0 = self.n;
        let m = self.m;
        let theta_k = self.theta(&self.iterate.c);
        let phi_k = self.barrier_objective(self.iterate.f, &self.iterate.y);
        self.search.filter.add(
            (1.0 - self.settings.gamma_theta) * theta_k,
            phi_k - self.settings.gamma_phi * theta_k,
        );
        self.search.watchdog = None;
        self.search.shortened = 0;
        let mu_r = self.barrier.mu.max(inf_norm(&self.iterate.c));
        let rho = self.settings.resto_penalty_parameter;
        // Starting point: x as now, p and n solving the barrier problem in (p, n).
        let mut y0 = self.iterate.y.clone();
        y0.resize(n0 + 2 * m, 0.0);
        for i in 0..m {
            // Minimiser of rho (p + n) - mu ln p - mu ln n with p - n = c
            // (IPOPT's formula), evaluated without cancellation: the larger
            // of p and n from the root, the other from the difference.
            let ci = self.iterate.c[i];
            let root = |c: f64| {
                let a = (mu_r - rho * c) / (2.0 * rho);
                a + (a * a + mu_r * c / (2.0 * rho)).sqrt()
            };
            let (p, nn) = if ci >= 0.0 {
                let nn = root(ci);
                (ci + nn, nn)
            } else {
                let p = root(-ci);
                (p, p - ci)
            };
            y0[n0 + i] = p;
            y0[n0 + m + i] = nn;
        }
        let lam0 = vec![0.0; m];
        let mut zl0: Vec<f64> = self.iterate.z_lower.iter().map(|z| z.min(rho)).collect();
        let mut zu0: Vec<f64> = self.iterate.z_upper.iter().map(|z| z.min(rho)).collect();
        for k in 0..2 * m {
            zl0.push(mu_r / y0[n0 + k].max(f64::MIN_POSITIVE));
            zu0.push(0.0);
        }
        let mut inner_set = self.settings.clone();
        inner_set.mu_init = mu_r;
        inner_set.restoration = false;
        inner_set.mu_strategy = MuStrategy::Monotone;
        // The inner solver counts from the outer count (`resto_iters` below),
        // so the same limit applies to the total.
        inner_set.max_iter = self.settings.max_iter;
        // The starting point is already interior (x from the current iterate,
        // p and n from the formula): do not push it.
        inner_set.warm_start_bound_push = 0.0;
        inner_set.warm_start_bound_frac = 0.0;
        let kappa = self.settings.required_infeasibility_reduction;
        let filter = self.search.filter.clone();
        let bounds = self.bounds.clone();
        let (mu, kd) = (self.barrier.mu, self.settings.kappa_d * self.barrier.mu);
        let mut accepted = false;
        let mut final_theta_inf = f64::INFINITY;
        let mut hook = |r: &mut RestoNlp<'_>, yr: &[f64], cr: &[f64]| -> bool {
            let mut theta = 0.0;
            let mut theta_inf = 0.0f64;
            for i in 0..m {
                let v = (cr[i] + yr[n0 + i] - yr[n0 + m + i]).abs();
                theta += v;
                theta_inf = theta_inf.max(v);
            }
            final_theta_inf = theta_inf;
            if theta > kappa * theta_k {
                return false;
            }
            let Some(f) = r.orig.f(&yr[..n0]) else {
                return false;
            };
            let phi = barrier_value(f, &yr[..n0], &bounds, mu, kd);
            accepted = phi.is_finite() && filter.acceptable(theta, phi);
            accepted
        };
        let base_iters = self.iterations();
        let kkt = self.resto_kkt.take();
        let x_ref = self.iterate.y.clone();
        let zeta = mu_r.sqrt();
        let (status, inner_iters, y_new, zl_new, zu_new, kkt) = {
            let mut resto = RestoNlp::new(&mut *self.nlp as &mut dyn Nlp, &x_ref, rho, zeta);
            let log: Option<&mut dyn std::io::Write> = match self.log.as_mut() {
                Some(l) => Some(&mut **l),
                None => None,
            };
            let mut inner = match Ipm::new(&mut resto, inner_set, log, self.start, true, kkt) {
                Ok(ipm) => ipm,
                Err(_) => return Some(Status::NumericalError),
            };
            inner.counters.resto_iters = base_iters;
            if inner.initialize(&y0, Some((&lam0, &zl0, &zu0))).is_err() {
                return Some(Status::RestorationFailed);
            }
            let status = inner.run(Some(&mut hook));
            let y_new = inner.iterate.y[..n0].to_vec();
            let zl_new = inner.iterate.z_lower[..n0].to_vec();
            let zu_new = inner.iterate.z_upper[..n0].to_vec();
            let iters = inner.counters.iter;
            (status, iters, y_new, zl_new, zu_new, inner.kkt)
        };
        self.resto_kkt = Some(kkt);
        self.counters.resto_iters += inner_iters;
        if !accepted {
            if matches!(
                status,
                Status::Solved | Status::Acceptable | Status::StepTooSmall
            ) {
                // Return the least-infeasible point found, as IPOPT does.
                let y_old = std::mem::replace(&mut self.iterate.y, y_new);
                if !self.eval_point() {
                    self.iterate.y = y_old;
                    let _ = self.eval_point();
                }
            }
            return Some(match status {
                Status::Solved | Status::Acceptable | Status::StepTooSmall
                    if final_theta_inf > self.settings.constr_viol_tol =>
                {
                    Status::Infeasible
                }
                Status::MaxIterations => Status::MaxIterations,
                Status::MaxTime => Status::MaxTime,
                Status::Interrupted => Status::Interrupted,
                Status::EvaluationError => Status::EvaluationError,
                _ => Status::RestorationFailed,
            });
        }
        self.iterate.y.copy_from_slice(&y_new);
        if !self.eval_point() {
            return Some(Status::EvaluationError);
        }
        let reset =
            inf_norm(&zl_new).max(inf_norm(&zu_new)) > self.settings.bound_mult_reset_threshold;
        for j in 0..n0 {
            self.iterate.z_lower[j] = if !self.bounds.has_lower[j] {
                0.0
            } else if reset {
                self.settings.bound_mult_init_val
            } else {
                zl_new[j]
            };
            self.iterate.z_upper[j] = if !self.bounds.has_upper[j] {
                0.0
            } else if reset {
                self.settings.bound_mult_init_val
            } else {
                zu_new[j]
            };
        }
        self.least_squares_multipliers();
        self.info.tag = 'r';
        self.info.alpha_pr = 1.0;
        self.info.alpha_du = 1.0;
        None
    }
}
