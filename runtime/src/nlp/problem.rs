//! The user-facing problem description: the [`Problem`] trait a caller
//! implements, and [`ClosureProblem`], a struct of closures implementing it.
//!
//! The problem is
//!
//! ```text
//! min f(x)  subject to  g_L <= g(x) <= g_U,  x_L <= x <= x_U
//! ```
//!
//! with equalities where `g_L[i] == g_U[i]` and infinite bounds allowed. The
//! caller supplies f, its gradient, g, the sparse Jacobian of g and the sparse
//! lower triangle of the Hessian of the Lagrangian `sigma f + lambda^T g`.
//! Patterns are given once as `(row, col)` pairs; values are written each call
//! in the order of the pattern. Duplicate pattern entries are summed.

/// An evaluation failed (for example a domain error at the given point).
///
/// Returning it from a callback makes the solver treat the point as invalid:
/// at a trial point the step is cut back; at the starting point the solve ends
/// with [`Status::EvaluationError`](super::Status::EvaluationError). A NaN or an
/// infinity in a returned value is treated the same way.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvalError;

impl std::fmt::Display for EvalError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("evaluation failed")
    }
}

impl std::error::Error for EvalError {}

/// A smooth nonlinear program for the interior-point solver.
///
/// Dimensions and patterns must not change during a solve. All slices passed
/// to the callbacks have the documented lengths.
pub trait Problem {
    /// Number of variables `n`.
    fn num_variables(&self) -> usize;
    /// Number of constraints `m`.
    fn num_constraints(&self) -> usize;
    /// Writes the variable bounds (length `n`; use +-infinity for none).
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Writes the constraint bounds (length `m`; equal for an equality).
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]);
    /// Writes the starting point (length `n`).
    fn initial_point(&self, x: &mut [f64]);
    /// Sparsity pattern of the constraint Jacobian as `(row, col)` pairs,
    /// `row < m`, `col < n`.
    fn jacobian_pattern(&self) -> Vec<(usize, usize)>;
    /// Sparsity pattern of the lower triangle of the Hessian of the
    /// Lagrangian as `(row, col)` pairs with `row >= col` (an upper entry is
    /// read as its mirror image).
    fn hessian_pattern(&self) -> Vec<(usize, usize)>;
    /// Objective value at `x`.
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError>;
    /// Gradient of the objective at `x` (length `n`).
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError>;
    /// Constraint values at `x` (length `m`).
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError>;
    /// Jacobian values at `x`, in the order of [`Problem::jacobian_pattern`].
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError>;
    /// Values of the lower triangle of the Hessian of
    /// `sigma f(x) + lambda^T g(x)`, in the order of
    /// [`Problem::hessian_pattern`].
    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError>;
    /// Optional user scaling of the variables (length `n`, positive): the
    /// solver works with `d_x[j] * x[j]`. Typically `1 / nominal value`.
    fn variable_scaling(&self) -> Option<Vec<f64>> {
        None
    }
    /// Optional user scaling of the constraints (length `m`, positive): the
    /// solver works with `d_g[i] * g[i](x)`.
    fn constraint_scaling(&self) -> Option<Vec<f64>> {
        None
    }
    /// User scaling factor of the objective (positive), multiplied with the
    /// gradient-based factor.
    fn objective_scaling(&self) -> f64 {
        1.0
    }
    /// Optional stage of every variable (length `n`) for the KKT matrix's
    /// ordering: for a problem that is a chain of stages (the mesh intervals
    /// of a transcribed optimal-control problem), the index of the stage a
    /// variable belongs to, `None` for a global one (a free final time).
    /// The solver then eliminates stage by stage, last stage first, instead
    /// of by AMD over the whole matrix; a constraint takes the latest stage
    /// of its variables. Only the order of elimination changes, not the
    /// iterates' mathematics.
    fn variable_stages(&self) -> Option<Vec<Option<u32>>> {
        None
    }
    /// A variable that scales the whole problem, bounded below by 0 (the
    /// free final time of a transcribed optimal-control problem: every
    /// interval's length is proportional to it). The solver lets a step
    /// shrink it at most by [`super::Settings::horizon_step_fraction`] of
    /// itself, where the fraction-to-the-boundary rule alone lets it fall
    /// to 1 %.
    fn horizon_variable(&self) -> Option<usize> {
        None
    }
    /// Variables without a lower bound that must nevertheless stay
    /// positive, because the model means nothing at or below zero (the
    /// spatial formulation's `dt/ds`: time may not stand still or run
    /// backwards). A step keeps each at least `1 - tau` of its value, as
    /// the fraction-to-the-boundary rule would a variable bounded below by
    /// 0, but it adds no barrier term and no multiplier: the problem and
    /// its solutions are unchanged, only iterates that leave the model's
    /// domain are cut short.
    fn positive_variables(&self) -> Vec<usize> {
        Vec::new()
    }
}

type ScalarFn<'a> = Box<dyn FnMut(&[f64]) -> f64 + 'a>;
type VectorFn<'a> = Box<dyn FnMut(&[f64], &mut [f64]) + 'a>;
type HessianFn<'a> = Box<dyn FnMut(&[f64], f64, &[f64], &mut [f64]) + 'a>;

/// A [`Problem`] made of plain data and closures, for tests and quick use.
///
/// Build it with [`ClosureProblem::new`] and the `with_*` methods. Closures
/// signal evaluation errors by returning NaN or infinity.
pub struct ClosureProblem<'a> {
    n: usize,
    m: usize,
    x_lower: Vec<f64>,
    x_upper: Vec<f64>,
    g_lower: Vec<f64>,
    g_upper: Vec<f64>,
    x0: Vec<f64>,
    jac_pattern: Vec<(usize, usize)>,
    hess_pattern: Vec<(usize, usize)>,
    f: ScalarFn<'a>,
    grad: VectorFn<'a>,
    g: VectorFn<'a>,
    jac: VectorFn<'a>,
    hess: HessianFn<'a>,
    x_scaling: Option<Vec<f64>>,
    g_scaling: Option<Vec<f64>>,
    f_scaling: f64,
    stages: Option<Vec<Option<u32>>>,
    positive: Vec<usize>,
}

impl<'a> ClosureProblem<'a> {
    /// A problem with `n` variables and `m` constraints, unbounded, starting
    /// at zero, with a zero objective and zero constraints until set.
    pub fn new(n: usize, m: usize) -> Self {
        Self {
            n,
            m,
            x_lower: vec![f64::NEG_INFINITY; n],
            x_upper: vec![f64::INFINITY; n],
            g_lower: vec![0.0; m],
            g_upper: vec![0.0; m],
            x0: vec![0.0; n],
            jac_pattern: Vec::new(),
            hess_pattern: Vec::new(),
            f: Box::new(|_| 0.0),
            grad: Box::new(|_, g| g.iter_mut().for_each(|v| *v = 0.0)),
            g: Box::new(|_, g| g.iter_mut().for_each(|v| *v = 0.0)),
            jac: Box::new(|_, _| {}),
            hess: Box::new(|_, _, _, _| {}),
            x_scaling: None,
            g_scaling: None,
            f_scaling: 1.0,
            stages: None,
            positive: Vec::new(),
        }
    }

    /// Sets the variable bounds.
    pub fn with_bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.x_lower = lower;
        self.x_upper = upper;
        self
    }

    /// Sets the constraint bounds.
    pub fn with_constraint_bounds(mut self, lower: Vec<f64>, upper: Vec<f64>) -> Self {
        self.g_lower = lower;
        self.g_upper = upper;
        self
    }

    /// Sets the starting point.
    pub fn with_start(mut self, x0: Vec<f64>) -> Self {
        self.x0 = x0;
        self
    }

    /// Sets the objective and its gradient.
    pub fn with_objective(
        mut self,
        f: impl FnMut(&[f64]) -> f64 + 'a,
        grad: impl FnMut(&[f64], &mut [f64]) + 'a,
    ) -> Self {
        self.f = Box::new(f);
        self.grad = Box::new(grad);
        self
    }

    /// Sets the constraint function, the Jacobian pattern and the Jacobian values.
    pub fn with_constraints(
        mut self,
        g: impl FnMut(&[f64], &mut [f64]) + 'a,
        jac_pattern: Vec<(usize, usize)>,
        jac: impl FnMut(&[f64], &mut [f64]) + 'a,
    ) -> Self {
        self.g = Box::new(g);
        self.jac_pattern = jac_pattern;
        self.jac = Box::new(jac);
        self
    }

    /// Sets the Hessian-of-the-Lagrangian pattern (lower triangle) and values
    /// `(x, sigma, lambda, values)`.
    pub fn with_hessian(
        mut self,
        pattern: Vec<(usize, usize)>,
        hess: impl FnMut(&[f64], f64, &[f64], &mut [f64]) + 'a,
    ) -> Self {
        self.hess_pattern = pattern;
        self.hess = Box::new(hess);
        self
    }

    /// Sets user scaling factors of variables and constraints and of the objective.
    pub fn with_scaling(
        mut self,
        x_scaling: Option<Vec<f64>>,
        g_scaling: Option<Vec<f64>>,
        f_scaling: f64,
    ) -> Self {
        self.x_scaling = x_scaling;
        self.g_scaling = g_scaling;
        self.f_scaling = f_scaling;
        self
    }

    /// Sets the variables that must stay positive (see [`Problem::positive_variables`]).
    pub fn with_positive(mut self, positive: Vec<usize>) -> Self {
        self.positive = positive;
        self
    }

    /// Sets the stage of every variable (see [`Problem::variable_stages`]).
    pub fn with_stages(mut self, stages: Vec<Option<u32>>) -> Self {
        self.stages = Some(stages);
        self
    }
}

/// Copies `src` into `dst`; on a length mismatch fills `dst` with NaN, which
/// the solver rejects as bad input rather than silently using defaults.
fn copy_into(dst: &mut [f64], src: &[f64]) {
    if dst.len() == src.len() {
        dst.copy_from_slice(src);
    } else {
        dst.iter_mut().for_each(|d| *d = f64::NAN);
    }
}

impl Problem for ClosureProblem<'_> {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_constraints(&self) -> usize {
        self.m
    }
    fn variable_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        copy_into(lower, &self.x_lower);
        copy_into(upper, &self.x_upper);
    }
    fn constraint_bounds(&self, lower: &mut [f64], upper: &mut [f64]) {
        copy_into(lower, &self.g_lower);
        copy_into(upper, &self.g_upper);
    }
    fn initial_point(&self, x: &mut [f64]) {
        copy_into(x, &self.x0);
    }
    fn jacobian_pattern(&self) -> Vec<(usize, usize)> {
        self.jac_pattern.clone()
    }
    fn hessian_pattern(&self) -> Vec<(usize, usize)> {
        self.hess_pattern.clone()
    }
    fn objective(&mut self, x: &[f64]) -> Result<f64, EvalError> {
        Ok((self.f)(x))
    }
    fn gradient(&mut self, x: &[f64], grad: &mut [f64]) -> Result<(), EvalError> {
        (self.grad)(x, grad);
        Ok(())
    }
    fn constraints(&mut self, x: &[f64], g: &mut [f64]) -> Result<(), EvalError> {
        (self.g)(x, g);
        Ok(())
    }
    fn jacobian_values(&mut self, x: &[f64], values: &mut [f64]) -> Result<(), EvalError> {
        (self.jac)(x, values);
        Ok(())
    }
    fn hessian_values(
        &mut self,
        x: &[f64],
        sigma: f64,
        lambda: &[f64],
        values: &mut [f64],
    ) -> Result<(), EvalError> {
        (self.hess)(x, sigma, lambda, values);
        Ok(())
    }
    fn variable_scaling(&self) -> Option<Vec<f64>> {
        self.x_scaling.clone()
    }
    fn constraint_scaling(&self) -> Option<Vec<f64>> {
        self.g_scaling.clone()
    }
    fn objective_scaling(&self) -> f64 {
        self.f_scaling
    }
    fn variable_stages(&self) -> Option<Vec<Option<u32>>> {
        self.stages.clone()
    }
    fn positive_variables(&self) -> Vec<usize> {
        self.positive.clone()
    }
}
