//! The tornado chart of a result's sensitivities: the change of the final
//! time for a 1 % increase of each parameter (dT*/dp; the objective's,
//! dJ*/dp, for a result without it), largest first, as horizontal bars
//! (red: slower, blue: faster). The final time, not J: "slower" and
//! "faster" are about T, and J's regularisation terms (control rates) are
//! not what a setup change is meant to improve. A parameter whose 1 % step
//! changes the active set is marked `!`. Parameters the problem sets or
//! optimises are left out; their effect is zero by construction. A result
//! whose solve did not end solved or acceptable (a file of an older vdm:
//! `vdm solve` no longer computes them there) says in its title that they
//! are not sensitivities of an optimum.

use super::data::Run;
use super::figures::{Curve, Dash, Figure, Note, Panel, Pen, BLUE, RED};

/// Bars drawn: the largest effects.
const BARS: usize = 15;

/// The chart of `run`'s sensitivities, if it has any.
pub fn figure(run: &Run) -> Option<Figure> {
    let of_t = run
        .sensitivities
        .iter()
        .any(|s| s.final_time_per_percent.is_some());
    let effect = |s: &vdm_runtime::solution::Sensitivity| {
        if of_t {
            s.final_time_per_percent.unwrap_or(f64::NAN)
        } else {
            s.per_percent
        }
    };
    let mut rows: Vec<_> = run
        .sensitivities
        .iter()
        .filter(|s| !s.set_by_problem && !s.optimized && effect(s).is_finite())
        .collect();
    if rows.is_empty() {
        return None;
    }
    rows.sort_by(|a, b| effect(b).abs().total_cmp(&effect(a).abs()));
    rows.truncate(BARS);
    let n = rows.len();
    let widest = rows
        .iter()
        .map(|s| effect(s).abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    for (k, s) in rows.iter().enumerate() {
        // The largest at the top.
        let y = (n - k) as f64;
        let color = if effect(s) > 0.0 { RED } else { BLUE };
        curves.push(Curve {
            points: vec![(0.0, y), (effect(s), y)],
            pen: Pen {
                color,
                width: 14,
                dash: Dash::Solid,
            },
            label: None,
        });
        notes.push(Note {
            at: (1.2 * widest, y),
            text: if s.active_set_changes > 0 {
                format!("{} !", s.key)
            } else {
                s.key.clone()
            },
        });
    }
    // The objective's unit: what `d_unit` has before the parameter's.
    let unit = rows[0].d_unit.split('/').next().unwrap_or("");
    let x_label = if of_t {
        "change of the final time for +1 % of the parameter [s]".to_string()
    } else {
        format!("change of the objective for +1 % of the parameter [{unit}]")
    };
    let y_label = if rows.iter().any(|s| s.active_set_changes > 0) {
        "parameters, largest effect at the top (!: 1 % changes the active set)"
    } else {
        "parameters, largest effect at the top"
    };
    let mut panel = Panel::new(x_label, y_label, curves);
    panel.range = Some([-1.15 * widest, 1.75 * widest, 0.3, n as f64 + 0.7]);
    panel.notes = notes;
    Some(Figure {
        name: "sensitivity",
        title: if run.status.is_success() {
            format!(
                "{}: sensitivity of the optimum (red slower, blue faster)",
                run.tag
            )
        } else {
            format!(
                "{}: NOT AN OPTIMUM (status {}): derivatives at the last iterate (red slower, blue faster)",
                run.tag, run.status
            )
        },
        grid: (1, 1),
        size: (1000, 120 + 42 * n as u32),
        panels: vec![Some(panel)],
    })
}
