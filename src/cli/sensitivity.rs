//! `vdm sensitivity RESULT.json`, and the table `vdm solve --sensitivities`
//! prints: dJ*/dp and dT*/dp of every parameter, sorted by the effect of a
//! 1 % change on J, and a warning for the parameters whose 1 % step would
//! change the active set. Sensitivities are those of an optimum: a result
//! whose solve did not end solved or acceptable has none from `vdm solve`,
//! and one from an older vdm is printed as what it is, with exit code 2.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use vdm_runtime::solution::{OcpSolution, Sensitivity, SolveStatus};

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
/// last, marked): dJ/dp, J per +1 %, and where the result has them dT/dp
/// and T per +1 % (a `!` marks a parameter whose 1 % step changes the
/// active set, explained under the table).
pub fn table(sens: &[Sensitivity], top: Option<usize>) -> String {
    let with_t = sens.iter().any(|s| s.d_final_time.is_some());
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
    let t_units: Vec<String> = rows
        .iter()
        .map(|s| vdm::sensitivity::per_unit("s", &s.unit))
        .collect();
    let t_w = t_units.iter().map(|u| u.len()).max().unwrap_or(4).max(4);
    let mut out = format!(
        "{:<key_w$}  {:>12} {:<unit_w$}  {:>13} {:<d_w$}  {:>11}",
        "parameter", "value", "", "dJ/dp", "", "J per +1 %"
    );
    if with_t {
        out += &format!("  {:>13} {:<t_w$}  {:>11}", "dT/dp", "", "T per +1 %");
    }
    out += "\n";
    let mut flagged = 0;
    for (s, t_unit) in rows.iter().zip(&t_units).take(top.unwrap_or(usize::MAX)) {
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
                "{:<key_w$}  {:>12.5e} {unit:<unit_w$}  {:>13.6e} {:<d_w$}  {:>11.3e}",
                s.key, s.value, s.d_objective, s.d_unit, s.per_percent
            );
            if let (Some(d), Some(pp)) = (s.d_final_time, s.final_time_per_percent) {
                out += &format!("  {d:>13.6e} {t_unit:<t_w$}  {pp:>11.3e}");
            }
            if s.active_set_changes > 0 {
                out += &format!("  ! {}", s.active_set_changes);
                flagged += 1;
            }
            out += "\n";
        }
    }
    if flagged > 0 {
        out += &format!(
            "! N: for {flagged} parameter(s) a 1 % step changes the active set to first order (N bounds reached or released); the derivatives hold for smaller steps, a 1 % re-solve may differ beyond first order\n"
        );
    }
    out
}

/// Runs `vdm sensitivity`: the table, exit code 0; 1 for a file that
/// does not read or has no sensitivities; 2, with the table and a warning,
/// for a result whose solve did not end solved or acceptable (written by
/// an older vdm: `vdm solve` computes none there), whose numbers are
/// derivatives at its last iterate, not at an optimum.
pub fn sensitivity(a: SensitivityArgs) -> ExitCode {
    let sol = match OcpSolution::read_json(&a.result) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", a.result.display());
            return ExitCode::FAILURE;
        }
    };
    let shown = a.result.display();
    if sol.sensitivities.is_empty() {
        if sol.status.is_success() {
            eprintln!(
                "error: {shown} has no sensitivities: it was solved without `--sensitivities` \
                 (`vdm solve ... --sensitivities`), or its model `{}` has no parameters",
                sol.model
            );
        } else {
            eprintln!(
                "error: {shown} has no sensitivities: its solve ended {}, and they are computed \
                 only at a solved or acceptable point",
                sol.status
            );
        }
        return ExitCode::FAILURE;
    }
    if !sol.status.is_success() {
        println!(
            "{}: {}, J = {:.6}, T = {:.6} s; NOT AN OPTIMUM: dJ/dp and dT/dp at the last iterate of a solve that ended {}, not sensitivities of an optimum",
            sol.problem, sol.status, sol.objective, sol.final_time, sol.status
        );
        print!("{}", table(&sol.sensitivities, a.top));
        eprintln!(
            "warning: {shown}: its solve ended {}: these are not sensitivities of an optimum \
             (solve it to the end and ask again with `vdm solve ... --sensitivities`)",
            sol.status
        );
        return ExitCode::from(2);
    }
    let at = if sol.status == SolveStatus::Acceptable {
        "at the acceptable point (only the acceptable tolerances held)"
    } else {
        "at the optimum"
    };
    println!(
        "{}: {}, J = {:.6}, T = {:.6} s; dJ*/dp and dT*/dp {at} (valid while the active set holds)",
        sol.problem, sol.status, sol.objective, sol.final_time
    );
    print!("{}", table(&sol.sensitivities, a.top));
    ExitCode::SUCCESS
}
