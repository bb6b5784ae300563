//! `vdm`: the command line of the vdm toolchain.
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
    /// Compare two solutions: final times, trajectories, peaks, pedal phases.
    Compare(cli::compare::CompareArgs),
    /// Solve the reference problems side by side: vdm compiled, interpreted, + IPOPT, CasADi + IPOPT.
    Bench(cli::bench::BenchArgs),
    /// Draw a solution's figures (trajectory, pedals, slips, forces, loads, friction circles) as PNG/SVG.
    Plot(cli::plot::PlotArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Check(a) => cli::check::check(a),
        Command::Dump(a) => cli::check::dump(a),
        Command::Compile(a) => cli::compile::compile(a),
        Command::Solve(a) => cli::solve::solve(a),
        Command::Compare(a) => cli::compare::compare(a),
        Command::Bench(a) => cli::bench::bench(a),
        Command::Plot(a) => cli::plot::plot(a),
    }
}
