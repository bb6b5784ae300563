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

use crate::nlp::{Problem, Solution};

use super::error::OcpError;
use super::spec::OcpSpec;
use super::transcribe::Transcription;
use crate::model::Model;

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
    pub fn nlp_bounds_of(
        model: &'m dyn Model,
        spec: &OcpSpec,
    ) -> Result<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>), OcpError> {
        Ok(Transcription::bounded(model, spec)?.nlp_bounds())
    }

    /// The NLP's bounds: variables' lower and upper, rows' lower and upper
    /// (what [`Transcription::bound_gradient`] differentiates).
    pub fn nlp_bounds(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let (n, m) = (self.num_variables(), self.num_constraints());
        let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
        let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
        self.variable_bounds(&mut xl, &mut xu);
        self.constraint_bounds(&mut gl, &mut gu);
        (xl, xu, gl, gu)
    }
}
