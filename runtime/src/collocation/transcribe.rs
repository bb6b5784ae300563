//! Building the transcribed NLP: bounds, boundary conditions, scaling, and
//! every index map from a model's local Jacobian/Hessian entries (and the
//! scheme's, track's and objective's own terms) to the global nonzero slots.
//!
//! Everything is built once in [`Transcription::new`]; evaluation (in
//! `evaluate.rs`) is then only model calls and scatters into preallocated
//! buffers.

use rustc_hash::FxHashMap;

use crate::model::{Model, RowKind};
use crate::track::Track;

use super::error::OcpError;
use super::grid::Grid;
use super::layout::{check_info, resolve, Layout, Target};
use super::spec::{Condition, FinalTime, OcpSpec};

/// One scatter entry: `values[slot] += coeff * local[src]` (32-bit indices:
/// 16 bytes an entry, streamed at every evaluation).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sc {
    /// Slot of the NLP's Jacobian or Hessian.
    pub slot: u32,
    /// Index of the model's local Jacobian or Hessian entry.
    pub src: u32,
    /// Factor of the local entry (interpolation weights).
    pub coeff: f64,
}

/// A slot or a model-local index as 32 bits, or an error for a problem
/// beyond them.
fn idx32(v: usize) -> Result<u32, OcpError> {
    u32::try_from(v).map_err(|_| {
        OcpError::BadModel(format!(
            "index {v} of the transcribed NLP does not fit 32 bits"
        ))
    })
}

/// A control-rate penalty `weight * sum_k ((c_{k+1} - c_k)^2) / h` on NLP columns `cols`.
#[derive(Clone, Debug)]
pub(crate) struct Rate {
    /// The control's NLP columns, in order along the horizon.
    pub cols: Vec<usize>,
    /// Weight of the penalty.
    pub weight: f64,
    /// Hessian slot `(c_k, c_k)` of each column.
    pub diag: Vec<usize>,
    /// Hessian slot `(c_{k+1}, c_k)` of each consecutive pair.
    pub off: Vec<usize>,
    /// With a free final time, Hessian slot `(T, c_k)` of each column.
    pub tcol: Vec<usize>,
    /// With a free final time, Hessian slot `(T, T)`.
    pub tt: Option<usize>,
}

/// The track, which states it constrains, and its slots.
#[derive(Clone, Debug)]
pub(crate) struct TrackMap {
    /// The track.
    pub track: Track,
    /// The state that is the position x.
    pub xi: usize,
    /// The state that is the position y.
    pub yi: usize,
    /// Jacobian slots per state node: (row X, s), (row X, w), (row Y, s), (row Y, w).
    pub jac: Vec<[usize; 4]>,
    /// Hessian slots per state node: (s, s), (w, s).
    pub hess: Vec<[usize; 2]>,
}

/// Evaluation workspace, allocated once.
#[derive(Clone, Debug, Default)]
pub(crate) struct Work {
    /// The model's input vectors of all points, `n_pt * n_v`.
    pub v: Vec<f64>,
    /// The model's row values of all points, `n_pt * n_rows`.
    pub res: Vec<f64>,
    /// The model's Jacobian values of all points.
    pub jac: Vec<f64>,
    /// The model's Hessian values at one point.
    pub hess: Vec<f64>,
    /// The model's row multipliers at one point.
    pub lam: Vec<f64>,
    /// The NLP point `res` and `jac` were evaluated at.
    pub last_x: Vec<f64>,
    /// `res` holds the values at `last_x`.
    pub have_res: bool,
    /// `jac` (and `res`) hold the values at `last_x`.
    pub have_jac: bool,
}

/// Assigns one slot per distinct `(row, col)`, in order of first use.
struct Slots {
    map: FxHashMap<(usize, usize), usize>,
    pat: Vec<(usize, usize)>,
}

impl Slots {
    fn with_capacity(n: usize) -> Slots {
        Slots {
            map: FxHashMap::with_capacity_and_hasher(n, Default::default()),
            pat: Vec::with_capacity(n),
        }
    }
    fn get(&mut self, r: usize, c: usize) -> usize {
        let n = self.pat.len();
        let s = *self.map.entry((r, c)).or_insert(n);
        if s == n {
            self.pat.push((r, c));
        }
        s
    }
    fn lower(&mut self, a: usize, b: usize) -> usize {
        self.get(a.max(b), a.min(b))
    }
}

/// A model and an [`OcpSpec`] transcribed into a sparse NLP; implements
/// [`Problem`](crate::nlp::Problem) with exact derivatives.
///
/// The NLP's variables are laid out by `Layout`; its rows are, in order,
/// the model's constraint rows at every collocation point, the scheme's
/// relations, the track rows, the boundary conditions and the periodic rows.
/// "Slot" below is a position in the sparse Jacobian or Hessian pattern.
pub struct Transcription<'m> {
    /// The vehicle model.
    pub(crate) model: &'m dyn Model,
    /// The problem description the transcription was built from.
    pub(crate) spec: OcpSpec,
    /// The model's parameter vector (its defaults with the spec's values).
    pub(crate) params: Vec<f64>,
    /// The collocation grid: nodes, points, weights and relations.
    pub(crate) grid: Grid,
    /// Where each state, control, algebraic variable and row lives in the NLP.
    pub(crate) layout: Layout,
    /// Lower bound of each NLP variable.
    pub(crate) x_lower: Vec<f64>,
    /// Upper bound of each NLP variable.
    pub(crate) x_upper: Vec<f64>,
    /// Lower bound of each NLP row.
    pub(crate) g_lower: Vec<f64>,
    /// Upper bound of each NLP row.
    pub(crate) g_upper: Vec<f64>,
    /// Scaling factor of each variable (1 / nominal value; all 1 without
    /// scaling).
    pub(crate) x_scale: Vec<f64>,
    /// Scaling factor of each row (1 / nominal value; all 1 without scaling).
    pub(crate) g_scale: Vec<f64>,
    /// The final time when fixed (NaN when it is an unknown).
    pub(crate) fixed_final_time: f64,
    /// Variable of each boundary-condition row.
    pub(crate) boundary_vars: Vec<usize>,
    /// Periodic rows `x_last - x_first = 0` (after the boundary-condition
    /// rows): the two variables of each.
    pub(crate) periodic: Vec<(usize, usize)>,
    /// Values of held controls, `n_pt * n_u` (NaN where free).
    pub(crate) held_control_values: Vec<f64>,
    /// Start of each (point, model input) in `v_columns`, `n_pt * n_v + 1`
    /// entries.
    pub(crate) v_columns_start: Vec<usize>,
    /// The model's input vector `v` at a point as NLP columns: `v[i] =
    /// sum coeff * x[col]` over the `(col, coeff)` of entry `i` (state
    /// interpolation and control interpolation weights).
    pub(crate) v_columns: Vec<(usize, f64)>,
    /// Weight of each model objective row in the integral (Lagrange term).
    pub(crate) integral_weights: Vec<f64>,
    /// Weight of the final time in the objective.
    pub(crate) final_time_weight: f64,
    /// Control-rate penalties of the objective.
    pub(crate) rates: Vec<Rate>,
    /// Control rates weighted by the time state (the spatial formulation).
    pub(crate) time_rates: Vec<super::time_rate::TimeRate>,
    /// Mayer terms of the objective: `(variable, weight)` of final values.
    pub(crate) mayer_terms: Vec<(usize, f64)>,
    /// The time-domain track and its rows' slots.
    pub(crate) track: Option<TrackMap>,
    /// The Jacobian's sparsity pattern, `(row, col)` of each slot.
    pub(crate) jac_pattern: Vec<(usize, usize)>,
    /// The Hessian's sparsity pattern (lower triangle), `(row, col)` of
    /// each slot.
    pub(crate) hess_pattern: Vec<(usize, usize)>,
    /// Scatter of the model's constraint-row Jacobian entries, per point,
    /// into Jacobian slots.
    pub(crate) model_jac_scatter: Vec<Sc>,
    /// Start of each point's entries in `model_jac_scatter`, `n_pt + 1`
    /// entries.
    pub(crate) model_jac_scatter_start: Vec<usize>,
    /// Constant Jacobian entries `(slot, value)`: the relations' state
    /// coefficients, the track rows' position entries, the boundary and
    /// periodic rows.
    pub(crate) jac_constants: Vec<(usize, f64)>,
    /// The relations' derivative terms `(slot, d)`: Jacobian entry `-h d`
    /// with `h` the interval length.
    pub(crate) jac_step_terms: Vec<(usize, f64)>,
    /// With a free final time, the relations' entries in its column:
    /// `(slot, xdot column, d)`, entry `-d xdot / intervals`.
    pub(crate) jac_final_time_terms: Vec<(usize, usize, f64)>,
    /// Scatter of the model's Hessian entries, per point, into Hessian slots.
    pub(crate) model_hess_scatter: Vec<Sc>,
    /// Start of each point's entries in `model_hess_scatter`, `n_pt + 1`
    /// entries.
    pub(crate) model_hess_scatter_start: Vec<usize>,
    /// Objective-row Jacobian entries per point, the gradient of the
    /// integral: `(column, model entry, coeff)`, coeff including the row's
    /// weight.
    pub(crate) lagrange_grad: Vec<(usize, usize, f64)>,
    /// With a free final time, the `(T, column)` Hessian slot of each
    /// `lagrange_grad` entry.
    pub(crate) lagrange_time_hess_slots: Vec<usize>,
    /// Start of each point's entries in `lagrange_grad`, `n_pt + 1` entries.
    pub(crate) lagrange_grad_start: Vec<usize>,
    /// With a free final time, the relations' `(T, xdot column)` Hessian
    /// entries: `(slot, row, d)`, entry `-lambda[row] d / intervals`.
    pub(crate) hess_final_time_terms: Vec<(usize, usize, f64)>,
    /// Evaluation buffers.
    pub(crate) work: Work,
    /// The starting point the solver is given: the default guess unless
    /// `set_initial_point` replaced it.
    pub(crate) initial_guess: Vec<f64>,
    /// The spatial formulation's default speed and time along the horizon.
    pub(crate) speed_profile: Option<super::profile::Profile>,
}

pub(crate) fn finite_pos(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

impl<'m> Transcription<'m> {
    /// Transcribes `spec` on `model`; checks every name and number of the spec.
    pub fn new(model: &'m dyn Model, spec: &OcpSpec) -> Result<Self, OcpError> {
        let mut t = Self::bounded(model, spec)?;
        t.objective_terms()?;
        t.build_maps()?;
        t.speed_profile = t.spatial_profile();
        t.initial_guess = t.default_guess();
        Ok(t)
    }

    /// The checked layout with its bounds, conditions and scaling, without
    /// the objective terms, the derivative maps and the guess: all that
    /// [`Transcription::nlp_bounds`] reads, at a fraction of the cost.
    pub(super) fn bounded(model: &'m dyn Model, spec: &OcpSpec) -> Result<Self, OcpError> {
        let info = model.info();
        check_info(info)?;
        if spec.intervals == 0 {
            return Err(OcpError::Invalid(
                "the number of intervals must be at least 1".into(),
            ));
        }
        if !finite_pos(spec.guess_speed) {
            return Err(OcpError::Invalid(format!(
                "guess speed {}",
                spec.guess_speed
            )));
        }
        let has_track = spec.track.is_some();
        if has_track {
            for n in ["s", "w"] {
                if info.var_index(n).is_some() {
                    return Err(OcpError::NameClash(n.into()));
                }
            }
        }
        let mut params = info.default_params();
        for (k, &v) in &spec.parameters {
            let i = info
                .param_index(k)
                .ok_or_else(|| OcpError::UnknownParameter(k.clone()))?;
            params[i] = v;
        }
        for name in spec.held.keys() {
            match resolve(info, has_track, "held", name)? {
                Target::Control(_) => {}
                _ => {
                    return Err(OcpError::WrongKind {
                        context: "held",
                        name: name.clone(),
                        expected: "a control",
                    })
                }
            }
        }
        let t_fixed = match spec.final_time {
            FinalTime::Fixed(t) if finite_pos(t) => t,
            FinalTime::Fixed(t) => return Err(OcpError::Invalid(format!("fixed final time {t}"))),
            FinalTime::Free { .. } => f64::NAN,
            FinalTime::Bounded { lower, upper, .. } => {
                if !(lower >= 0.0 && lower <= upper) {
                    return Err(OcpError::Invalid(format!(
                        "final time bounds [{lower}, {upper}]"
                    )));
                }
                f64::NAN
            }
        };
        let grid = match &spec.mesh {
            None => Grid::new(spec.scheme, spec.intervals, spec.controls),
            Some(m) => {
                let ok = m.len() == spec.intervals + 1
                    && m.first() == Some(&0.0)
                    && m.last() == Some(&1.0)
                    && m.windows(2).all(|w| w[0] < w[1]);
                if !ok {
                    return Err(OcpError::Invalid(format!(
                        "the mesh needs {} increasing positions from 0 to 1",
                        spec.intervals + 1
                    )));
                }
                Grid::with_mesh(spec.scheme, m, spec.controls)
            }
        };
        if let Some(sp) = &spec.spatial {
            if has_track || t_fixed.is_nan() {
                return Err(OcpError::Invalid(
                    "the spatial formulation needs a fixed horizon (the final time is the length along the track) and no time-domain track".into(),
                ));
            }
            for n in [&sp.offset, &sp.time] {
                if !matches!(resolve(info, false, "spatial", n)?, Target::State(_)) {
                    return Err(OcpError::WrongKind {
                        context: "spatial",
                        name: n.clone(),
                        expected: "a state",
                    });
                }
            }
            for n in &sp.inputs {
                if !matches!(resolve(info, false, "spatial", n)?, Target::Control(_)) {
                    return Err(OcpError::WrongKind {
                        context: "spatial",
                        name: n.clone(),
                        expected: "a control (a track input)",
                    });
                }
            }
        }
        let lay = Layout::new(info, &grid, spec);
        let mut t = Transcription {
            model,
            spec: spec.clone(),
            params,
            grid,
            layout: lay,
            x_lower: Vec::new(),
            x_upper: Vec::new(),
            g_lower: Vec::new(),
            g_upper: Vec::new(),
            x_scale: Vec::new(),
            g_scale: Vec::new(),
            fixed_final_time: t_fixed,
            boundary_vars: Vec::new(),
            periodic: Vec::new(),
            held_control_values: Vec::new(),
            v_columns_start: Vec::new(),
            v_columns: Vec::new(),
            integral_weights: vec![0.0; info.n_obj],
            final_time_weight: 0.0,
            rates: Vec::new(),
            time_rates: Vec::new(),
            mayer_terms: Vec::new(),
            track: None,
            jac_pattern: Vec::new(),
            hess_pattern: Vec::new(),
            model_jac_scatter: Vec::new(),
            model_jac_scatter_start: Vec::new(),
            jac_constants: Vec::new(),
            jac_step_terms: Vec::new(),
            jac_final_time_terms: Vec::new(),
            model_hess_scatter: Vec::new(),
            model_hess_scatter_start: Vec::new(),
            lagrange_grad: Vec::new(),
            lagrange_time_hess_slots: Vec::new(),
            lagrange_grad_start: Vec::new(),
            hess_final_time_terms: Vec::new(),
            work: Work::default(),
            initial_guess: Vec::new(),
            speed_profile: None,
        };
        t.held_values()?;
        t.bounds_and_conditions()?;
        Ok(t)
    }

    /// Variable bounds, boundary conditions, constraint bounds and scaling.
    fn bounds_and_conditions(&mut self) -> Result<(), OcpError> {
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
                lo = b.lower;
                hi = b.upper;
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
            match c {
                Condition::Fixed(v) if v.is_finite() => {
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
            periodic.push((lay.x(0, i), lay.x(lay.n_sn - 1, i)));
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

    /// The map from `v` entries of every point to NLP columns, and every scatter map.
    /// The model's inputs at every point as combinations of the NLP's
    /// variables (`v_columns`), what [`Transcription::point_v`] reads.
    fn input_map(&mut self) {
        let lay = &self.layout;
        let (n_x, n_v) = (lay.n_x, lay.n_v);
        self.v_columns_start.clear();
        self.v_columns.clear();
        self.v_columns_start.push(0);
        for p in 0..lay.n_pt {
            for i in 0..n_v {
                if i < n_x {
                    self.v_columns.push((lay.xdot(p, i), 1.0));
                } else if i < 2 * n_x {
                    let s = i - n_x;
                    self.v_columns
                        .extend(self.grid.pt_x[p].iter().map(|&(sn, c)| (lay.x(sn, s), c)));
                } else if i < 2 * n_x + lay.n_z {
                    self.v_columns.push((lay.z(p, i - 2 * n_x), 1.0));
                } else if let Some(f) = lay.free_u[i - 2 * n_x - lay.n_z] {
                    self.v_columns
                        .extend(self.grid.pt_u[p].iter().map(|&(cp, a)| (lay.u(cp, f), a)));
                }
                self.v_columns_start.push(self.v_columns.len());
            }
        }
    }

    /// The checked layout with its bounds, conditions and scaling, the
    /// objective terms and the map of the model's inputs: what
    /// [`Transcription::parameter_gradient`] and
    /// [`Transcription::bound_gradient`] read, without the derivative maps
    /// and the guess of [`Transcription::new`].
    pub fn for_sensitivities(model: &'m dyn Model, spec: &OcpSpec) -> Result<Self, OcpError> {
        let mut t = Self::bounded(model, spec)?;
        t.objective_terms()?;
        t.input_map();
        Ok(t)
    }

    fn build_maps(&mut self) -> Result<(), OcpError> {
        let info = self.model.info();
        let lay = self.layout.clone();
        let (n_x, n_v) = (lay.n_x, lay.n_v);
        let mjp = self.model.jacobian_pattern();
        let mhp = self.model.hessian_pattern();
        for &(r, c) in mjp {
            if r as usize >= lay.n_rows || c as usize >= n_v {
                return Err(OcpError::BadModel(format!(
                    "Jacobian pattern entry ({r}, {c}) out of range"
                )));
            }
        }
        for &(r, c) in mhp {
            if r as usize >= n_v || c > r {
                return Err(OcpError::BadModel(format!(
                    "Hessian pattern entry ({r}, {c}) not in the lower triangle"
                )));
            }
        }
        self.input_map();
        let vm = |p: usize, i: usize| {
            &self.v_columns
                [self.v_columns_start[p * n_v + i]..self.v_columns_start[p * n_v + i + 1]]
        };
        let obj0 = info.obj_range().start;
        // About one slot per model entry and point (the shared node
        // states merge some): sized up front, no rehashing.
        let mut js = Slots::with_capacity(lay.n_pt * mjp.len());
        let mut hs = Slots::with_capacity(lay.n_pt * mhp.len());
        let mut jm = Vec::new();
        let mut jm_start = vec![0];
        let mut hm = Vec::new();
        let mut hm_start = vec![0];
        let mut gl = Vec::new();
        let mut gl_slot = Vec::new();
        let mut gl_start = vec![0];
        for p in 0..lay.n_pt {
            for (e, &(r, c)) in mjp.iter().enumerate() {
                let (r, c) = (r as usize, c as usize);
                for &(g, a) in vm(p, c) {
                    if r < lay.n_mc {
                        jm.push(Sc {
                            slot: idx32(js.get(lay.point_row(p) + r, g))?,
                            src: idx32(e)?,
                            coeff: a,
                        });
                    } else if r >= obj0 && self.integral_weights[r - obj0] != 0.0 {
                        gl.push((g, e, a * self.integral_weights[r - obj0]));
                        if let Some(ti) = lay.t_idx {
                            gl_slot.push(hs.lower(ti, g));
                        }
                    }
                }
            }
            jm_start.push(jm.len());
            gl_start.push(gl.len());
            for (e, &(i, j)) in mhp.iter().enumerate() {
                let (i, j) = (i as usize, j as usize);
                for &(gi, ai) in vm(p, i) {
                    for &(gj, aj) in vm(p, j) {
                        let coeff = if i == j {
                            if gi < gj {
                                continue;
                            }
                            ai * aj
                        } else if gi == gj {
                            2.0 * ai * aj
                        } else {
                            ai * aj
                        };
                        hm.push(Sc {
                            slot: idx32(hs.lower(gi, gj))?,
                            src: idx32(e)?,
                            coeff,
                        });
                    }
                }
            }
            hm_start.push(hm.len());
        }
        for (ri, rel) in self.grid.relations.iter().enumerate() {
            for i in 0..n_x {
                let row = lay.rel_row(ri, i);
                for &(sn, c) in &rel.x {
                    self.jac_constants.push((js.get(row, lay.x(sn, i)), c));
                }
                for &(pt, d) in &rel.xdot {
                    let col = lay.xdot(pt, i);
                    self.jac_step_terms.push((js.get(row, col), d));
                    if let Some(ti) = lay.t_idx {
                        self.jac_final_time_terms.push((js.get(row, ti), col, d));
                        self.hess_final_time_terms.push((hs.lower(ti, col), row, d));
                    }
                }
            }
        }
        if let Some(tm) = self.track.as_mut() {
            for sn in 0..lay.n_sn {
                let (rx, ry) = lay.track_rows(sn);
                let (Some(s), Some(w)) = (lay.s(sn), lay.w(sn)) else {
                    continue;
                };
                self.jac_constants.push((js.get(rx, lay.x(sn, tm.xi)), 1.0));
                self.jac_constants.push((js.get(ry, lay.x(sn, tm.yi)), 1.0));
                tm.jac
                    .push([js.get(rx, s), js.get(rx, w), js.get(ry, s), js.get(ry, w)]);
                tm.hess.push([hs.lower(s, s), hs.lower(w, s)]);
            }
        }
        for (b, &g) in self.boundary_vars.iter().enumerate() {
            self.jac_constants.push((js.get(lay.bc_off + b, g), 1.0));
        }
        let per_off = lay.bc_off + self.boundary_vars.len();
        for (q, &(first, last)) in self.periodic.iter().enumerate() {
            self.jac_constants.push((js.get(per_off + q, last), 1.0));
            self.jac_constants.push((js.get(per_off + q, first), -1.0));
        }
        for r in &mut self.time_rates {
            for p in &mut r.pairs {
                let ([c0, c1], [(t0, _), (t1, _)]) = (p.c, p.t);
                p.cc = [hs.lower(c0, c0), hs.lower(c1, c1), hs.lower(c1, c0)];
                p.ct = [
                    hs.lower(c0, t0),
                    hs.lower(c0, t1),
                    hs.lower(c1, t0),
                    hs.lower(c1, t1),
                ];
                p.tt = [hs.lower(t0, t0), hs.lower(t1, t1), hs.lower(t1, t0)];
            }
        }
        for rate in &mut self.rates {
            let k = rate.cols.len();
            rate.diag = rate.cols.iter().map(|&c| hs.lower(c, c)).collect();
            rate.off = (0..k.saturating_sub(1))
                .map(|q| hs.lower(rate.cols[q + 1], rate.cols[q]))
                .collect();
            if let Some(ti) = lay.t_idx {
                rate.tcol = rate.cols.iter().map(|&c| hs.lower(ti, c)).collect();
                rate.tt = Some(hs.lower(ti, ti));
            }
        }
        self.jac_pattern = js.pat;
        self.hess_pattern = hs.pat;
        (
            self.model_jac_scatter,
            self.model_jac_scatter_start,
            self.model_hess_scatter,
            self.model_hess_scatter_start,
        ) = (jm, jm_start, hm, hm_start);
        (
            self.lagrange_grad,
            self.lagrange_time_hess_slots,
            self.lagrange_grad_start,
        ) = (gl, gl_slot, gl_start);
        self.work = Work {
            v: vec![0.0; lay.n_pt * n_v],
            res: vec![0.0; lay.n_pt * lay.n_rows],
            jac: vec![0.0; lay.n_pt * mjp.len()],
            hess: vec![0.0; mhp.len()],
            lam: vec![0.0; lay.n_rows],
            last_x: vec![f64::NAN; lay.n],
            have_res: false,
            have_jac: false,
        };
        Ok(())
    }

    /// The model this problem is on.
    pub fn model(&self) -> &'m dyn Model {
        self.model
    }

    /// The problem description.
    pub fn spec(&self) -> &OcpSpec {
        &self.spec
    }

    /// The parameter vector the model is evaluated with.
    pub fn params(&self) -> &[f64] {
        &self.params
    }
}
