//! The tornado chart of a result's sensitivities: the change of the
//! objective for a 1 % increase of each parameter, largest first, as
//! horizontal bars (red: slower, blue: faster). Parameters the problem sets
//! or optimises are left out; their effect is zero by construction.

use super::data::Run;
use super::figures::{Curve, Dash, Figure, Note, Panel, Pen, BLUE, RED};

/// Bars drawn: the largest effects.
const BARS: usize = 15;

/// The chart of `run`'s sensitivities, if it has any.
pub fn figure(run: &Run) -> Option<Figure> {
    let mut rows: Vec<_> = run
        .sensitivities
        .iter()
        .filter(|s| !s.set_by_problem && !s.optimized && s.per_percent.is_finite())
        .collect();
    if rows.is_empty() {
        return None;
    }
    rows.sort_by(|a, b| b.per_percent.abs().total_cmp(&a.per_percent.abs()));
    rows.truncate(BARS);
    let n = rows.len();
    let widest = rows
        .iter()
        .map(|s| s.per_percent.abs())
        .fold(0.0, f64::max)
        .max(1e-300);
    let mut curves = Vec::new();
    let mut notes = Vec::new();
    for (k, s) in rows.iter().enumerate() {
        // The largest at the top.
        let y = (n - k) as f64;
        let color = if s.per_percent > 0.0 { RED } else { BLUE };
        curves.push(Curve {
            points: vec![(0.0, y), (s.per_percent, y)],
            pen: Pen {
                color,
                width: 14,
                dash: Dash::Solid,
            },
            label: None,
        });
        notes.push(Note {
            at: (1.2 * widest, y),
            text: s.key.clone(),
        });
    }
    // The objective's unit: what `d_unit` has before the parameter's.
    let unit = rows[0].d_unit.split('/').next().unwrap_or("");
    let mut panel = Panel::new(
        format!("change of the objective for +1 % of the parameter [{unit}]"),
        "parameters, largest effect at the top",
        curves,
    );
    panel.range = Some([-1.15 * widest, 1.75 * widest, 0.3, n as f64 + 0.7]);
    panel.notes = notes;
    Some(Figure {
        name: "sensitivity",
        title: format!(
            "{}: sensitivity of the optimum (red slower, blue faster)",
            run.tag
        ),
        grid: (1, 1),
        size: (1000, 120 + 42 * n as u32),
        panels: vec![Some(panel)],
    })
}
