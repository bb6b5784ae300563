//! Loading: reads a root file and, depth first, every file it imports
//! (paths relative to the importing file), parses each once, and reports
//! unreadable files and import cycles. The track files a `csv` statement
//! names (relative to the file of the track) are read too and added to the
//! source map unparsed, for the checker and for messages on their lines.
//! Files come from disk or, for tests and tools, from memory.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::ast::{Item, Module, TrackItemKind};
use crate::diagnostic::Diagnostic;
use crate::parse::parse;
use crate::source::{FileId, SourceMap, Span};

/// Longest chain of imports (a file importing one that imports another ...).
pub const MAX_IMPORT_DEPTH: usize = 256;

/// Where file texts come from.
pub trait Loader {
    /// The text of a file.
    fn read(&self, path: &Path) -> std::io::Result<String>;
}

/// Reads from the file system.
pub struct FsLoader;

impl Loader for FsLoader {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        std::fs::read_to_string(path)
    }
}

/// Reads from an in-memory map of paths to texts.
#[derive(Default)]
pub struct MemLoader(pub HashMap<PathBuf, String>);

impl Loader for MemLoader {
    fn read(&self, path: &Path) -> std::io::Result<String> {
        let key = normalise(path);
        self.0
            .iter()
            .find(|(p, _)| normalise(p) == key)
            .map(|(_, t)| t.clone())
            .ok_or_else(|| std::io::Error::new(std::io::ErrorKind::NotFound, "no such file"))
    }
}

/// Removes `.` and resolves `..` lexically.
fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::CurDir => {}
            std::path::Component::ParentDir => {
                if !out.pop() {
                    out.push("..");
                }
            }
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Every file of a compilation, parsed, dependencies before dependants.
pub struct Loaded {
    /// The texts.
    pub sources: SourceMap,
    /// Parsed modules in dependency order.
    pub modules: Vec<(FileId, Module)>,
    /// The root files.
    pub roots: Vec<FileId>,
    /// Read, syntax and cycle errors.
    pub diagnostics: Vec<Diagnostic>,
}

/// Loads root files and their imports.
pub fn load(roots: &[PathBuf], loader: &dyn Loader) -> Loaded {
    let mut st = State {
        sources: SourceMap::new(),
        modules: Vec::new(),
        diagnostics: Vec::new(),
        done: HashMap::new(),
        stack: Vec::new(),
    };
    let mut root_ids = Vec::new();
    for r in roots {
        if let Some(id) = st.visit(&normalise(r), loader, None) {
            root_ids.push(id);
        }
    }
    Loaded {
        sources: st.sources,
        modules: st.modules,
        roots: root_ids,
        diagnostics: st.diagnostics,
    }
}

struct State {
    sources: SourceMap,
    modules: Vec<(FileId, Module)>,
    diagnostics: Vec<Diagnostic>,
    done: HashMap<PathBuf, FileId>,
    stack: Vec<PathBuf>,
}

impl State {
    fn visit(&mut self, path: &Path, loader: &dyn Loader, from: Option<Span>) -> Option<FileId> {
        if self.stack.iter().any(|p| p == path) {
            self.diagnostics.push(Diagnostic::ImportCycle {
                span: from.unwrap_or_default(),
                path: path.display().to_string(),
            });
            return None;
        }
        if let Some(id) = self.done.get(path) {
            return Some(*id);
        }
        if self.stack.len() >= MAX_IMPORT_DEPTH {
            self.diagnostics.push(Diagnostic::TooDeep {
                span: from.unwrap_or_default(),
                what: format!("the import of `{}`", path.display()),
                depth: self.stack.len() + 1,
                limit: MAX_IMPORT_DEPTH,
                unit: "files",
            });
            return None;
        }
        let text = match loader.read(path) {
            Ok(t) => t,
            Err(e) => {
                let span = match from {
                    Some(s) => s,
                    None => Span::new(
                        self.sources
                            .add(path.display().to_string(), Some(path.to_path_buf()), ""),
                        0,
                        0,
                    ),
                };
                self.diagnostics.push(Diagnostic::Io {
                    span,
                    path: path.display().to_string(),
                    message: e.to_string(),
                });
                return None;
            }
        };
        let id = self
            .sources
            .add(path.display().to_string(), Some(path.to_path_buf()), text);
        self.done.insert(path.to_path_buf(), id);
        let module = match parse(id, &self.sources.file(id).text) {
            Ok(m) => m,
            Err(d) => {
                self.diagnostics.push(*d);
                return Some(id);
            }
        };
        self.read_track_files(path, &module, loader);
        self.stack.push(path.to_path_buf());
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        for item in &module.items {
            if let Item::Import(imp) = item {
                let target = normalise(&dir.join(&imp.path));
                self.visit(&target, loader, Some(imp.span));
            }
        }
        self.stack.pop();
        self.modules.push((id, module));
        Some(id)
    }

    /// Reads the files of the `csv` statements of `module` (once each).
    fn read_track_files(&mut self, path: &Path, module: &Module, loader: &dyn Loader) {
        for item in &module.items {
            let Item::Track(t) = item else { continue };
            for it in &t.items {
                let TrackItemKind::Csv { path: rel, .. } = &it.kind else {
                    continue;
                };
                let target = track_file(path, rel);
                if self.sources.find_path(&target).is_some() {
                    continue;
                }
                match loader.read(&target) {
                    Ok(text) => {
                        self.sources
                            .add(target.display().to_string(), Some(target), text);
                    }
                    Err(e) => {
                        // Text that is not UTF-8: where, from the bytes.
                        let message = (e.kind() == std::io::ErrorKind::InvalidData)
                            .then(|| std::fs::read(&target).ok())
                            .flatten()
                            .and_then(|bytes| vdm_track::csv::decode(&bytes).err())
                            .map_or_else(|| e.to_string(), |why| why.to_string());
                        self.diagnostics.push(Diagnostic::Io {
                            span: it.span,
                            path: target.display().to_string(),
                            message,
                        })
                    }
                }
            }
        }
    }
}

/// The path of the track file `rel` named in the file at `from`.
pub(crate) fn track_file(from: &Path, rel: &str) -> PathBuf {
    let dir = from.parent().map(Path::to_path_buf).unwrap_or_default();
    normalise(&dir.join(rel))
}
