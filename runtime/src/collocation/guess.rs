//! Initial guesses for the transcribed NLP: a default that needs nothing from
//! the user, and one interpolated from a previous solution (matched by name,
//! in normalised time; derivatives, algebraics and controls from its point
//! values, states and track variables from its node trajectories), falling
//! back to the default for missing names.
//!
//! Default: with a track, the vehicle runs along the centre line at the guess
//! speed (positions from `p_s(s) + w n(s)`, heading `psi_s`, speed state at the
//! guess speed, `T = length / speed`); otherwise every variable runs linearly
//! between its fixed initial and final values, or stays at the one given, or
//! at the model's start value. Derivatives are the slopes of the guessed
//! states. Every value is clamped into its bounds. Only guesses, and the
//! solver's starting point they are installed as, live here.

use crate::solution::{interpolate, OcpSolution};

use super::error::OcpError;
use super::layout::{resolve, Target};
use super::profile::Profile;
use super::spec::{Condition, FinalTime};
use super::transcribe::Transcription;

fn fixed(c: Option<&Condition>) -> Option<f64> {
    match c {
        Some(Condition::Fixed(v)) => Some(*v),
        _ => None,
    }
}

impl Transcription<'_> {
    /// The start value of variable `i` of the model: its declared `start`,
    /// but for a parameter freed as a state (`optimize p`: a state named as
    /// a parameter) the parameter's value in this problem, which is where
    /// the problem without `optimize` would be.
    fn start_value(&self, i: usize) -> f64 {
        let info = self.model.info();
        let v = &info.vars[i];
        let freed = matches!(v.kind, crate::model::VarKind::State)
            .then(|| info.params.iter().position(|q| q.name == v.name))
            .flatten();
        match freed {
            Some(k) => self.params[k],
            None => v.start,
        }
    }

    /// The default guess of the final time.
    pub(crate) fn time_guess(&self) -> f64 {
        let track_t = self.spec.track.as_ref().map(|ts| {
            let (s0, s1) = self.s_range(ts.track.length());
            (s1 - s0).abs() / self.spec.guess_speed
        });
        let t = match self.spec.final_time {
            FinalTime::Fixed(t) => t,
            FinalTime::Free { guess } => guess.or(track_t).unwrap_or(1.0),
            FinalTime::Bounded {
                lower,
                upper,
                guess,
            } => {
                let mid = if upper.is_finite() {
                    0.5 * (lower + upper)
                } else {
                    lower.max(1.0)
                };
                guess.or(track_t).unwrap_or(mid).clamp(lower, upper)
            }
        };
        if t.is_finite() && t > 0.0 {
            t
        } else {
            1.0
        }
    }

    /// Arc lengths at the start and the end of the default guess: the fixed
    /// values, else the guess speed times a fixed final time, else the track length.
    fn s_range(&self, length: f64) -> (f64, f64) {
        let s0 = fixed(self.spec.initial.get("s")).unwrap_or(0.0);
        let run = match self.spec.final_time {
            FinalTime::Fixed(t) => self.spec.guess_speed * t,
            _ => length,
        };
        let s1 = fixed(self.spec.terminal.get("s")).unwrap_or(s0 + run);
        (s0, s1)
    }

    /// Linear between fixed initial and final values, else the one given, else `fallback`.
    fn profile(&self, name: &str, tau: f64, fallback: f64) -> f64 {
        let a = fixed(self.spec.initial.get(name));
        let b = fixed(self.spec.terminal.get(name));
        match (a, b) {
            (Some(a), Some(b)) => a + (b - a) * tau,
            (Some(a), None) => a,
            (None, Some(b)) => b,
            (None, None) => fallback,
        }
    }

    /// The spatial formulation's speed profile (see `profile.rs`).
    pub(crate) fn spatial_profile(&self) -> Option<Profile> {
        let sp = self.spec.spatial.as_ref()?;
        let len = self.fixed_final_time;
        let v_start = sp
            .speed
            .as_ref()
            .and_then(|n| fixed(self.spec.initial.get(n)));
        Some(match &sp.profile {
            Some(p) => Profile::quasi_steady(
                &sp.track,
                sp.s0,
                len,
                p,
                v_start,
                !self.spec.periodic.is_empty(),
            ),
            None => Profile::constant(len, self.spec.guess_speed),
        })
    }

    /// The default value at normalised `tau` in the spatial formulation: the
    /// profile's speed and time along the centre line.
    fn spatial_value(&self, name: &str, tau: f64, start: f64, prev_v: Option<f64>) -> f64 {
        let (Some(sp), Some(pr)) = (&self.spec.spatial, &self.speed_profile) else {
            return self.profile(name, tau, start);
        };
        let x = tau * self.fixed_final_time;
        let (v, t) = pr.at(x);
        let v = prev_v.unwrap_or(v);
        let f = sp.track.frame(sp.s0 + x);
        if name == sp.time {
            t
        } else if sp.speed.as_deref() == Some(name) || name == sp.velocity[3] {
            v
        } else if name == sp.velocity[0] {
            v * f.psi.cos()
        } else if name == sp.velocity[1] {
            v * f.psi.sin()
        } else if name == sp.velocity[2] {
            v * f.kappa
        } else {
            let speed = sp.speed.as_deref();
            self.profile(name, tau, self.with_speed(name, start, speed, v))
        }
    }

    /// A model's start value of a speed (m/s) or an angular speed (rad/s),
    /// scaled by the guessed speed `v` over the start value of the speed
    /// state `speed`: the start values describe one consistent operating
    /// point (wheel speeds with the car's speed), which the guess moves along.
    fn with_speed(&self, name: &str, start: f64, speed: Option<&str>, v: f64) -> f64 {
        let info = self.model.info();
        let v0 = speed
            .and_then(|n| info.var_index(n))
            .map(|i| info.vars[i].start)
            .filter(|s| s.is_finite() && *s > 0.0);
        let unit = info
            .var_index(name)
            .map(|i| info.vars[i].unit.as_ref())
            .unwrap_or("");
        match v0 {
            Some(v0) if start != 0.0 && (unit == "rad/s" || unit == "m/s") => start * v / v0,
            _ => start,
        }
    }

    /// The default value of a non-derivative target at normalised time `tau`.
    /// `prev_v` is the car's speed in a previous solution, which speeds the
    /// model's start values scale with instead of the guess's (or in the
    /// spatial formulation the profile's) speed.
    fn default_value_at(
        &self,
        t: Target,
        name: &str,
        tau: f64,
        start: f64,
        prev_v: Option<f64>,
    ) -> f64 {
        let Some(ts) = &self.spec.track else {
            return self.spatial_value(name, tau, start, prev_v);
        };
        let (s0, s1) = self.s_range(ts.track.length());
        let s = s0 + (s1 - s0) * tau;
        let w = self.profile("w", tau, 0.0);
        let tm = self.track.as_ref();
        match t {
            Target::S => s,
            Target::W => w,
            Target::State(i) if tm.map(|m| m.xi) == Some(i) => {
                let f = ts.track.frame(s);
                f.p[0] + w * f.n[0]
            }
            Target::State(i) if tm.map(|m| m.yi) == Some(i) => {
                let f = ts.track.frame(s);
                f.p[1] + w * f.n[1]
            }
            _ if ts.heading.as_deref() == Some(name) => ts.track.heading(s),
            _ if ts.speed.as_deref() == Some(name) => self.spec.guess_speed,
            _ => {
                let v = prev_v.unwrap_or(self.spec.guess_speed);
                let start = self.with_speed(name, start, ts.speed.as_deref(), v);
                self.profile(name, tau, start)
            }
        }
    }

    /// The default initial guess (see the module documentation).
    pub fn default_guess(&self) -> Vec<f64> {
        self.guess_with(None)
    }

    /// A guess interpolated from `prev` (by variable name, in normalised time);
    /// names `prev` lacks take their default guess.
    pub fn guess_from(&self, prev: &OcpSolution) -> Vec<f64> {
        self.guess_with(Some(prev))
    }

    fn guess_with(&self, prev: Option<&OcpSolution>) -> Vec<f64> {
        let info = self.model.info();
        let lay = &self.layout;
        let mut x = vec![0.0; lay.n];
        let axis = if self.spec.spatial.is_some() {
            "s"
        } else {
            "time"
        };
        let prev_tau: Option<Vec<f64>> = prev.and_then(|p| {
            let t = p.trajectory(axis)?;
            let (first, last) = (*t.first()?, *t.last()?);
            (last > first).then(|| t.iter().map(|v| (v - first) / (last - first)).collect())
        });
        let prev_pt_tau: Option<Vec<f64>> = prev.and_then(|p| {
            let t = p.at_points(axis)?;
            let first = *p.trajectory(axis)?.first()?;
            let last = *p.trajectory(axis)?.last()?;
            (last > first).then(|| t.iter().map(|v| (v - first) / (last - first)).collect())
        });
        // Derivatives, algebraics and controls read the previous point values
        // where it has them: on the same midpoint grid they are exact, where
        // the node trajectories would smooth them twice (onto the nodes, then
        // back) and average each piecewise-constant control with the next.
        // The node values of a midpoint solution on another grid are read
        // through its points (the mean of each two neighbours, with the two
        // end nodes): the model saw only those, and a stiff mode (tyre
        // slip, wheel spin on intervals of metres) leaves the nodes
        // alternating about them, which interpolating the nodes themselves
        // would carry onto the new points. Its derivatives at the points
        // alternate with the nodes, so the new points' derivatives are the
        // new nodes' differences instead, which the new relations hold
        // exactly. On its own grid nodes and derivatives are taken as they
        // are: there they reproduce its points exactly.
        // Its own grid: its nodes are this grid's mesh (a mesh along the
        // track of the same size but another rule is another grid); only a
        // midpoint grid is asked, whose nodes are its mesh.
        let same_grid = prev_tau
            .as_deref()
            .is_some_and(|t| self.grid.has_mesh(Some(t)));
        let midpoint_prev = prev.is_some_and(|p| {
            p.scheme == super::spec::Scheme::Midpoint
                && (self.spec.scheme != super::spec::Scheme::Midpoint || !same_grid)
        });
        // The node values of a quantity `prev` has at its points (its
        // derivatives, algebraics, controls and outputs), carried from those
        // points: the result file evaluates its outputs at the nodes, which
        // the points seen by its model do not reproduce.
        let node_values = |p: &OcpSolution, name: &str| -> Option<Vec<f64>> {
            let nodes = p.trajectory(name)?;
            match (
                name != axis,
                p.at_points(name),
                p.at_points(axis),
                p.trajectory(axis),
            ) {
                (true, Some(vals), Some(tp), Some(tn)) if vals.len() == tp.len() => Some(
                    tn.iter()
                        .map(|&t| super::extract::to_node(tp, vals, t))
                        .collect(),
                ),
                _ => Some(nodes.to_vec()),
            }
        };
        // Those node trajectories through the points, once for all.
        let (mid_tau, mid_vals): (Option<Vec<f64>>, Vec<Vec<f64>>) = match (prev, &prev_tau) {
            (Some(p), Some(tau)) if midpoint_prev => (
                Some(through_midpoints(tau)),
                p.trajectories
                    .iter()
                    .map(|c| through_midpoints(&node_values(p, &c.name).unwrap_or_default()))
                    .collect(),
            ),
            _ => (None, Vec::new()),
        };
        let from_prev = |name: &str, tau: f64, t: Target| -> Option<f64> {
            let p = prev?;
            if midpoint_prev && matches!(t, Target::Deriv(_)) {
                // From the differences of the new nodes instead.
                return None;
            }
            let at_point = matches!(t, Target::Deriv(_) | Target::Alg(_) | Target::Control(_));
            let v = match (at_point, p.at_points(name), prev_pt_tau.as_ref()) {
                (true, Some(vals), Some(pt)) => interpolate(pt, vals, tau),
                _ if midpoint_prev => {
                    let c = p.trajectories.iter().position(|c| c.name == name)?;
                    interpolate(mid_tau.as_ref()?, &mid_vals[c], tau)
                }
                _ => interpolate(prev_tau.as_ref()?, &node_values(p, name)?, tau),
            };
            v.is_finite().then_some(v)
        };
        let has_track = self.spec.track.is_some();
        // The car's speed, whose value in `prev` the speeds that `prev`
        // lacks scale with (wheel speeds from a kinematic solution).
        let speed = match (&self.spec.spatial, &self.spec.track) {
            (Some(sp), _) => sp.speed.as_deref(),
            (None, Some(ts)) => ts.speed.as_deref(),
            (None, None) => None,
        };
        let mut names: Vec<String> = info.vars.iter().map(|v| v.name.to_string()).collect();
        if has_track {
            names.extend(["s".to_string(), "w".to_string()]);
        }
        let mut derivs = Vec::new();
        for name in &names {
            let Ok(t) = resolve(info, has_track, "guess", name) else {
                continue;
            };
            let start = super::layout::v_index(info, t)
                .map(|i| self.start_value(i))
                .unwrap_or(0.0);
            for (g, tau) in lay.instances(t, &self.grid) {
                let v = match (t, from_prev(name, tau, t)) {
                    (_, Some(v)) => v,
                    (Target::Deriv(i), None) => {
                        derivs.push((g, i, tau));
                        continue;
                    }
                    (_, None) => {
                        let v = speed.and_then(|n| from_prev(n, tau, Target::State(0)));
                        self.default_value_at(t, name, tau, start, v)
                    }
                };
                x[g] = v;
            }
        }
        let t_guess = match (self.layout.t_idx, prev.map(|p| p.final_time)) {
            (Some(_), Some(tp)) if tp.is_finite() && tp > 0.0 => tp,
            _ => self.time_guess(),
        };
        if let Some(ti) = lay.t_idx {
            x[ti] = t_guess;
        }
        let t_now = if lay.t_idx.is_some() {
            t_guess
        } else {
            self.fixed_final_time
        };
        let sn_tau = &self.grid.sn_tau;
        for (g, i, tau) in derivs {
            let j = sn_tau
                .partition_point(|&s| s <= tau)
                .clamp(1, sn_tau.len() - 1);
            let (a, b) = if sn_tau[j - 1] == tau && j >= 2 {
                (j - 2, j)
            } else {
                (j - 1, j)
            };
            let dx = x[lay.x(b, i)] - x[lay.x(a, i)];
            x[g] = dx / ((sn_tau[b] - sn_tau[a]) * t_now);
        }
        for (g, v) in x.iter_mut().enumerate() {
            if !v.is_finite() {
                *v = 0.0;
            }
            if self.x_lower[g].is_finite() && *v < self.x_lower[g] {
                *v = self.x_lower[g];
            }
            if self.x_upper[g].is_finite() && *v > self.x_upper[g] {
                *v = self.x_upper[g];
            }
        }
        x
    }
}

impl Transcription<'_> {
    /// Sets the starting point of the solver (length: the number of NLP variables).
    pub fn set_initial_point(&mut self, x: Vec<f64>) -> Result<(), OcpError> {
        if x.len() != self.layout.n {
            return Err(OcpError::Invalid(format!(
                "initial point of length {}, expected {}",
                x.len(),
                self.layout.n
            )));
        }
        self.initial_guess = x;
        Ok(())
    }

    /// The current starting point of the solver.
    pub fn initial_point_values(&self) -> &[f64] {
        &self.initial_guess
    }
}

/// Node values (or the nodes' normalised times) as a midpoint scheme's
/// points see them: the first node, the mean of every two neighbours, the
/// last node.
fn through_midpoints(vals: &[f64]) -> Vec<f64> {
    let n = vals.len();
    if n < 3 {
        return vals.to_vec();
    }
    let mut v = Vec::with_capacity(n + 1);
    v.push(vals[0]);
    v.extend(vals.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    v.push(vals[n - 1]);
    v
}
