//! Helpers for users' `build.rs`: compile every `.vdm` file of a folder into
//! one Rust file in `OUT_DIR`, re-run only when a `.vdm` changes, and turn
//! diagnostics into a readable build error that points at the `.vdm` line.
//!
//! ```no_run
//! // build.rs of a crate that depends on vdm-runtime
//! fn main() {
//!     vdm_codegen::build::build("models");
//! }
//! // src/lib.rs: include!(concat!(env!("OUT_DIR"), "/vdm_models.rs"));
//! ```
#![allow(
    clippy::needless_doctest_main,
    reason = "the example is a whole build script, `fn main` included"
)]

use std::fmt;
use std::path::{Path, PathBuf};

use crate::emit::{self, EmitOptions};
use crate::ir::{CompiledIr, ModelIr};
use crate::lower;
use crate::spatial;

/// Why a folder could not be compiled.
#[derive(Debug)]
pub enum BuildError {
    /// The folder or an output file could not be read or written.
    Io(PathBuf, std::io::Error),
    /// The `.vdm` files have errors: the rendered diagnostics.
    Diagnostics(String),
    /// Lowering, differentiation or emission failed (a compiler bug).
    Compile(String),
}

impl fmt::Display for BuildError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BuildError::Io(p, e) => write!(f, "{}: {e}", p.display()),
            BuildError::Diagnostics(d) => write!(f, "{d}"),
            BuildError::Compile(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for BuildError {}

/// What a compilation produced.
#[derive(Clone, Debug)]
pub struct BuildOutput {
    /// Every `.vdm` file read (for `rerun-if-changed`).
    pub inputs: Vec<PathBuf>,
    /// The models compiled, in order.
    pub models: Vec<String>,
    /// The generated source.
    pub source: String,
}

/// Every `.vdm` file under a folder, sorted.
pub fn vdm_files(dir: &Path) -> Result<Vec<PathBuf>, BuildError> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let entries = std::fs::read_dir(&d).map_err(|e| BuildError::Io(d.clone(), e))?;
        for e in entries {
            let p = e.map_err(|e| BuildError::Io(d.clone(), e))?.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "vdm") {
                out.push(p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Compiles every model of the `.vdm` files under `dir` into one Rust source:
/// each model as declared; the spatial form (`<model>_spatial`) of every
/// model a problem solves in s; and, for a problem with `integral(...)`
/// terms, its model with those terms as objective rows (and for a problem
/// that frees parameters, `optimize`, its model with them as states,
/// `lower::freed_name`). The variants of one name differ by fingerprint,
/// which is how a solve finds the one it needs (`vdm_model::Registry`).
pub fn compile_dir(dir: &Path, opts: &EmitOptions) -> Result<BuildOutput, BuildError> {
    let inputs = vdm_files(dir)?;
    let checked = vdm_dsl::check_files(&inputs);
    if checked.has_errors() {
        return Err(BuildError::Diagnostics(checked.render()));
    }
    let rendered = checked.render();
    let program = checked.program.ok_or(BuildError::Diagnostics(rendered))?;
    let mut irs: Vec<ModelIr> = Vec::new();
    let mut prints: Vec<u64> = Vec::new();
    let mut add = |ir: ModelIr| {
        let f = fingerprint(&ir);
        if !irs
            .iter()
            .zip(&prints)
            .any(|(m, g)| m.name == ir.name && *g == f)
        {
            irs.push(ir);
            prints.push(f);
        }
    };
    let compile_err = |e: lower::LowerError| BuildError::Compile(e.to_string());
    for m in &program.models {
        add(lower::lower(&program, m, None).map_err(compile_err)?);
    }
    for pr in &program.problems {
        let m = &program.models[pr.model];
        let with_terms = pr
            .objective
            .iter()
            .any(|o| matches!(o, vdm_dsl::checked::Objective::Integral(..)));
        let own = with_terms || !pr.optimize.is_empty();
        let ir = lower::lower(&program, m, own.then_some(pr)).map_err(compile_err)?;
        match pr.independent {
            vdm_dsl::checked::Independent::Time => add(ir),
            vdm_dsl::checked::Independent::Space => {
                let ir = spatial::to_spatial(&ir, &pose(pr))
                    .map_err(|e| BuildError::Compile(e.to_string()))?;
                add(ir);
            }
        }
    }
    let mut compiled: Vec<CompiledIr> = Vec::new();
    for ir in &irs {
        compiled.push(
            ir.compile()
                .map_err(|e| BuildError::Compile(format!("model `{}`: {e}", ir.name)))?,
        );
    }
    let refs: Vec<&CompiledIr> = compiled.iter().collect();
    let mut source =
        emit::emit_models(&refs, opts).map_err(|e| BuildError::Compile(e.to_string()))?;
    let names: Vec<&str> = irs.iter().map(|m| m.name.as_str()).collect();
    source.push_str(&registry(
        &names,
        &emit::item_names(&refs),
        &prints,
        &opts.model_path,
    ));
    let mut models: Vec<String> = Vec::new();
    for n in names {
        if !models.iter().any(|m| m == n) {
            models.push(n.to_string());
        }
    }
    Ok(BuildOutput {
        inputs,
        models,
        source,
    })
}

/// The pose a spatial problem replaces: its track's position states (the
/// model's heading is found by name, see [`spatial::Pose`]).
pub fn pose(pr: &vdm_dsl::checked::Problem) -> spatial::Pose {
    let mut pose = spatial::Pose::default();
    if let Some((_, x, y)) = &pr.track {
        (pose.x, pose.y) = (x.clone(), y.clone());
    }
    pose
}

/// A hash of everything a lowered model computes (its DAG, rows, variables
/// and parameters), stable across runs: equal fingerprints mean the compiled
/// code computes what lowering the `.vdm` now would.
pub fn fingerprint(ir: &ModelIr) -> u64 {
    let text = format!(
        "{:?}|{:?}|{:?}|{:?}|{:?}|{:?}|{:?}",
        ir.dag.nodes(),
        ir.objectives.iter().map(|r| r.expr).collect::<Vec<_>>(),
        ir.equations.iter().map(|r| r.expr).collect::<Vec<_>>(),
        ir.constraints
            .iter()
            .map(|r| (r.expr, r.lower.to_bits(), r.upper.to_bits()))
            .collect::<Vec<_>>(),
        ir.vars
            .iter()
            .map(|v| (
                v.name.as_ref(),
                v.lower.to_bits(),
                v.upper.to_bits(),
                v.nominal.to_bits(),
                v.start.to_bits()
            ))
            .collect::<Vec<_>>(),
        ir.params.iter().map(|p| p.key.as_ref()).collect::<Vec<_>>(),
        ir.outputs
            .iter()
            .map(|o| (o.name.as_str(), o.expr))
            .collect::<Vec<_>>(),
    );
    // FNV-1a, 64 bits.
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    h
}

/// `MODELS`, `model(name)`, `fingerprint(name)` and the registry `Models`:
/// every compiled model by name (the first entry of a name is the model as
/// declared, without a problem's terms) and by name and fingerprint.
fn registry(names: &[&str], items: &[(String, String)], prints: &[u64], rt: &str) -> String {
    let mut unique: Vec<&str> = Vec::new();
    for n in names {
        if !unique.contains(n) {
            unique.push(n);
        }
    }
    let path = |k: usize| format!("{}::{}", items[k].0, items[k].1);
    let mut s =
        String::from("\n/// The names of every compiled model.\npub const MODELS: &[&str] = &[");
    for n in &unique {
        s.push_str(&format!("{n:?}, "));
    }
    s.push_str(
        "];\n\n/// The compiled model of a name (as declared, without a problem's terms).\n",
    );
    s.push_str(&format!(
        "pub fn model(name: &str) -> Option<Box<dyn {rt}::Model>> {{\n    match name {{\n"
    ));
    for n in &unique {
        let k = names.iter().position(|m| m == n).unwrap_or(0);
        s.push_str(&format!("        {n:?} => Some(Box::new({})),\n", path(k)));
    }
    s.push_str("        _ => None,\n    }\n}\n");
    s.push_str("\n/// The fingerprint (`vdm_codegen::build::fingerprint`) of the model `model(name)` was generated from.\n");
    s.push_str("pub fn fingerprint(name: &str) -> Option<u64> {\n    match name {\n");
    for n in &unique {
        let k = names.iter().position(|m| m == n).unwrap_or(0);
        s.push_str(&format!("        {n:?} => Some({}),\n", prints[k]));
    }
    s.push_str("        _ => None,\n    }\n}\n");
    s.push_str("\n/// Every compiled model of this crate, by name and fingerprint.\n");
    s.push_str("#[derive(Clone, Copy, Debug, Default)]\npub struct Models;\n\n");
    s.push_str(&format!("impl {rt}::Registry for Models {{\n"));
    s.push_str("    fn entries(&self) -> &[(&'static str, u64)] {\n        &[\n");
    for (n, f) in names.iter().zip(prints) {
        s.push_str(&format!("            ({n:?}, {f}),\n"));
    }
    s.push_str("        ]\n    }\n\n");
    s.push_str(&format!(
        "    fn model(&self, name: &str, fingerprint: u64) -> Option<Box<dyn {rt}::Model>> {{\n        match (name, fingerprint) {{\n"
    ));
    for (k, (n, f)) in names.iter().zip(prints).enumerate() {
        s.push_str(&format!(
            "            ({n:?}, {f}) => Some(Box::new({})),\n",
            path(k)
        ));
    }
    s.push_str("            _ => None,\n        }\n    }\n}\n");
    s
}

/// For a `build.rs`: compiles `dir` into `$OUT_DIR/vdm_models.rs`, asks cargo
/// to re-run only when a `.vdm` changes, and on error prints the diagnostics
/// and stops the build.
pub fn build(dir: impl AsRef<Path>) {
    let dir = dir.as_ref();
    println!("cargo:rerun-if-changed={}", dir.display());
    if let Ok(files) = vdm_files(dir) {
        for f in &files {
            println!("cargo:rerun-if-changed={}", f.display());
        }
    }
    let out_dir = match std::env::var_os("OUT_DIR") {
        Some(d) => PathBuf::from(d),
        None => {
            eprintln!("vdm_codegen::build must run from a build script (OUT_DIR is not set)");
            std::process::exit(1);
        }
    };
    match compile_dir(dir, &EmitOptions::default()) {
        Ok(out) => {
            let target = out_dir.join("vdm_models.rs");
            if let Err(e) = std::fs::write(&target, out.source) {
                eprintln!("cannot write {}: {e}", target.display());
                std::process::exit(1);
            }
        }
        Err(e) => {
            for line in e.to_string().lines().filter(|l| l.contains(": error: ")) {
                println!("cargo:warning={line}");
            }
            eprintln!("error: the .vdm models do not compile\n\n{e}");
            std::process::exit(1);
        }
    }
}
