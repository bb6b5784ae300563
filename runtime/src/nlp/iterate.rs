//! The interior-point solver's state as typed values: the primal-dual
//! [`Iterate`] (used for the current point, the trial point and the saved
//! points of the watchdog and of the acceptable-point fallback), the Newton
//! [`Step`], the variable [`Bounds`], and the small groups of scalars the
//! iteration keeps ([`BarrierState`], [`Counters`]) and its buffers
//! ([`Workspace`]).
//!
//! Names follow Waechter & Biegler (2006) and IPOPT, with `y = (x, s)` the
//! variables of the internal form (the problem's variables and the slacks of
//! its inequality rows; see `formulation.rs`) and `c(y) = 0` its equality
//! constraints.

/// A primal-dual point of the barrier problem and the problem functions
/// evaluated at its primal part.
///
/// The current iterate is always evaluated (all of `f`, `grad_f`, `c` and
/// `jac_c` belong to `y`). In the trial point, `f` and `c` are evaluated first
/// and the derivatives only once the point passes the line-search tests; its
/// multipliers are set when the trial point is accepted.
#[derive(Debug, Default)]
pub(crate) struct Iterate {
    /// Primal variables `y = (x, s)` (IPOPT's `x` and `s` together).
    pub y: Vec<f64>,
    /// Multipliers `lambda` of the constraints `c(y) = 0` (IPOPT's `y_c`
    /// and `y_d`).
    pub lambda: Vec<f64>,
    /// Multipliers `z_L` of the lower bounds (0 where a variable has none).
    pub z_lower: Vec<f64>,
    /// Multipliers `z_U` of the upper bounds (0 where a variable has none).
    pub z_upper: Vec<f64>,
    /// Objective value `f(y)`.
    pub f: f64,
    /// Objective gradient `grad f(y)`.
    pub grad_f: Vec<f64>,
    /// Constraint values `c(y)`.
    pub c: Vec<f64>,
    /// Values of the constraint Jacobian `J(y)` in the pattern of
    /// `Ipm::jac_rows` and `Ipm::jac_cols`.
    pub jac_c: Vec<f64>,
}

impl Iterate {
    /// All zeros, for `n` variables, `m` constraints and `nnz_jac` Jacobian
    /// entries.
    pub fn zeros(n: usize, m: usize, nnz_jac: usize) -> Self {
        Self {
            y: vec![0.0; n],
            lambda: vec![0.0; m],
            z_lower: vec![0.0; n],
            z_upper: vec![0.0; n],
            f: 0.0,
            grad_f: vec![0.0; n],
            c: vec![0.0; m],
            jac_c: vec![0.0; nnz_jac],
        }
    }
}

impl Clone for Iterate {
    fn clone(&self) -> Self {
        Self {
            y: self.y.clone(),
            lambda: self.lambda.clone(),
            z_lower: self.z_lower.clone(),
            z_upper: self.z_upper.clone(),
            f: self.f,
            grad_f: self.grad_f.clone(),
            c: self.c.clone(),
            jac_c: self.jac_c.clone(),
        }
    }

    /// Copies into the existing buffers (no allocation when the sizes match).
    fn clone_from(&mut self, source: &Self) {
        self.y.clone_from(&source.y);
        self.lambda.clone_from(&source.lambda);
        self.z_lower.clone_from(&source.z_lower);
        self.z_upper.clone_from(&source.z_upper);
        self.f = source.f;
        self.grad_f.clone_from(&source.grad_f);
        self.c.clone_from(&source.c);
        self.jac_c.clone_from(&source.jac_c);
    }
}

/// The Newton direction of the primal-dual system (IPOPT's `delta`).
#[derive(Debug, Default)]
pub(crate) struct Step {
    /// Direction of the primal variables `y`.
    pub dy: Vec<f64>,
    /// Direction of the constraint multipliers `lambda`.
    pub dlambda: Vec<f64>,
    /// Direction of the lower-bound multipliers `z_L` (0 where no bound).
    pub dz_lower: Vec<f64>,
    /// Direction of the upper-bound multipliers `z_U` (0 where no bound).
    pub dz_upper: Vec<f64>,
}

impl Step {
    /// All zeros, for `n` variables and `m` constraints.
    pub fn zeros(n: usize, m: usize) -> Self {
        Self {
            dy: vec![0.0; n],
            dlambda: vec![0.0; m],
            dz_lower: vec![0.0; n],
            dz_upper: vec![0.0; n],
        }
    }
}

impl Clone for Step {
    fn clone(&self) -> Self {
        Self {
            dy: self.dy.clone(),
            dlambda: self.dlambda.clone(),
            dz_lower: self.dz_lower.clone(),
            dz_upper: self.dz_upper.clone(),
        }
    }

    /// Copies into the existing buffers (no allocation when the sizes match).
    fn clone_from(&mut self, source: &Self) {
        self.dy.clone_from(&source.dy);
        self.dlambda.clone_from(&source.dlambda);
        self.dz_lower.clone_from(&source.dz_lower);
        self.dz_upper.clone_from(&source.dz_upper);
    }
}

/// A copy of the current iterate and the iteration it was taken at.
#[derive(Debug, Clone)]
pub(crate) struct SavedIterate {
    /// The iteration count (`Counters::iter`) when the copy was taken.
    pub iter: usize,
    /// The iterate.
    pub iterate: Iterate,
}

/// The bounds `y_L <= y <= y_U` of the variables.
#[derive(Debug, Clone)]
pub(crate) struct Bounds {
    /// Lower bounds `y_L` (may be -infinity). Moved by IPOPT's `slack_move`
    /// when a variable reaches its bound in floating point.
    pub lower: Vec<f64>,
    /// Upper bounds `y_U` (may be +infinity), moved as `lower`.
    pub upper: Vec<f64>,
    /// Whether each variable has a finite lower bound.
    pub has_lower: Vec<bool>,
    /// Whether each variable has a finite upper bound.
    pub has_upper: Vec<bool>,
    /// Number of finite bounds, lower and upper together.
    pub count: usize,
}

impl Bounds {
    /// The bounds `lower` and `upper`; infinite values are absent bounds.
    pub fn new(lower: &[f64], upper: &[f64]) -> Self {
        let has_lower: Vec<bool> = lower.iter().map(|v| v.is_finite()).collect();
        let has_upper: Vec<bool> = upper.iter().map(|v| v.is_finite()).collect();
        let count =
            has_lower.iter().filter(|b| **b).count() + has_upper.iter().filter(|b| **b).count();
        Self {
            lower: lower.to_vec(),
            upper: upper.to_vec(),
            has_lower,
            has_upper,
            count,
        }
    }
}

/// The barrier parameter and the state of its update rule (see
/// `barrier.rs`).
#[derive(Debug, Clone)]
pub(crate) struct BarrierState {
    /// Barrier parameter `mu`.
    pub mu: f64,
    /// Fraction-to-the-boundary parameter `tau = max(tau_min, 1 - mu)`.
    pub tau: f64,
    /// Whether the adaptive (free) mu mode is on; false in the monotone
    /// (Fiacco-McCormick) mode.
    pub free_mode: bool,
    /// The last optimality errors the free mode's progress is measured
    /// against (at most `NUM_REFS` of them).
    pub refs: Vec<f64>,
    /// Decrease mu at the next update regardless of the barrier problem's
    /// error (set after a tiny step).
    pub force_mu_decrease: bool,
}

/// Iteration counts.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Counters {
    /// Iterations of this solver (the restoration phases not included).
    pub iter: usize,
    /// Iterations spent in restoration phases (for an inner restoration
    /// solver: the outer count it started from).
    pub resto_iters: usize,
    /// Consecutive iterates that met the acceptable tolerances.
    pub acceptable: usize,
    /// What the iterations had to do (see `IterationProfile`).
    pub profile: super::status::IterationProfile,
    /// Whether each of the last `Settings::stall_window` iterations cut its
    /// step: bit k for the iteration k back.
    pub stall_bits: u128,
}

/// Buffers the iteration reuses, allocated once.
#[derive(Debug, Default)]
pub(crate) struct Workspace {
    /// The primal step lengths of the last `Settings::stall_window`
    /// iterations, oldest first.
    pub stall_steps: std::collections::VecDeque<f64>,
    /// Hessian of the Lagrangian at the current iterate (values in the
    /// problem's Hessian pattern).
    pub hess: Vec<f64>,
    /// Diagonal `Sigma = Z_L / (y - y_L) + Z_U / (y_U - y)` of the KKT matrix.
    pub sigma: Vec<f64>,
    /// Right-hand side of the KKT system, `n + m` entries.
    pub rhs: Vec<f64>,
    /// Solution of the KKT system, `n + m` entries.
    pub sol: Vec<f64>,
    /// Dual residual `grad f + J^T lambda - z_L + z_U` left by the last
    /// `Ipm::errors`.
    pub dual_residual: Vec<f64>,
    /// `dual_residual` is that of the objective in use (set by `errors`,
    /// cleared when the objective changes with mu). Only the barrier update
    /// reads it, right after the iteration's first `errors`, before the
    /// point moves.
    pub dual_residual_current: bool,
    /// The direction a second-order correction replaces, kept to restore
    /// it when the correction fails.
    pub soc_saved_step: Step,
    /// Constraint right-hand side of the second-order correction.
    pub c_soc: Vec<f64>,
}
