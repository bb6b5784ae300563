//! Direct collocation of optimal-control problems on implicit-DAE models.
//!
//! An [`OcpSpec`] (grid, [`Scheme`], final time, bounds, boundary conditions,
//! held controls, objective, optional track) and a [`Model`](crate::model::Model)
//! are transcribed by [`Transcription::new`] into a sparse NLP that implements
//! [`Problem`](crate::nlp::Problem). At every collocation point the NLP has the
//! model's `xdot`, `z` and `u` as unknowns and evaluates the model at
//! `v = [xdot; x_point; z; u]`, where `x_point` is a fixed linear combination
//! of state unknowns; the scheme's relations are linear in the states and
//! bilinear in `h * xdot` (`h = T/N`). The NLP's Jacobian and Hessian are the
//! model's exact local blocks composed with these constant maps, scattered
//! through index maps built once: nothing is differentiated numerically.
//!
//! Simulation is the same machinery: hold every control, fix `T`, no objective
//! ([`OcpSpec::simulation`]). [`solve`] runs everything and returns an
//! [`OcpSolution`](crate::solution::OcpSolution).
//!
//! This module builds on `model` and `nlp` and may not change them; it knows
//! nothing of the `.vdm` language or of the compiler.

mod bounds;
mod consistent;
mod coverage;
mod dae_rank;
mod dependent;
mod error;
mod evaluate;
mod extract;
mod grid;
mod guess;
mod layout;
mod profile;
mod scatter;
mod sensitivity;
mod site;
mod size;
mod spec;
mod terms;
mod time_rate;
mod transcribe;
mod violation;
mod warm;

pub use coverage::{guess_coverage, GuessCoverage};
pub use dae_rank::{dae_rank, RankDeficiency, RANK_TOLERANCE};
pub use dependent::DependentRows;
pub use error::OcpError;
pub use extract::{solve, solve_from, solve_from_reusing, solve_with_sensitivities, status_name};
pub use sensitivity::{KktSensitivity, NlpBounds};
pub use site::{EvaluationSite, SiteKind};
pub use size::{memory_estimate, nlp_size, BASE_BYTES, BYTES_PER_KKT_ROW};
pub use spec::{
    Bounds, Condition, ControlFn, ControlInterpolation, FinalTime, HeldControl, ObjectiveTerm,
    OcpSpec, Scheme, SpatialSpec, SpeedProfile, TrackSpec,
};
pub use transcribe::Transcription;
pub use violation::Violation;
pub use warm::WarmPoint;
