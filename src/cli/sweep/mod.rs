//! `vdm sweep STUDY.toml`: a setup study ([`vdm::sweep`]) solved into a
//! folder ([`store`]): each point's solution and row as it finishes, then
//! the table ([`table`]: CSV and Parquet) and the figures (final time
//! against each parameter, the map over two). `--shard i/n` solves a
//! deterministic slice into a folder of its own, `vdm sweep merge` joins the
//! slices' folders into the folder the whole study would have made. A
//! second run into the same folder solves only what is missing; SIGINT or
//! SIGTERM stops the points being solved (they are solved again on resume)
//! and writes the table of what is done.

pub mod store;
pub mod table;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Instant;

use clap::{Args, Subcommand};
use vdm::sweep::{self, PointStart, Row, Shard, SweepOptions};
use vdm::SolveStatus;

use super::interrupt;
use store::{Folder, Manifest};
use table::Table;

/// `println!` that ignores a closed standard output (see `vdm solve`).
macro_rules! println {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

/// Arguments of `vdm sweep`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The study (TOML: file, problem, [[parameter]] keys and values, design).
    #[arg(required = true, value_name = "STUDY.toml")]
    study: Option<PathBuf>,
    /// The folder of the results (default: STUDY_sweep beside the study;
    /// with --shard i/n, STUDY_sweep/shard-i-of-n). Run again into the same
    /// folder, it solves only the points it does not have.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Solve only slice i of n (1 <= i <= n): contiguous runs of the
    /// study's segments, the same points and results on every machine.
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Segments solved at once, 1 to 1024 (default: the machine's cores).
    #[arg(long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    threads: Option<usize>,
    /// Use the interpreter even when a compiled model exists.
    #[arg(long)]
    interpreted: bool,
    /// Print the summary only, not a line per point.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the folders of a study's shards into one folder: the points, the
    /// table and the figures of the whole study.
    Merge {
        /// The shards' folders (every shard of one study, once each).
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
        /// The folder of the whole study.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

/// Runs `vdm sweep`.
pub fn sweep(a: SweepArgs) -> ExitCode {
    let result = match a.command {
        Some(SweepCommand::Merge { dirs, out }) => merge(&dirs, &out),
        None => run(&a),
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {e}");
        ExitCode::from(1)
    })
}

/// The default folder of a study's results.
fn default_out(study: &Path, shard: Option<Shard>) -> PathBuf {
    let stem = study
        .file_stem()
        .map_or("study".into(), |s| s.to_string_lossy().into_owned());
    let dir = study
        .parent()
        .unwrap_or(Path::new("."))
        .join(format!("{stem}_sweep"));
    match shard {
        Some(s) => dir.join(format!("shard-{}-of-{}", s.index, s.count)),
        None => dir,
    }
}

fn run(a: &SweepArgs) -> Result<ExitCode, String> {
    let path = a.study.as_ref().expect("clap requires the study");
    let (study, loaded) = sweep::study::read(path).map_err(|e| e.to_string())?;
    if !loaded.warnings.is_empty() {
        eprint!("{}", loaded.warnings);
    }
    let program = &loaded.program;
    let top =
        vdm::load::find_problem(program, &study.problem, &study.file).map_err(|e| e.to_string())?;
    let keys: Vec<String> = program.models[program.problems[top].model]
        .params
        .iter()
        .map(|p| p.key.clone())
        .collect();
    let dir = a.out.clone().unwrap_or_else(|| default_out(path, a.shard));
    let manifest = Manifest::new(&study, a.shard, &keys);
    let threads = a.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get)
    });
    let mut chain = vdm::Options {
        interpreted: a.interpreted,
        // Each thread's solve gets its share of what the machine has.
        max_memory: super::memory::available().map(|b| b / threads.max(1) as u64),
        ..vdm::Options::default()
    };
    // A grid too large for the memory is bad input before the folder is
    // made (a folder of failed rows would be refused as another study's
    // once `intervals` is changed).
    sweep::check_memory(&study, program, &vdm_models::Models, chain.max_memory)
        .map_err(|e| e.to_string())?;
    let folder = Folder::open(&dir, &manifest)?;
    let stop = interrupt::install();
    chain.settings.stop = Some(stop);
    let opts = SweepOptions {
        chain,
        threads,
        shard: a.shard,
    };
    let mine = &manifest.shard_points;
    let before = folder.rows(mine).len();
    println!(
        "study {}: {} points of problem `{}` ({}), segments of {}",
        path.display(),
        study.points.len(),
        study.problem,
        manifest.design,
        study.segment
    );
    println!(
        "{}{} points to solve ({before} already in {}), {threads} thread{}",
        a.shard.map_or(String::new(), |s| format!("shard {s}: ")),
        mine.len() - before,
        dir.display(),
        if threads == 1 { "" } else { "s" }
    );
    if let (Some(s), true) = (a.shard, mine.is_empty()) {
        println!(
            "shard {s} has no point: the study has {} segments of up to {} points, fewer than {} shards",
            sweep::segments(&study).len(),
            study.segment,
            s.count
        );
    }
    let t0 = Instant::now();
    let done = Mutex::new(before);
    let total = mine.len();
    let print_row = |r: &Row| {
        if a.quiet {
            return;
        }
        let mut n = done.lock().unwrap_or_else(|e| e.into_inner());
        *n += 1;
        println!("[{:>4}/{total}] {}", *n, describe(&study, r));
    };
    let report = sweep::run(
        &study,
        program,
        &vdm_models::Models,
        &opts,
        &folder,
        &print_row,
    )
    .map_err(|e| e.to_string())?;
    let _writing = interrupt::Writing::start();
    let rows = folder.rows(mine);
    let written = finish(&manifest, rows.clone(), &dir)?;
    summary(&rows, total, report.reused, t0.elapsed().as_secs_f64());
    for w in written {
        println!("wrote {}", w.display());
    }
    if report.interrupted || rows.len() < total {
        let sig = interrupt::requested().unwrap_or(2);
        println!(
            "stopped by {}: {} of {total} points done; run the same command again to solve the rest",
            interrupt::name(sig),
            rows.len()
        );
        return Ok(ExitCode::from((128 + sig) as u8));
    }
    Ok(if rows.iter().all(|r| r.status.is_success()) {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

/// One point as a line of the log.
fn describe(study: &sweep::Study, r: &Row) -> String {
    let values: Vec<String> = study
        .parameters
        .iter()
        .zip(&r.values)
        .map(|(p, v)| {
            if p.unit == "1" {
                format!("{} = {v}", p.key)
            } else {
                format!("{} = {v} {}", p.key, p.unit)
            }
        })
        .collect();
    let from = match (r.start, r.from) {
        (PointStart::Chain, _) => "chain".to_string(),
        (s, Some(f)) => format!("{} {f}", s.name()),
        (s, None) => s.name().to_string(),
    };
    let tail = r
        .message
        .as_ref()
        .map_or(String::new(), |m| format!(": {m}"));
    format!(
        "point {}: {}: {}  T = {:.6} s  {} its  {:.2} s  ({from}){tail}",
        r.point,
        values.join(", "),
        r.status,
        r.final_time,
        r.iterations,
        r.seconds
    )
}

/// Writes the table and the figures of `rows` into `dir`.
fn finish(manifest: &Manifest, rows: Vec<Row>, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let t = Table {
        manifest: manifest.clone(),
        rows,
    };
    let mut written = table::write(&t, dir)?;
    let fig = super::plot::sweep::Study {
        problem: &manifest.problem,
        grid: manifest.design == "grid",
        parameters: manifest
            .parameters
            .iter()
            .map(|p| (p.key.as_str(), p.unit.as_str()))
            .collect(),
        rows: &t.rows,
    };
    written.extend(super::plot::sweep_figures(&fig, dir)?);
    Ok(written)
}

/// The run's summary: statuses, iterations of chain and warm starts, times.
fn summary(rows: &[Row], total: usize, reused: usize, seconds: f64) {
    let solved = rows.iter().filter(|r| r.status.is_success()).count();
    println!("{solved} of {total} points solved ({reused} from an earlier run)");
    for r in rows.iter().filter(|r| r.status != SolveStatus::Solved) {
        println!(
            "  point {}: {}{}",
            r.point,
            r.status,
            r.message
                .as_ref()
                .map_or(String::new(), |m| format!(": {m}"))
        );
    }
    let mean = |pick: &dyn Fn(&Row) -> bool| {
        let v: Vec<usize> = rows
            .iter()
            .filter(|r| pick(r))
            .map(|r| r.iterations)
            .collect();
        (!v.is_empty()).then(|| (v.len(), v.iter().sum::<usize>() as f64 / v.len() as f64))
    };
    if let Some((n, m)) = mean(&|r| r.start == PointStart::Chain) {
        println!("  through the chain: {n} points, {m:.1} iterations each");
    }
    if let Some((_, m)) = mean(&|r| r.start == PointStart::Nominal) {
        println!(
            "  the root from the problem's own values: {m:.0} iterations (their chain and one step)"
        );
    }
    if let Some((n, m)) = mean(&|r| r.start == PointStart::Neighbour) {
        println!("  from a neighbour:  {n} points, {m:.1} iterations each");
    }
    for (start, what) in [
        (
            PointStart::ChainAfterNominal,
            "the root through the chain at its values after its start from the problem's own values failed",
        ),
        (
            PointStart::ChainAfterNeighbour,
            "through the chain after a failed warm start",
        ),
    ] {
        let after: Vec<&Row> = rows.iter().filter(|r| r.start == start).collect();
        if !after.is_empty() {
            let ok = after.iter().filter(|r| r.status.is_success()).count();
            println!("  {what}: {}, {ok} of them solved", points(after.len()));
        }
    }
    let new = rows.len().saturating_sub(reused);
    if new > 0 {
        println!(
            "{} in {seconds:.2} s wall-clock ({:.3} s a point)",
            points(new),
            seconds / new as f64
        );
    }
}

/// `n points`, `1 point`.
fn points(n: usize) -> String {
    if n == 1 {
        "1 point".to_string()
    } else {
        format!("{n} points")
    }
}

/// `vdm sweep merge`: the shards' folders joined into `out`.
fn merge(dirs: &[PathBuf], out: &Path) -> Result<ExitCode, String> {
    let manifests: Vec<Manifest> = dirs
        .iter()
        .map(|d| Manifest::read(d))
        .collect::<Result<_, _>>()?;
    let first = &manifests[0];
    let mut count = None;
    let mut seen: Vec<Option<&Path>> = Vec::new();
    for (m, d) in manifests.iter().zip(dirs) {
        if m.fingerprint != first.fingerprint {
            return Err(format!(
                "{} is a shard of another study than {} ({} against {}): merge the shards of one study",
                d.display(),
                dirs[0].display(),
                m.study,
                first.study
            ));
        }
        let shard: Shard = m
            .shard
            .as_deref()
            .ok_or_else(|| format!("{} holds a whole study, not a shard", d.display()))?
            .parse()?;
        let n = *count.get_or_insert(shard.count);
        if n != shard.count {
            return Err(format!(
                "{} is shard {shard}, the first folder is a shard of {n}: merge the shards of one split",
                d.display()
            ));
        }
        seen.resize(n, None);
        if let Some(other) = seen[shard.index - 1] {
            return Err(format!(
                "shard {shard} is given twice: {} and {}",
                other.display(),
                d.display()
            ));
        }
        seen[shard.index - 1] = Some(d);
    }
    let missing: Vec<String> = (0..seen.len())
        .filter(|&i| seen[i].is_none())
        .map(|i| format!("{}/{}", i + 1, seen.len()))
        .collect();
    if !missing.is_empty() {
        return Err(format!("shards missing: {}", missing.join(", ")));
    }
    let mut whole = first.clone();
    whole.shard = None;
    whole.shard_points = (0..first.points).collect();
    let folder = Folder::open(out, &whole)?;
    let mut rows = Vec::new();
    for (m, d) in manifests.iter().zip(dirs) {
        let have = copy_points(d, out, &m.shard_points)?;
        if have < m.shard_points.len() {
            return Err(format!(
                "shard {} in {} is not finished: {have} of {} points; run it again to solve the rest",
                m.shard.as_deref().unwrap_or("?"),
                d.display(),
                m.shard_points.len()
            ));
        }
    }
    rows.extend(folder.rows(&whole.shard_points));
    let written = finish(&whole, rows.clone(), out)?;
    let solved = rows.iter().filter(|r| r.status.is_success()).count();
    println!(
        "merged {} shards: {} points, {solved} solved",
        dirs.len(),
        rows.len()
    );
    for w in written {
        println!("wrote {}", w.display());
    }
    Ok(if solved == rows.len() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}

/// Copies the files of `points` from the folder `from` into `to`; how many
/// points had a row.
fn copy_points(from: &Path, to: &Path, points: &[usize]) -> Result<usize, String> {
    let mut have = 0;
    for &p in points {
        let row = from.join("points").join(format!("p{p:06}.row.json"));
        if !row.is_file() {
            continue;
        }
        have += 1;
        for ext in ["json", "row.json"] {
            let name = format!("p{p:06}.{ext}");
            let src = from.join("points").join(&name);
            if !src.is_file() {
                continue;
            }
            let bytes =
                std::fs::read(&src).map_err(|e| format!("cannot read {}: {e}", src.display()))?;
            let dst = to.join("points").join(&name);
            vdm_runtime::solution::write_atomic(&dst, &bytes)
                .map_err(|e| format!("cannot write {}: {e}", dst.display()))?;
        }
    }
    Ok(have)
}
