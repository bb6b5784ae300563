//! `vdm sensitivity RESULT.json`, and the table `vdm solve --sensitivities`
//! prints: dJ*/dp of every parameter, sorted by the effect of a 1 % change.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use vdm_runtime::solution::{OcpSolution, Sensitivity};

/// Arguments of `vdm sensitivity`.
#[derive(Args)]
pub struct SensitivityArgs {
    /// A result written by `vdm solve --sensitivities`.
    result: PathBuf,
    /// Print only the first N rows.
    #[arg(long, value_name = "N")]
    top: Option<usize>,
}

/// The table of `sens`, largest effect first (parameters the problem sets
/// last, marked).
pub fn table(sens: &[Sensitivity], top: Option<usize>) -> String {
    let mut rows: Vec<&Sensitivity> = sens.iter().collect();
    rows.sort_by(|a, b| {
        (a.set_by_problem || a.optimized, -a.per_percent.abs())
            .partial_cmp(&(b.set_by_problem || b.optimized, -b.per_percent.abs()))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let key_w = rows.iter().map(|s| s.key.len()).max().unwrap_or(9).max(9);
    let unit_w = rows.iter().map(|s| s.unit.len()).max().unwrap_or(4).max(4);
    let d_w = rows
        .iter()
        .map(|s| s.d_unit.len())
        .max()
        .unwrap_or(4)
        .max(4);
    let mut out = format!(
        "{:<key_w$}  {:>12} {:<unit_w$}  {:>13} {:<d_w$}  {:>11}\n",
        "parameter", "value", "", "dJ/dp", "", "J per +1 %"
    );
    for s in rows.iter().take(top.unwrap_or(usize::MAX)) {
        let unit = if s.unit == "1" { "" } else { s.unit.as_str() };
        if s.optimized {
            out += &format!(
                "{:<key_w$}  {:>12} {unit:<unit_w$}  (optimised by the problem: see its trajectory)\n",
                s.key, ""
            );
        } else if s.set_by_problem {
            out += &format!(
                "{:<key_w$}  {:>12.5e} {unit:<unit_w$}  (set by the problem: not free)\n",
                s.key, s.value
            );
        } else {
            out += &format!(
                "{:<key_w$}  {:>12.5e} {unit:<unit_w$}  {:>13.6e} {:<d_w$}  {:>11.3e}\n",
                s.key, s.value, s.d_objective, s.d_unit, s.per_percent
            );
        }
    }
    out
}

/// Runs `vdm sensitivity`.
pub fn sensitivity(a: SensitivityArgs) -> ExitCode {
    let sol = match OcpSolution::read_json(&a.result) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", a.result.display());
            return ExitCode::FAILURE;
        }
    };
    if sol.sensitivities.is_empty() {
        eprintln!(
            "error: {} has no sensitivities (solve with `vdm solve ... --sensitivities`)",
            a.result.display()
        );
        return ExitCode::FAILURE;
    }
    println!(
        "{}: {}, J = {:.6}, T = {:.6} s; dJ*/dp at the optimum (valid while the active set holds)",
        sol.problem, sol.status, sol.objective, sol.final_time
    );
    print!("{}", table(&sol.sensitivities, a.top));
    ExitCode::SUCCESS
}
