//! Equality rows of a transcription that no unknown is left to satisfy
//! ([`crate::nlp::unmatched_equalities`]), described in the model's names:
//! variables fixed by equal bounds, fixed boundary values or a scheme with
//! more collocation points than a held control has values can leave a part
//! of the problem with more equations than unknowns. Such rows are
//! dependent at every point, the KKT matrix is singular but for its
//! regularisation, and the solver may crawl or stall; the message says
//! which rows, so that the user can free what over-determines them. This
//! module reads the transcription; it changes nothing.

use std::fmt;

use crate::nlp::{unmatched_equalities, Problem};

use super::transcribe::Transcription;

/// The equality rows with no unknown of their own, grouped by what they are.
#[derive(Clone, Debug, PartialEq)]
pub struct DependentRows {
    /// How many equality rows a maximum matching leaves without an unknown
    /// (the structural rank deficiency of the equality rows).
    pub count: usize,
    /// The equality rows of the transcription.
    pub equalities: usize,
    /// The independent variable: `time`, or `s` in the spatial formulation.
    pub axis: &'static str,
    /// Each kind of row among them (`equation `eq3``, `periodic condition
    /// on `w``): how many, and the first and last place along the horizon.
    pub groups: Vec<(String, usize, f64, f64)>,
}

impl fmt::Display for DependentRows {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "the equality rows are dependent at every point: {} of {} have no unknown of their own \
             (that part of the problem has more equations than free unknowns; a variable fixed by \
             equal bounds or by a fixed initial or final value counts as a constant), among them ",
            self.count, self.equalities
        )?;
        for (k, (row, n, first, last)) in self.groups.iter().enumerate() {
            if k > 0 {
                write!(f, ", ")?;
            }
            match n {
                1 => write!(f, "{row} ({} = {first:.4})", self.axis)?,
                _ => write!(
                    f,
                    "{row} ({n} rows, {} = {first:.4} ... {last:.4})",
                    self.axis
                )?,
            }
        }
        write!(
            f,
            "; the solver can only regularise such rows and may crawl or stall: free a fixed \
             variable, loosen an equal bound to a narrow band, or use a scheme with fewer \
             collocation points an interval"
        )
    }
}

impl Transcription<'_> {
    /// The equality rows left without an unknown (see the module docs);
    /// `None` when the equality rows have full structural rank.
    pub fn dependent_rows(&self) -> Option<DependentRows> {
        let rows = unmatched_equalities(self);
        if rows.is_empty() {
            return None;
        }
        let m = self.g_lower.len();
        let equalities = (0..m)
            .filter(|&r| self.g_lower[r] == self.g_upper[r])
            .count();
        let mut x = vec![0.0; self.num_variables()];
        self.initial_point(&mut x);
        let horizon = self.final_time_at(&x);
        let mut groups: Vec<(String, usize, f64, f64)> = Vec::new();
        for &r in &rows {
            let (row, _) = self.describe_row(r);
            let at = self.row_tau(r) * horizon;
            match groups.iter_mut().find(|g| g.0 == row) {
                Some(g) => {
                    g.1 += 1;
                    g.2 = g.2.min(at);
                    g.3 = g.3.max(at);
                }
                None => groups.push((row, 1, at, at)),
            }
        }
        groups.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        Some(DependentRows {
            count: rows.len(),
            equalities,
            axis: if self.spec.spatial.is_some() {
                "s"
            } else {
                "time"
            },
            groups,
        })
    }
}
