//! `vdm compile`: lowers, differentiates and (optionally) emits the models of
//! a `.vdm` file, reporting sizes and the time each stage takes.
//!
//! `--emit FILE.rs` is checked before anything is compiled: it may not be one
//! of the `.vdm` files, a file they import or a track's CSV (compared with
//! links and `./` resolved, as `vdm solve --out` is), nor an existing file
//! that is not regular, and its folder must exist. The Rust is written to
//! a temporary file beside it, then renamed over it ([`super::output`]).

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use vdm_codegen::{emit, ir::CompiledIr, lower};

/// Arguments of `vdm compile`.
#[derive(Args)]
pub struct CompileArgs {
    /// The `.vdm` files whose models to compile.
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Write the generated Rust source of all models to this file (not one
    /// of the inputs or their imports; written atomically).
    #[arg(long, value_name = "FILE.rs")]
    emit: Option<PathBuf>,
}

/// Runs `vdm compile`.
pub fn compile(a: CompileArgs) -> ExitCode {
    let t0 = Instant::now();
    let checked = vdm_dsl::check_files(&a.files);
    eprint!("{}", checked.render());
    let Some(program) = checked.program else {
        return ExitCode::FAILURE;
    };
    if let Some(path) = &a.emit {
        let mut inputs: Vec<(String, PathBuf)> = Vec::new();
        for f in checked.sources.files() {
            let Some(p) = &f.path else { continue };
            let given = a.files.iter().any(|g| super::output::same_file(g, p));
            let kind = if given { "input file" } else { "imported file" };
            inputs.push((kind.into(), p.clone()));
        }
        inputs.extend(
            program
                .tracks
                .iter()
                .filter_map(|t| t.csv.as_ref())
                .map(|c| ("track file".to_string(), PathBuf::from(&c.file))),
        );
        if let Err(e) = super::output::plan_file("--emit", path, &inputs) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    let t_check = t0.elapsed();
    let mut compiled: Vec<CompiledIr> = Vec::new();
    let mut names: Vec<&str> = Vec::new();
    let t1 = Instant::now();
    for m in &program.models {
        if names.contains(&m.name.as_str()) {
            continue;
        }
        let ir = match lower::lower(&program, m, None) {
            Ok(ir) => ir,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        let c = match ir.compile() {
            Ok(c) => c,
            Err(e) => {
                eprintln!("error: model `{}`: {e}", m.name);
                return ExitCode::FAILURE;
            }
        };
        println!(
            "{:<24} {:>3} vars {:>3} rows  jacobian {:>4} nonzeros  hessian {:>4} nonzeros  {:>6} DAG nodes",
            m.name,
            c.info.n_v(),
            c.info.n_rows(),
            c.jacobian.len(),
            c.hessian.len(),
            c.dag.len()
        );
        names.push(&m.name);
        compiled.push(c);
    }
    let t_compile = t1.elapsed();
    let t2 = Instant::now();
    let refs: Vec<&CompiledIr> = compiled.iter().collect();
    let source = match emit::emit_models(&refs, &emit::EmitOptions::default()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let t_emit = t2.elapsed();
    println!(
        "check {:.1} ms, lower + differentiate + schedule {:.1} ms, emit {:.1} ms ({} lines of Rust)",
        t_check.as_secs_f64() * 1e3,
        t_compile.as_secs_f64() * 1e3,
        t_emit.as_secs_f64() * 1e3,
        source.lines().count()
    );
    if let Some(path) = a.emit {
        if let Err(e) = super::output::write_file(&path, source.as_bytes()) {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
