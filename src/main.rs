//! `vdm`: the command line of the vdm toolchain.
//!
//! Exit codes, the same for every subcommand: 0 success (`solve`: solved),
//! 1 bad input (a file that does not check or read, a refused `--out`, a
//! failed write), 2 `solve`: not converged (the last iterate is written),
//! 64 a usage error of the command line (EX_USAGE: an unknown option, a
//! missing or malformed argument; clap's own code 2 would read as "not
//! converged"), 128 + N `solve` stopped by signal N (130 SIGINT, 143
//! SIGTERM; the last iterate is written with status `interrupted`).
#![warn(missing_docs)]

mod cli;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Vehicle-dynamics simulation and minimum-time trajectory optimisation.
#[derive(Parser)]
#[command(name = "vdm", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check .vdm files: print every error and warning; exit 1 on errors.
    Check(cli::check::CheckArgs),
    /// Print the checked form of a .vdm file: unknowns, units, equations, problems.
    Dump(cli::check::DumpArgs),
    /// Differentiate the models of .vdm files and emit Rust: sizes and stage times.
    Compile(cli::compile::CompileArgs),
    /// Solve a problem of a .vdm file (optimal control or simulation); write JSON and CSV.
    Solve(cli::solve::SolveArgs),
    /// Print the sensitivities of a result (written by `vdm solve --sensitivities`).
    Sensitivity(cli::sensitivity::SensitivityArgs),
    /// Solve a setup study: a problem at many parameter values (grid, list, Latin hypercube), in parallel; a table and figures.
    Sweep(cli::sweep::SweepArgs),
    /// Compare two solutions: final times, trajectories, peaks, pedal phases.
    Compare(cli::compare::CompareArgs),
    /// Solve the reference problems side by side: vdm compiled, interpreted, + IPOPT, CasADi + IPOPT.
    Bench(cli::bench::BenchArgs),
    /// Draw a solution's figures (trajectory, pedals, slips, forces, loads, friction circles) as PNG/SVG.
    Plot(cli::plot::PlotArgs),
}

/// Exit code of a command line that cannot be parsed (BSD's EX_USAGE).
const EXIT_USAGE: u8 = 64;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            // --help and --version print to stdout and succeed; every real
            // usage error goes to stderr with EX_USAGE.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(EXIT_USAGE)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    match cli.command {
        Command::Check(a) => cli::check::check(a),
        Command::Dump(a) => cli::check::dump(a),
        Command::Compile(a) => cli::compile::compile(a),
        Command::Solve(a) => cli::solve::solve(a),
        Command::Sensitivity(a) => cli::sensitivity::sensitivity(a),
        Command::Sweep(a) => cli::sweep::sweep(a),
        Command::Compare(a) => cli::compare::compare(a),
        Command::Bench(a) => cli::bench::bench(a),
        Command::Plot(a) => cli::plot::plot(a),
    }
}
