//! `vdm compare A.json B.json`: where and by how much two solutions differ
//! (final time, objective, every common trajectory, peak values, braking and
//! full-throttle phases), aligned on the track's arc length when both have one
//! and on normalised time otherwise.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use vdm_runtime::solution::{interpolate, OcpSolution};

/// Arguments of `vdm compare`.
#[derive(Args)]
pub struct CompareArgs {
    /// The first solution (e.g. the open differential).
    a: PathBuf,
    /// The second solution (e.g. the limited-slip differential).
    b: PathBuf,
    /// How many of the most different trajectories to list.
    #[arg(long, default_value_t = 12)]
    top: usize,
}

fn read(p: &PathBuf) -> Result<OcpSolution, String> {
    OcpSolution::read_json(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The abscissa both solutions are compared on: arc length, or time / T.
fn abscissa(s: &OcpSolution) -> (Vec<f64>, &'static str) {
    if let Some(x) = s.trajectory("s") {
        return (x.to_vec(), "s [m]");
    }
    let t = s.trajectory("time").unwrap_or(&[]);
    let tf = if s.final_time > 0.0 {
        s.final_time
    } else {
        1.0
    };
    (t.iter().map(|x| x / tf).collect(), "t/T")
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

/// Runs `vdm compare`.
pub fn compare(a: CompareArgs) -> ExitCode {
    let (sa, sb) = match (read(&a.a), read(&a.b)) {
        (Ok(x), Ok(y)) => (x, y),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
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
    let dt = sb.final_time - sa.final_time;
    println!(
        "final time: B - A = {dt:+.6} s ({:+.4} %)",
        100.0 * dt / sa.final_time
    );
    let (xa, label) = abscissa(&sa);
    let (xb, label_b) = abscissa(&sb);
    if label != label_b {
        eprintln!("error: one solution has a track and the other has not; they cannot be aligned");
        return ExitCode::FAILURE;
    }
    let mut rows = Vec::new();
    for col in &sa.trajectories {
        if matches!(col.name.as_str(), "time" | "s") {
            continue;
        }
        let Some(yb) = sb.trajectory(&col.name) else {
            continue;
        };
        if yb.len() != xb.len() || col.values.len() != xa.len() {
            continue;
        }
        let (mut worst, mut at, mut lo, mut hi) = (0.0f64, 0.0, f64::INFINITY, f64::NEG_INFINITY);
        for (x, ya) in xa.iter().zip(&col.values) {
            let d = interpolate(&xb, yb, *x) - ya;
            lo = lo.min(*ya);
            hi = hi.max(*ya);
            if d.abs() > worst.abs() {
                worst = d;
                at = *x;
            }
        }
        let range = (hi - lo).abs().max(1e-12);
        let peak = |v: &[f64]| {
            v.iter()
                .fold(0.0f64, |m, x| if x.abs() > m.abs() { *x } else { m })
        };
        rows.push((
            worst.abs() / range,
            col.name.clone(),
            col.unit.clone(),
            worst,
            at,
            peak(&col.values),
            peak(yb),
        ));
    }
    rows.sort_by(|p, q| q.0.total_cmp(&p.0));
    println!("\nlargest differences (B - A, on {label}; relative to A's range):");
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
    for (pedal, what, pred) in [
        (
            "b",
            "braking (b > 0.05)",
            (|v: f64| v > 0.05) as fn(f64) -> bool,
        ),
        ("a", "full throttle (a > 0.95)", |v| v > 0.95),
    ] {
        if let (Some(pa), Some(pb)) = (sa.trajectory(pedal), sb.trajectory(pedal)) {
            println!(
                "\n{what} on {label}:\n  A: {}\n  B: {}",
                phases(&xa, pa, pred),
                phases(&xb, pb, pred)
            );
        }
    }
    ExitCode::SUCCESS
}
