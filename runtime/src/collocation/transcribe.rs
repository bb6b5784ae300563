//! Building the transcribed NLP: bounds, boundary conditions, scaling, and
//! every index map from a model's local Jacobian/Hessian entries (and the
//! scheme's, track's and objective's own terms) to the global nonzero slots.
//!
//! Everything is built once in [`Transcription::new`]; evaluation (in
//! `evaluate.rs`) is then only model calls and scatters into preallocated
//! buffers.
//! The bounds and conditions are set in `bounds.rs`, the sparsity
//! patterns and scatter maps built in `scatter.rs`.

use crate::model::Model;
use crate::track::Track;

use super::error::OcpError;
use super::grid::Grid;
use super::layout::{check_info, resolve, Layout, Target};
use super::spec::{FinalTime, OcpSpec};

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
        let mut guess = t.default_guess();
        if t.spec.spatial.is_some() {
            let mut consistent = guess.clone();
            if t.make_points_consistent(&mut consistent) {
                guess = consistent;
            }
        }
        t.initial_guess = guess;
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
