//! The numeric description of an optimal-control problem ([`OcpSpec`]): grid,
//! scheme, final time, bounds, boundary conditions, held controls, objective
//! terms and an optional track. Plain data (serde), except for held controls
//! given as closures.
//!
//! Variables are named as in the model's [`ModelInfo`](crate::model::ModelInfo)
//! (`der(x)` for derivatives); with a track, `s` and `w` name the arc length
//! and the lateral offset. This module only describes; `transcribe` checks
//! the names against a model.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

use serde::{Deserialize, Serialize};

use crate::track::Track;

/// The collocation scheme.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// The thesis's reference rule `(x_{k+1} - x_k)/h = f((x_k + x_{k+1})/2, u_k)`,
    /// algebraic unknowns and controls at the mid-point (order 2).
    #[default]
    Midpoint,
    /// `x_{k+1} - x_k = h/2 (xdot_k + xdot_{k+1})`, unknowns at the nodes (order 2).
    /// With piecewise-constant controls each side of a node has its own
    /// `xdot`, `z`, `u` (the control jumps there); with piecewise-linear
    /// controls adjacent intervals share them.
    Trapezoidal,
    /// Separated Hermite-Simpson: a mid-point state per interval, unknowns at the
    /// nodes and mid-points (order 4); nodes shared as for [`Scheme::Trapezoidal`].
    HermiteSimpson,
    /// Legendre-Gauss-Radau (Radau IIA) with 3 points per interval (order 5).
    Radau3,
}

impl Scheme {
    /// The snake-case name used in files (`midpoint`, `trapezoidal`, `hermite_simpson`, `radau3`).
    pub fn name(self) -> &'static str {
        match self {
            Scheme::Midpoint => "midpoint",
            Scheme::Trapezoidal => "trapezoidal",
            Scheme::HermiteSimpson => "hermite_simpson",
            Scheme::Radau3 => "radau3",
        }
    }
    /// Every scheme, in order of increasing order of accuracy.
    pub const ALL: [Scheme; 4] = [
        Scheme::Midpoint,
        Scheme::Trapezoidal,
        Scheme::HermiteSimpson,
        Scheme::Radau3,
    ];
}

impl std::fmt::Display for Scheme {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for ControlInterpolation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How the free controls vary in time.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ControlInterpolation {
    /// One value per interval (N values).
    #[default]
    PiecewiseConstant,
    /// One value per mesh node (N + 1 values), linear in between.
    PiecewiseLinear,
}

impl ControlInterpolation {
    /// The snake-case name used in files.
    pub fn name(self) -> &'static str {
        match self {
            ControlInterpolation::PiecewiseConstant => "piecewise_constant",
            ControlInterpolation::PiecewiseLinear => "piecewise_linear",
        }
    }
}

/// The final time `T` (the grid has `N` equal steps `h = T/N`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FinalTime {
    /// `T >= 0` is an unknown; `guess` is its starting value (default: from the track, else 1 s).
    Free {
        /// Starting value (s).
        guess: Option<f64>,
    },
    /// `T` is given (s).
    Fixed(f64),
    /// `lower <= T <= upper` is an unknown.
    Bounded {
        /// Lower bound (s).
        lower: f64,
        /// Upper bound (s).
        upper: f64,
        /// Starting value (s); default: the track's, clamped, else the mid-point of the bounds.
        guess: Option<f64>,
    },
}

impl Default for FinalTime {
    fn default() -> Self {
        FinalTime::Free { guess: None }
    }
}

/// Lower and upper bound of a variable (either may be infinite).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bounds {
    /// Lower bound.
    pub lower: f64,
    /// Upper bound.
    pub upper: f64,
}

/// A condition on a variable at the initial or the final time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Condition {
    /// The value is given (an equality constraint; the variable's bounds do not
    /// apply at that instant).
    Fixed(f64),
    /// The value lies in `[lower, upper]` (intersected with the variable's bounds).
    Bounded {
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// No condition.
    Free,
}

/// A closure giving a held control's value as a function of time (s).
#[derive(Clone)]
pub struct ControlFn(pub Arc<dyn Fn(f64) -> f64 + Send + Sync>);

impl fmt::Debug for ControlFn {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("ControlFn(..)")
    }
}

/// The value of a control that is held, not optimised.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeldControl {
    /// A constant.
    Constant(f64),
    /// Linear interpolation in a table of increasing times (s), held constant
    /// outside it.
    Table {
        /// Times (s), increasing.
        times: Vec<f64>,
        /// Values, one per time.
        values: Vec<f64>,
    },
    /// A closure of time (not serialisable).
    #[serde(skip)]
    Function(ControlFn),
}

impl HeldControl {
    /// Whether the value does not depend on time.
    pub fn is_constant(&self) -> bool {
        matches!(self, HeldControl::Constant(_))
    }

    /// The value at time `t` (s). A table with no entries gives NaN.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            HeldControl::Constant(c) => *c,
            HeldControl::Function(f) => (f.0)(t),
            HeldControl::Table { times, values } => crate::solution::interpolate(times, values, t),
        }
    }
}

/// One term of the objective (all terms are summed).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveTerm {
    /// `weight * T`.
    FinalTime {
        /// Weight.
        weight: f64,
    },
    /// `weight * integral of L_row dt`, by the scheme's quadrature; `row` names
    /// one of the model's objective rows.
    Integral {
        /// Name of the model's objective row.
        row: String,
        /// Weight.
        weight: f64,
    },
    /// `weight * sum_k h ((u_{k+1} - u_k)/h)^2` over the control values of `control`.
    ControlRate {
        /// Name of a free control.
        control: String,
        /// Weight.
        weight: f64,
    },
    /// `weight * x(T)`, a state at the final time.
    Final {
        /// Name of a state.
        state: String,
        /// Weight.
        weight: f64,
    },
}

/// The track of a problem and how the model's states relate to it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackSpec {
    /// The centre line and width.
    pub track: Track,
    /// Name of the state holding the global X position.
    pub x: String,
    /// Name of the state holding the global Y position.
    pub y: String,
    /// Name of the heading state, guessed as the centre-line heading (optional).
    #[serde(default)]
    pub heading: Option<String>,
    /// Name of the forward-speed variable, guessed as the guess speed (optional).
    #[serde(default)]
    pub speed: Option<String>,
}

/// A numeric optimal-control problem on a model, ready to be transcribed.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct OcpSpec {
    /// Name of the problem (reported in the solution).
    pub name: String,
    /// Number of intervals `N` (at least 1).
    pub intervals: usize,
    /// Collocation scheme.
    pub scheme: Scheme,
    /// Interpolation of the free controls.
    pub controls: ControlInterpolation,
    /// The final time.
    pub final_time: FinalTime,
    /// Bounds within the model's, by variable name (the intersection holds).
    pub bounds: BTreeMap<String, Bounds>,
    /// Conditions at the initial time, by variable name.
    pub initial: BTreeMap<String, Condition>,
    /// Conditions at the final time, by variable name.
    #[serde(rename = "final")]
    pub terminal: BTreeMap<String, Condition>,
    /// Controls held at given values instead of being optimised, by name.
    pub held: BTreeMap<String, HeldControl>,
    /// Objective terms (empty: a feasibility problem, e.g. a simulation).
    pub objective: Vec<ObjectiveTerm>,
    /// Parameter values that override the model's defaults, by name or dotted key.
    pub parameters: BTreeMap<String, f64>,
    /// Optional track and the states it constrains.
    pub track: Option<TrackSpec>,
    /// Speed (m/s) of the default guess along a track.
    pub guess_speed: f64,
    /// Whether to pass nominal-value scaling of variables and rows to the solver.
    pub scaling: bool,
    /// Normalised positions of the mesh nodes (`0 = m[0] < ... < m[N] = 1`,
    /// `N = intervals`); `None` for equal intervals.
    pub mesh: Option<Vec<f64>>,
    /// The spatial formulation: the model's independent variable is the arc
    /// length along this track (see [`SpatialSpec`]); `None` in time.
    pub spatial: Option<SpatialSpec>,
    /// States whose final value equals their initial value (closed laps).
    pub periodic: Vec<String>,
}

/// A problem in the spatial formulation: the model (made by the compiler's
/// spatial pass) has the arc length `s` as its independent variable, the
/// horizon `[s0, s0 + L]` is the fixed "final time" `L`, the offset state is
/// bounded at every node by the track's edges, and the final time reported
/// is the time state's increase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpatialSpec {
    /// The track.
    pub track: Track,
    /// Arc length at the start of the horizon (m).
    pub s0: f64,
    /// The state of the lateral offset (bounded by the track's edges).
    pub offset: String,
    /// The state of the time.
    pub time: String,
    /// The held controls the track gives at every point: curvature, heading
    /// and centre-line point, in this order.
    pub inputs: [String; 4],
    /// The model's speed state (guessed as the profile's speed), if any.
    #[serde(default)]
    pub speed: Option<String>,
    /// The algebraic unknowns of the velocity: `Xdot`, `Ydot`, `psidot` and
    /// `ds/dt` (guessed from the profile along the centre line).
    pub velocity: [String; 4],
    /// A speed profile for the default guess (see `profile.rs`); `None` for
    /// the constant guess speed.
    #[serde(default)]
    pub profile: Option<SpeedProfile>,
}

/// A quasi-steady speed profile on the centre line, the default guess of a
/// lap: the speed allowed by the lateral acceleration `lateral` on the
/// curvature, capped by `top_speed`, then limited by forward (`accel`) and
/// backward (`brake`) passes, each scaled by the friction ellipse.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedProfile {
    /// Lateral acceleration limit (m/s^2).
    pub lateral: f64,
    /// Longitudinal acceleration limit (m/s^2).
    pub accel: f64,
    /// Braking deceleration limit (m/s^2, positive).
    pub brake: f64,
    /// Top speed (m/s).
    pub top_speed: f64,
}

impl Default for OcpSpec {
    fn default() -> Self {
        OcpSpec {
            name: String::new(),
            intervals: 200,
            scheme: Scheme::Midpoint,
            controls: ControlInterpolation::PiecewiseConstant,
            final_time: FinalTime::default(),
            bounds: BTreeMap::new(),
            initial: BTreeMap::new(),
            terminal: BTreeMap::new(),
            held: BTreeMap::new(),
            objective: Vec::new(),
            parameters: BTreeMap::new(),
            track: None,
            guess_speed: 20.0,
            scaling: true,
            mesh: None,
            spatial: None,
            periodic: Vec::new(),
        }
    }
}

impl OcpSpec {
    /// A problem named `name` with `intervals` intervals of `scheme` and otherwise default settings.
    pub fn new(name: impl Into<String>, intervals: usize, scheme: Scheme) -> Self {
        OcpSpec {
            name: name.into(),
            intervals,
            scheme,
            ..OcpSpec::default()
        }
    }

    /// A simulation as a "fake optimisation": fixed final time, no objective
    /// (hold every control with [`OcpSpec::hold`] and fix the initial states).
    pub fn simulation(
        name: impl Into<String>,
        intervals: usize,
        scheme: Scheme,
        t_final: f64,
    ) -> Self {
        OcpSpec {
            final_time: FinalTime::Fixed(t_final),
            ..OcpSpec::new(name, intervals, scheme)
        }
    }

    /// Sets the condition on `var` at the initial time.
    pub fn initial(mut self, var: impl Into<String>, c: Condition) -> Self {
        self.initial.insert(var.into(), c);
        self
    }

    /// Sets the condition on `var` at the final time.
    pub fn terminal(mut self, var: impl Into<String>, c: Condition) -> Self {
        self.terminal.insert(var.into(), c);
        self
    }

    /// Narrows the bounds of `var` to `[lower, upper]` (within the model's own: a
    /// problem's bound never widens a declaration).
    pub fn bound(mut self, var: impl Into<String>, lower: f64, upper: f64) -> Self {
        self.bounds.insert(var.into(), Bounds { lower, upper });
        self
    }

    /// Holds the control `control` at the given values.
    pub fn hold(mut self, control: impl Into<String>, value: HeldControl) -> Self {
        self.held.insert(control.into(), value);
        self
    }

    /// Adds an objective term.
    pub fn minimize(mut self, term: ObjectiveTerm) -> Self {
        self.objective.push(term);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_round_trips_through_json() {
        let spec = OcpSpec::new("p", 10, Scheme::Radau3)
            .initial("x", Condition::Fixed(1.0))
            .terminal(
                "x",
                Condition::Bounded {
                    lower: 0.0,
                    upper: 2.0,
                },
            )
            .bound("u", -1.0, 1.0)
            .hold(
                "d",
                HeldControl::Table {
                    times: vec![0.0, 1.0],
                    values: vec![0.0, 0.5],
                },
            )
            .minimize(ObjectiveTerm::FinalTime { weight: 1.0 })
            .minimize(ObjectiveTerm::ControlRate {
                control: "u".into(),
                weight: 1e-3,
            });
        let text = serde_json::to_string(&spec).unwrap();
        assert!(text.contains("\"final\":{\"x\""));
        let back: OcpSpec = serde_json::from_str(&text).unwrap();
        assert_eq!(back.scheme, Scheme::Radau3);
        assert_eq!(
            back.terminal.get("x"),
            Some(&Condition::Bounded {
                lower: 0.0,
                upper: 2.0
            })
        );
        assert_eq!(back.objective, spec.objective);
        assert!(matches!(
            back.held.get("d"),
            Some(HeldControl::Table { .. })
        ));
        let partial: OcpSpec = serde_json::from_str("{\"intervals\": 5}").unwrap();
        assert_eq!(
            (partial.intervals, partial.scheme, partial.guess_speed),
            (5, Scheme::Midpoint, 20.0)
        );
        let f = HeldControl::Function(ControlFn(Arc::new(|t| 2.0 * t)));
        assert_eq!(f.value(1.5), 3.0);
        assert!(serde_json::to_string(&f).is_err());
    }
}
