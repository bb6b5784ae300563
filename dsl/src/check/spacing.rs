//! `intervals every L [after L1, L2, ...];`: the grids of a spatial problem
//! given by the longest interval along the track instead of by their number.
//! Each grid gets `ceil(horizon / L)` intervals, so no interval is longer
//! than `L` on average (the mesh rule then lays them, shorter in the
//! bends). The counts are fixed here, when the horizon is known, and the
//! rest of the checker and the runtime see only counts.
//!
//! This module reads the statement and writes `intervals` and
//! `intervals_after` of the checked problem; it does not lay the mesh.

use super::problem::M;
use super::{const_value, Globals};
use crate::ast::{self, ProblemItemKind};
use crate::checked;
use crate::diagnostic::Diagnostic;
use crate::source::Span;

/// The most intervals a grid may have (as `intervals N`).
const MAX_INTERVALS: f64 = 1_000_000.0;

/// The lengths of `intervals every`, as checked: the final grid's and the
/// coarser grids' (in the order written, longest first).
pub(super) struct Spacing {
    /// The statement.
    pub span: Span,
    /// The final grid's longest interval (m).
    pub every: f64,
    /// The coarser grids' (m), each longer than the next.
    pub after: Vec<f64>,
}

/// The problem's `intervals every` statement, if its grid is given so (the
/// first `intervals` statement wins, as for the count form) and its lengths
/// are right (each wrong one has its error).
pub(super) fn read(
    g: &Globals,
    diags: &mut Vec<Diagnostic>,
    items: &[&ast::ProblemItem],
) -> Option<Spacing> {
    let first = items.iter().find(|it| {
        matches!(
            it.kind,
            ProblemItemKind::Intervals { .. } | ProblemItemKind::IntervalsEvery { .. }
        )
    });
    let it = first?;
    let ProblemItemKind::IntervalsEvery { every, after } = &it.kind else {
        return None;
    };
    let what = "the length of an interval";
    let mut length = |e: &ast::Expr| {
        let (v, _) = const_value(g, diags, e, Some(M), what)?;
        if v.is_finite() && v > 0.0 {
            Some(v)
        } else {
            diags.push(Diagnostic::BadValue {
                span: e.span,
                message: format!("{what} must be a positive length, found {v} m"),
            });
            None
        }
    };
    let every_v = length(every);
    let after_v: Vec<Option<f64>> = after.iter().map(&mut length).collect();
    let every = every_v?;
    let after = after_v.into_iter().collect::<Option<Vec<_>>>()?;
    let mut longest_first = after.clone();
    longest_first.push(every);
    if longest_first.windows(2).any(|w| w[0] <= w[1]) {
        diags.push(Diagnostic::BadValue {
            span: it.span,
            message: "`intervals every L after L1, L2` needs L1 > L2 > ... > L: the grids solved first are coarser".into(),
        });
        return None;
    }
    Some(Spacing {
        span: it.span,
        every,
        after,
    })
}

/// Sets the problem's grids from the horizon's length `horizon` (m).
pub(super) fn counts(
    diags: &mut Vec<Diagnostic>,
    spacing: &Spacing,
    horizon: f64,
    cp: &mut checked::Problem,
) {
    // The intervals of at most `l`: a whole multiple of `l` (to rounding)
    // gets that many, not one more.
    let n = |l: f64| ((horizon / l) * (1.0 - 1e-12)).ceil().max(1.0);
    let all: Vec<f64> = spacing
        .after
        .iter()
        .chain(std::iter::once(&spacing.every))
        .map(|&l| n(l))
        .collect();
    if all.iter().any(|&k| k > MAX_INTERVALS) {
        diags.push(Diagnostic::BadValue {
            span: spacing.span,
            message: format!(
                "intervals of at most {} m on a horizon of {} m are more than {MAX_INTERVALS} intervals",
                spacing.every,
                checked::metres(horizon)
            ),
        });
        return;
    }
    if let Some(w) = all.windows(2).find(|w| w[0] >= w[1]) {
        diags.push(Diagnostic::BadValue {
            span: spacing.span,
            message: format!(
                "two grids of `intervals every` have {} intervals each on the horizon of {} m: make their lengths further apart",
                w[1],
                checked::metres(horizon)
            ),
        });
        return;
    }
    cp.intervals = n(spacing.every) as usize;
    cp.intervals_after = all[..all.len() - 1].iter().map(|&k| k as usize).collect();
}
