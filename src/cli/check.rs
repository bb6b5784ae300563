//! `vdm check` and `vdm dump`: the front end from the command line.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use vdm_dsl::diagnostic::{to_json, Severity};

/// Arguments of `vdm check`.
#[derive(Args)]
pub struct CheckArgs {
    /// The files to check (their imports are checked too).
    #[arg(required = true)]
    files: Vec<PathBuf>,
    /// Print diagnostics as JSON (one array) instead of text.
    #[arg(long)]
    json: bool,
    /// Check the files this many times and print the time per check (for measuring).
    #[arg(long, value_name = "N")]
    bench: Option<u32>,
}

/// Arguments of `vdm dump`.
#[derive(Args)]
pub struct DumpArgs {
    /// The file to dump.
    file: PathBuf,
}

/// Runs `vdm check`.
pub fn check(a: CheckArgs) -> ExitCode {
    if let Some(n) = a.bench {
        let n = n.max(1);
        let t0 = Instant::now();
        for _ in 0..n {
            for f in &a.files {
                let _ = vdm_dsl::check_files(std::slice::from_ref(f));
            }
        }
        let dt = t0.elapsed().as_secs_f64() / n as f64;
        println!(
            "checked {} file(s) {} times: {:.3} ms per check of all files",
            a.files.len(),
            n,
            dt * 1e3
        );
        return ExitCode::SUCCESS;
    }
    let mut errors = 0;
    let mut warnings = 0;
    let mut json = Vec::new();
    for f in &a.files {
        let c = vdm_dsl::check_files(std::slice::from_ref(f));
        for d in &c.diagnostics {
            match d.severity() {
                Severity::Error => errors += 1,
                Severity::Warning => warnings += 1,
            }
        }
        if a.json {
            json.extend(c.diagnostics.iter().map(|d| to_json(d, &c.sources)));
        } else {
            eprint!("{}", c.render());
        }
    }
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json).unwrap_or_else(|_| "[]".into())
        );
    } else if errors + warnings > 0 {
        eprintln!("{errors} error(s), {warnings} warning(s)");
    } else {
        eprintln!("ok: {} file(s), no errors, no warnings", a.files.len());
    }
    if errors > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

/// Runs `vdm dump`.
pub fn dump(a: DumpArgs) -> ExitCode {
    let c = vdm_dsl::check_files(std::slice::from_ref(&a.file));
    eprint!("{}", c.render());
    match &c.program {
        Some(p) => {
            print!("{}", vdm_dsl::dump::program(p));
            ExitCode::SUCCESS
        }
        None => ExitCode::FAILURE,
    }
}
