//! Metadata of a model: its variables, parameters, rows and outputs, and the
//! dimensions and index ranges derived from them ([`ModelInfo`]).

use std::borrow::Cow;

/// Text of the metadata: `&'static str` in generated code, owned in interpreted models.
pub type Text = Cow<'static, str>;

/// What a variable of `v` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarKind {
    /// The time derivative of the state with index `state` (0-based among the states).
    Derivative {
        /// Index of the state (0-based among the states, so the state is `v[n_x + state]`).
        state: u32,
    },
    /// A differential state.
    State,
    /// An algebraic unknown.
    Algebraic,
    /// A control.
    Control,
}

/// Metadata of one entry of the evaluation point `v`.
#[derive(Clone, Debug, PartialEq)]
pub struct VarInfo {
    /// Name from the model (e.g. `u`, or `der(u)` for a derivative).
    pub name: Text,
    /// Unit, as written in the model (e.g. `m/s`); empty when dimensionless.
    pub unit: Text,
    /// What the variable is.
    pub kind: VarKind,
    /// Lower bound (may be `-inf`).
    pub lower: f64,
    /// Upper bound (may be `+inf`).
    pub upper: f64,
    /// Nominal magnitude, for scaling (positive).
    pub nominal: f64,
    /// Default start value (initial guess).
    pub start: f64,
    /// Free description.
    pub description: Text,
}

impl VarInfo {
    /// A variable with no unit, unbounded, nominal 1, start 0 and no description.
    pub fn new(name: impl Into<Text>, kind: VarKind) -> Self {
        VarInfo {
            name: name.into(),
            unit: Cow::Borrowed(""),
            kind,
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            nominal: 1.0,
            start: 0.0,
            description: Cow::Borrowed(""),
        }
    }
}

/// Metadata of one entry of the parameter vector `p`.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Name in the model (e.g. `m`).
    pub name: Text,
    /// Dotted key in the parameter file (e.g. `chassis.m`).
    pub key: Text,
    /// Unit; empty when dimensionless.
    pub unit: Text,
    /// Value used when the parameter file does not give one.
    pub default: f64,
    /// Free description.
    pub description: Text,
}

impl ParamInfo {
    /// A parameter with the given key and default, no unit and no description.
    pub fn new(name: impl Into<Text>, key: impl Into<Text>, default: f64) -> Self {
        ParamInfo {
            name: name.into(),
            key: key.into(),
            unit: Cow::Borrowed(""),
            default,
            description: Cow::Borrowed(""),
        }
    }
}

/// What a row is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RowKind {
    /// A DAE residual, `row = 0`.
    Equation,
    /// A path constraint, `lower <= row <= upper`.
    Constraint {
        /// Lower bound (may be `-inf`).
        lower: f64,
        /// Upper bound (may be `+inf`).
        upper: f64,
    },
    /// An objective integrand term.
    Objective,
}

/// Metadata of one row (equation, constraint or objective term).
#[derive(Clone, Debug, PartialEq)]
pub struct RowInfo {
    /// Name from the model.
    pub name: Text,
    /// Unit of the row's value; empty when dimensionless.
    pub unit: Text,
    /// Nominal magnitude of the row, for scaling (positive).
    pub nominal: f64,
    /// What the row is.
    pub kind: RowKind,
    /// Free description.
    pub description: Text,
}

impl RowInfo {
    /// A row with no unit, nominal 1 and no description.
    pub fn new(name: impl Into<Text>, kind: RowKind) -> Self {
        RowInfo {
            name: name.into(),
            unit: Cow::Borrowed(""),
            nominal: 1.0,
            kind,
            description: Cow::Borrowed(""),
        }
    }
}

/// Metadata of one output (a quantity reported but not constrained, e.g. a tyre force).
#[derive(Clone, Debug, PartialEq)]
pub struct OutputInfo {
    /// Name from the model.
    pub name: Text,
    /// Unit; empty when dimensionless.
    pub unit: Text,
    /// Free description.
    pub description: Text,
}

/// Dimensions and metadata of a model.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelInfo {
    /// Name of the model.
    pub name: Text,
    /// Number of differential states `n_x`.
    pub n_x: usize,
    /// Number of algebraic unknowns `n_z`.
    pub n_z: usize,
    /// Number of controls `n_u`.
    pub n_u: usize,
    /// Number of path constraints.
    pub n_con: usize,
    /// Number of objective integrand terms.
    pub n_obj: usize,
    /// The entries of `v`, in order (`2 n_x + n_z + n_u` of them).
    pub vars: Cow<'static, [VarInfo]>,
    /// The entries of `p`, in order.
    pub params: Cow<'static, [ParamInfo]>,
    /// The rows, in order: equations, constraints, objective terms.
    pub rows: Cow<'static, [RowInfo]>,
    /// The outputs, in order.
    pub outputs: Cow<'static, [OutputInfo]>,
}

impl ModelInfo {
    /// Length of the evaluation point `v`: `2 n_x + n_z + n_u`.
    pub fn n_v(&self) -> usize {
        2 * self.n_x + self.n_z + self.n_u
    }
    /// Number of DAE residuals: `n_x + n_z`.
    pub fn n_eq(&self) -> usize {
        self.n_x + self.n_z
    }
    /// Length of `p`.
    pub fn n_p(&self) -> usize {
        self.params.len()
    }
    /// Number of rows: `n_eq + n_con + n_obj` (the length of `residual`'s output and of `lambda`).
    pub fn n_rows(&self) -> usize {
        self.n_eq() + self.n_con + self.n_obj
    }
    /// Number of outputs.
    pub fn n_out(&self) -> usize {
        self.outputs.len()
    }
    /// Range of the derivatives `xdot` in `v`.
    pub fn xdot_range(&self) -> std::ops::Range<usize> {
        0..self.n_x
    }
    /// Range of the states `x` in `v`.
    pub fn x_range(&self) -> std::ops::Range<usize> {
        self.n_x..2 * self.n_x
    }
    /// Range of the algebraic unknowns `z` in `v`.
    pub fn z_range(&self) -> std::ops::Range<usize> {
        2 * self.n_x..2 * self.n_x + self.n_z
    }
    /// Range of the controls `u` in `v`.
    pub fn u_range(&self) -> std::ops::Range<usize> {
        2 * self.n_x + self.n_z..self.n_v()
    }
    /// Range of the equations among the rows.
    pub fn eq_range(&self) -> std::ops::Range<usize> {
        0..self.n_eq()
    }
    /// Range of the path constraints among the rows.
    pub fn con_range(&self) -> std::ops::Range<usize> {
        self.n_eq()..self.n_eq() + self.n_con
    }
    /// Range of the objective terms among the rows.
    pub fn obj_range(&self) -> std::ops::Range<usize> {
        self.n_eq() + self.n_con..self.n_rows()
    }
    /// Index in `v` of the variable named `name`, if any.
    pub fn var_index(&self, name: &str) -> Option<usize> {
        self.vars.iter().position(|v| v.name == name)
    }
    /// Index in `p` of the parameter with name or dotted key `name`, if any.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params
            .iter()
            .position(|p| p.key == name || p.name == name)
    }
    /// The parameter vector of default values.
    pub fn default_params(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.default).collect()
    }
}
