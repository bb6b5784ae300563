//! Warm starts of the transcribed NLP from the raw result of an earlier
//! solve, primal and dual: exact on the same transcription (same model, grid
//! and scheme: a homotopy step that changes only bounds or parameters), and,
//! for the same model on another midpoint grid (mesh refinement), its
//! multipliers interpolated in normalised time.
//!
//! On a uniform grid of N intervals the multipliers of the relations are the
//! costates (independent of h), while those of the model rows, the track rows
//! and the variable bounds at the points and nodes are quadrature weights
//! times a density: they scale with h = T / N, here with N_old / N_new.
//! Boundary rows keep theirs. Other schemes refine from the primal guess
//! alone (their several points and relations per interval would need one
//! density per kind). This module reads layouts and grids, and writes
//! nothing but the warm start it returns.

use crate::nlp::{self, WarmStart};
use crate::solution::interpolate;

use super::grid::Grid;
use super::layout::{Layout, Target};
use super::spec::Scheme;
use super::transcribe::Transcription;

/// What a later solve needs of an earlier one to start from its result.
#[derive(Clone)]
pub struct WarmPoint {
    model: String,
    scheme: Scheme,
    lay: Layout,
    grid: Grid,
    n_bc: usize,
    n_periodic: usize,
    m: usize,
    /// The raw result: unscaled primal values and multipliers.
    sol: nlp::Solution,
    /// The sensitivities from the KKT matrix at `sol`, when the solve was
    /// asked for them ([`super::solve_with_sensitivities`]).
    pub(crate) sensitivity: Option<super::KktSensitivity>,
}

impl std::fmt::Debug for WarmPoint {
    /// The model, scheme and sizes: the vectors are too long to print.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WarmPoint")
            .field("model", &self.model)
            .field("scheme", &self.scheme)
            .field("intervals", &self.lay.intervals)
            .field("variables", &self.sol.x.len())
            .finish_non_exhaustive()
    }
}

impl WarmPoint {
    /// The raw solver result this warm start carries.
    pub fn solution(&self) -> &nlp::Solution {
        &self.sol
    }

    /// The sensitivities from the KKT matrix at the result, when its solve
    /// computed them (and the final time is free).
    pub fn kkt_sensitivity(&self) -> Option<&super::KktSensitivity> {
        self.sensitivity.as_ref()
    }
    /// Whether it can seed the multipliers of a transcription of `model` on
    /// `intervals` intervals of `scheme`: the same model, and the same grid
    /// or two midpoint grids ([`Transcription::warm_start`] checks the
    /// dimensions as well).
    pub fn seeds(&self, model: &str, scheme: Scheme, intervals: usize) -> bool {
        self.model == model
            && ((self.scheme, self.lay.intervals) == (scheme, intervals)
                || (self.scheme, scheme) == (Scheme::Midpoint, Scheme::Midpoint))
    }
}

/// `vals` over the old times `from` at each of the new times `to`, times `scale`.
fn resample(from: &[f64], vals: &[f64], to: &[f64], scale: f64) -> Vec<f64> {
    to.iter()
        .map(|&t| scale * interpolate(from, vals, t))
        .collect()
}

/// The normalised time of each relation: the mean of its state nodes'.
fn relation_tau(grid: &Grid) -> Vec<f64> {
    grid.relations
        .iter()
        .map(|r| r.x.iter().map(|&(sn, _)| grid.sn_tau[sn]).sum::<f64>() / r.x.len().max(1) as f64)
        .collect()
}

/// Every variable target of a layout.
fn targets(lay: &Layout) -> Vec<Target> {
    let mut t: Vec<Target> = (0..lay.n_x)
        .flat_map(|i| [Target::State(i), Target::Deriv(i)])
        .collect();
    t.extend((0..lay.n_z).map(Target::Alg));
    t.extend((0..lay.n_u).map(Target::Control));
    t.extend([Target::S, Target::W]);
    t
}

impl Transcription<'_> {
    /// Keeps the raw result `sol` of solving this transcription for a warm start.
    pub fn warm_point(&self, sol: nlp::Solution) -> WarmPoint {
        WarmPoint {
            model: self.model.info().name.to_string(),
            scheme: self.spec.scheme,
            lay: self.layout.clone(),
            grid: self.grid.clone(),
            n_bc: self.boundary_vars.len(),
            n_periodic: self.periodic.len(),
            m: self.g_lower.len(),
            sol,
            sensitivity: None,
        }
    }

    /// The warm start from `prev`: its values exactly when it solved a
    /// transcription of the same shape; for the same model on another
    /// midpoint grid, the current initial point (the interpolated guess)
    /// with `prev`'s multipliers interpolated; otherwise `None`.
    pub fn warm_start(&self, prev: &WarmPoint) -> Option<WarmStart> {
        let (old, new) = (&prev.lay, &self.layout);
        let w = &prev.sol;
        let same_model = prev.seeds(
            self.model.info().name.as_ref(),
            self.spec.scheme,
            new.intervals,
        ) && (old.n_x, old.n_z, old.n_u, old.n_mc)
            == (new.n_x, new.n_z, new.n_u, new.n_mc)
            && prev.n_bc == self.boundary_vars.len()
            && prev.n_periodic == self.periodic.len()
            && old.tr_off.is_some() == new.tr_off.is_some()
            && old.t_idx.is_some() == new.t_idx.is_some();
        let complete = w.x.len() == old.n
            && w.lambda.len() == prev.m
            && w.z_lower.len() == old.n
            && w.z_upper.len() == old.n;
        if !same_model || !complete {
            return None;
        }
        let same_grid = old.intervals == new.intervals && prev.scheme == self.spec.scheme;
        if same_grid && (old.n, prev.m) == (new.n, self.g_lower.len()) {
            return Some(WarmStart {
                x: w.x.clone(),
                lambda: w.lambda.clone(),
                z_lower: w.z_lower.clone(),
                z_upper: w.z_upper.clone(),
            });
        }
        let midpoint = (prev.scheme, self.spec.scheme) == (Scheme::Midpoint, Scheme::Midpoint);
        midpoint.then(|| self.refined_warm_start(prev))
    }

    /// Multipliers of `prev` (another midpoint grid) resampled onto this one.
    fn refined_warm_start(&self, prev: &WarmPoint) -> WarmStart {
        let (old, new) = (&prev.lay, &self.layout);
        let (og, ng) = (&prev.grid, &self.grid);
        let w = &prev.sol;
        let scale = old.intervals as f64 / new.intervals as f64;
        let mut lambda = vec![0.0; self.g_lower.len()];
        for r in 0..new.n_mc {
            let vals: Vec<f64> = (0..old.n_pt)
                .map(|p| w.lambda[old.point_row(p) + r])
                .collect();
            let to = resample(&og.pt_tau, &vals, &ng.pt_tau, scale);
            for (p, v) in to.into_iter().enumerate() {
                lambda[new.point_row(p) + r] = v;
            }
        }
        let (ort, nrt) = (relation_tau(og), relation_tau(ng));
        for i in 0..new.n_x {
            let vals: Vec<f64> = (0..og.relations.len())
                .map(|r| w.lambda[old.rel_row(r, i)])
                .collect();
            let to = resample(&ort, &vals, &nrt, 1.0);
            for (r, v) in to.into_iter().enumerate() {
                lambda[new.rel_row(r, i)] = v;
            }
        }
        if old.tr_off.is_some() {
            for side in 0..2 {
                let vals: Vec<f64> = (0..old.n_sn)
                    .map(|sn| w.lambda[old.track_rows(sn).0 + side])
                    .collect();
                let to = resample(&og.sn_tau, &vals, &ng.sn_tau, scale);
                for (sn, v) in to.into_iter().enumerate() {
                    lambda[new.track_rows(sn).0 + side] = v;
                }
            }
        }
        for b in 0..self.boundary_vars.len() + self.periodic.len() {
            lambda[new.bc_off + b] = w.lambda[old.bc_off + b];
        }
        let (mut z_lower, mut z_upper) = (vec![0.0; new.n], vec![0.0; new.n]);
        for t in targets(new) {
            let (oi, ni) = (old.instances(t, og), new.instances(t, ng));
            if oi.is_empty() || ni.is_empty() {
                continue;
            }
            let from: Vec<f64> = oi.iter().map(|&(_, tau)| tau).collect();
            let to: Vec<f64> = ni.iter().map(|&(_, tau)| tau).collect();
            for (src, dst) in [(&w.z_lower, &mut z_lower), (&w.z_upper, &mut z_upper)] {
                let vals: Vec<f64> = oi.iter().map(|&(g, _)| src[g]).collect();
                for ((g, _), v) in ni.iter().zip(resample(&from, &vals, &to, scale)) {
                    dst[*g] = v;
                }
            }
        }
        if let (Some(a), Some(b)) = (old.t_idx, new.t_idx) {
            z_lower[b] = w.z_lower[a];
            z_upper[b] = w.z_upper[a];
        }
        for v in lambda.iter_mut().chain(&mut z_lower).chain(&mut z_upper) {
            if !v.is_finite() {
                *v = 0.0;
            }
        }
        WarmStart {
            x: self.initial_guess.clone(),
            lambda,
            z_lower,
            z_upper,
        }
    }
}
