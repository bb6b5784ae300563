//! How a solve ended: [`Status`], the [`Solution`] with the last iterate, the
//! time split [`Timings`], the [`WarmStart`] data, and the input error enum
//! [`NlpError`].

use std::time::Duration;

/// How a solve ended. Every outcome of the algorithm is a status, never a panic.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// The scaled optimality error is below `tol` (and the unscaled tolerances hold).
    Solved,
    /// The acceptable tolerances held for `acceptable_iter` consecutive iterations.
    Acceptable,
    /// `max_iter` iterations were done.
    MaxIterations,
    /// The wall-time limit was reached.
    MaxTime,
    /// The stop flag of the settings (`Settings::stop`) was set: the solve
    /// was interrupted from outside (for example by SIGINT).
    Interrupted,
    /// The iterates converged to a stationary point of the infeasibility:
    /// the problem is locally infeasible.
    Infeasible,
    /// The objective decreased below -1e20 at a feasible point.
    Unbounded,
    /// The iterates grew beyond `diverging_iterates_tol`.
    Diverging,
    /// The feasibility restoration phase failed to find a better point.
    RestorationFailed,
    /// The search direction became too small to make progress (IPOPT's
    /// "search direction becomes too small"); the point is usually close to optimal.
    StepTooSmall,
    /// The iterates crawled: the line search cut the step
    /// [`CUT_STEP_TRIALS`] times or more in at least half of the last
    /// `Settings::stall_window` iterations (for example after a restoration
    /// phase that ended where the filter and negative curvature leave only
    /// tiny steps), or the primal steps of those iterations added up to
    /// less than half of one full step (the fraction to the boundary held
    /// every step short). A different start (a larger barrier parameter)
    /// usually helps.
    Stalled,
    /// The linear algebra failed (for example no inertia correction helped).
    NumericalError,
    /// The problem functions could not be evaluated (NaN, infinity or
    /// [`EvalError`](super::EvalError)) where the solver could not recover.
    EvaluationError,
}

impl Status {
    /// Whether the status means an optimal (or acceptable) point was found.
    pub fn is_success(self) -> bool {
        matches!(self, Status::Solved | Status::Acceptable)
    }
}

/// Time spent in the parts of a solve.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Timings {
    /// Total wall time.
    pub total: Duration,
    /// Evaluations of the problem functions and derivatives.
    pub function_evaluations: Duration,
    /// Assembly of the KKT matrix.
    pub kkt_assembly: Duration,
    /// The symbolic analysis of the KKT matrix: ordering, pattern and the
    /// structure of the factor, once per solve (zero for a solve that reuses
    /// an earlier one's, `nlp::solve_reusing`; the restoration phase's own
    /// system included).
    pub analysis: Duration,
    /// Numeric factorisations.
    pub factorization: Duration,
    /// Triangular solves and iterative refinement.
    pub solves: Duration,
    /// Everything else.
    pub other: Duration,
    /// Numeric factorisations of the KKT matrix (inertia-correction trials
    /// included; 0 where the solver does not report them).
    pub factorizations: usize,
    /// Solves with the KKT factor.
    pub kkt_solves: usize,
    /// Preconditioned products of the iterative refinement of those solves.
    pub refinement_products: usize,
    /// Solves whose refinement ended above `Settings::residual_ratio_max`.
    pub inaccurate_solves: usize,
}

/// The result of a solve, carrying the last iterate whatever the status.
#[derive(Debug, Clone)]
pub struct Solution {
    /// How the solve ended.
    pub status: Status,
    /// Last primal iterate (unscaled).
    pub x: Vec<f64>,
    /// Constraint multipliers: `grad f + J^T lambda - z_lower + z_upper = 0`.
    pub lambda: Vec<f64>,
    /// Multipliers of the lower variable bounds (0 where there is none).
    pub z_lower: Vec<f64>,
    /// Multipliers of the upper variable bounds (0 where there is none).
    pub z_upper: Vec<f64>,
    /// Constraint values g(x).
    pub g: Vec<f64>,
    /// Objective value f(x) (unscaled).
    pub objective: f64,
    /// Largest unscaled violation of the constraint and variable bounds.
    pub constraint_violation: f64,
    /// Unscaled dual infeasibility (infinity norm of the Lagrangian gradient).
    pub dual_infeasibility: f64,
    /// Unscaled complementarity (infinity norm).
    pub complementarity: f64,
    /// Scaled optimality error used by the termination test.
    pub optimality_error: f64,
    /// Number of iterations (restoration iterations included).
    pub iterations: usize,
    /// Final barrier parameter.
    pub mu: f64,
    /// Number of objective evaluations.
    pub objective_evaluations: usize,
    /// Number of constraint evaluations.
    pub constraint_evaluations: usize,
    /// Time split.
    pub timings: Timings,
    /// What the iterations had to do: the log's answer to "why so many".
    pub profile: IterationProfile,
}

/// What a solve's iterations had to do besides full Newton steps (zero for
/// a solver that does not report them, such as IPOPT through its bridge).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct IterationProfile {
    /// Iterations whose line search cut the step four times or more
    /// ([`CUT_STEP_TRIALS`] trial points or more): far from where the
    /// constraints hold, or a poorly scaled problem.
    pub cut_steps: usize,
    /// Iterations whose KKT matrix needed a Hessian regularisation
    /// (`delta_w > 0`): negative curvature, the problem is not convex there.
    pub regularised: usize,
    /// Feasibility restoration phases entered.
    pub restorations: usize,
}

/// The number of line-search trial points from which an iteration counts
/// in [`IterationProfile::cut_steps`] (the step halved four times or more).
pub const CUT_STEP_TRIALS: usize = 5;

impl Solution {
    /// The data to warm-start another solve from this one's last iterate.
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            x: self.x.clone(),
            lambda: self.lambda.clone(),
            z_lower: self.z_lower.clone(),
            z_upper: self.z_upper.clone(),
        }
    }
}

/// A starting point with multipliers (unscaled, as in [`Solution`]).
#[derive(Debug, Clone, PartialEq)]
pub struct WarmStart {
    /// Primal point (length n).
    pub x: Vec<f64>,
    /// Constraint multipliers (length m).
    pub lambda: Vec<f64>,
    /// Lower bound multipliers (length n).
    pub z_lower: Vec<f64>,
    /// Upper bound multipliers (length n).
    pub z_upper: Vec<f64>,
}

/// Bad input: the problem or settings cannot be solved as given.
#[derive(Debug, Clone, PartialEq)]
pub enum NlpError {
    /// The problem has no variables.
    NoVariables,
    /// A vector has the wrong length.
    DimensionMismatch {
        /// Which vector.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A sparsity pattern entry is outside the matrix.
    PatternOutOfRange {
        /// "jacobian" or "hessian".
        which: &'static str,
        /// Position in the pattern.
        index: usize,
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// A lower bound is above its upper bound, or a bound is NaN.
    InvalidBounds {
        /// "variable" or "constraint".
        which: &'static str,
        /// Index of the variable or constraint.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A starting value is not finite.
    InvalidStart {
        /// Which vector.
        what: &'static str,
        /// Index of the bad entry.
        index: usize,
    },
    /// A scale factor is not positive and finite.
    InvalidScaling {
        /// "variable", "constraint" or "objective".
        which: &'static str,
        /// Index of the factor.
        index: usize,
    },
    /// A setting is out of its range.
    InvalidSetting(&'static str),
}

impl std::fmt::Display for NlpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NlpError::NoVariables => write!(f, "the problem has no variables"),
            NlpError::DimensionMismatch {
                what,
                expected,
                found,
            } => {
                write!(f, "{what} has length {found}, expected {expected}")
            }
            NlpError::PatternOutOfRange {
                which,
                index,
                row,
                col,
            } => {
                write!(
                    f,
                    "{which} pattern entry {index} ({row}, {col}) is out of range"
                )
            }
            NlpError::InvalidBounds {
                which,
                index,
                lower,
                upper,
            } => {
                write!(f, "{which} {index} has invalid bounds [{lower}, {upper}]")
            }
            NlpError::InvalidStart { what, index } => {
                write!(f, "{what}[{index}] of the starting point is not finite")
            }
            NlpError::InvalidScaling { which, index } => {
                write!(f, "{which} scale factor {index} is not positive and finite")
            }
            NlpError::InvalidSetting(name) => write!(f, "invalid setting {name}"),
        }
    }
}

impl std::error::Error for NlpError {}
