//! The contract between generated (or interpreted) model code and the runtime.
//!
//! A model is evaluated at one point
//! `v = [xdot (n_x); x (n_x); z (n_z); u (n_u)]` (derivatives of the states, the
//! states, the algebraic unknowns, the controls) with a parameter vector `p`
//! (runtime values). Its rows are, in this order:
//!
//! 1. the implicit DAE residuals `F(xdot, x, z, u, p) = 0` (`n_eq = n_x + n_z` rows),
//! 2. the path constraints `lower <= g(v, p) <= upper` (`n_con` rows, bounds may be infinite),
//! 3. the objective integrand terms `L_j(v, p)` (`n_obj` rows) a problem integrates.
//!
//! **Derivatives with respect to `v`.** The Jacobian has a fixed sparse
//! pattern of `(row, col)` pairs; the Hessian is the lower triangle (`row >= col`)
//! of the Hessian of `sum_i lambda_i row_i`, also with a fixed pattern.
//!
//! **Derivatives with respect to `p`.** The parameter Jacobian
//! ([`Model::param_jacobian`]) is `d row_i / d p_j`, with a fixed pattern of
//! `(row, parameter)` pairs; the mixed Hessian ([`Model::mixed_hessian`]) is
//! `d^2 (sum_i lambda_i row_i) / (d v_k d p_j)`, with a fixed pattern of
//! `(variable, parameter)` pairs (the full block: `v` and `p` are different
//! vectors, there is no triangle). With them a solver gets the sensitivity of
//! an optimum to the parameters: at a KKT point, `dJ*/dp = dL/dp`, and the
//! derivative of the solution itself solves the KKT system with the right-hand
//! side `-[d(grad_v L)/dp; dc/dp]`, whose blocks are these two.
//!
//! Every pattern is sorted by its first index, then its second, without
//! duplicates, and exact: a pair is listed iff its symbolic derivative is not
//! identically zero.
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

use std::fmt;

mod info;

pub use info::{ModelInfo, OutputInfo, ParamInfo, RowInfo, RowKind, Text, VarInfo, VarKind};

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
    /// The parameter Jacobian values output.
    ParamJacobian,
    /// The mixed (`v`, `p`) Hessian values output.
    MixedHessian,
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
            Arg::ParamJacobian => "param_jacobian",
            Arg::MixedHessian => "mixed_hessian",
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
/// first and second derivatives with respect to `v` and to `p`. Implemented by
/// generated code and by the interpreter.
///
/// All lengths come from [`Model::info`]: `v` has `n_v`, `p` has `n_p`, row outputs
/// and `lambda` have `n_rows`, Jacobian values have `jacobian_pattern().len()`,
/// Hessian values have `hessian_pattern().len()`, parameter Jacobian values have
/// `param_jacobian_pattern().len()`, mixed Hessian values have
/// `mixed_hessian_pattern().len()`, outputs have `n_out`. A call with any other
/// length returns [`EvalError::Length`] and writes nothing.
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

    /// The structural sparsity of the Jacobian of the rows w.r.t. the parameters
    /// `p`, as `(row, parameter index)` pairs sorted by row then parameter, without
    /// duplicates; exact like [`Model::jacobian_pattern`].
    fn param_jacobian_pattern(&self) -> &[(u32, u32)];

    /// Writes the values `d row / d p` at `(v, p)`, in the order of
    /// [`Model::param_jacobian_pattern`].
    fn param_jacobian(&self, v: &[f64], p: &[f64], out: &mut [f64]) -> Result<(), EvalError>;

    /// The structural sparsity of the mixed second derivatives
    /// `d^2 (sum_i lambda_i row_i) / (d v d p)`, as `(index in v, parameter index)`
    /// pairs sorted by variable then parameter, without duplicates; exact (a pair
    /// is listed iff some row's symbolic derivative `d^2 row / (d v d p)` at it is
    /// not identically zero).
    fn mixed_hessian_pattern(&self) -> &[(u32, u32)];

    /// Writes the values of `d^2 (sum_i lambda_i row_i) / (d v d p)` at
    /// `(v, p, lambda)`, in the order of [`Model::mixed_hessian_pattern`].
    fn mixed_hessian(
        &self,
        v: &[f64],
        p: &[f64],
        lambda: &[f64],
        out: &mut [f64],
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
