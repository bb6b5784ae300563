//! Warm starts of the transcribed NLP from the raw result of an earlier
//! solve, primal and dual: exact on the same transcription (same model, grid
//! and scheme: a homotopy step that changes only bounds or parameters); for
//! the same model on another midpoint grid (mesh refinement), its
//! multipliers interpolated in normalised time; and on the same grid for a
//! model that extends the earlier one (every variable and row of it, by
//! name, and more: the model with a parameter freed by `optimize`), its
//! values and multipliers copied by name, the new unknowns' from the guess
//! and the new rows' zero.
//!
//! A grid is its scheme and its mesh: as many intervals laid by another rule
//! along the track (`mesh uniform` against `mesh turning`) are another grid,
//! whose start is interpolated, never copied node by node.
//!
//! On a uniform grid of N intervals the multipliers of the relations are the
//! costates (independent of h), while those of the model rows, the track rows
//! and the variable bounds at the points and nodes are quadrature weights
//! times a density: they scale with h = T / N, here with N_old / N_new. On a
//! mesh along the track's turning the same ratio holds interval by interval
//! for a refinement of the same rule (each interval about halves), and is
//! the mean ratio otherwise: a start, not the solution.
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
use crate::model::ModelInfo;

/// What a later solve needs of an earlier one to start from its result.
#[derive(Clone)]
pub struct WarmPoint {
    model: String,
    /// The names of the model's variables (its `v`) and of its rows at a
    /// point (equations, then constraints), for a model that extends it.
    vars: Vec<String>,
    rows: Vec<String>,
    /// The parameters' names and values: a model that frees one starts
    /// it at the value this solve had.
    params: Vec<(String, f64)>,
    scheme: Scheme,
    lay: Layout,
    grid: Grid,
    /// The unknowns the boundary rows pin, and the periodic rows' pairs.
    boundary_vars: Vec<usize>,
    periodic: Vec<(usize, usize)>,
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
    /// `intervals` intervals of `scheme` with the mesh `mesh` (normalised
    /// node positions, `None`: equal intervals; `OcpSpec::mesh`): the same
    /// model on the same grid or two midpoint grids, or a model that
    /// extends this one on the same grid ([`Transcription::warm_start`]
    /// checks the dimensions as well).
    pub fn seeds(
        &self,
        model: &ModelInfo,
        scheme: Scheme,
        intervals: usize,
        mesh: Option<&[f64]>,
    ) -> bool {
        let same_grid =
            (self.scheme, self.lay.intervals) == (scheme, intervals) && self.grid.has_mesh(mesh);
        if self.model == model.name.as_ref() {
            same_grid || (self.scheme, scheme) == (Scheme::Midpoint, Scheme::Midpoint)
        } else {
            same_grid && self.extended_by(model)
        }
    }

    /// Whether `model` has every variable and point row of this one's, by
    /// name and kind, and more (a parameter freed as a state).
    fn extended_by(&self, model: &ModelInfo) -> bool {
        let (vars, rows) = names(model);
        let has = |all: &[String], n: &String| all.contains(n);
        vars.len() > self.vars.len()
            && self.vars.iter().all(|n| has(&vars, n))
            && self.rows.iter().all(|n| has(&rows, n))
            && (0..self.lay.n_x).all(|i| {
                let at = vars.iter().position(|n| *n == self.vars[self.lay.n_x + i]);
                at.is_some_and(|k| k >= model.n_x && k < 2 * model.n_x)
            })
    }
}

/// `vals` over the old times `from` at each of the new times `to`, times `scale`.
fn resample(from: &[f64], vals: &[f64], to: &[f64], scale: f64) -> Vec<f64> {
    to.iter()
        .map(|&t| scale * interpolate(from, vals, t))
        .collect()
}

/// The normalised time of each relation ([`Grid::relation_tau`]).
fn relation_tau(grid: &Grid) -> Vec<f64> {
    (0..grid.relations.len())
        .map(|r| grid.relation_tau(r))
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
        let (vars, rows) = names(self.model.info());
        WarmPoint {
            model: self.model.info().name.to_string(),
            vars,
            rows,
            params: (self.model.info().params.iter())
                .map(|q| q.name.to_string())
                .zip(self.params.iter().copied())
                .collect(),
            scheme: self.spec.scheme,
            lay: self.layout.clone(),
            grid: self.grid.clone(),
            boundary_vars: self.boundary_vars.clone(),
            periodic: self.periodic.clone(),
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
        let mesh = self.spec.mesh.as_deref();
        let (old, new) = (&prev.lay, &self.layout);
        let w = &prev.sol;
        let complete = w.x.len() == old.n
            && w.lambda.len() == prev.m
            && w.z_lower.len() == old.n
            && w.z_upper.len() == old.n;
        let info = self.model.info();
        if prev.model != info.name.as_ref() {
            let fits = prev.seeds(info, self.spec.scheme, new.intervals, mesh)
                && old.tr_off.is_some() == new.tr_off.is_some()
                && old.t_idx.is_some() == new.t_idx.is_some();
            return (fits && complete).then(|| self.extended_warm_start(prev));
        }
        let same_model = prev.seeds(info, self.spec.scheme, new.intervals, mesh)
            && (old.n_x, old.n_z, old.n_u, old.n_mc) == (new.n_x, new.n_z, new.n_u, new.n_mc)
            && prev.boundary_vars.len() == self.boundary_vars.len()
            && prev.periodic.len() == self.periodic.len()
            && old.tr_off.is_some() == new.tr_off.is_some()
            && old.t_idx.is_some() == new.t_idx.is_some();
        if !same_model || !complete {
            return None;
        }
        let same_grid = old.intervals == new.intervals
            && prev.scheme == self.spec.scheme
            && prev.grid.has_mesh(mesh);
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

    /// The values and multipliers of `prev` (a model this one extends, on
    /// the same grid) copied by name: every variable instance of a variable
    /// of both (and the final time and the track's unknowns), the rows of
    /// both at every point, the relations of the states of both, the track
    /// rows, and the boundary and periodic rows of variables of both; the
    /// other unknowns from the initial point, the other multipliers zero.
    fn extended_warm_start(&self, prev: &WarmPoint) -> WarmStart {
        let (old, new) = (&prev.lay, &self.layout);
        let info = self.model.info();
        let (vars, rows) = names(info);
        let w = &prev.sol;
        let grid = &self.grid;
        let mut x = self.initial_guess.clone();
        let (mut z_lower, mut z_upper) = (vec![0.0; new.n], vec![0.0; new.n]);
        // The new index of every old unknown.
        let mut to_new = vec![None; old.n];
        let old_index = |name: &String| prev.vars.iter().position(|n| n == name);
        for t in targets(new) {
            let name = match t {
                Target::State(i) => &vars[new.n_x + i],
                Target::Deriv(i) => &vars[i],
                Target::Alg(i) => &vars[2 * new.n_x + i],
                Target::Control(j) => &vars[2 * new.n_x + new.n_z + j],
                Target::S | Target::W => {
                    for ((o, _), (g, _)) in
                        old.instances(t, grid).iter().zip(new.instances(t, grid))
                    {
                        to_new[*o] = Some(g);
                    }
                    continue;
                }
            };
            let Some(k) = old_index(name) else {
                // A parameter freed as a state: at the value it had.
                if let (Target::State(_), Some((_, value))) =
                    (t, prev.params.iter().find(|(n, _)| n == name))
                {
                    for (g, _) in new.instances(t, grid) {
                        x[g] = *value;
                    }
                }
                continue;
            };
            let ot = match k {
                k if k < old.n_x => Target::Deriv(k),
                k if k < 2 * old.n_x => Target::State(k - old.n_x),
                k if k < 2 * old.n_x + old.n_z => Target::Alg(k - 2 * old.n_x),
                k => Target::Control(k - 2 * old.n_x - old.n_z),
            };
            let (oi, ni) = (old.instances(ot, grid), new.instances(t, grid));
            if oi.len() == ni.len() {
                for ((o, _), (g, _)) in oi.iter().zip(ni) {
                    to_new[*o] = Some(g);
                }
            }
        }
        if let (Some(a), Some(b)) = (old.t_idx, new.t_idx) {
            to_new[a] = Some(b);
        }
        if let (Some(a), Some(b)) = (old.tr_off, new.tr_off) {
            for k in 0..2 * old.n_sn {
                to_new[a + k] = Some(b + k);
            }
        }
        for (o, g) in to_new.iter().enumerate() {
            if let Some(g) = *g {
                x[g] = w.x[o];
                z_lower[g] = w.z_lower[o];
                z_upper[g] = w.z_upper[o];
            }
        }
        let mut lambda = vec![0.0; self.g_lower.len()];
        for (r, name) in rows.iter().enumerate() {
            if let Some(ro) = prev.rows.iter().position(|n| n == name) {
                for p in 0..new.n_pt {
                    lambda[new.point_row(p) + r] = w.lambda[old.point_row(p) + ro];
                }
            }
        }
        for i in 0..new.n_x {
            if let Some(io) = old_index(&vars[new.n_x + i]).map(|k| k - old.n_x) {
                for r in 0..grid.relations.len() {
                    lambda[new.rel_row(r, i)] = w.lambda[old.rel_row(r, io)];
                }
            }
        }
        if old.tr_off.is_some() {
            for sn in 0..new.n_sn {
                let (a, b) = (old.track_rows(sn).0, new.track_rows(sn).0);
                lambda[b] = w.lambda[a];
                lambda[b + 1] = w.lambda[a + 1];
            }
        }
        let old_bc: Vec<Option<usize>> = prev.boundary_vars.iter().map(|&g| to_new[g]).collect();
        for (b, g) in self.boundary_vars.iter().enumerate() {
            if let Some(ob) = old_bc.iter().position(|o| *o == Some(*g)) {
                lambda[new.bc_off + b] = w.lambda[old.bc_off + ob];
            }
        }
        let per_old = old.bc_off + prev.boundary_vars.len();
        let per_new = new.bc_off + self.boundary_vars.len();
        for (q, &(first, last)) in self.periodic.iter().enumerate() {
            let found = prev
                .periodic
                .iter()
                .position(|&(f, l)| to_new[f] == Some(first) && to_new[l] == Some(last));
            if let Some(oq) = found {
                lambda[per_new + q] = w.lambda[per_old + oq];
            }
        }
        WarmStart {
            x,
            lambda,
            z_lower,
            z_upper,
        }
    }
}

/// The names of `model`'s variables (its `v`) and of its rows at a point.
fn names(model: &ModelInfo) -> (Vec<String>, Vec<String>) {
    let n_mc = model.n_eq() + model.n_con;
    (
        model.vars.iter().map(|v| v.name.to_string()).collect(),
        model.rows[..n_mc]
            .iter()
            .map(|r| r.name.to_string())
            .collect(),
    )
}
