//! The contract between generated (or interpreted) model code and the runtime.
//!
//! A model is evaluated at one point
//! `v = [xdot (n_x); x (n_x); z (n_z); u (n_u)]` (derivatives of the states, the
//! states, the algebraic unknowns, the controls) with a parameter vector `p`
//! (runtime values, never differentiated). Its rows are, in this order:
//!
//! 1. the implicit DAE residuals `F(xdot, x, z, u, p) = 0` (`n_eq = n_x + n_z` rows),
//! 2. the path constraints `lower <= g(v, p) <= upper` (`n_con` rows, bounds may be infinite),
//! 3. the objective integrand terms `L_j(v, p)` (`n_obj` rows) a problem integrates.
//!
//! Derivatives are always with respect to `v`. The Jacobian has a fixed sparse
//! pattern of `(row, col)` pairs; the Hessian is the lower triangle (`row >= col`)
//! of the Hessian of `sum_i lambda_i row_i`, also with a fixed pattern. Both
//! patterns are sorted by row, then column, without duplicates.
//!
//! **Wrong lengths.** Every evaluation checks the length of every slice first. If
//! one is wrong it returns [`EvalError::Length`] and writes nothing; it never
//! panics. Non-finite values are not errors: they propagate to the outputs.
//!
//! A crate's compiled models are a [`Registry`]: `vdm_codegen::build` emits
//! one (`Models`) beside the model types, and the solver's facade looks a
//! model up in it by name and fingerprint.
//!
//! This crate holds only the contract and small helpers that generated code
//! uses; it knows nothing of the compiler or of the solver, and depends on
//! nothing, so that a crate of generated models builds in seconds.
#![warn(missing_docs)]

use std::borrow::Cow;
use std::fmt;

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

/// Which argument of an evaluation had a wrong length.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arg {
    /// The evaluation point `v`.
    V,
    /// The parameters `p`.
    P,
    /// The row multipliers `lambda`.
    Lambda,
    /// The residual output.
    Residual,
    /// The Jacobian values output.
    Jacobian,
    /// The Hessian values output.
    Hessian,
    /// The outputs' output.
    Outputs,
}

impl fmt::Display for Arg {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Arg::V => "v",
            Arg::P => "p",
            Arg::Lambda => "lambda",
            Arg::Residual => "residual",
            Arg::Jacobian => "jacobian",
            Arg::Hessian => "hessian",
            Arg::Outputs => "outputs",
        })
    }
}

/// Why an evaluation wrote nothing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EvalError {
    /// A slice had the wrong length.
    Length {
        /// Which slice.
        arg: Arg,
        /// The length the model needs.
        expected: usize,
        /// The length it was given.
        found: usize,
    },
}

impl fmt::Display for EvalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            EvalError::Length {
                arg,
                expected,
                found,
            } => {
                write!(
                    f,
                    "model argument `{arg}` has length {found}, expected {expected}"
                )
            }
        }
    }
}

impl std::error::Error for EvalError {}

/// Views `s` as a fixed-size array, or reports its wrong length (used by generated code).
pub fn as_array<const N: usize>(arg: Arg, s: &[f64]) -> Result<&[f64; N], EvalError> {
    s.try_into().map_err(|_| EvalError::Length {
        arg,
        expected: N,
        found: s.len(),
    })
}

/// Views `s` as a fixed-size mutable array, or reports its wrong length (used by generated code).
pub fn as_array_mut<const N: usize>(arg: Arg, s: &mut [f64]) -> Result<&mut [f64; N], EvalError> {
    let found = s.len();
    s.try_into().map_err(|_| EvalError::Length {
        arg,
        expected: N,
        found,
    })
}

/// Checks that `s` has length `expected` (used by interpreted models).
pub fn check_len(arg: Arg, s: &[f64], expected: usize) -> Result<(), EvalError> {
    if s.len() == expected {
        Ok(())
    } else {
        Err(EvalError::Length {
            arg,
            expected,
            found: s.len(),
        })
    }
}

/// A model: DAE residuals, path constraints and objective terms with exact sparse
/// first and second derivatives. Implemented by generated code and by the interpreter.
///
/// All lengths come from [`Model::info`]: `v` has `n_v`, `p` has `n_p`, row outputs
/// and `lambda` have `n_rows`, Jacobian values have `jacobian_pattern().len()`,
/// Hessian values have `hessian_pattern().len()`, outputs have `n_out`. A call with
/// any other length returns [`EvalError::Length`] and writes nothing.
pub trait Model: Send + Sync {
    /// Dimensions and metadata.
    fn info(&self) -> &ModelInfo;

    /// Writes the rows (equations, constraints, objective terms) at `(v, p)` into `out`.
    fn residual(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError>;

    /// The structural sparsity of the Jacobian of the rows w.r.t. `v`, as `(row, col)`
    /// pairs sorted by row then column; exact: an entry is listed iff its symbolic
    /// derivative is not identically zero.
    fn jacobian_pattern(&self) -> &[(u32, u32)];

    /// Writes the Jacobian values, in the order of [`Model::jacobian_pattern`].
    fn jacobian(&self, v: &[f64], p: &[f64], values: &mut [f64]) -> Result<(), EvalError>;

    /// The structural sparsity of the lower triangle (`row >= col`) of the Hessian
    /// w.r.t. `v` of `sum_i lambda_i row_i`, as `(row, col)` pairs sorted by row then column.
    fn hessian_pattern(&self) -> &[(u32, u32)];

    /// Writes the values of the Hessian of `sum_i lambda_i row_i`, in the order of
    /// [`Model::hessian_pattern`].
    fn hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError>;

    /// Writes the outputs at `(v, p)` into `out`.
    fn outputs(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError>;

    /// Evaluates the rows and the Jacobian values, and, when `hessian` is
    /// `Some((lambda, values))`, the Hessian values, in one pass sharing common
    /// subexpressions. Same lengths and same results as the separate calls.
    fn evaluate(
        &self,
        v: &[f64],
        p: &[f64],
        residual: &mut [f64],
        jacobian: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError>;

    /// [`Model::evaluate`] at several points sharing `p`: point `k` is
    /// `vs[k * n_v..(k + 1) * n_v]`, its rows go to `residuals[k * n_rows..]`, its
    /// Jacobian values to `jacobians[k * n_jac..]`, and with `hessian =
    /// Some((lambdas, values))` its multipliers are `lambdas[k * n_rows..]` and its
    /// Hessian values go to `values[k * n_hess..]`. The number of points is
    /// `vs.len() / n_v`; every other length must match it, or nothing is written.
    /// Same results as one [`Model::evaluate`] per point (the default does exactly
    /// that); an implementation may share work between the points.
    fn evaluate_batch(
        &self,
        vs: &[f64],
        p: &[f64],
        residuals: &mut [f64],
        jacobians: &mut [f64],
        hessian: Option<(&[f64], &mut [f64])>,
    ) -> Result<(), EvalError> {
        let n = check_batch(self, vs, p, residuals, jacobians, &hessian)?;
        let info = self.info();
        let (n_v, n_rows) = (info.n_v(), info.n_rows());
        let (n_jac, n_hess) = (self.jacobian_pattern().len(), self.hessian_pattern().len());
        let mut hessian = hessian;
        for k in 0..n {
            let v = &vs[k * n_v..(k + 1) * n_v];
            let r = &mut residuals[k * n_rows..(k + 1) * n_rows];
            let j = &mut jacobians[k * n_jac..(k + 1) * n_jac];
            let h = hessian.as_mut().map(|(l, h)| {
                (
                    &l[k * n_rows..(k + 1) * n_rows],
                    &mut h[k * n_hess..(k + 1) * n_hess],
                )
            });
            self.evaluate(v, p, r, j, h)?;
        }
        Ok(())
    }
}

/// Checks the lengths of the arguments of [`Model::evaluate_batch`] and returns
/// the number of points (used by the default and by implementations).
pub fn check_batch<M: Model + ?Sized>(
    m: &M,
    vs: &[f64],
    p: &[f64],
    residuals: &[f64],
    jacobians: &[f64],
    hessian: &Option<(&[f64], &mut [f64])>,
) -> Result<usize, EvalError> {
    let info = m.info();
    let n_v = info.n_v();
    let n = vs.len().checked_div(n_v).unwrap_or(0);
    check_len(Arg::V, vs, n * n_v)?;
    check_len(Arg::P, p, info.n_p())?;
    check_len(Arg::Residual, residuals, n * info.n_rows())?;
    check_len(Arg::Jacobian, jacobians, n * m.jacobian_pattern().len())?;
    if let Some((lambdas, values)) = hessian {
        check_len(Arg::Lambda, lambdas, n * info.n_rows())?;
        check_len(Arg::Hessian, values, n * m.hessian_pattern().len())?;
    }
    Ok(n)
}

/// A set of compiled models, each known by its name and the fingerprint of
/// the lowered model it was generated from (`vdm_codegen::build::fingerprint`):
/// what `vdm_codegen::build` generates for a crate (the unit type `Models`).
/// One name may have several entries, e.g. a model and its variant with a
/// problem's `integral` terms as objective rows.
pub trait Registry: Send + Sync {
    /// Every compiled model: its name and fingerprint, in the order compiled.
    fn entries(&self) -> &[(&'static str, u64)];

    /// The compiled model `name` generated from a model of fingerprint
    /// `fingerprint`, if this registry has it.
    fn model(&self, name: &str, fingerprint: u64) -> Option<Box<dyn Model>>;
}

/// The registry without models: everything is interpreted.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoModels;

impl Registry for NoModels {
    fn entries(&self) -> &[(&'static str, u64)] {
        &[]
    }

    fn model(&self, _name: &str, _fingerprint: u64) -> Option<Box<dyn Model>> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn as_array_checks_length() {
        let s = [1.0, 2.0, 3.0];
        assert_eq!(as_array::<3>(Arg::V, &s), Ok(&[1.0, 2.0, 3.0]));
        assert_eq!(
            as_array::<2>(Arg::P, &s),
            Err(EvalError::Length {
                arg: Arg::P,
                expected: 2,
                found: 3
            })
        );
        let mut m = [0.0; 2];
        assert!(as_array_mut::<2>(Arg::Residual, &mut m).is_ok());
        assert!(as_array_mut::<4>(Arg::Residual, &mut m).is_err());
        assert!(check_len(Arg::Hessian, &s, 3).is_ok());
        assert!(check_len(Arg::Hessian, &s, 1).is_err());
    }

    #[test]
    fn info_ranges() {
        let vars = vec![
            VarInfo::new("der(x)", VarKind::Derivative { state: 0 }),
            VarInfo::new("x", VarKind::State),
            VarInfo::new("z", VarKind::Algebraic),
            VarInfo::new("u", VarKind::Control),
        ];
        let info = ModelInfo {
            name: "m".into(),
            n_x: 1,
            n_z: 1,
            n_u: 1,
            n_con: 1,
            n_obj: 1,
            vars: vars.into(),
            params: vec![ParamInfo::new("m", "chassis.m", 250.0)].into(),
            rows: Vec::new().into(),
            outputs: Vec::new().into(),
        };
        assert_eq!(info.n_v(), 4);
        assert_eq!(info.n_rows(), 4);
        assert_eq!(info.x_range(), 1..2);
        assert_eq!(info.z_range(), 2..3);
        assert_eq!(info.u_range(), 3..4);
        assert_eq!(info.con_range(), 2..3);
        assert_eq!(info.obj_range(), 3..4);
        assert_eq!(info.var_index("z"), Some(2));
        assert_eq!(info.param_index("chassis.m"), Some(0));
        assert_eq!(info.default_params(), vec![250.0]);
        let e = EvalError::Length {
            arg: Arg::Lambda,
            expected: 4,
            found: 3,
        };
        assert_eq!(
            e.to_string(),
            "model argument `lambda` has length 3, expected 4"
        );
    }
}
