//! `vdm compare A.json B.json`: where and by how much two solutions differ
//! (final time, objective, every common trajectory, peak values, braking and
//! full-throttle phases), aligned on the track's arc length when both have one
//! and on normalised time otherwise; B is interpolated onto A's grid, on the
//! stretch both grids cover.
//!
//! Trajectories that one file lacks, holds with a length other than its
//! grid's, or holds with values that are not finite (none, or some: a
//! diverged result's `null`s), are listed as not compared with the reason
//! (never as a difference of zero). The table of the largest differences
//! ranks them by `rel`, the largest |B - A| over a scale that a nearly
//! constant trajectory cannot shrink to nothing ([`rel_scale`]); its peaks
//! are taken on the common stretch too. Two results on different tracks
//! (their `track` keys), or one solved in `s` and one in time, are compared
//! all the same, under a warning. When
//! both solutions have the arc length `s` and the time, the time difference
//! along the track `t_B(s) - t_A(s)` is reported: its value at the end, and
//! where it is won or lost, in sectors of a fixed length (`--sector`) and in
//! the sections between the points where it changes trend (`--min-swing`);
//! `--plot DIR` draws it (see [`super::plot::delta`]).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use vdm_runtime::solution::{interpolate, OcpSolution};
use vdm_runtime::track::TrackDifference;

use vdm::params::format_number;

use super::plot::delta::{self, Section};
use super::plot::Format;

/// Arguments of `vdm compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The first solution (e.g. the open differential).
    a: PathBuf,
    /// The second solution (e.g. the limited-slip differential).
    b: PathBuf,
    /// How many of the most different trajectories to list.
    ///
    /// They are ranked by `rel`: the largest |B - A| on the common stretch
    /// divided by the largest of A's range there, B's range there, a tenth
    /// of the largest |value| of either there, and 1e-3 (in the variable's
    /// unit), so that a trajectory that is nearly constant (a pedal held at
    /// 0 or 1) is measured against its size, not ranked first for a
    /// percentage of billions. `max diff`, `rel`, `peak A` and `peak B` (the
    /// values of largest magnitude) are all taken on the common stretch.
    #[arg(long, default_value_t = 12)]
    top: usize,
    /// Length of the sectors of the time-difference table (m; default 200,
    /// or a fifth of a stretch shorter than 1 km); the stretch is cut into
    /// the whole number of equal sectors nearest to it.
    #[arg(long, value_name = "M", value_parser = sector_length, allow_negative_numbers = true)]
    sector: Option<f64>,
    /// The smallest swing of the time difference (s) that starts a new
    /// section of the trend table; smaller wiggles stay inside a section.
    #[arg(
        long,
        default_value_t = 0.002,
        value_name = "SECONDS",
        value_parser = swing,
        allow_negative_numbers = true
    )]
    min_swing: f64,
    /// Draw the time difference along s (and the two speed traces) into DIR.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Which files `--plot` writes.
    #[arg(long, value_enum, default_value_t = Format::Both, requires = "plot")]
    format: Format,
}

/// A number of the command line; `what` names what it should be.
fn number(s: &str, what: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| format!("`{s}` is not a number; expected {what}"))
}

/// `--sector`: a finite length above zero (m); anything else is a usage
/// error of the command line.
fn sector_length(s: &str) -> Result<f64, String> {
    let what = "a finite sector length above 0 (m)";
    match number(s, what)? {
        v if v.is_finite() && v > 0.0 => Ok(v),
        v => Err(format!("{} is not {what}", format_number(v))),
    }
}

/// `--min-swing`: a finite swing of zero or more (s).
fn swing(s: &str) -> Result<f64, String> {
    let what = "a finite swing of 0 s or more";
    match number(s, what)? {
        v if v.is_finite() && v >= 0.0 => Ok(v),
        v => Err(format!("{} is not {what}", format_number(v))),
    }
}

/// The smallest scale of the `rel` column, in the variable's unit: a
/// difference is never divided by less, so that two trajectories that are
/// both zero up to the solver's tolerance (1e-7 apart) differ by 0.01 %,
/// not by 100 %.
const REL_FLOOR: f64 = 1e-3;

/// The scale `rel` divides the largest difference by: the larger range of
/// A and B, a tenth of the largest magnitude, or [`REL_FLOOR`], whichever
/// is largest (all on the common stretch).
fn rel_scale(range_a: f64, range_b: f64, magnitude: f64) -> f64 {
    range_a.max(range_b).max(0.1 * magnitude).max(REL_FLOOR)
}

/// How the tracks of `a` and `b` (their `track` keys) differ, if they do
/// ([`Track::difference`](vdm_runtime::track::Track::difference)).
fn track_difference(
    a: &vdm_runtime::track::Track,
    b: &vdm_runtime::track::Track,
) -> Option<String> {
    Some(match a.difference(b)? {
        TrackDifference::Length(la, lb) => format!("A's is {la:.3} m long, B's {lb:.3} m"),
        TrackDifference::Shape { length, apart } => format!(
            "both are {length:.3} m long, but their centre lines or widths are up to {apart:.3} m apart"
        ),
    })
}

/// Warnings when the two results are not of the same kind: on different
/// tracks (their `track` keys), or solved in different independent
/// variables (one in arc length `s`, one in time).
fn mismatches(sa: &OcpSolution, sb: &OcpSolution) -> Vec<String> {
    let mut out = Vec::new();
    match (&sa.track, &sb.track) {
        (Some(ta), Some(tb)) => {
            if let Some(why) = track_difference(ta, tb) {
                out.push(format!(
                    "A ({}) and B ({}) are on different tracks ({why}): the tables put \
                     different places side by side at the same s",
                    sa.problem, sb.problem
                ));
            }
        }
        (Some(_), None) | (None, Some(_)) => {
            let (with, without) = if sa.track.is_some() {
                ("A", "B")
            } else {
                ("B", "A")
            };
            out.push(format!(
                "only {with}'s file records its track (`track` key), {without}'s does not: \
                 whether both are on the same track cannot be checked"
            ));
        }
        (None, None) => {}
    }
    let (spa, spb) = (sa.solved_in_s(), sb.solved_in_s());
    if spa != spb {
        let (s, t) = if spa { ("A", "B") } else { ("B", "A") };
        out.push(format!(
            "the independent variables differ: {s} is solved in arc length s (`independent s`), \
             {t} in time: the grids and d/dt against d/ds are not alike"
        ));
    }
    out
}

fn read(p: &Path) -> Result<OcpSolution, String> {
    OcpSolution::read_json(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The abscissa both solutions are compared on: arc length, or time / T.
fn abscissa(s: &OcpSolution, use_s: bool) -> Vec<f64> {
    if use_s {
        if let Some(x) = s.trajectory("s") {
            return x.to_vec();
        }
    }
    let t = s.trajectory("time").unwrap_or(&[]);
    let tf = if s.final_time > 0.0 {
        s.final_time
    } else {
        1.0
    };
    t.iter().map(|x| x / tf).collect()
}

/// The smallest and largest value of a trajectory on the common stretch,
/// and its value of largest magnitude (`peak`).
struct Values {
    lo: f64,
    hi: f64,
    peak: f64,
}

impl Default for Values {
    fn default() -> Values {
        Values {
            lo: f64::INFINITY,
            hi: f64::NEG_INFINITY,
            peak: 0.0,
        }
    }
}

impl Values {
    fn add(&mut self, v: f64) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
        if v.abs() > self.peak.abs() {
            self.peak = v;
        }
    }

    /// `hi - lo`, 0 for no value.
    fn range(&self) -> f64 {
        if self.hi >= self.lo {
            self.hi - self.lo
        } else {
            0.0
        }
    }
}

/// Whether `x` never decreases (what [`interpolate`] needs of its table).
fn sorted(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite()) && x.windows(2).all(|w| w[1] >= w[0])
}

/// The ranges of the abscissa where `pred` holds, as text.
fn phases(x: &[f64], y: &[f64], pred: impl Fn(f64) -> bool) -> String {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (k, (&xk, &yk)) in x.iter().zip(y).enumerate() {
        match (pred(yk), start) {
            (true, None) => start = Some(xk),
            (false, Some(s0)) => {
                out.push(format!("{s0:.1}-{:.1}", x[k.saturating_sub(1)]));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s0), Some(last)) = (start, x.last()) {
        out.push(format!("{s0:.1}-{last:.1}"));
    }
    if out.is_empty() {
        "none".into()
    } else {
        out.join(", ")
    }
}

/// The names of `s`'s trajectories other than the grid's.
fn names(s: &OcpSolution) -> Vec<&str> {
    s.trajectories
        .iter()
        .map(|c| c.name.as_str())
        .filter(|n| !matches!(*n, "time" | "s"))
        .collect()
}

/// Why `values` (of the grid's length) cannot be compared, if they cannot:
/// none of them finite, or some not (a diverged or hand-edited result; a
/// non-finite value is written as `null`).
fn not_finite(tag: &str, values: &[f64]) -> Option<String> {
    let bad = values.iter().filter(|v| !v.is_finite()).count();
    if bad == 0 {
        None
    } else if bad == values.len() {
        Some(format!("{tag} has no finite value"))
    } else {
        Some(format!(
            "{tag}: {bad} of {} values not finite",
            values.len()
        ))
    }
}

/// Prints the trajectories not compared: missing in one file, with a
/// length other than the grid's, or with values that are not finite;
/// returns the names that are compared.
fn availability<'a>(sa: &'a OcpSolution, sb: &OcpSolution, na: usize, nb: usize) -> Vec<&'a str> {
    let (a, b) = (names(sa), names(sb));
    let only_a: Vec<&str> = a.iter().copied().filter(|n| !b.contains(n)).collect();
    let only_b: Vec<&str> = b.iter().copied().filter(|n| !a.contains(n)).collect();
    for (tag, list) in [("A", &only_a), ("B", &only_b)] {
        if !list.is_empty() {
            println!("only in {tag} (not compared): {}", list.join(", "));
        }
    }
    let mut bad = Vec::new();
    let mut nan = Vec::new();
    let mut ok = Vec::new();
    for n in a.iter().copied().filter(|n| b.contains(n)) {
        let ya = sa.trajectory(n).unwrap_or(&[]);
        let yb = sb.trajectory(n).unwrap_or(&[]);
        let (la, lb) = (ya.len(), yb.len());
        let mut why = Vec::new();
        if la != na {
            why.push(format!("A has {la} values on a grid of {na}"));
        }
        if lb != nb {
            why.push(format!("B has {lb} values on a grid of {nb}"));
        }
        if !why.is_empty() {
            bad.push(format!("{n} ({})", why.join("; ")));
            continue;
        }
        let why: Vec<String> = [not_finite("A", ya), not_finite("B", yb)]
            .into_iter()
            .flatten()
            .collect();
        if why.is_empty() {
            ok.push(n);
        } else {
            nan.push(format!("{n} ({})", why.join("; ")));
        }
    }
    if !bad.is_empty() {
        println!(
            "not compared, a length other than the grid's: {}",
            bad.join(", ")
        );
    }
    if !nan.is_empty() {
        println!(
            "not compared, values that are not finite: {}",
            nan.join(", ")
        );
    }
    ok
}

fn faster(gain: f64) -> &'static str {
    if gain.abs() < 5e-7 {
        "same"
    } else if gain > 0.0 {
        "A"
    } else {
        "B"
    }
}

/// `x` with a rounding error's distance from zero shown as 0 (not `-0.0`).
fn clean(x: f64) -> f64 {
    if x.abs() < 1e-9 {
        0.0
    } else {
        x
    }
}

fn table(rows: &[Section], total: f64) {
    println!(
        "  {:>7} {:>10} {:>10} {:>12} {:>12} {:>12}  faster",
        "#", "s from", "s to", "A [s]", "B [s]", "B - A [s]"
    );
    for (k, r) in rows.iter().enumerate() {
        println!(
            "  {:>7} {:>10.1} {:>10.1} {:>12.6} {:>12.6} {:>+12.6}  {}",
            k + 1,
            clean(r.from),
            clean(r.to),
            r.time_a,
            r.time_b,
            r.gain(),
            faster(r.gain())
        );
    }
    let (ta, tb): (f64, f64) = rows
        .iter()
        .fold((0.0, 0.0), |(a, b), r| (a + r.time_a, b + r.time_b));
    println!(
        "  {:>7} {:>10.1} {:>10.1} {:>12.6} {:>12.6} {:>+12.6}  {}",
        "total",
        clean(rows.first().map_or(0.0, |r| r.from)),
        clean(rows.last().map_or(0.0, |r| r.to)),
        ta,
        tb,
        total,
        faster(total)
    );
}

/// The time difference along `s`, when both solutions have `s` and `time`.
fn time_difference(sa: &OcpSolution, sb: &OcpSolution, a: &CompareArgs) {
    let get = |s: &OcpSolution, n: &str| s.trajectory(n).map(<[f64]>::to_vec);
    let (Some(s_a), Some(t_a), Some(s_b), Some(t_b)) =
        (get(sa, "s"), get(sa, "time"), get(sb, "s"), get(sb, "time"))
    else {
        return;
    };
    println!(
        "\ntime difference along the track t_B(s) - t_A(s) (B's time interpolated onto A's s):"
    );
    let d = match delta::delta(&s_a, &t_a, &s_b, &t_b) {
        Ok(d) => d,
        Err(e) => {
            println!("  not computed: {e}");
            return;
        }
    };
    let (lo, hi) = d.stretch();
    let [ca, cb] = d.covers;
    let tol = 1e-9 * (ca.1 - ca.0).abs().max(1.0);
    if (ca.0 - cb.0).abs() > tol || (ca.1 - cb.1).abs() > tol {
        println!(
            "  on the common stretch s = {lo:.3} .. {hi:.3} m (A covers {:.3} .. {:.3} m, B {:.3} .. {:.3} m)",
            ca.0, ca.1, cb.0, cb.1
        );
    }
    let end = clean(d.delta[d.delta.len() - 1]);
    println!(
        "  at s = {hi:.3} m: {end:+.6} s (final times B - A: {:+.6} s)",
        sb.final_time - sa.final_time
    );
    let (kmax, kmin) = (0..d.delta.len()).fold((0, 0), |(i, j), k| {
        (
            if d.delta[k] > d.delta[i] { k } else { i },
            if d.delta[k] < d.delta[j] { k } else { j },
        )
    });
    println!(
        "  largest {:+.6} s at s = {:.1} m, smallest {:+.6} s at s = {:.1} m",
        clean(d.delta[kmax]),
        clean(d.s[kmax]),
        clean(d.delta[kmin]),
        clean(d.s[kmin])
    );
    if d.delta[0].abs() >= 5e-7 {
        println!(
            "  at the start of the stretch: {:+.6} s (the tables count from there)",
            d.delta[0]
        );
    }
    let length = a.sector.unwrap_or(if hi - lo < 1000.0 {
        (hi - lo) / 5.0
    } else {
        200.0
    });
    if (hi - lo) / length > 10_000.0 {
        println!(
            "\nno sector table: sectors of {} m make more than 10 000 of them",
            format_number(length)
        );
    } else {
        let sectors = d.sectors(length);
        println!(
            "\nsectors of {:.1} m (time on the sector; B - A > 0: A faster there):",
            (hi - lo) / sectors.len() as f64
        );
        table(&sectors, d.total());
    }
    let trends = d.trends(a.min_swing);
    println!(
        "\nwhere the gap changes trend (sections between turning points of t_B - t_A with swings of at least {} s):",
        format_number(a.min_swing)
    );
    table(&trends, d.total());
}

fn run(a: &CompareArgs) -> Result<(), String> {
    let sa = read(&a.a)?;
    let sb = read(&a.b)?;
    for (tag, s) in [("A", &sa), ("B", &sb)] {
        println!(
            "{tag}: {} (model {}): {}, T = {:.6} s, objective {:.6}, {} iterations, {} nodes, {}",
            s.problem,
            s.model,
            s.status,
            s.final_time,
            s.objective,
            s.iterations,
            s.nodes,
            s.scheme
        );
    }
    for w in mismatches(&sa, &sb) {
        eprintln!("warning: {w}");
    }
    let dt = sb.final_time - sa.final_time;
    println!(
        "final time: B - A = {dt:+.6} s ({:+.4} %)",
        100.0 * dt / sa.final_time
    );
    let (has_a, has_b) = (sa.trajectory("s").is_some(), sb.trajectory("s").is_some());
    if has_a != has_b {
        return Err(
            "one solution has a track (`s`) and the other has not; they cannot be aligned".into(),
        );
    }
    let mut use_s = has_a;
    if use_s && !sorted(sb.trajectory("s").unwrap_or(&[])) {
        println!(
            "note: B's arc length `s` is not finite everywhere or decreases somewhere along its grid: compared on t/T"
        );
        use_s = false;
    }
    let label = if use_s { "s [m]" } else { "t/T" };
    let (xa, xb) = (abscissa(&sa, use_s), abscissa(&sb, use_s));
    let mut common = availability(&sa, &sb, xa.len(), xb.len());
    let (spa, spb) = (sa.solved_in_s(), sb.solved_in_s());
    if spa != spb {
        // der(x) is dx/dt of a result in time and dx/ds of one in s.
        let ders: Vec<&str> = common
            .iter()
            .copied()
            .filter(|n| n.starts_with("der("))
            .collect();
        common.retain(|n| !n.starts_with("der("));
        if !ders.is_empty() {
            let (t, s) = if spa { ("B", "A") } else { ("A", "B") };
            println!(
                "not compared, d/dt in {t} (solved in time) and d/ds in {s} (solved in s): {}",
                ders.join(", ")
            );
        }
    }
    let (lo, hi) = match (xa.first(), xa.last(), xb.first(), xb.last()) {
        (Some(a0), Some(a1), Some(b0), Some(b1)) => (a0.max(*b0), a1.min(*b1)),
        _ => (f64::NAN, f64::NAN),
    };
    let tol = 1e-9
        * (xa.last().unwrap_or(&1.0) - xa.first().unwrap_or(&0.0))
            .abs()
            .max(1e-9);
    let inside: Vec<usize> = (0..xa.len())
        .filter(|&k| xa[k] >= lo - tol && xa[k] <= hi + tol)
        .collect();
    let unusable: Vec<&str> = [("A", &xa), ("B", &xb)]
        .into_iter()
        .filter(|(_, x)| x.iter().any(|v| !v.is_finite()))
        .map(|(tag, _)| tag)
        .collect();
    if !unusable.is_empty() {
        let grid = if use_s { "arc length `s`" } else { "`time`" };
        println!(
            "\nthe {grid} of {} has values that are not finite: no trajectory compared",
            unusable.join(" and ")
        );
    } else if hi.is_nan() || lo.is_nan() || hi <= lo || inside.is_empty() {
        println!(
            "\nthe grids do not overlap (A: {label} = {:.3} .. {:.3}, B: {:.3} .. {:.3}): no trajectory compared",
            xa.first().unwrap_or(&f64::NAN),
            xa.last().unwrap_or(&f64::NAN),
            xb.first().unwrap_or(&f64::NAN),
            xb.last().unwrap_or(&f64::NAN)
        );
    } else {
        let partial = inside.len() < xa.len()
            || xb.first().is_some_and(|b| *b < lo - tol)
            || xb.last().is_some_and(|b| *b > hi + tol);
        if partial {
            println!("\ncompared on the common stretch {label} = {lo:.3} .. {hi:.3} only");
        }
        let mut rows = Vec::new();
        for name in &common {
            let (Some(ya), Some(yb)) = (sa.trajectory(name), sb.trajectory(name)) else {
                continue;
            };
            let (mut worst, mut at) = (0.0f64, xa[inside[0]]);
            let (mut va, mut vb) = (Values::default(), Values::default());
            for &k in &inside {
                let ybk = interpolate(&xb, yb, xa[k]);
                let d = ybk - ya[k];
                va.add(ya[k]);
                vb.add(ybk);
                if d.abs() > worst.abs() {
                    worst = d;
                    at = xa[k];
                }
            }
            // B's own nodes on the stretch: its extremes between A's nodes.
            for (x, y) in xb.iter().zip(yb) {
                if *x >= lo - tol && *x <= hi + tol {
                    vb.add(*y);
                }
            }
            let scale = rel_scale(va.range(), vb.range(), va.peak.abs().max(vb.peak.abs()));
            let rel = worst.abs() / scale;
            let unit = sa.unit(name).unwrap_or("").to_string();
            rows.push((rel, name, unit, worst, at, va.peak, vb.peak));
        }
        rows.sort_by(|p, q| q.0.total_cmp(&p.0));
        println!(
            "\nlargest differences (B - A, on {label}; every column on the common stretch; \
             rel = |max diff| / max(range of A, range of B, |peak| / 10, {}), see --help):",
            format_number(REL_FLOOR)
        );
        println!(
            "{:<16} {:>12} {:>10} {:>10} {:>14} {:>14}",
            "variable", "max diff", "at", "rel", "peak A", "peak B"
        );
        for (rel, name, unit, worst, at, pa, pb) in rows.iter().take(a.top) {
            println!(
                "{:<16} {:>12.4e} {:>10.2} {:>9.2}% {:>14.4e} {:>14.4e}  {unit}",
                name,
                worst,
                at,
                100.0 * rel,
                pa,
                pb
            );
        }
    }
    for (pedal, what, pred) in [
        (
            "b",
            "braking (b > 0.05)",
            (|v: f64| v > 0.05) as fn(f64) -> bool,
        ),
        ("a", "full throttle (a > 0.95)", |v| v > 0.95),
    ] {
        if let (Some(pa), Some(pb)) = (sa.trajectory(pedal), sb.trajectory(pedal)) {
            let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
            let usable = unusable.is_empty() && pa.len() == xa.len() && pb.len() == xb.len();
            if usable && finite(pa) && finite(pb) {
                println!(
                    "\n{what} on {label}:\n  A: {}\n  B: {}",
                    phases(&xa, pa, pred),
                    phases(&xb, pb, pred)
                );
            }
        }
    }
    if has_a {
        time_difference(&sa, &sb, a);
    }
    if let Some(dir) = &a.plot {
        let written =
            super::plot::delta_plot(&[a.a.as_path(), a.b.as_path()], [sa, sb], dir, a.format)?;
        println!("\nwrote {} files:", written.len());
        for w in &written {
            println!("  {}", w.display());
        }
    }
    Ok(())
}

/// Runs `vdm compare`.
pub fn compare(a: CompareArgs) -> ExitCode {
    match run(&a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
