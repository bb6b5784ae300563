//! The `.vdm` equation language: parser, checker, units and diagnostics.
//!
//! Stages, each handing the next a typed value:
//! text --[`parse`]--> [`ast::Module`] --[`load`] (imports)--> modules
//! --[`check()`]--> [`checked::Program`]. Every stage reports
//! [`Diagnostic`]s with spans; [`diagnostic::render`] prints them.
#![warn(missing_docs)]

pub mod ast;
pub mod check;
pub mod checked;
pub mod diagnostic;
pub mod dump;
pub mod load;
pub mod parse;
pub mod pretty;
pub mod source;
pub mod units;

use std::path::PathBuf;

pub use diagnostic::{render, Diagnostic, Severity};
pub use source::{SourceMap, Span};

/// The result of checking files: the program (when there is no error), every
/// diagnostic, and the sources to render them with.
pub struct Checked {
    /// The program, if no error was found.
    pub program: Option<checked::Program>,
    /// Errors and warnings: loading and syntax first, then the checker's.
    pub diagnostics: Vec<Diagnostic>,
    /// The sources.
    pub sources: SourceMap,
}

impl Checked {
    /// True if any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity() == Severity::Error)
    }

    /// Every diagnostic rendered for a terminal.
    pub fn render(&self) -> String {
        diagnostic::render_all(&self.diagnostics, &self.sources)
    }
}

/// Loads and checks files (and their imports) with a loader.
pub fn check_with(roots: &[PathBuf], loader: &dyn load::Loader) -> Checked {
    let loaded = load::load(roots, loader);
    let mut diagnostics = loaded.diagnostics;
    if diagnostics.iter().any(|d| d.severity() == Severity::Error) {
        return Checked {
            program: None,
            diagnostics,
            sources: loaded.sources,
        };
    }
    let result = check::check(loaded.sources.clone(), &loaded.modules, &loaded.roots);
    diagnostics.extend(result.diagnostics);
    Checked {
        program: result.program,
        diagnostics,
        sources: loaded.sources,
    }
}

/// Loads and checks files from disk.
pub fn check_files(roots: &[PathBuf]) -> Checked {
    check_with(roots, &load::FsLoader)
}

/// Checks one in-memory text named `name` (imports resolve in `others`).
pub fn check_source(name: &str, text: &str, others: &[(&str, &str)]) -> Checked {
    let mut map = load::MemLoader::default();
    map.0.insert(PathBuf::from(name), text.to_string());
    for (n, t) in others {
        map.0.insert(PathBuf::from(n), t.to_string());
    }
    check_with(&[PathBuf::from(name)], &map)
}
