//! `vdm compile`: lowers, differentiates and (optionally) emits the models of
//! a `.vdm` file, reporting sizes and the time each stage takes.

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
    /// Write the generated Rust source of all models to this file.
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
        if let Err(e) = std::fs::write(&path, source) {
            eprintln!("error: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}
