//! Errors of the transcription: a problem that does not fit its model, or bad
//! input to the solver. How a solve ends is never an error: it is the status
//! in the solution.

use std::fmt;

use crate::model::EvalError;
use crate::nlp::NlpError;
use crate::track::TrackError;

/// Why a problem could not be transcribed or solved.
#[derive(Clone, Debug, PartialEq)]
pub enum OcpError {
    /// A name in the problem is not a variable of the model (or `s`, `w` with a track).
    UnknownVariable {
        /// Where the name was used (e.g. `initial`).
        context: &'static str,
        /// The name.
        name: String,
    },
    /// A name used as a control, state or objective row is something else.
    WrongKind {
        /// Where the name was used.
        context: &'static str,
        /// The name.
        name: String,
        /// What it had to be.
        expected: &'static str,
    },
    /// A parameter override names no parameter of the model.
    UnknownParameter(String),
    /// A model variable is called `s` or `w`, the names of the track variables.
    NameClash(String),
    /// The problem's numbers are unusable (the message says which).
    Invalid(String),
    /// The model's metadata and patterns disagree (the message says how).
    BadModel(String),
    /// The track is invalid (boxed: a track error carries its places).
    Track(Box<TrackError>),
    /// The model refused an evaluation while the solution was being assembled.
    Eval(EvalError),
    /// The solver rejected the transcribed problem.
    Nlp(NlpError),
}

impl fmt::Display for OcpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OcpError::UnknownVariable { context, name } => {
                write!(f, "{context}: `{name}` is not a variable of the model")
            }
            OcpError::WrongKind {
                context,
                name,
                expected,
            } => {
                write!(f, "{context}: `{name}` is not {expected}")
            }
            OcpError::UnknownParameter(n) => write!(f, "`{n}` is not a parameter of the model"),
            OcpError::NameClash(n) => {
                write!(
                    f,
                    "the model has a variable `{n}`, which names a track variable"
                )
            }
            OcpError::Invalid(m) => write!(f, "invalid problem: {m}"),
            OcpError::BadModel(m) => write!(f, "inconsistent model: {m}"),
            OcpError::Track(e) => write!(f, "track: {e}"),
            OcpError::Eval(e) => write!(f, "model evaluation: {e}"),
            OcpError::Nlp(e) => write!(f, "solver input: {e}"),
        }
    }
}

impl std::error::Error for OcpError {}

impl From<TrackError> for OcpError {
    fn from(e: TrackError) -> Self {
        OcpError::Track(Box::new(e))
    }
}

impl From<EvalError> for OcpError {
    fn from(e: EvalError) -> Self {
        OcpError::Eval(e)
    }
}

impl From<NlpError> for OcpError {
    fn from(e: NlpError) -> Self {
        OcpError::Nlp(e)
    }
}
