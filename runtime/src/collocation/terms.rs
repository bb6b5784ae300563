//! Resolving the parts of a problem that name model quantities besides
//! variables: held controls (their values at every collocation point) and the
//! objective terms (weights of the model's objective rows, control-rate
//! penalties on NLP columns, Mayer terms on final states).

use super::error::OcpError;
use super::layout::{resolve, Target};
use super::spec::{HeldControl, ObjectiveTerm};
use super::transcribe::{Rate, Transcription};

/// Input `q` of the spatial formulation at arc length `s`: the centre line's
/// curvature, heading, X and Y.
pub(crate) fn track_input(track: &crate::track::Track, q: usize, s: f64) -> f64 {
    let f = track.frame(s);
    match q {
        0 => f.kappa,
        1 => f.psi,
        2 => f.p[0],
        _ => f.p[1],
    }
}

impl Transcription<'_> {
    /// The value of held control `name` at time (or arc length from the
    /// start) `t`, if it is held.
    pub(crate) fn held_at(&self, name: &str, t: f64) -> Option<f64> {
        if let Some(sp) = &self.spec.spatial {
            if let Some(q) = sp.inputs.iter().position(|n| n == name) {
                return Some(track_input(&sp.track, q, sp.s0 + t));
            }
        }
        self.spec.held.get(name).map(|h| h.value(t))
    }

    /// Values of the held controls at every point.
    pub(crate) fn held_values(&mut self) -> Result<(), OcpError> {
        let info = self.model.info();
        let (n_u, n_pt) = (self.layout.n_u, self.layout.n_pt);
        self.held_control_values = vec![f64::NAN; n_pt * n_u];
        for j in 0..n_u {
            let name = &info.vars[2 * info.n_x + info.n_z + j].name;
            if let Some(sp) = &self.spec.spatial {
                if let Some(q) = sp.inputs.iter().position(|n| n == name.as_ref()) {
                    for p in 0..n_pt {
                        let s = sp.s0 + self.grid.pt_sample[p] * self.fixed_final_time;
                        self.held_control_values[p * n_u + j] = track_input(&sp.track, q, s);
                    }
                    continue;
                }
            }
            let Some(h) = self.spec.held.get(name.as_ref()) else {
                continue;
            };
            if let HeldControl::Table { times, values } = h {
                let increasing = times.windows(2).all(|w| w[0] < w[1]);
                if times.is_empty() || times.len() != values.len() || !increasing {
                    return Err(OcpError::Invalid(format!(
                        "held control `{name}`: the table needs as many values as times, and increasing times"
                    )));
                }
            }
            if !h.is_constant() && self.fixed_final_time.is_nan() {
                return Err(OcpError::Invalid(format!(
                    "held control `{name}` varies in time, which needs a fixed final time"
                )));
            }
            for p in 0..n_pt {
                let v = h.value(self.grid.pt_sample[p] * self.fixed_final_time);
                if !v.is_finite() {
                    return Err(OcpError::Invalid(format!(
                        "held control `{name}` is not finite"
                    )));
                }
                self.held_control_values[p * n_u + j] = v;
            }
        }
        Ok(())
    }

    /// Resolves the objective terms.
    pub(crate) fn objective_terms(&mut self) -> Result<(), OcpError> {
        let info = self.model.info();
        let has_track = self.spec.track.is_some();
        for term in self.spec.objective.clone() {
            match term {
                ObjectiveTerm::FinalTime { weight } => self.final_time_weight += weight,
                ObjectiveTerm::Integral { row, weight } => {
                    let j = info.rows[info.obj_range()]
                        .iter()
                        .position(|r| r.name == row.as_str())
                        .ok_or_else(|| OcpError::WrongKind {
                            context: "objective",
                            name: row.clone(),
                            expected: "an objective row of the model",
                        })?;
                    self.integral_weights[j] += weight;
                }
                ObjectiveTerm::ControlRate { control, weight } => {
                    let Target::Control(j) = resolve(info, has_track, "objective", &control)?
                    else {
                        return Err(OcpError::WrongKind {
                            context: "objective",
                            name: control,
                            expected: "a control",
                        });
                    };
                    if let (Some(f), Some(sp)) = (self.layout.free_u[j], &self.spec.spatial) {
                        let Target::State(ti) = resolve(info, false, "spatial", &sp.time)? else {
                            continue;
                        };
                        let cols: Vec<usize> = (0..self.layout.n_cp)
                            .map(|cp| self.layout.u(cp, f))
                            .collect();
                        let (lay, grid) = (&self.layout, &self.grid);
                        let pairs = super::time_rate::pairs(&cols, self.spec.controls, |k| {
                            lay.x(grid.mesh_sn[k], ti)
                        });
                        self.time_rates
                            .push(super::time_rate::TimeRate { weight, pairs });
                    } else if let Some(f) = self.layout.free_u[j] {
                        let cols = (0..self.layout.n_cp)
                            .map(|cp| self.layout.u(cp, f))
                            .collect();
                        self.rates.push(Rate {
                            cols,
                            weight,
                            diag: vec![],
                            off: vec![],
                            tcol: vec![],
                            tt: None,
                        });
                    }
                }
                ObjectiveTerm::Final { state, weight } => {
                    let Target::State(i) = resolve(info, has_track, "objective", &state)? else {
                        return Err(OcpError::WrongKind {
                            context: "objective",
                            name: state,
                            expected: "a state",
                        });
                    };
                    self.mayer_terms
                        .push((self.layout.x(self.layout.n_sn - 1, i), weight));
                }
            }
        }
        let all = self.spec.objective.iter().map(|t| match t {
            ObjectiveTerm::FinalTime { weight }
            | ObjectiveTerm::Integral { weight, .. }
            | ObjectiveTerm::ControlRate { weight, .. }
            | ObjectiveTerm::Final { weight, .. } => *weight,
        });
        for w in all {
            if !w.is_finite() {
                return Err(OcpError::Invalid(format!("objective weight {w}")));
            }
        }
        Ok(())
    }
}
