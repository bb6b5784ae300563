//! Which rows of the transcription are violated most at a point: each by
//! the model's name of its row (or the state of its relation, the track or
//! boundary row), with where along the horizon it lies and by how much. A
//! failed or slow solve is read from it: "the `vx` relation at s = 1234 m"
//! says more than "inf_pr 6.5e3". This module reads the transcription and
//! evaluates its rows; it changes nothing.

use crate::nlp::Problem;

use super::transcribe::Transcription;

/// One violated row of the transcription.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// What the row is, in the model's names: "equation `fz_fl`",
    /// "collocation relation of `vx`", "boundary condition on `vx`" ...
    pub row: String,
    /// The independent variable: `time`, or `s` in the spatial formulation.
    pub axis: &'static str,
    /// Where along the horizon it lies, in the independent variable (a
    /// relation: the middle of its nodes).
    pub at: f64,
    /// By how much the row leaves its bounds, in the row's own unit.
    pub amount: f64,
    /// That unit (empty when dimensionless or not known).
    pub unit: String,
    /// The same in the solver's scaling of the row (its nominal magnitude;
    /// what the ranking uses, so that rows of different units compare).
    pub scaled: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} at {} = {:.4}: off by {:.3e}",
            self.row, self.axis, self.at, self.amount
        )?;
        if !self.unit.is_empty() {
            write!(f, " {}", self.unit)?;
        }
        if self.scaled != self.amount {
            write!(f, " ({:.3e} of its nominal size)", self.scaled)?;
        }
        Ok(())
    }
}

impl Transcription<'_> {
    /// The `k` rows violated most at `x` (NLP variables), ranked by their
    /// violation in the solver's row scaling (over their nominal size;
    /// unscaled when the problem turns scaling off); empty when the rows
    /// cannot be evaluated there or none is violated.
    pub fn largest_violations(&mut self, x: &[f64], k: usize) -> Vec<Violation> {
        let m = self.g_lower.len();
        let mut g = vec![0.0; m];
        if x.len() != self.layout.n || self.constraints(x, &mut g).is_err() {
            return Vec::new();
        }
        let scale = &self.g_scale;
        let mut found: Vec<(usize, f64, f64)> = (0..m)
            .filter_map(|r| {
                let amount = (self.g_lower[r] - g[r]).max(g[r] - self.g_upper[r]);
                (amount > 0.0).then(|| (r, amount, amount * scale[r]))
            })
            .collect();
        found.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
        found.truncate(k);
        let horizon = self.final_time_at(x);
        let axis = if self.spec.spatial.is_some() {
            "s"
        } else {
            "time"
        };
        found
            .into_iter()
            .map(|(r, amount, scaled)| {
                let (row, unit) = self.describe_row(r);
                Violation {
                    row,
                    axis,
                    at: self.row_tau(r) * horizon,
                    amount,
                    unit,
                    scaled,
                }
            })
            .collect()
    }

    /// What row `r` is, by the model's names, and its unit: a model row's
    /// own, a relation's state's, metres for a track row, the pinned
    /// variable's for a boundary or periodic row.
    pub(super) fn describe_row(&self, r: usize) -> (String, String) {
        let (lay, info) = (&self.layout, self.model.info());
        let per_off = lay.bc_off + self.boundary_vars.len();
        if r < lay.rel_off {
            let row = &info.rows[r % lay.n_mc];
            let kind = if r % lay.n_mc < lay.n_x + lay.n_z {
                "equation"
            } else {
                "constraint"
            };
            (format!("{kind} `{}`", row.name), row.unit.to_string())
        } else if r < lay.tr_row_off {
            let state = &info.vars[lay.n_x + (r - lay.rel_off) % lay.n_x];
            (
                format!("collocation relation of `{}`", state.name),
                state.unit.to_string(),
            )
        } else if r < lay.bc_off {
            let axis = if (r - lay.tr_row_off) % 2 == 0 {
                "x"
            } else {
                "y"
            };
            (
                format!("track row ({axis} of the car on the track's frame)"),
                "m".into(),
            )
        } else {
            let (what, g) = if r < per_off {
                ("boundary", self.boundary_vars[r - lay.bc_off])
            } else {
                ("periodic", self.periodic[r - per_off].0)
            };
            let unit = self
                .variable_index(g)
                .map(|i| info.vars[i].unit.to_string())
                .unwrap_or_default();
            (
                format!("{what} condition on {}", self.variable_name(g)),
                unit,
            )
        }
    }

    /// The model's name of the NLP variable `g` (a state, derivative,
    /// algebraic unknown or control; the track's unknowns; the final time).
    fn variable_name(&self, g: usize) -> String {
        let lay = &self.layout;
        if Some(g) == lay.t_idx {
            return "the final time".into();
        }
        if let Some(o) = lay.tr_off.filter(|&o| g >= o && g < o + 2 * lay.n_sn) {
            return if (g - o) % 2 == 0 { "`s`" } else { "`w`" }.into();
        }
        match self.variable_index(g) {
            Some(i) => format!("`{}`", self.model.info().vars[i].name),
            None => format!("unknown {g}"),
        }
    }

    /// The entry of the model's `v` that the NLP variable `g` is an
    /// instance of; `None` for the track's unknowns and the final time.
    fn variable_index(&self, g: usize) -> Option<usize> {
        let lay = &self.layout;
        // `v` is `der(x)`, `x`, `z`, `u`; a point holds `der(x)` then `z`.
        if g < lay.pt_off {
            Some(lay.n_x + (g - lay.x_off) % lay.n_x)
        } else if g < lay.u_off {
            let i = (g - lay.pt_off) % (lay.n_x + lay.n_z);
            Some(if i < lay.n_x { i } else { lay.n_x + i })
        } else if g < lay.u_off + lay.n_cp * lay.n_uf {
            let f = (g - lay.u_off) % lay.n_uf;
            let j = lay.free_u.iter().position(|&u| u == Some(f))?;
            Some(2 * lay.n_x + lay.n_z + j)
        } else {
            None
        }
    }

    /// The normalised time of row `r`: its point's, its relation's (the mean
    /// of its nodes'), its state node's; a boundary or periodic row: 0.
    pub(super) fn row_tau(&self, r: usize) -> f64 {
        let lay = &self.layout;
        if r < lay.rel_off {
            self.grid.pt_tau[r / lay.n_mc]
        } else if r < lay.tr_row_off {
            self.grid.relation_tau((r - lay.rel_off) / lay.n_x)
        } else if r < lay.bc_off {
            self.grid.sn_tau[(r - lay.tr_row_off) / 2]
        } else {
            0.0
        }
    }
}
