//! The bounds of a transcription: variable bounds (the spatial offset's
//! within the track), boundary and periodic conditions, constraint-row
//! bounds, the track rows, and the scaling of variables and rows.

use crate::model::RowKind;

use super::error::OcpError;
use super::layout::{resolve, Target};
use super::spec::{Condition, FinalTime};
use super::transcribe::{TrackMap, Transcription};

impl Transcription<'_> {
    /// Variable bounds, boundary conditions, constraint bounds and scaling.
    pub(super) fn bounds_and_conditions(&mut self) -> Result<(), OcpError> {
        let info = self.model.info();
        let lay = self.layout.clone();
        let n = lay.n;
        self.x_lower = vec![f64::NEG_INFINITY; n];
        self.x_upper = vec![f64::INFINITY; n];
        self.x_scale = vec![1.0; n];
        let has_track = self.spec.track.is_some();
        let targets: Vec<(Target, String)> = info
            .vars
            .iter()
            .map(|v| v.name.to_string())
            .chain(if has_track {
                vec!["s".to_string(), "w".to_string()]
            } else {
                vec![]
            })
            .map(|name| resolve(info, has_track, "model", &name).map(|t| (t, name)))
            .collect::<Result<_, _>>()?;
        for name in self.spec.bounds.keys() {
            resolve(info, has_track, "bounds", name)?;
        }
        let track = self.spec.track.as_ref().map(|ts| ts.track.clone());
        for (t, name) in &targets {
            let (mut lo, mut hi, nominal) = match (t, super::layout::v_index(info, *t), &track) {
                (_, Some(i), _) => (info.vars[i].lower, info.vars[i].upper, info.vars[i].nominal),
                (Target::W, None, Some(tr)) => {
                    let (a, b) = tr.w_bounds();
                    (a, b, b)
                }
                (_, None, Some(tr)) => (f64::NEG_INFINITY, f64::INFINITY, tr.length().max(1.0)),
                (_, None, None) => (f64::NEG_INFINITY, f64::INFINITY, 1.0),
            };
            if let Some(b) = self.spec.bounds.get(name) {
                if b.lower.is_nan() || b.upper.is_nan() || b.lower > b.upper {
                    return Err(OcpError::Invalid(format!(
                        "bounds of `{name}`: [{}, {}]",
                        b.lower, b.upper
                    )));
                }
                // On top of the declaration's range (and the track's
                // edges), never instead of it.
                let declared = (lo, hi);
                lo = lo.max(b.lower);
                hi = hi.min(b.upper);
                if lo > hi {
                    return Err(OcpError::Invalid(format!(
                        "`bound {name} in [{}, {}]` leaves no value within [{}, {}], the range of its declaration",
                        b.lower, b.upper, declared.0, declared.1
                    )));
                }
            }
            for (g, _) in lay.instances(*t, &self.grid) {
                self.x_lower[g] = lo;
                self.x_upper[g] = hi;
                self.x_scale[g] = 1.0 / nominal;
            }
        }
        if let Some(sp) = self.spec.spatial.clone() {
            self.offset_bounds(&sp)?;
        }
        let t0 = self.time_guess();
        if let Some(ti) = lay.t_idx {
            let (lo, hi) = match self.spec.final_time {
                FinalTime::Bounded { lower, upper, .. } => (lower, upper),
                _ => (0.0, f64::INFINITY),
            };
            self.x_lower[ti] = lo;
            self.x_upper[ti] = hi;
            self.x_scale[ti] = 1.0 / t0;
        }
        let mut fixed = Vec::new();
        let conds: Vec<(bool, String, Condition)> = self
            .spec
            .initial
            .iter()
            .map(|(k, c)| (false, k.clone(), *c))
            .chain(
                self.spec
                    .terminal
                    .iter()
                    .map(|(k, c)| (true, k.clone(), *c)),
            )
            .collect();
        for (last, name, c) in conds {
            let context = if last { "final" } else { "initial" };
            let t = resolve(info, has_track, context, &name)?;
            let g = lay
                .boundary_var(t, last)
                .ok_or_else(|| OcpError::WrongKind {
                    context,
                    name: name.clone(),
                    expected: "a free variable (it is a held control)",
                })?;
            // A derivative or algebraic unknown exists at the collocation
            // points only: a condition on it at an end without a point
            // would hold half an interval (midpoint) or a Radau node
            // away from that end.
            if matches!(t, Target::Alg(_) | Target::Deriv(_)) && !matches!(c, Condition::Free) {
                let p = if last { lay.n_pt - 1 } else { 0 };
                let tau = self.grid.pt_tau[p];
                if tau != if last { 1.0 } else { 0.0 } {
                    return Err(OcpError::Invalid(format!(
                        "{context} `{name}`: `{name}` is known only at the collocation points, and the {} scheme has none at the {}; \
                         give the condition on a state, or use a scheme with points at both ends (trapezoidal, hermite_simpson)",
                        self.spec.scheme.name(),
                        if last { "end" } else { "start" }
                    )));
                }
            }
            match c {
                Condition::Fixed(v) if v.is_finite() => {
                    // A value from parameters is judged here (a constant
                    // one by the checker): outside the variable's bounds
                    // there, the problem has no solution.
                    let (lo, hi) = (self.x_lower[g], self.x_upper[g]);
                    if v < lo || v > hi {
                        return Err(OcpError::Invalid(format!(
                            "{context} value of `{name}`, {v}, is outside its bounds [{lo}, {hi}] there"
                        )));
                    }
                    self.x_lower[g] = f64::NEG_INFINITY;
                    self.x_upper[g] = f64::INFINITY;
                    fixed.push((g, v));
                }
                Condition::Fixed(v) => {
                    return Err(OcpError::Invalid(format!(
                        "{context} value of `{name}`: {v}"
                    )))
                }
                Condition::Bounded { lower, upper } => {
                    self.x_lower[g] = self.x_lower[g].max(lower);
                    self.x_upper[g] = self.x_upper[g].min(upper);
                    if self.x_lower[g].is_nan()
                        || self.x_upper[g].is_nan()
                        || self.x_lower[g] > self.x_upper[g]
                    {
                        return Err(OcpError::Invalid(format!(
                            "{context} bounds of `{name}` leave no value"
                        )));
                    }
                }
                Condition::Free => {}
            }
        }
        let mut periodic = Vec::new();
        for name in &self.spec.periodic {
            let Target::State(i) = resolve(info, has_track, "periodic", name)? else {
                return Err(OcpError::WrongKind {
                    context: "periodic",
                    name: name.clone(),
                    expected: "a state",
                });
            };
            let (first, last) = (lay.x(0, i), lay.x(lay.n_sn - 1, i));
            let fixed_at =
                |g: usize| (self.x_lower[g] == self.x_upper[g]).then_some(self.x_lower[g]);
            match (fixed_at(first), fixed_at(last)) {
                // Both ends fixed at one value by equal bounds: the condition
                // holds at every point, and its row would have no unknown
                // (the equality rows dependent, the KKT matrix singular).
                (Some(a), Some(b)) if a == b => {}
                (Some(a), Some(b)) => {
                    return Err(OcpError::Invalid(format!(
                    "periodic `{name}`: its bounds fix its first value at {a} and its last at {b}"
                )))
                }
                _ => periodic.push((first, last)),
            }
        }
        let m = lay.bc_off + fixed.len() + periodic.len();
        self.g_lower = vec![0.0; m];
        self.g_upper = vec![0.0; m];
        self.g_scale = vec![1.0; m];
        for p in 0..lay.n_pt {
            for r in 0..lay.n_mc {
                let row = &info.rows[r];
                if let RowKind::Constraint { lower, upper } = row.kind {
                    self.g_lower[lay.point_row(p) + r] = lower;
                    self.g_upper[lay.point_row(p) + r] = upper;
                }
                self.g_scale[lay.point_row(p) + r] = 1.0 / row.nominal;
            }
        }
        for r in 0..self.grid.relations.len() {
            for i in 0..lay.n_x {
                self.g_scale[lay.rel_row(r, i)] = 1.0 / info.vars[lay.n_x + i].nominal;
            }
        }
        for (b, &(g, v)) in fixed.iter().enumerate() {
            self.g_lower[lay.bc_off + b] = v;
            self.g_upper[lay.bc_off + b] = v;
            self.g_scale[lay.bc_off + b] = self.x_scale[g];
            self.boundary_vars.push(g);
        }
        let per_off = lay.bc_off + fixed.len();
        for (q, &(first, _)) in periodic.iter().enumerate() {
            self.g_scale[per_off + q] = self.x_scale[first];
        }
        self.periodic = periodic;
        if let Some(ts) = &self.spec.track {
            let xi = match resolve(info, true, "track x", &ts.x)? {
                Target::State(i) => i,
                _ => {
                    return Err(OcpError::WrongKind {
                        context: "track x",
                        name: ts.x.clone(),
                        expected: "a state",
                    })
                }
            };
            let yi = match resolve(info, true, "track y", &ts.y)? {
                Target::State(i) => i,
                _ => {
                    return Err(OcpError::WrongKind {
                        context: "track y",
                        name: ts.y.clone(),
                        expected: "a state",
                    })
                }
            };
            for name in ts.heading.iter().chain(ts.speed.iter()) {
                resolve(info, true, "track", name)?;
            }
            for sn in 0..lay.n_sn {
                let (rx, ry) = lay.track_rows(sn);
                self.g_scale[rx] = 1.0 / info.vars[lay.n_x + xi].nominal;
                self.g_scale[ry] = 1.0 / info.vars[lay.n_x + yi].nominal;
            }
            self.track = Some(TrackMap {
                track: ts.track.clone(),
                xi,
                yi,
                jac: Vec::new(),
                hess: Vec::new(),
            });
        }
        if !self.spec.scaling {
            self.x_scale.iter_mut().for_each(|d| *d = 1.0);
            self.g_scale.iter_mut().for_each(|d| *d = 1.0);
        }
        Ok(())
    }

    /// The spatial formulation's offset at every state node: within the
    /// track's edges (and the declared bounds), and on the inner side of a
    /// bend no farther than 0.9 of its radius, so that `1 - w kappa` stays
    /// positive.
    fn offset_bounds(&mut self, sp: &super::spec::SpatialSpec) -> Result<(), OcpError> {
        let info = self.model.info();
        let Target::State(i) = resolve(info, false, "spatial", &sp.offset)? else {
            return Ok(());
        };
        for sn in 0..self.layout.n_sn {
            let s = sp.s0 + self.grid.sn_tau[sn] * self.fixed_final_time;
            let (mut lo, mut hi) = sp.track.offset_bounds(s);
            let kappa = sp.track.frame(s).kappa;
            if kappa > 0.0 {
                hi = hi.min(0.9 / kappa);
            } else if kappa < 0.0 {
                lo = lo.max(0.9 / kappa);
            }
            let g = self.layout.x(sn, i);
            self.x_lower[g] = self.x_lower[g].max(lo);
            self.x_upper[g] = self.x_upper[g].min(hi);
            let (lower, upper) = (self.x_lower[g], self.x_upper[g]);
            if lower.is_nan() || upper.is_nan() || lower > upper {
                return Err(OcpError::Invalid(format!(
                    "the track leaves no room for `{}` at s = {s:.3} m",
                    sp.offset
                )));
            }
        }
        Ok(())
    }
}
