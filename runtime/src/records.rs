//! What a result records besides its trajectories, as typed values:
//! how the solve ended ([`SolveStatus`]), one record per step of the chain
//! that produced it ([`ChainStep`], where it started: [`Start`]), and the
//! sensitivities of the optimum ([`Sensitivity`]). Re-exported by
//! [`crate::solution`], which writes and reads them (keys `status`,
//! `chain`, `sensitivities`). This module knows nothing of the solver but
//! its status enum.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::collocation::Scheme;

/// How a solve (or a chain of solves) ended, as a result says it: the key
/// `status`, in snake case. `solved` means a KKT point to the stated
/// tolerances; a point that met only the looser acceptable ones (IPOPT's
/// `acceptable_*`: a constraint violation up to 1e-2, any dual
/// infeasibility) is `acceptable`, a success that says so.
/// `Statistics::solver_status` keeps the solver's own word.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolveStatus {
    /// A KKT point to the tolerances, checked on the unscaled problem.
    Solved,
    /// The acceptable tolerances held for several iterations in a row, the
    /// stated ones did not (a success, but a looser one).
    Acceptable,
    /// The iteration limit.
    MaxIterations,
    /// The wall-time limit.
    MaxTime,
    /// Stopped from outside (SIGINT, SIGTERM, `Settings::stop`).
    Interrupted,
    /// Locally infeasible: a stationary point of the infeasibility.
    Infeasible,
    /// The objective went below -1e20 at a feasible point.
    Unbounded,
    /// The iterates grew without bound.
    Diverging,
    /// The feasibility restoration found no better point.
    RestorationFailed,
    /// The step became too small to make progress (usually near a solution).
    StepTooSmall,
    /// The iterates crawled: the line search cut nearly every step for a
    /// window of iterations (a different start usually helps).
    Stalled,
    /// The linear algebra failed.
    NumericalError,
    /// The model could not be evaluated where the solver could not recover.
    EvaluationError,
    /// Not solved: a starting point or an extraction before any solve.
    NotSolved,
}

impl SolveStatus {
    /// Every status, in declaration order.
    pub const ALL: [SolveStatus; 14] = [
        SolveStatus::Solved,
        SolveStatus::Acceptable,
        SolveStatus::MaxIterations,
        SolveStatus::MaxTime,
        SolveStatus::Interrupted,
        SolveStatus::Infeasible,
        SolveStatus::Unbounded,
        SolveStatus::Diverging,
        SolveStatus::RestorationFailed,
        SolveStatus::StepTooSmall,
        SolveStatus::Stalled,
        SolveStatus::NumericalError,
        SolveStatus::EvaluationError,
        SolveStatus::NotSolved,
    ];

    /// The snake-case name that files use.
    pub fn name(self) -> &'static str {
        match self {
            SolveStatus::Solved => "solved",
            SolveStatus::Acceptable => "acceptable",
            SolveStatus::MaxIterations => "max_iterations",
            SolveStatus::MaxTime => "max_time",
            SolveStatus::Interrupted => "interrupted",
            SolveStatus::Infeasible => "infeasible",
            SolveStatus::Unbounded => "unbounded",
            SolveStatus::Diverging => "diverging",
            SolveStatus::RestorationFailed => "restoration_failed",
            SolveStatus::StepTooSmall => "step_too_small",
            SolveStatus::Stalled => "stalled",
            SolveStatus::NumericalError => "numerical_error",
            SolveStatus::EvaluationError => "evaluation_error",
            SolveStatus::NotSolved => "not_solved",
        }
    }

    /// The status of a name, if it is one.
    pub fn from_name(name: &str) -> Option<SolveStatus> {
        SolveStatus::ALL.into_iter().find(|s| s.name() == name)
    }

    /// Whether the solve succeeded: `solved` or `acceptable`.
    pub fn is_success(self) -> bool {
        matches!(self, SolveStatus::Solved | SolveStatus::Acceptable)
    }

    /// The result status of an NLP solver's status.
    pub fn from_nlp(s: crate::nlp::Status) -> SolveStatus {
        use crate::nlp::Status as N;
        match s {
            N::Solved => SolveStatus::Solved,
            N::Acceptable => SolveStatus::Acceptable,
            N::MaxIterations => SolveStatus::MaxIterations,
            N::MaxTime => SolveStatus::MaxTime,
            N::Interrupted => SolveStatus::Interrupted,
            N::Infeasible => SolveStatus::Infeasible,
            N::Unbounded => SolveStatus::Unbounded,
            N::Diverging => SolveStatus::Diverging,
            N::RestorationFailed => SolveStatus::RestorationFailed,
            N::StepTooSmall => SolveStatus::StepTooSmall,
            N::Stalled => SolveStatus::Stalled,
            N::NumericalError => SolveStatus::NumericalError,
            N::EvaluationError => SolveStatus::EvaluationError,
        }
    }
}

impl fmt::Display for SolveStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The sensitivity of the optimum to one parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    /// The parameter's key (`group.name`, as in a parameter file).
    pub key: String,
    /// Its unit, as declared.
    pub unit: String,
    /// Its value in the solve.
    pub value: f64,
    /// dJ*/dp: the objective's change per unit of the parameter.
    pub d_objective: f64,
    /// The unit of `d_objective` (e.g. `s/kg` for a minimum-time problem).
    pub d_unit: String,
    /// The objective's change for a 1 % change of the parameter
    /// (`0.01 * value * d_objective`): comparable across units.
    pub per_percent: f64,
    /// The problem sets the parameter (`set`), so it is not free: zero.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub set_by_problem: bool,
    /// The problem optimises the parameter (`optimize`): its value is
    /// the optimum's, and the objective no longer depends on it (zero).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub optimized: bool,
    /// dT*/dp: the optimal final time's change per unit of the parameter
    /// (s per the parameter's unit), from the first-order change of the
    /// solution; `None` for a fixed final time or a result without it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d_final_time: Option<f64>,
    /// The final time's change for a 1 % change of the parameter (s).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_time_per_percent: Option<f64>,
    /// Bounds whose status a +-1 % step of the parameter would change to
    /// first order (an inactive bound reached, or an active bound's
    /// multiplier through zero): where nonzero, the derivatives hold for
    /// smaller steps only, and a 1 % re-solve can differ from
    /// `per_percent` beyond first order.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub active_set_changes: usize,
}

/// Whether a count is zero (to leave it out of a file).
fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// Where a solve of a chain started.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Start {
    /// The problem's own guess (`guess centerline`, the model's `start`s).
    DefaultGuess,
    /// A previous solution (another model's, a file's).
    Solution,
    /// The previous step's solution and its multipliers (the same model).
    SolutionAndMultipliers,
}

/// One solve of a chain: what was solved, from where, and how it ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChainStep {
    /// The problem solved.
    pub problem: String,
    /// The model evaluated (the runtime's name: `<model>_spatial` in s).
    pub model: String,
    /// Whether the model was compiled code (else the interpreter).
    pub compiled: bool,
    /// Intervals of the grid.
    pub intervals: usize,
    /// Collocation scheme.
    pub scheme: Scheme,
    /// Where the solve started.
    pub start: Start,
    /// Initial barrier parameter of the attempt that counts.
    pub mu_init: f64,
    /// How it ended.
    pub status: SolveStatus,
    /// Iterations of the attempt that counts.
    pub iterations: usize,
    /// Wall time of the step, every attempt included (s).
    pub seconds: f64,
    /// Final time reached (s).
    pub final_time: f64,
    /// Objective reached.
    pub objective: f64,
    /// A first attempt that failed and was repeated from another barrier
    /// parameter: its `mu_init`, status and iterations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed_attempt: Option<(f64, SolveStatus, usize)>,
    /// What the step found doubtful before solving (a DAE that does not
    /// determine its unknowns at the start values).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}
