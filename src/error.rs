//! The errors of the facade: bad input (files that do not check or read,
//! a problem that is not there, parameter values, a spec that cannot be
//! built) and a solve that could not start. A solve that runs and does not
//! converge is not an error: its status says so, and its last iterate is
//! the result.

use std::path::PathBuf;

use vdm_runtime::collocation::OcpError;
use vdm_runtime::solution::SolutionError;

/// Why a problem could not be loaded or solved.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The `.vdm` files have errors: the rendered diagnostics (file, line,
    /// column, what is wrong).
    #[error("{rendered}")]
    Check {
        /// The diagnostics, rendered as `vdm check` prints them.
        rendered: String,
    },
    /// No problem of that name in the files.
    #[error("no problem `{name}` in {} (problems: {})", file.display(), known.join(", "))]
    UnknownProblem {
        /// The name asked for.
        name: String,
        /// The file searched.
        file: PathBuf,
        /// The problems it has.
        known: Vec<String>,
    },
    /// The parameter values could not be formed (a parameter file's key or
    /// value, a `set` that does not evaluate).
    #[error("{0}")]
    Params(String),
    /// The problem's numeric form could not be built (a bound or condition
    /// that does not evaluate, a track, a grid).
    #[error("problem `{problem}`: {message}")]
    Spec {
        /// The problem.
        problem: String,
        /// What is wrong.
        message: String,
    },
    /// The model could not be lowered or interpreted.
    #[error("{0}")]
    Model(String),
    /// A guess file could not be read.
    #[error("the guess file {} of problem `{problem}`: {source}", path.display())]
    Guess {
        /// The problem whose guess it is.
        problem: String,
        /// The file.
        path: PathBuf,
        /// Why it could not be read.
        #[source]
        source: SolutionError,
    },
    /// A guess (a `--guess` solution, a problem's guess file) of another
    /// model, or of which nothing can be used.
    #[error("problem `{problem}`: the guess cannot be used: {message}")]
    BadGuess {
        /// The problem.
        problem: String,
        /// Why.
        message: String,
    },
    /// The transcription refused the problem (before any iteration).
    #[error("problem `{problem}`: {source}")]
    Solve {
        /// The problem.
        problem: String,
        /// Why.
        #[source]
        source: OcpError,
    },
    /// A study file (`vdm sweep`) is not valid: every error, each with the
    /// file, line and column.
    #[error("{rendered}")]
    Study {
        /// The errors, one per line.
        rendered: String,
    },
    /// A step would need more memory than allowed (`Options::max_memory`).
    #[error(
        "{at}: problem `{problem}` on {intervals} intervals needs about {} MB, more than the {} MB allowed \
         (the memory available, or --max-memory): use a coarser grid",
        estimate >> 20, limit >> 20
    )]
    TooLarge {
        /// Where the problem is declared (`file:line:column`).
        at: String,
        /// The problem.
        problem: String,
        /// Its grid.
        intervals: usize,
        /// The estimated peak memory, bytes.
        estimate: u64,
        /// The limit, bytes.
        limit: u64,
    },
    /// IPOPT was asked for in a build without it.
    #[error(
        "vdm was built without the `ipopt` feature; rebuild with `cargo build --release --features ipopt`"
    )]
    NoIpopt,
}
