//! The discretised tracking optimal-control problem used by the large-problem
//! test (`nlp_large.rs`) and the criterion bench (`benches/nlp_scaling.rs`),
//! which include this file with `#[path]`:
//!
//! ```text
//! min  sum_i h ((x_i - r(t_i))^2 + 0.1 u_i^2),   r(t) = 2 sin(2 pi t),  h = 2 / N
//! s.t. x_{i+1} = x_i + h (u_i - x_i^3 / 2),  x_0 = 0,  -1.5 <= u_i <= 1.5,  |x_i| <= 3
//! ```
#![allow(dead_code)]

use vdm_runtime::nlp::{EvalError, Problem};

/// Variables: x_0..x_N then u_0..u_{N-1}. Constraints: N dynamics rows, then x_0 = 0.
pub struct Tracking {
    n_int: usize,
    h: f64,
    staged: bool,
}

impl Tracking {
    /// The problem with `n_int` intervals on [0, 2].
    pub fn new(n_int: usize) -> Self {
        Self {
            n_int,
            h: 2.0 / n_int as f64,
            staged: false,
        }
    }
    fn r(&self, i: usize) -> f64 {
        2.0 * (2.0 * std::f64::consts::PI * i as f64 * self.h).sin()
    }
    fn u(&self, i: usize) -> usize {
        self.n_int + 1 + i
    }

    /// The same problem naming its variables' stages (interval i holds u_i
    /// and x_{i+1}; x_0 goes with the first), for the stage-wise ordering.
    #[allow(dead_code)]
    pub fn with_stages(mut self) -> Self {
        self.staged = true;
        self
    }
}

impl Problem for Tracking {
    fn num_variables(&self) -> usize {
        2 * self.n_int + 1
    }
    fn variable_stages(&self) -> Option<Vec<Option<u32>>> {
        self.staged.then(|| {
            let x = (0..=self.n_int).map(|j| Some(j.saturating_sub(1) as u32));
            x.chain((0..self.n_int).map(|i| Some(i as u32))).collect()
        })
    }
    fn num_constraints(&self) -> usize {
        self.n_int + 1
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        for j in 0..=self.n_int {
            lower[j] = -3.0;
            upper[j] = 3.0;
        }
        for i in 0..self.n_int {
            lower[self.u(i)] = -1.5;
            upper[self.u(i)] = 1.5;
        }
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower.iter_mut().for_each(|v| *v = 0.0);
        upper.iter_mut().for_each(|v| *v = 0.0);
    }
    fn initial_point(&self, x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        let mut p = Vec::with_capacity(3 * self.n_int + 1);
        for i in 0..self.n_int {
            p.push((i, i));
            p.push((i, i + 1));
            p.push((i, self.u(i)));
        }
        p.push((self.n_int, 0));
        p
    }
    fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        (0..self.num_variables()).map(|j| (j, j)).collect()
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        let mut f = 0.0;
        for i in 0..self.n_int {
            f += self.h * ((x[i] - self.r(i)).powi(2) + 0.1 * x[self.u(i)].powi(2));
        }
        Ok(f)
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        g.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..self.n_int {
            g[i] = 2.0 * self.h * (x[i] - self.r(i));
            g[self.u(i)] = 0.2 * self.h * x[self.u(i)];
        }
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        for i in 0..self.n_int {
            g[i] = x[i + 1] - x[i] - self.h * (x[self.u(i)] - 0.5 * x[i].powi(3));
        }
        g[self.n_int] = x[0];
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], v: &mut [f64]) -> Result<(), EvalError> {
        for i in 0..self.n_int {
            v[3 * i] = -1.0 + 1.5 * self.h * x[i] * x[i];
            v[3 * i + 1] = 1.0;
            v[3 * i + 2] = -self.h;
        }
        v[3 * self.n_int] = 1.0;
        Ok(())
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        v: &mut [f64],
    ) -> Result<(), EvalError> {
        v.iter_mut().for_each(|e| *e = 0.0);
        for i in 0..self.n_int {
            v[i] = sigma * 2.0 * self.h + lambda[i] * 3.0 * self.h * x[i];
            v[self.u(i)] = sigma * 0.2 * self.h;
        }
        Ok(())
    }
}

#[test]
fn tracking_derivatives_match_finite_differences() {
    let mut p = Tracking::new(7);
    let n = p.num_variables();
    let m = p.num_constraints();
    let x: Vec<f64> = (0..n).map(|j| 0.3 * (j as f64 * 1.3).sin()).collect();
    let lambda: Vec<f64> = (0..m).map(|i| 0.5 - (i as f64) * 0.1).collect();
    let eps = 1e-6;
    let mut grad = vec![0.0; n];
    p.gradient(&x, &mut grad).unwrap();
    let jp = p.jacobian_pattern();
    let mut jv = vec![0.0; jp.len()];
    p.jacobian_values(&x, &mut jv).unwrap();
    let mut dense_j = vec![0.0; m * n];
    for (k, &(r, c)) in jp.iter().enumerate() {
        dense_j[r * n + c] += jv[k];
    }
    let hp = p.hessian_pattern();
    let mut hv = vec![0.0; hp.len()];
    p.hessian_values(&x, 1.0, &lambda, &mut hv).unwrap();
    let mut dense_h = vec![0.0; n * n];
    for (k, &(r, c)) in hp.iter().enumerate() {
        dense_h[r * n + c] += hv[k];
    }
    // Lagrangian gradient for the Hessian check.
    let lag_grad = |p: &mut Tracking, x: &[f64]| {
        let mut g = vec![0.0; n];
        p.gradient(x, &mut g).unwrap();
        let mut v = vec![0.0; jp.len()];
        p.jacobian_values(x, &mut v).unwrap();
        for (k, &(r, c)) in jp.iter().enumerate() {
            g[c] += lambda[r] * v[k];
        }
        g
    };
    let g0 = lag_grad(&mut p, &x);
    let f0 = p.objective(&x).unwrap();
    let mut c0 = vec![0.0; m];
    p.constraints(&x, &mut c0).unwrap();
    for j in 0..n {
        let mut xp = x.clone();
        xp[j] += eps;
        let fd = (p.objective(&xp).unwrap() - f0) / eps;
        assert!(
            (fd - grad[j]).abs() < 1e-5,
            "gradient {j}: {fd} vs {}",
            grad[j]
        );
        let mut cp = vec![0.0; m];
        p.constraints(&xp, &mut cp).unwrap();
        for i in 0..m {
            let fd = (cp[i] - c0[i]) / eps;
            assert!(
                (fd - dense_j[i * n + j]).abs() < 1e-5,
                "jacobian ({i}, {j})"
            );
        }
        let gp = lag_grad(&mut p, &xp);
        for i in j..n {
            let fd = (gp[i] - g0[i]) / eps;
            assert!(
                (fd - dense_h[i * n + j]).abs() < 1e-5,
                "hessian ({i}, {j}): {fd} vs {}",
                dense_h[i * n + j]
            );
        }
    }
}
