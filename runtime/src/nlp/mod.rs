//! Interior-point NLP solver in the spirit of IPOPT (Waechter & Biegler 2006).
//!
//! Solves `min f(x)` subject to `g_L <= g(x) <= g_U`, `x_L <= x <= x_U` for a
//! [`Problem`] with sparse first and second derivatives: a primal-dual barrier
//! method with a filter line search, second-order corrections, inertia
//! correction on faer's sparse LDL^T, a feasibility restoration phase and
//! gradient-based scaling. See `docs/solver.md` for the algorithm, the
//! settings and the verification.
//!
//! ```
//! use vdm_runtime::nlp::{solve, ClosureProblem, Settings};
//! // min (x - 1)^2 subject to x >= 2
//! let mut p = ClosureProblem::new(1, 0)
//!     .with_bounds(vec![2.0], vec![f64::INFINITY])
//!     .with_objective(|x| (x[0] - 1.0).powi(2), |x, g| g[0] = 2.0 * (x[0] - 1.0))
//!     .with_hessian(vec![(0, 0)], |_, sigma, _, h| h[0] = 2.0 * sigma);
//! let sol = solve(&mut p, &Settings::default()).unwrap();
//! assert!((sol.x[0] - 2.0).abs() < 1e-6);
//! ```

// Numerical kernels index several arrays with one loop variable, and the
// negated comparisons (`!(a <= b)`) deliberately treat NaN as failure.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

mod barrier;
mod formulation;
mod init;
mod ipm;
#[cfg(feature = "ipopt")]
pub mod ipopt;
mod iterate;
mod kkt;
mod kkt_pattern;
mod krylov;
mod ldlt;
mod linesearch;
mod log;
mod matching;
mod problem;
mod restoration;
mod reuse;
mod scaling;
mod sensitivity;
mod settings;
mod solver;
mod stage_order;
mod status;

pub use kkt::KktMatrix;
pub use matching::unmatched_equalities;
pub use problem::{ClosureProblem, EvalError, Problem};
pub use reuse::KktReuse;
pub use sensitivity::{KktAt, KktAtError, KktEntries, KktVector};
pub use settings::{
    AlphaForY, MuStrategy, PrintLevel, ScalingMethod, Settings, COLLOCATION_MAX_REFINEMENT_STEPS,
    COLLOCATION_PERTURB_SKIP_ZERO_ABOVE, COLLOCATION_PIVOT_DELTA, COLLOCATION_PIVOT_TOL,
    COLLOCATION_STATIC_DELTA_C,
};
pub use solver::{solve, solve_reusing, solve_with, solve_with_kkt};
pub use status::{
    IterationProfile, NlpError, Solution, Status, Timings, WarmStart, CUT_STEP_TRIALS,
};
