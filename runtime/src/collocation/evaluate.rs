//! The transcribed NLP as a [`Problem`]: model evaluations at every
//! collocation point, composed with the constant linear maps built in
//! `scatter.rs`, plus the scheme's bilinear `h * xdot` terms, the track rows
//! and the objective terms. Every derivative is exact; nothing is
//! differentiated numerically. The rows and Jacobians of all collocation points
//! come from one [`crate::model::Model::evaluate_batch`] (an interpreted model
//! runs the points together). Model values at the last point asked for are
//! cached, since the solver asks for several quantities at the same point.

use crate::nlp::{EvalError, Problem};

use super::layout::{resolve, Target};
use super::transcribe::Transcription;

impl Transcription<'_> {
    /// The final time at `x`.
    pub(crate) fn final_time_at(&self, x: &[f64]) -> f64 {
        match self.layout.t_idx {
            Some(i) => x[i],
            None => self.fixed_final_time,
        }
    }

    /// Writes the model point `v` of point `p` at `x` into `out`.
    pub(crate) fn point_v(&self, p: usize, x: &[f64], out: &mut [f64]) {
        let n_v = self.layout.n_v;
        let u0 = n_v - self.layout.n_u;
        for (i, o) in out.iter_mut().enumerate().take(n_v) {
            let k = p * n_v + i;
            let mut s = 0.0;
            for &(g, a) in &self.v_columns[self.v_columns_start[k]..self.v_columns_start[k + 1]] {
                s += a * x[g];
            }
            if i >= u0 && self.layout.free_u[i - u0].is_none() {
                s = self.held_control_values[p * self.layout.n_u + i - u0];
            }
            *o = s;
        }
    }

    /// Makes the cached model rows (and Jacobians when `jac`) valid for `x`.
    fn ensure(&mut self, x: &[f64], jac: bool) -> Result<(), EvalError> {
        if x.len() != self.layout.n {
            return Err(EvalError);
        }
        if self.work.last_x.as_slice() != x {
            self.work.last_x.copy_from_slice(x);
            self.work.have_res = false;
            self.work.have_jac = false;
        }
        if self.work.have_jac || (self.work.have_res && !jac) {
            return Ok(());
        }
        let (nr, nj) = (self.layout.n_rows, self.model.jacobian_pattern().len());
        let mut v = std::mem::take(&mut self.work.v);
        let mut res = std::mem::take(&mut self.work.res);
        let mut jv = std::mem::take(&mut self.work.jac);
        let n_v = self.layout.n_v;
        for p in 0..self.layout.n_pt {
            self.point_v(p, x, &mut v[p * n_v..(p + 1) * n_v]);
        }
        let ok = if jac {
            self.model
                .evaluate_batch(
                    &v,
                    &self.params,
                    &mut res,
                    &mut jv[..self.layout.n_pt * nj],
                    None,
                )
                .is_ok()
        } else {
            (0..self.layout.n_pt).all(|p| {
                let r = &mut res[p * nr..(p + 1) * nr];
                let vp = &v[p * n_v..(p + 1) * n_v];
                self.model.residual(vp, &self.params, r).is_ok()
            })
        };
        self.work.v = v;
        self.work.res = res;
        self.work.jac = jv;
        if !ok {
            return Err(EvalError);
        }
        self.work.have_res = true;
        self.work.have_jac = jac;
        Ok(())
    }

    /// The model part of the Hessian: every point's local Hessian (with the
    /// integrand rows weighted by `sigma w h b`) scattered, plus the `(T, v)`
    /// cross terms of the integral when `T` is free. `buf` is (v, lambda, values).
    fn model_hessian(
        &self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
        buf: (&mut [f64], &mut [f64], &mut [f64]),
    ) -> Result<(), EvalError> {
        let (v, lam, hv) = buf;
        let lay = &self.layout;
        let lagrange = self.integral_weights.iter().any(|&w| w != 0.0);
        let nf = lay.intervals as f64;
        let h = self.final_time_at(x) / nf;
        let nj = self.model.jacobian_pattern().len();
        for p in 0..lay.n_pt {
            let b = self.grid.pt_weight[p];
            let r0 = lay.point_row(p);
            lam[..lay.n_mc].copy_from_slice(&lambda[r0..r0 + lay.n_mc]);
            for (j, w) in self.integral_weights.iter().enumerate() {
                lam[lay.n_mc + j] = sigma * w * h * b;
            }
            self.point_v(p, x, v);
            self.model
                .hessian(&v[..lay.n_v], &self.params, lam, hv)
                .map_err(|_| EvalError)?;
            for sc in &self.model_hess_scatter
                [self.model_hess_scatter_start[p]..self.model_hess_scatter_start[p + 1]]
            {
                values[sc.slot as usize] += sc.coeff * hv[sc.src as usize];
            }
            if lagrange && lay.t_idx.is_some() {
                let jac = &self.work.jac[p * nj..(p + 1) * nj];
                let range = self.lagrange_grad_start[p]..self.lagrange_grad_start[p + 1];
                for (&(_, e, c), &slot) in self.lagrange_grad[range.clone()]
                    .iter()
                    .zip(&self.lagrange_time_hess_slots[range])
                {
                    values[slot] += sigma * b * c * jac[e] / nf;
                }
            }
        }
        Ok(())
    }

    /// The control-rate sum `sum_k (c_{k+1} - c_k)^2` of rate term `r`.
    fn rate_sum(&self, r: usize, x: &[f64]) -> f64 {
        self.rates[r]
            .cols
            .windows(2)
            .zip(&self.grid.cp_gap)
            .map(|(c, g)| (x[c[1]] - x[c[0]]).powi(2) / g)
            .sum()
    }
}

impl Problem for Transcription<'_> {
    fn num_variables(&self) -> usize {
        self.layout.n
    }

    fn num_constraints(&self) -> usize {
        self.g_lower.len()
    }

    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower
            .iter_mut()
            .zip(&self.x_lower)
            .for_each(|(d, s)| *d = *s);
        upper
            .iter_mut()
            .zip(&self.x_upper)
            .for_each(|(d, s)| *d = *s);
    }

    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        lower
            .iter_mut()
            .zip(&self.g_lower)
            .for_each(|(d, s)| *d = *s);
        upper
            .iter_mut()
            .zip(&self.g_upper)
            .for_each(|(d, s)| *d = *s);
    }

    fn initial_point(&self, x: &mut [f64]) {
        x.iter_mut()
            .zip(&self.initial_guess)
            .for_each(|(d, s)| *d = *s);
    }

    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.jac_pattern.clone()
    }

    fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        self.hess_pattern.clone()
    }

    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        self.ensure(x, false)?;
        let t = self.final_time_at(x);
        let h = t / self.layout.intervals as f64;
        let mut f = self.final_time_weight * t;
        let (nr, obj0) = (self.layout.n_rows, self.layout.n_mc);
        if self.integral_weights.iter().any(|&w| w != 0.0) {
            for p in 0..self.layout.n_pt {
                let l: f64 = self
                    .integral_weights
                    .iter()
                    .enumerate()
                    .map(|(j, w)| w * self.work.res[p * nr + obj0 + j])
                    .sum();
                f += h * self.grid.pt_weight[p] * l;
            }
        }
        for r in 0..self.rates.len() {
            f += self.rates[r].weight * self.rate_sum(r, x) / h;
        }
        for &(g, w) in &self.mayer_terms {
            f += w * x[g];
        }
        f += self.time_rate_value(x);
        Ok(f)
    }

    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        let lagrange = self.integral_weights.iter().any(|&w| w != 0.0);
        self.ensure(x, lagrange)?;
        if grad.len() != self.layout.n {
            return Err(EvalError);
        }
        grad.iter_mut().for_each(|g| *g = 0.0);
        let t = self.final_time_at(x);
        let nf = self.layout.intervals as f64;
        let h = t / nf;
        let (nr, obj0, nj) = (
            self.layout.n_rows,
            self.layout.n_mc,
            self.model.jacobian_pattern().len(),
        );
        let mut dt = self.final_time_weight;
        if lagrange {
            for p in 0..self.layout.n_pt {
                let b = self.grid.pt_weight[p];
                for &(g, e, c) in &self.lagrange_grad
                    [self.lagrange_grad_start[p]..self.lagrange_grad_start[p + 1]]
                {
                    grad[g] += h * b * c * self.work.jac[p * nj + e];
                }
                let l: f64 = self
                    .integral_weights
                    .iter()
                    .enumerate()
                    .map(|(j, w)| w * self.work.res[p * nr + obj0 + j])
                    .sum();
                dt += b * l / nf;
            }
        }
        for (r, rate) in self.rates.iter().enumerate() {
            let c = &rate.cols;
            for q in 0..c.len().saturating_sub(1) {
                let d = 2.0 * rate.weight * (x[c[q + 1]] - x[c[q]]) / (h * self.grid.cp_gap[q]);
                grad[c[q + 1]] += d;
                grad[c[q]] -= d;
            }
            dt -= rate.weight * self.rate_sum(r, x) / (h * t);
        }
        for &(g, w) in &self.mayer_terms {
            grad[g] += w;
        }
        self.time_rate_gradient(x, grad);
        if let Some(ti) = self.layout.t_idx {
            grad[ti] += dt;
        }
        Ok(())
    }

    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        self.ensure(x, false)?;
        if g.len() != self.g_lower.len() {
            return Err(EvalError);
        }
        let lay = &self.layout;
        let h = self.final_time_at(x) / lay.intervals as f64;
        for p in 0..lay.n_pt {
            let r0 = lay.point_row(p);
            g[r0..r0 + lay.n_mc]
                .copy_from_slice(&self.work.res[p * lay.n_rows..p * lay.n_rows + lay.n_mc]);
        }
        for (ri, rel) in self.grid.relations.iter().enumerate() {
            for i in 0..lay.n_x {
                let mut s = 0.0;
                for &(sn, c) in &rel.x {
                    s += c * x[lay.x(sn, i)];
                }
                for &(pt, d) in &rel.xdot {
                    s -= h * d * x[lay.xdot(pt, i)];
                }
                g[lay.rel_row(ri, i)] = s;
            }
        }
        if let Some(tm) = &self.track {
            for sn in 0..lay.n_sn {
                let (Some(si), Some(wi)) = (lay.s(sn), lay.w(sn)) else {
                    continue;
                };
                let f = tm.track.frame(x[si]);
                let w = x[wi];
                let (rx, ry) = lay.track_rows(sn);
                g[rx] = x[lay.x(sn, tm.xi)] - f.p[0] - w * f.n[0];
                g[ry] = x[lay.x(sn, tm.yi)] - f.p[1] - w * f.n[1];
            }
        }
        for (b, &col) in self.boundary_vars.iter().enumerate() {
            g[lay.bc_off + b] = x[col];
        }
        let per_off = lay.bc_off + self.boundary_vars.len();
        for (q, &(first, last)) in self.periodic.iter().enumerate() {
            g[per_off + q] = x[last] - x[first];
        }
        Ok(())
    }

    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        self.ensure(x, true)?;
        if values.len() != self.jac_pattern.len() {
            return Err(EvalError);
        }
        values.iter_mut().for_each(|v| *v = 0.0);
        let nj = self.model.jacobian_pattern().len();
        let nf = self.layout.intervals as f64;
        let h = self.final_time_at(x) / nf;
        for p in 0..self.layout.n_pt {
            let jac = &self.work.jac[p * nj..(p + 1) * nj];
            for sc in &self.model_jac_scatter
                [self.model_jac_scatter_start[p]..self.model_jac_scatter_start[p + 1]]
            {
                values[sc.slot as usize] += sc.coeff * jac[sc.src as usize];
            }
        }
        for &(slot, c) in &self.jac_constants {
            values[slot] += c;
        }
        for &(slot, d) in &self.jac_step_terms {
            values[slot] -= h * d;
        }
        for &(slot, col, d) in &self.jac_final_time_terms {
            values[slot] -= d * x[col] / nf;
        }
        if let Some(tm) = &self.track {
            for (sn, slots) in tm.jac.iter().enumerate() {
                let (Some(si), Some(wi)) = (self.layout.s(sn), self.layout.w(sn)) else {
                    continue;
                };
                let f = tm.track.frame(x[si]);
                let w = x[wi];
                values[slots[0]] -= f.dp[0] + w * f.dn[0];
                values[slots[1]] -= f.n[0];
                values[slots[2]] -= f.dp[1] + w * f.dn[1];
                values[slots[3]] -= f.n[1];
            }
        }
        Ok(())
    }

    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        let lagrange = self.integral_weights.iter().any(|&w| w != 0.0);
        self.ensure(x, lagrange && self.layout.t_idx.is_some())?;
        if lambda.len() != self.g_lower.len() || values.len() != self.hess_pattern.len() {
            return Err(EvalError);
        }
        values.iter_mut().for_each(|v| *v = 0.0);
        let mut v = std::mem::take(&mut self.work.v);
        let mut lam = std::mem::take(&mut self.work.lam);
        let mut hv = std::mem::take(&mut self.work.hess);
        let ok = self.model_hessian(x, sigma, lambda, values, (&mut v, &mut lam, &mut hv));
        self.work.v = v;
        self.work.lam = lam;
        self.work.hess = hv;
        ok?;
        let lay = &self.layout;
        let nf = lay.intervals as f64;
        let t = self.final_time_at(x);
        let h = t / nf;
        for &(slot, row, d) in &self.hess_final_time_terms {
            values[slot] -= lambda[row] * d / nf;
        }
        if let Some(tm) = &self.track {
            for (sn, slots) in tm.hess.iter().enumerate() {
                let (Some(si), Some(wi)) = (lay.s(sn), lay.w(sn)) else {
                    continue;
                };
                let f = tm.track.frame(x[si]);
                let w = x[wi];
                let (rx, ry) = lay.track_rows(sn);
                let (lx, ly) = (lambda[rx], lambda[ry]);
                values[slots[0]] -= lx * (f.ddp[0] + w * f.ddn[0]) + ly * (f.ddp[1] + w * f.ddn[1]);
                values[slots[1]] -= lx * f.dn[0] + ly * f.dn[1];
            }
        }
        self.time_rate_hessian(x, sigma, values);
        for (r, rate) in self.rates.iter().enumerate() {
            let c = &rate.cols;
            let k = c.len();
            let a = sigma * 2.0 * rate.weight / h;
            let gap = &self.grid.cp_gap;
            for q in 0..k {
                let mut deg = 0.0;
                if q > 0 {
                    deg += 1.0 / gap[q - 1];
                }
                if q + 1 < k {
                    deg += 1.0 / gap[q];
                }
                values[rate.diag[q]] += a * deg;
            }
            for q in 0..k.saturating_sub(1) {
                values[rate.off[q]] -= a / gap[q];
            }
            if let Some(tt) = rate.tt {
                let f = rate.weight * self.rate_sum(r, x) / h;
                values[tt] += sigma * 2.0 * f / (t * t);
                for q in 0..k {
                    let mut d = 0.0;
                    if q > 0 {
                        d += (x[c[q]] - x[c[q - 1]]) / gap[q - 1];
                    }
                    if q + 1 < k {
                        d -= (x[c[q + 1]] - x[c[q]]) / gap[q];
                    }
                    values[rate.tcol[q]] -= sigma * 2.0 * rate.weight * d / (h * t);
                }
            }
        }
        Ok(())
    }

    fn variable_scaling(&self) -> Option<Vec<f64>> {
        self.spec.scaling.then(|| self.x_scale.clone())
    }

    fn constraint_scaling(&self) -> Option<Vec<f64>> {
        self.spec.scaling.then(|| self.g_scale.clone())
    }

    fn variable_stages(&self) -> Option<Vec<Option<u32>>> {
        Some(self.layout.stages(&self.grid))
    }
    fn horizon_variable(&self) -> Option<usize> {
        self.layout.t_idx
    }
    /// The spatial formulation's `dt/ds` at every point.
    fn positive_variables(&self) -> Vec<usize> {
        let Some(sp) = &self.spec.spatial else {
            return Vec::new();
        };
        match resolve(self.model.info(), true, "spatial", &sp.time) {
            Ok(Target::State(i)) => self
                .layout
                .instances(Target::Deriv(i), &self.grid)
                .into_iter()
                .map(|(g, _)| g)
                .collect(),
            _ => Vec::new(),
        }
    }
}
