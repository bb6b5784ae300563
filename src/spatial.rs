//! A problem in the spatial formulation (`independent s;`): its time-domain
//! [`OcpSpec`] rewritten for the model the compiler's spatial pass makes
//! (`vdm_codegen::spatial`).
//!
//! The horizon is the arc length from `initial s` (default 0) to `final s`
//! (default one track length on), fixed, so the spec's final time becomes
//! that length; the time is a state starting at 0, and `final_time` in the
//! objective is its final value. Conditions on the heading `psi` become
//! conditions on the relative heading `xi = psi - psi_s(s)`; `time = T` and
//! `time in [a, b]` become final conditions on the time state. The mesh
//! follows the problem's `mesh` rule (`checked::MeshRule`): on a segment
//! track a node on every join of two pieces (where the curvature jumps),
//! the intervals shared among the pieces by length (plus L times their
//! turning); on a CSV centre line intervals of equal length plus L times
//! their turning (L = 50 m by default). This module only rewrites values:
//! it reads no file and solves nothing.

use vdm_codegen::spatial::names;
use vdm_dsl::checked::{self, MeshRule, Program};
use vdm_runtime::collocation::{
    Condition, FinalTime, ObjectiveTerm, OcpSpec, SpatialSpec, SpeedProfile,
};
use vdm_runtime::track::Track;

/// The heading state of a model in the spatial formulation.
pub const HEADING: &str = "psi";

fn take_fixed(map: &mut std::collections::BTreeMap<String, Condition>, name: &str) -> Option<f64> {
    match map.remove(name) {
        Some(Condition::Fixed(v)) => Some(v),
        _ => None,
    }
}

fn shifted(c: Condition, by: f64) -> Condition {
    match c {
        Condition::Fixed(v) => Condition::Fixed(v - by),
        Condition::Bounded { lower, upper } => Condition::Bounded {
            lower: lower - by,
            upper: upper - by,
        },
        Condition::Free => Condition::Free,
    }
}

/// The mesh on `[s0, s1]` with `n` intervals by `rule`
/// (`checked::MeshRule`): on a curve (a centre line from a CSV file)
/// intervals of equal measure `ds + L |dpsi|` ([`Track::equidistributed_mesh`]),
/// `None` (equal lengths) for [`MeshRule::Uniform`]; on a track with
/// breakpoints, a node on each breakpoint inside the horizon and the
/// intervals shared among the pieces in proportion to their lengths, plus
/// `L` times their turning with [`MeshRule::Turning`] (at least one each;
/// largest remainders first), each piece's share of equal intervals; `None`
/// with fewer intervals than pieces (which [`apply`] refuses).
pub fn mesh(track: &Track, s0: f64, s1: f64, n: usize, rule: MeshRule) -> Option<Vec<f64>> {
    let turning = match rule {
        MeshRule::Uniform => 0.0,
        MeshRule::Turning(l) => l,
    };
    let mut cuts = track.breakpoints_between(s0, s1);
    if cuts.is_empty() {
        return (turning > 0.0).then(|| track.equidistributed_mesh(s0, s1, n, turning));
    }
    if cuts.len() + 1 > n {
        return None;
    }
    let len = s1 - s0;
    cuts.insert(0, s0);
    cuts.push(s1);
    let pieces: Vec<f64> = cuts.windows(2).map(|w| w[1] - w[0]).collect();
    let k = pieces.len();
    let weight: Vec<f64> = cuts
        .windows(2)
        .map(|w| w[1] - w[0] + turning * track.turning_between(w[0], w[1]))
        .collect();
    let total: f64 = weight.iter().sum();
    let share: Vec<f64> = weight.iter().map(|l| l / total * n as f64).collect();
    let mut counts: Vec<usize> = share.iter().map(|x| (x.floor() as usize).max(1)).collect();
    while counts.iter().sum::<usize>() > n {
        let i = (0..k).filter(|&i| counts[i] > 1).max_by(|&a, &b| {
            (counts[a] as f64 - share[a]).total_cmp(&(counts[b] as f64 - share[b]))
        })?;
        counts[i] -= 1;
    }
    while counts.iter().sum::<usize>() < n {
        let i = (0..k).max_by(|&a, &b| {
            (share[a] - counts[a] as f64).total_cmp(&(share[b] - counts[b] as f64))
        })?;
        counts[i] += 1;
    }
    let mut out = Vec::with_capacity(n + 1);
    for (p, &c) in counts.iter().enumerate() {
        for j in 0..c {
            out.push((cuts[p] - s0 + pieces[p] * j as f64 / c as f64) / len);
        }
    }
    out.push(1.0);
    out[0] = 0.0;
    Some(out)
}

/// Rewrites `spec` (built in time by `problem::ocp_spec`) for problem `pr`
/// in the spatial formulation.
pub fn apply(spec: &mut OcpSpec, program: &Program, pr: &checked::Problem) -> Result<(), String> {
    let m = &program.models[pr.model];
    let ts = spec
        .track
        .take()
        .ok_or_else(|| "`independent s` needs a track".to_string())?;
    let track = ts.track;
    let s0 = take_fixed(&mut spec.initial, "s").unwrap_or(0.0);
    let s1 = take_fixed(&mut spec.terminal, "s").unwrap_or(s0 + track.length());
    let len = s1 - s0;
    if !(len.is_finite() && len > 0.0) {
        return Err(format!(
            "the horizon from s = {} m to s = {} m is empty: `final s` must be greater than `initial s`",
            checked::metres(s0),
            checked::metres(s1)
        ));
    }
    // Only a closed curve repeats its lap beyond its ends; pieces and open
    // curves continue as straight lines there, which is no track.
    if !track.covers(s0, s1) {
        return Err(format!(
            "the horizon from s = {} m to s = {} m leaves the track, which runs from s = 0 m to s = {} m (only a closed track from a CSV file repeats beyond its ends)",
            checked::metres(s0),
            checked::metres(s1),
            checked::metres(track.length())
        ));
    }
    let time = names::TIME.to_string();
    match spec.final_time {
        FinalTime::Fixed(t) => {
            spec.terminal.insert(time.clone(), Condition::Fixed(t));
        }
        FinalTime::Bounded { lower, upper, .. } => {
            spec.terminal
                .insert(time.clone(), Condition::Bounded { lower, upper });
        }
        FinalTime::Free { .. } => {}
    }
    spec.final_time = FinalTime::Fixed(len);
    spec.initial.insert(time.clone(), Condition::Fixed(0.0));
    for (map, s) in [(&mut spec.initial, s0), (&mut spec.terminal, s1)] {
        if let Some(c) = map.remove(HEADING) {
            map.insert(
                names::REL_HEADING.to_string(),
                shifted(c, track.frame(s).psi),
            );
        }
    }
    for term in &mut spec.objective {
        if let ObjectiveTerm::FinalTime { weight } = *term {
            *term = ObjectiveTerm::Final {
                state: time.clone(),
                weight,
            };
        }
    }
    if let Some(list) = &pr.periodic {
        if !track.is_circuit() {
            return Err("`periodic` needs a closed track".to_string());
        }
        if let Err(laps) = checked::whole_laps(len, track.length()) {
            return Err(checked::periodic_horizon_message(len, track.length(), laps));
        }
        let (x, y) = pr
            .track
            .as_ref()
            .map(|(_, x, y)| (x.as_str(), y.as_str()))
            .unwrap_or(("X", "Y"));
        let rename = |n: &str| {
            if n == HEADING {
                names::REL_HEADING.to_string()
            } else {
                n.to_string()
            }
        };
        spec.periodic = if list.is_empty() {
            m.states
                .iter()
                .map(|v| v.name.as_str())
                .filter(|n| *n != x && *n != y)
                .map(rename)
                .chain(std::iter::once(names::OFFSET.to_string()))
                .collect()
        } else {
            list.iter().map(|n| rename(n)).collect()
        };
        spec.periodic.sort();
        spec.periodic.dedup();
    }
    // A piece with no interval of its own is sampled at no collocation
    // point, or only at the curvature of its neighbour: with fewer intervals
    // than pieces a stadium's arcs vanish and its lap takes 24 us.
    let pieces = 1 + track.breakpoints_between(s0, s1).len();
    if spec.intervals < pieces {
        return Err(format!(
            "a grid of {} intervals cannot give each of the {pieces} pieces of the track from s = {s0:.3} m to s = {s1:.3} m an interval of its own (the mesh puts a node where the curvature jumps): use at least {pieces}",
            spec.intervals
        ));
    }
    let rule = pr
        .mesh
        .unwrap_or_else(|| MeshRule::default_for(track.points().is_some()));
    spec.mesh = mesh(&track, s0, s1, spec.intervals, rule);
    let speed = m
        .states
        .iter()
        .any(|v| v.name == "u")
        .then(|| "u".to_string());
    let profile = pr
        .guess_profile
        .map(|[lateral, accel, brake]| SpeedProfile {
            lateral,
            accel,
            brake,
            top_speed: spec.guess_speed,
        });
    spec.spatial = Some(SpatialSpec {
        track,
        s0,
        offset: names::OFFSET.to_string(),
        time,
        inputs: names::INPUTS.map(String::from),
        speed,
        velocity: [
            "Xdot".to_string(),
            "Ydot".to_string(),
            "psidot".to_string(),
            names::SDOT.to_string(),
        ],
        profile,
    });
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use vdm_runtime::track::{Piece, TrackDef};

    /// 50 m straight, a quarter circle of radius 20 m, 50 m straight.
    fn corner() -> Track {
        Track::new(TrackDef {
            start: [0.0, 0.0],
            heading: 0.0,
            pieces: vec![
                Piece::Straight { length: 50.0 },
                Piece::Arc {
                    radius: 20.0,
                    angle: std::f64::consts::FRAC_PI_2,
                },
                Piece::Straight { length: 50.0 },
            ],
            width: 10.0,
            margin: 0.75,
        })
        .expect("track")
    }

    #[test]
    fn mesh_has_a_node_on_every_join() {
        let tr = corner();
        let len = tr.length();
        let m = mesh(&tr, 0.0, len, 40, MeshRule::Uniform).expect("mesh");
        assert_eq!(m.len(), 41);
        assert!(m.windows(2).all(|w| w[0] < w[1]));
        for b in [50.0, 50.0 + 10.0 * std::f64::consts::PI] {
            assert!(
                m.iter().any(|&t| (t * len - b).abs() < 1e-9),
                "no node at {b}"
            );
        }
        assert!(mesh(&tr, 0.0, len, 2, MeshRule::Uniform).is_none());
    }

    #[test]
    fn mesh_turning_gives_the_arc_of_a_track_of_pieces_more_intervals() {
        let tr = corner();
        let len = tr.length();
        let arc = (50.0, 50.0 + 10.0 * std::f64::consts::PI);
        let in_arc = |m: &[f64]| {
            m.windows(2)
                .filter(|w| w[0] * len >= arc.0 - 1e-9 && w[1] * len <= arc.1 + 1e-9)
                .count()
        };
        let uniform = mesh(&tr, 0.0, len, 40, MeshRule::Uniform).expect("mesh");
        let turning = mesh(&tr, 0.0, len, 40, MeshRule::Turning(20.0)).expect("mesh");
        // By length the arc (31.4 of 131.4 m) gets 10 of 40; by length plus
        // 20 m a radian (62.8 of 162.8) 15.4, and the last interval by the
        // largest remainder: 16.
        assert_eq!((in_arc(&uniform), in_arc(&turning)), (10, 16));
        assert_eq!(turning.len(), 41);
        for b in [arc.0, arc.1] {
            assert!(turning.iter().any(|&t| (t * len - b).abs() < 1e-9));
        }
        // Within one straight the turning adds nothing: equal intervals.
        let one = mesh(&tr, 0.0, 50.0, 10, MeshRule::Turning(20.0)).expect("mesh");
        for (k, t) in one.iter().enumerate() {
            assert!((t - k as f64 / 10.0).abs() < 1e-12, "{one:?}");
        }
    }
}
