//! The warning of a chain's last step whose mesh cannot follow its track:
//! in the spatial formulation, an interval within which the centre line
//! turns by more than [`MAX_TURN_PER_INTERVAL`]. The chain's earlier steps
//! are coarse by design (a lap's first step on about 20 m turns by up to
//! 84 degrees an interval in Spielberg's hairpin) and only seed the next
//! one; the last step is the result the user reads. This module reads the
//! spec and the track; it changes nothing.

use vdm_runtime::collocation::{FinalTime, OcpSpec};

/// The most the centre line may turn within one interval of a result's mesh
/// (45 degrees). The reference laps' meshes of about 5 m stay below 30
/// degrees an interval; on 10 m Spielberg's and Monza's hairpins turn by 51
/// and 46 (docs/models.md: the mesh study puts Catalunya's 10 m lap 0.42 s
/// from its 5 m one).
pub(super) const MAX_TURN_PER_INTERVAL: f64 = std::f64::consts::FRAC_PI_4;

/// Curvature samples an interval (the midpoint rule on |kappa|).
const SAMPLES: usize = 16;

/// The largest turn of the centre line within one interval of `spec`'s
/// mesh (the integral of |kappa| over it, rad) with the interval's start and
/// end in s; `None` outside the spatial formulation.
pub(super) fn largest_turn(spec: &OcpSpec) -> Option<(f64, f64, f64)> {
    let sp = spec.spatial.as_ref()?;
    let FinalTime::Fixed(length) = spec.final_time else {
        return None;
    };
    let n = spec.intervals;
    let node = |k: usize| match &spec.mesh {
        Some(m) => m[k],
        None => k as f64 / n as f64,
    };
    let mut best: Option<(f64, f64, f64)> = None;
    for k in 0..n {
        let (a, b) = (sp.s0 + node(k) * length, sp.s0 + node(k + 1) * length);
        let h = (b - a) / SAMPLES as f64;
        let turn: f64 = (0..SAMPLES)
            .map(|i| sp.track.frame(a + (i as f64 + 0.5) * h).kappa.abs() * h)
            .sum();
        if best.is_none_or(|(t, _, _)| turn > t) {
            best = Some((turn, a, b));
        }
    }
    best
}

/// The warning for a last step whose mesh turns by more than
/// [`MAX_TURN_PER_INTERVAL`] within an interval.
pub(super) fn coarse_mesh_warning(spec: &OcpSpec) -> Option<String> {
    let (turn, a, b) = largest_turn(spec)?;
    (turn > MAX_TURN_PER_INTERVAL).then(|| {
        format!(
            "the mesh is coarse for the track: the centre line turns by {:.0} degrees within \
             the interval from s = {a:.1} m to {b:.1} m ({:.1} m; at most {:.0} degrees follow \
             it), so the result is a sketch of the lap: use more intervals (docs/models.md, \
             the mesh study)",
            turn.to_degrees(),
            b - a,
            MAX_TURN_PER_INTERVAL.to_degrees()
        )
    })
}
