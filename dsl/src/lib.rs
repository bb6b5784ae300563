//! The `.vdm` equation language: parser, checker, units and diagnostics.
//!
//! Stages, each handing the next a typed value:
//! text --[`parse`]--> [`ast::Module`] --[`load`] (imports)--> modules
//! --[`check::check`]--> [`checked::Program`]. Every stage reports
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

/// The stack of the thread that parses and checks. The front end recurses
/// over nested input, bounded by the parser's limits
/// ([`parse::MAX_NESTING`], [`parse::MAX_EXPR_DEPTH`]) and the checker's
/// ([`check::MAX_EXPANDED_DEPTH`]); the deepest input they accept needs
/// about 4 MiB in a release build (the parser's 128 nested brackets), more
/// than a test thread's 2 MiB, so the front end runs on its own thread
/// with this much (only what is used is committed).
pub const FRONT_END_STACK: usize = 64 << 20;

thread_local! {
    static ON_FRONT_END_STACK: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `f` on a thread with [`FRONT_END_STACK`] bytes of stack (on this
/// thread if it is one already, or if no thread can be started).
pub fn with_front_end_stack<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    if ON_FRONT_END_STACK.with(|c| c.get()) {
        return f();
    }
    let f = std::sync::Mutex::new(Some(f));
    let run = || {
        ON_FRONT_END_STACK.with(|c| c.set(true));
        let f = f.lock().unwrap_or_else(|p| p.into_inner()).take();
        f.map(|f| f())
    };
    let spawned = std::thread::scope(|s| {
        let h = std::thread::Builder::new()
            .name("vdm-front-end".into())
            .stack_size(FRONT_END_STACK)
            .spawn_scoped(s, run);
        match h {
            Ok(h) => Some(h.join().unwrap_or_else(|p| std::panic::resume_unwind(p))),
            Err(_) => None,
        }
    });
    match spawned.flatten() {
        Some(v) => v,
        None => {
            let f = f.lock().unwrap_or_else(|p| p.into_inner()).take();
            f.map(|f| f()).expect("the front end ran")
        }
    }
}

/// Loads and checks files (and their imports) with a loader, on a thread
/// with a large stack (see [`with_front_end_stack`]).
pub fn check_with(roots: &[PathBuf], loader: &(dyn load::Loader + Sync)) -> Checked {
    with_front_end_stack(|| check_here(roots, loader))
}

fn check_here(roots: &[PathBuf], loader: &(dyn load::Loader + Sync)) -> Checked {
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
