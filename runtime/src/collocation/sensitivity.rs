//! The derivative of the optimal objective with respect to the model's
//! parameters, from a KKT point: at an optimum where the active set does
//! not change, dJ*/dp is the parameter gradient of the Lagrangian
//! `L = f + lambda^T c - z_L^T (x - x_L) + z_U^T (x - x_U)` (IPOPT's signs),
//! so no re-solve is needed. This module computes the part that comes
//! through the model: the model rows at every collocation point weighted by
//! their multipliers, and the objective's integrand rows weighted by the
//! quadrature, with the exact `Model::param_jacobian`. The part through
//! bounds and boundary conditions that are expressions of parameters is
//! the caller's (they are numbers here): [`Transcription::bound_gradient`]
//! turns the change of the NLP's bounds into the same kind of term.

use crate::nlp::{KktAt, KktAtError, KktEntries, KktReuse, KktVector, Problem, Settings, Solution};

use super::error::OcpError;
use super::spec::OcpSpec;
use super::transcribe::Transcription;
use crate::model::Model;

/// A KKT matrix that could not be had, as an error of the transcription.
pub(super) fn kkt_error(e: KktAtError) -> OcpError {
    OcpError::Invalid(format!("the KKT matrix at the solution: {e}"))
}

impl<'m> Transcription<'m> {
    /// dL/dp through the model at the raw result `raw` (unscaled primal
    /// values and multipliers of this transcription): one entry per model
    /// parameter.
    pub fn parameter_gradient(&self, raw: &Solution) -> Result<Vec<f64>, OcpError> {
        let model = self.model;
        let lay = &self.layout;
        let pat = model.param_jacobian_pattern();
        let n_p = model.info().params.len();
        let mut grad = vec![0.0; n_p];
        if raw.x.len() != lay.n || raw.lambda.len() < lay.n_pt * lay.n_mc {
            return Err(OcpError::Invalid(format!(
                "a result of {} variables and {} multipliers is not one of this transcription ({} variables)",
                raw.x.len(),
                raw.lambda.len(),
                lay.n
            )));
        }
        let h = self.final_time_at(&raw.x) / lay.intervals as f64;
        let mut v = vec![0.0; lay.n_v];
        let mut vals = vec![0.0; pat.len()];
        for p in 0..lay.n_pt {
            self.point_v(p, &raw.x, &mut v);
            model
                .param_jacobian(&v, &self.params, &mut vals)
                .map_err(OcpError::Eval)?;
            let r0 = lay.point_row(p);
            let quad = h * self.grid.pt_weight[p];
            for (&(row, param), &d) in pat.iter().zip(&vals) {
                let (row, param) = (row as usize, param as usize);
                let weight = if row < lay.n_mc {
                    raw.lambda[r0 + row]
                } else {
                    quad * self.integral_weights[row - lay.n_mc]
                };
                grad[param] += weight * d;
            }
        }
        Ok(grad)
    }

    /// dL/dp through the NLP's bounds, for bounds that moved by
    /// `(d x_L, d x_U)` per unit of a parameter (variables) and `(d g_L,
    /// d g_U)` (constraint rows), at the raw result `raw`: `z_L . d x_L -
    /// z_U . d x_U - sum over rows of lambda_i d b_i`, where `b_i` is the
    /// row's bound on the side its multiplier says is active (upper for
    /// lambda > 0, lower for lambda < 0; either for an equality row).
    pub fn bound_gradient(
        &self,
        raw: &Solution,
        dx: (&[f64], &[f64]),
        dg: (&[f64], &[f64]),
    ) -> f64 {
        let mut s = 0.0;
        for (k, (&dl, &du)) in dx.0.iter().zip(dx.1).enumerate() {
            if dl != 0.0 {
                s += raw.z_lower[k] * dl;
            }
            if du != 0.0 {
                s -= raw.z_upper[k] * du;
            }
        }
        for (i, (&dl, &du)) in dg.0.iter().zip(dg.1).enumerate() {
            let lam = raw.lambda[i];
            let db = if lam > 0.0 { du } else { dl };
            s -= lam * db;
        }
        s
    }

    /// [`Transcription::nlp_bounds`] of `spec` on `model`, without building
    /// the rest of its transcription (for the bounds of a perturbed spec).
    pub fn nlp_bounds_of(model: &'m dyn Model, spec: &OcpSpec) -> Result<NlpBounds, OcpError> {
        Ok(Transcription::bounded(model, spec)?.nlp_bounds())
    }

    /// The NLP's bounds (what [`Transcription::bound_gradient`]
    /// differentiates).
    pub fn nlp_bounds(&self) -> NlpBounds {
        let (n, m) = (self.num_variables(), self.num_constraints());
        let mut b = NlpBounds {
            x_lower: vec![0.0; n],
            x_upper: vec![0.0; n],
            g_lower: vec![0.0; m],
            g_upper: vec![0.0; m],
        };
        self.variable_bounds(&mut b.x_lower, &mut b.x_upper);
        self.constraint_bounds(&mut b.g_lower, &mut b.g_upper);
        b
    }
}

/// The bounds of a transcription's NLP (see [`Transcription::nlp_bounds`]).
#[derive(Clone, Debug, PartialEq)]
pub struct NlpBounds {
    /// The variables' lower bounds, one per NLP variable.
    pub x_lower: Vec<f64>,
    /// The variables' upper bounds.
    pub x_upper: Vec<f64>,
    /// The constraint rows' lower bounds, one per row.
    pub g_lower: Vec<f64>,
    /// The constraint rows' upper bounds.
    pub g_upper: Vec<f64>,
}

/// What the KKT matrix at a solution adds to dJ*/dp (see
/// [`Transcription::kkt_sensitivity`]): dT*/dp through the model, the
/// adjoint of the final time for the bounds' part of dT*/dp, and where a
/// 1 % step of a parameter would change the active set.
#[derive(Clone, Debug)]
pub struct KktSensitivity {
    /// dL/dp through the model, as [`Transcription::parameter_gradient`]
    /// gives it (from the same evaluations), one entry per model parameter.
    pub model_gradient: Vec<f64>,
    /// dT*/dp through the model (its equations, constraints and integrand
    /// rows), one entry per model parameter.
    pub d_final_time: Vec<f64>,
    /// Per model parameter: the bounds (variables' and inequality rows')
    /// whose first-order change for a +-1 % step of the parameter crosses
    /// complementarity: an inactive bound reached, or an active bound's
    /// multiplier through zero (see [`Transcription::kkt_sensitivity`]).
    pub active_set_changes: Vec<usize>,
    /// The Hessian regularisation the factorisation needed (0: none, the
    /// first-order change is that of the barrier problem itself).
    pub delta_w: f64,
    /// Wall time of the factorisation, the solves and the contractions (s).
    pub seconds: f64,
    /// `w` with `K w = e_T` (the final time as a function of the NLP's
    /// variables), in the NLP's units.
    adjoint: KktVector,
    /// `Sigma` of the variables' bounds and of the rows' slacks.
    sigma_x: (Vec<f64>, Vec<f64>),
    sigma_g: (Vec<f64>, Vec<f64>),
    /// Whether each row is an equality (`g_L = g_U`: no slack).
    equality: Vec<bool>,
}

impl KktSensitivity {
    /// dT*/dp through the NLP's bounds that moved by `(d x_L, d x_U)` per
    /// unit of a parameter (variables) and `(d g_L, d g_U)` (rows):
    /// `-w^T r_p` with the bounds' part of `r_p` (`-Sigma d x_L - Sigma
    /// d x_U` for the variables and the slacks, `-d g_L` for an equality
    /// row); what [`Transcription::bound_gradient`] is to dJ*/dp.
    pub fn bound_final_time(&self, dx: (&[f64], &[f64]), dg: (&[f64], &[f64])) -> f64 {
        let w = &self.adjoint;
        let mut s = 0.0;
        for (k, (&dl, &du)) in dx.0.iter().zip(dx.1).enumerate() {
            s += w.x[k] * (self.sigma_x.0[k] * dl + self.sigma_x.1[k] * du);
        }
        for (i, (&dl, &du)) in dg.0.iter().zip(dg.1).enumerate() {
            if self.equality[i] {
                s += w.lambda[i] * dl;
            } else {
                s += w.slack[i] * (self.sigma_g.0[i] * dl + self.sigma_g.1[i] * du);
            }
        }
        s
    }
}

impl<'m> Transcription<'m> {
    /// The columns and coefficients of the final time as a linear function
    /// of the NLP's variables: `T` itself, or in the spatial formulation
    /// the time state's last value minus its first; `None` when the final
    /// time is fixed (or the time state is not a state).
    pub(super) fn final_time_functional(&self) -> Option<Vec<(usize, f64)>> {
        let lay = &self.layout;
        match &self.spec.spatial {
            Some(sp) => {
                let info = self.model.info();
                match super::layout::resolve(info, self.track.is_some(), "time", &sp.time).ok()? {
                    super::layout::Target::State(i) => {
                        Some(vec![(lay.x(lay.n_sn - 1, i), 1.0), (lay.x(0, i), -1.0)])
                    }
                    _ => None,
                }
            }
            None => lay.t_idx.map(|t| vec![(t, 1.0)]),
        }
    }

    /// The model's part of `r_p` (see [`KktAt`]) for every model parameter
    /// at the raw result `raw`: `d(grad_x L)/dp` from the mixed second
    /// derivatives (`Model::mixed_hessian`, the rows weighted by their
    /// multipliers and the integrand rows by the quadrature) mapped to the
    /// NLP's columns, the final time's column from the quadrature's
    /// `h = T / N`, and `dg/dp` of the model rows (`Model::param_jacobian`).
    ///
    /// Also returns [`Transcription::parameter_gradient`] (dL/dp through the
    /// model), from the same evaluations of the parameter Jacobian.
    fn model_param_residuals(
        &self,
        raw: &Solution,
    ) -> Result<(Vec<KktEntries>, Vec<f64>), OcpError> {
        let model = self.model;
        let lay = &self.layout;
        let n_p = model.info().params.len();
        let pj_pat = model.param_jacobian_pattern();
        let mh_pat = model.mixed_hessian_pattern();
        let mut r: Vec<KktEntries> = vec![KktEntries::default(); n_p];
        let mut grad = vec![0.0; n_p];
        let nf = lay.intervals as f64;
        let h = self.final_time_at(&raw.x) / nf;
        let mut v = vec![0.0; lay.n_v];
        let mut lam = vec![0.0; lay.n_rows];
        let mut pj = vec![0.0; pj_pat.len()];
        let mut mh = vec![0.0; mh_pat.len()];
        for p in 0..lay.n_pt {
            self.point_v(p, &raw.x, &mut v);
            let r0 = lay.point_row(p);
            let b = self.grid.pt_weight[p];
            lam[..lay.n_mc].copy_from_slice(&raw.lambda[r0..r0 + lay.n_mc]);
            for (j, w) in self.integral_weights.iter().enumerate() {
                lam[lay.n_mc + j] = w * h * b;
            }
            model
                .mixed_hessian(&v, &self.params, &lam, &mut mh)
                .map_err(OcpError::Eval)?;
            for (&(vi, param), &d) in mh_pat.iter().zip(&mh) {
                if d == 0.0 {
                    continue;
                }
                let k = p * lay.n_v + vi as usize;
                let rx = &mut r[param as usize].x;
                for &(col, a) in
                    &self.v_columns[self.v_columns_start[k]..self.v_columns_start[k + 1]]
                {
                    rx.push((col, a * d));
                }
            }
            model
                .param_jacobian(&v, &self.params, &mut pj)
                .map_err(OcpError::Eval)?;
            for (&(row, param), &d) in pj_pat.iter().zip(&pj) {
                let (row, param) = (row as usize, param as usize);
                if row < lay.n_mc {
                    r[param].lambda.push((r0 + row, d));
                    grad[param] += raw.lambda[r0 + row] * d;
                } else {
                    let w = self.integral_weights[row - lay.n_mc];
                    grad[param] += h * b * w * d;
                    if let Some(t) = lay.t_idx {
                        // d/dT of the quadrature weight h b = T b / N.
                        r[param].x.push((t, b / nf * w * d));
                    }
                }
            }
        }
        Ok((r, grad))
    }

    /// The first-order sensitivities of the solution `raw` of this
    /// transcription that need its KKT matrix `K` (see [`KktAt`]; `settings`
    /// as the solve had them, the symbolic analysis from `reuse` when it
    /// holds this pattern's, given back): dT*/dp through the model by one
    /// adjoint solve `K w = e_T`, `dT/dp_j = -w^T r_{p_j}`; and, from one
    /// solve `du_j = -K^{-1} r_{p_j}` per parameter the model depends on,
    /// the bounds whose complementarity pair `(d, z)` (distance and
    /// multiplier, `d z = mu` on the barrier path) a step of `+-1 %` of the
    /// parameter would take through zero: `0.01 |p_j dx| >= d`, which on
    /// the barrier's linearisation (`dz = -Sigma dx`) is the same test as
    /// `0.01 |p_j dz| >= z`. Both through the model only: bounds that move
    /// with a parameter are the caller's ([`KktSensitivity::bound_final_time`]).
    /// `None` when the final time is fixed.
    pub fn kkt_sensitivity(
        &mut self,
        raw: &Solution,
        settings: &Settings,
        reuse: Option<&mut KktReuse>,
    ) -> Result<Option<KktSensitivity>, OcpError> {
        if self.final_time_functional().is_none() {
            return Ok(None);
        }
        let mut reuse = reuse;
        let mut kkt = KktAt::new(self, settings, raw, reuse.as_deref_mut()).map_err(kkt_error)?;
        let out = self.kkt_sensitivity_at(raw, &mut kkt);
        if let Some(reuse) = reuse {
            kkt.give_back(reuse);
        }
        out
    }

    /// As [`Transcription::kkt_sensitivity`] with the KKT matrix `kkt` at
    /// `raw` already factorised (by [`crate::nlp::solve_with_kkt`]); its
    /// factorisation's time is counted in `seconds`.
    pub fn kkt_sensitivity_at(
        &self,
        raw: &Solution,
        kkt: &mut KktAt,
    ) -> Result<Option<KktSensitivity>, OcpError> {
        let t0 = std::time::Instant::now();
        let Some(e_t) = self.final_time_functional() else {
            return Ok(None);
        };
        let (n, m) = (self.layout.n, self.g_lower.len());
        if raw.x.len() != n || raw.lambda.len() != m {
            return Err(OcpError::Invalid(format!(
                "a result of {} variables and {} multipliers is not one of this transcription ({n} variables)",
                raw.x.len(),
                raw.lambda.len(),
            )));
        }
        let (r, model_gradient) = self.model_param_residuals(raw)?;
        let mut e = KktVector::zeros(n, m);
        for &(c, a) in &e_t {
            e.x[c] = a;
        }
        let w = kkt.solve(&e);
        // The forward directions of the parameters the model depends on,
        // in blocks (one pass over the factor per block).
        let mut active = vec![0; r.len()];
        let wanted: Vec<usize> = (0..r.len())
            .filter(|&j| self.params[j] != 0.0 && !r[j].is_zero())
            .collect();
        let rhs: Vec<&KktEntries> = wanted.iter().map(|&j| &r[j]).collect();
        let steps: Vec<f64> = wanted
            .iter()
            .map(|&j| 0.01 * self.params[j].abs())
            .collect();
        if let Some(counts) = kkt.bound_crossings(&rhs, &steps) {
            for (&j, c) in wanted.iter().zip(counts) {
                active[j] = c;
            }
        }
        let delta_w = kkt.delta_w();
        let (sigma_x, sigma_g) = (kkt.sigma_x.clone(), kkt.sigma_g.clone());
        let Some(w) = w else {
            return Err(kkt_error(KktAtError::Factorization));
        };
        let d_final_time = r.iter().map(|rj| -rj.dot(&w)).collect();
        let equality = self
            .g_lower
            .iter()
            .zip(&self.g_upper)
            .map(|(l, u)| l == u)
            .collect();
        Ok(Some(KktSensitivity {
            model_gradient,
            d_final_time,
            active_set_changes: active,
            delta_w,
            seconds: kkt.seconds() + t0.elapsed().as_secs_f64(),
            adjoint: w,
            sigma_x,
            sigma_g,
            equality,
        }))
    }
}
