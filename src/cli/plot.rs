//! `vdm plot RESULT.json`: the thesis's figures of a solution, one PNG and/or
//! SVG file per figure: the trajectory on the track, pedals, steering, tyre
//! slips, tyre forces, vertical loads, wheel speeds, drive torques, the
//! speeds `u`, `v`, `r`, and the friction circles. `--compare OTHER.json`
//! overlays a second solution (dashed) on every figure: both against `s`
//! or both against time (a pair of which only one has `s` is refused), a
//! variable whose unit differs between them drawn for the first only. A
//! trajectory of another length than its grid's, or without a finite
//! value, is left out of every figure with a note. A lap (a result of
//! the spatial formulation) gets the race engineer's figures of [`lap`]
//! instead of the trajectory: the circuit coloured by speed and by pedal,
//! speed against `s`, the g-g diagram, the lateral offset between the edges,
//! and with `--compare` the time difference along `s`. A solution whose
//! solve did not end `solved` or `acceptable` is drawn from its last
//! iterate: a warning says so, and every figure's title carries
//! `[NOT AN OPTIMUM: status STATUS]` after its name (with `--compare`, per
//! solution).
//!
//! A solution holds the model's unknowns and outputs, not its `let`s, and a
//! track only in a `track` key: `--file FILE.vdm` (the file of the
//! solution's problem) gives the track edges and recomputes the per-wheel
//! `let`s the figures need (the slips and tyre forces) from the model, see
//! [`data`]. Which variable goes in which figure is decided by name, see
//! [`figures`]; a figure whose variables are absent is skipped with a note.

mod data;
pub(crate) mod delta;
mod figures;
mod lap;
mod render;
pub(crate) mod sweep;
mod tornado;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;

/// Draws the figures of a study ([`sweep`]) into `dir`, PNG and SVG; the
/// files written.
pub(crate) fn sweep_figures(study: &sweep::Study<'_>, dir: &Path) -> Result<Vec<PathBuf>, String> {
    render::register_fonts()?;
    let mut out = Vec::new();
    for f in sweep::figures(study) {
        out.extend(render::write(
            &f,
            dir,
            render::Formats {
                png: true,
                svg: true,
            },
        )?);
    }
    Ok(out)
}

/// Arguments of `vdm plot`.
#[derive(Args)]
pub struct PlotArgs {
    /// The solution to draw (a RESULT.json of `vdm solve`).
    result: PathBuf,
    /// Folder for the figures (default: RESULT_plots beside RESULT.json).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Which files to write per figure.
    #[arg(long, value_enum, default_value_t = Format::Both)]
    format: Format,
    /// A second solution, drawn dashed over the first on every figure.
    #[arg(long, value_name = "OTHER.json")]
    compare: Option<PathBuf>,
    /// The .vdm file of the solutions' problems: track edges, and the model's
    /// per-wheel lets (slips, tyre forces) recomputed on the solution.
    #[arg(long, visible_alias = "model", value_name = "FILE.vdm")]
    file: Option<PathBuf>,
    /// The parameter file the solve used (with --file; default: the model's values).
    #[arg(long, value_name = "FILE.toml", requires = "file")]
    params: Option<PathBuf>,
}

/// The output formats, as the command line names them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// PNG only.
    Png,
    /// SVG only.
    Svg,
    /// PNG and SVG.
    Both,
}

/// The default output folder: `RESULT_plots` beside `RESULT.json`.
fn default_out(result: &Path) -> PathBuf {
    let stem = result
        .file_stem()
        .map_or("result".into(), |s| s.to_string_lossy().into_owned());
    result
        .parent()
        .unwrap_or(Path::new("."))
        .join(format!("{stem}_plots"))
}

/// Different legend names for two solutions: their problems, else their file stems.
fn tags(runs: &mut [data::Run], paths: &[&Path]) {
    if let [a, b] = runs {
        if a.tag == b.tag {
            let stem = |p: &Path| p.file_stem().map(|s| s.to_string_lossy().into_owned());
            if let (Some(x), Some(y)) = (stem(paths[0]), stem(paths[1])) {
                if x != y {
                    a.tag = x;
                    b.tag = y;
                    return;
                }
            }
            a.tag = format!("{} (A)", a.tag);
            b.tag = format!("{} (B)", b.tag);
        }
    }
}

/// Two runs drawn over each other share the abscissa and each variable's
/// axis: refused when one has an arc length `s` and the other has not (the
/// figures would silently switch from `s` to time; `vdm compare` refuses
/// such a pair too), and a variable whose unit differs between them (a
/// cart's control `u` and a car's speed `u`) is drawn for the first only,
/// with a note.
fn overlay(runs: &mut [data::Run], paths: &[&Path], notes: &mut Vec<String>) -> Result<(), String> {
    let [a, b] = runs else {
        return Ok(());
    };
    let has_s = |r: &data::Run| r.get("s").is_some();
    if has_s(a) != has_s(b) {
        let (with, without) = if has_s(a) {
            (paths[0], paths[1])
        } else {
            (paths[1], paths[0])
        };
        return Err(format!(
            "{} has an arc length `s` and {} has not: their figures cannot share an axis \
             (s or time), so they cannot be overlaid",
            with.display(),
            without.display()
        ));
    }
    let unit = |u: &str| figures::unit_text(u);
    let mut differ = Vec::new();
    b.columns.retain(|c| {
        let Some(x) = a.columns.iter().find(|x| x.name == c.name) else {
            return true;
        };
        if matches!(c.name.as_str(), "time" | "s") || unit(&x.unit) == unit(&c.unit) {
            return true;
        }
        differ.push(format!(
            "{} ([{}] in {}, [{}] in {})",
            c.name,
            unit(&x.unit),
            paths[0].display(),
            unit(&c.unit),
            paths[1].display()
        ));
        false
    });
    if !differ.is_empty() {
        notes.push(format!(
            "not overlaid, the units differ (drawn for {} only): {}",
            paths[0].display(),
            differ.join(", ")
        ));
    }
    Ok(())
}

fn run(a: &PlotArgs) -> Result<(), String> {
    render::register_fonts()?;
    let mut paths: Vec<&Path> = vec![&a.result];
    if let Some(c) = &a.compare {
        paths.push(c);
    }
    let solutions = paths
        .iter()
        .map(|p| data::read(p))
        .collect::<Result<Vec<_>, _>>()?;
    let program = match &a.file {
        Some(f) => {
            let checked = vdm_dsl::check_files(std::slice::from_ref(f));
            eprint!("{}", checked.render());
            Some(
                checked
                    .program
                    .ok_or_else(|| format!("{} has errors", f.display()))?,
            )
        }
        None => None,
    };
    let source = program.as_ref().map(|p| data::Source {
        program: p,
        params_file: a.params.as_deref(),
    });
    let mut notes = Vec::new();
    let mut runs = Vec::new();
    for ((sol, track), path) in solutions.into_iter().zip(&paths) {
        let r = data::run(sol, track, source.as_ref(), &figures::wanted, &mut notes)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        if !r.recomputed.is_empty() {
            println!(
                "{}: recomputed from the model: {}",
                path.display(),
                r.recomputed.join(", ")
            );
        }
        if let Some(mark) = figures::unconverged(&r) {
            eprintln!(
                "warning: {}: its solve ended {}, not at an optimum: its figures draw the last \
                 iterate, and their titles say [{mark}]",
                path.display(),
                r.status
            );
        }
        if !r.sensitivities.is_empty() && !r.status.is_success() {
            notes.push(format!(
                "{}: its solve ended {}: the sensitivities of its tornado chart are derivatives \
                 at the last iterate, not at an optimum",
                path.display(),
                r.status
            ));
        }
        let left = r.unusable();
        if !left.is_empty() {
            notes.push(format!(
                "{}: left out of every figure: {}",
                path.display(),
                left.join(", ")
            ));
        }
        runs.push(r);
    }
    overlay(&mut runs, &paths, &mut notes)?;
    tags(&mut runs, &paths);
    let (figs, skipped) = figures::build(&runs);
    notes.extend(skipped);
    for n in &notes {
        println!("note: {n}");
    }
    if figs.is_empty() {
        return Err(format!(
            "{}: no figure can be drawn from this solution",
            a.result.display()
        ));
    }
    let out = a.out.clone().unwrap_or_else(|| default_out(&a.result));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let mut written = Vec::new();
    for f in &figs {
        written.extend(render::write(f, &out, formats(a.format))?);
    }
    println!("wrote {} files:", written.len());
    for w in &written {
        println!("  {}", w.display());
    }
    Ok(())
}

/// The formats `f` asks for.
fn formats(f: Format) -> render::Formats {
    render::Formats {
        png: matches!(f, Format::Png | Format::Both),
        svg: matches!(f, Format::Svg | Format::Both),
    }
}

/// `vdm compare --plot DIR`: the time difference of two solutions along `s`
/// under their speed traces, `DIR/delta_time.png` and/or `.svg`; the files written.
pub(crate) fn delta_plot(
    paths: &[&Path],
    solutions: [vdm_runtime::solution::OcpSolution; 2],
    dir: &Path,
    format: Format,
) -> Result<Vec<PathBuf>, String> {
    render::register_fonts()?;
    let mut notes = Vec::new();
    let mut runs = solutions
        .into_iter()
        .map(|s| data::run(s, None, None, &|_, _| false, &mut notes))
        .collect::<Result<Vec<_>, _>>()?;
    tags(&mut runs, paths);
    let cx = figures::Ctx::new(&runs);
    let fig = lap::delta_figure(&cx).map_err(|e| format!("no time difference to draw: {e}"))?;
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    render::write(&fig, dir, formats(format))
}

/// Runs `vdm plot`.
pub fn plot(a: PlotArgs) -> ExitCode {
    match run(&a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
