//! What a previous solution can give a problem as its guess, said before
//! the solve: which of the problem's variables it covers, which it lacks
//! (they get the default guess), which it holds in a form that cannot be
//! used (a trajectory of another length than its axis, or with no finite
//! value), and which of its trajectories are nothing of this problem. The
//! guess itself ([`super::Transcription::guess_from`]) uses exactly the
//! covered ones; this module reads names and lengths and changes nothing.

use crate::model::ModelInfo;
use crate::solution::OcpSolution;
use crate::track::TrackDifference;

use super::spec::OcpSpec;

/// How a solution covers a problem's variables.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GuessCoverage {
    /// The solution's model.
    pub from_model: String,
    /// The problem's model.
    pub model: String,
    /// The problem's variables it gives values to.
    pub used: Vec<String>,
    /// The problem's variables it does not have.
    pub missing: Vec<String>,
    /// The problem's variables it has in a form that cannot be used, with why.
    pub unusable: Vec<(String, String)>,
    /// Its trajectories that are no variable or output of the problem.
    pub ignored: Vec<String>,
    /// Why nothing at all can be used (no usable independent axis), if so.
    pub no_axis: Option<String>,
    /// How the solution's track differs from the problem's, if both have
    /// one and they differ (its values are placed by arc length all the same).
    pub other_track: Option<String>,
}

impl GuessCoverage {
    /// Whether nothing of the solution can be used.
    pub fn is_empty(&self) -> bool {
        self.no_axis.is_some() || self.used.is_empty()
    }
}

/// What `prev` covers of the variables of `spec` on a model described by `info`.
pub fn guess_coverage(info: &ModelInfo, spec: &OcpSpec, prev: &OcpSolution) -> GuessCoverage {
    let axis = if spec.spatial.is_some() { "s" } else { "time" };
    let mut names: Vec<String> = info.vars.iter().map(|v| v.name.to_string()).collect();
    if spec.track.is_some() {
        names.extend(["s".to_string(), "w".to_string()]);
    }
    let mut out = GuessCoverage {
        from_model: prev.model.clone(),
        model: info.name.to_string(),
        ..GuessCoverage::default()
    };
    if prev.solved_in_s() != spec.spatial.is_some() {
        let (it, this) = if spec.spatial.is_some() {
            ("time", "s")
        } else {
            ("s", "time")
        };
        out.no_axis = Some(format!(
            "it was solved in {it} and the problem is solved in {this} (its grid is in the other variable)"
        ));
        return out;
    }
    let track = spec
        .spatial
        .as_ref()
        .map(|sp| &sp.track)
        .or(spec.track.as_ref().map(|t| &t.track));
    if let (Some(a), Some(b)) = (&prev.track, track) {
        out.other_track = a.difference(b).map(|d| match d {
            TrackDifference::Length(la, lb) => {
                format!("it was solved on another track ({la:.3} m long, the problem's {lb:.3} m)")
            }
            TrackDifference::Shape { length, apart } => format!(
                "it was solved on another track as long as the problem's ({length:.3} m), whose centre line or widths are up to {apart:.3} m from it"
            ),
        });
    }
    let n_axis = match prev.trajectory(axis) {
        None => {
            out.no_axis = Some(format!("it has no `{axis}` trajectory"));
            None
        }
        Some(t) => {
            let increasing = t.len() >= 2
                && t.iter().all(|v| v.is_finite())
                && t.windows(2).all(|w| w[0] <= w[1])
                && t[t.len() - 1] > t[0];
            if !increasing {
                out.no_axis = Some(format!(
                    "its `{axis}` trajectory is not finite and increasing"
                ));
            }
            Some(t.len())
        }
    };
    for name in &names {
        if name == axis {
            continue;
        }
        match prev.trajectory(name) {
            None if prev.at_points(name).is_some() => out.used.push(name.clone()),
            None => out.missing.push(name.clone()),
            Some(v) if n_axis.is_some_and(|n| v.len() != n) => out.unusable.push((
                name.clone(),
                format!(
                    "{} values, its `{axis}` has {}",
                    v.len(),
                    n_axis.unwrap_or(0)
                ),
            )),
            Some(v) if !v.iter().any(|x| x.is_finite()) => out
                .unusable
                .push((name.clone(), "no finite value".to_string())),
            Some(_) => out.used.push(name.clone()),
        }
    }
    let known = |n: &str| {
        n == "time"
            || n == "s"
            || n == axis
            || names.iter().any(|v| v == n)
            || info.outputs.iter().any(|o| o.name == n)
    };
    out.ignored = prev
        .trajectories
        .iter()
        .map(|c| c.name.clone())
        .filter(|n| !known(n))
        .collect();
    out
}
