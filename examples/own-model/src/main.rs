//! Solves the hairpin of `models/hairpin.vdm` with this crate's compiled
//! model, through the same chain as `vdm solve`, and prints the result.

use std::process::ExitCode;

fn main() -> ExitCode {
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/models/hairpin.vdm");
    let outcome = match vdm::solve(
        file,
        "hairpin",
        &own_model::Models,
        &vdm::Options::default(),
    ) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    for step in &outcome.steps {
        println!(
            "{} ({}, {}): {} after {} iterations",
            step.problem,
            step.model,
            if step.compiled {
                "compiled"
            } else {
                "interpreted"
            },
            step.status,
            step.iterations
        );
    }
    let Some(sol) = outcome.solution else {
        return ExitCode::FAILURE;
    };
    let u = sol.trajectory("u").unwrap_or_default();
    let slowest = u.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "{}: T = {:.4} s, slowest {slowest:.2} m/s",
        sol.status, sol.final_time
    );
    if sol.is_solved() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    }
}
