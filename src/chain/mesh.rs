//! The warnings of a chain's last step whose mesh cannot resolve its
//! problem: in the spatial formulation, an interval within which the centre
//! line turns by more than [`MAX_TURN_PER_INTERVAL`], or a grid given on
//! the command line whose intervals are far longer than the spacing of the
//! track file's points (checked before the solve); and a solution whose
//! states ring from node to node (after it).
//! The chain's earlier steps are coarse by design (a lap's first step on
//! about 20 m turns by up to 84 degrees an interval in Spielberg's hairpin)
//! and only seed the next one; the last step is the result the user reads.
//! This module reads the spec, its track and the solution; it changes
//! nothing.

use vdm_dsl::checked::{coarse_mesh, COARSE_MESH_FACTOR};
use vdm_model::VarKind;
use vdm_runtime::collocation::{FinalTime, OcpSpec};
use vdm_runtime::model::Model;
use vdm_runtime::solution::OcpSolution;

/// The most the centre line may turn within one interval of a result's mesh
/// (45 degrees). The reference laps' meshes of about 5 m stay below 30
/// degrees an interval; on 10 m Spielberg's and Monza's hairpins turn by 51
/// and 46 (docs/models.md: the mesh study puts Catalunya's 10 m lap 0.42 s
/// from its 5 m one).
const MAX_TURN_PER_INTERVAL: f64 = std::f64::consts::FRAC_PI_4;

/// Curvature samples an interval (the midpoint rule on |kappa|).
const SAMPLES: usize = 16;

/// The largest turn of the centre line within one interval of `spec`'s
/// mesh (the integral of |kappa| over it, rad) with the interval's start and
/// end in s; `None` outside the spatial formulation.
fn largest_turn(spec: &OcpSpec) -> Option<(f64, f64, f64)> {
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

/// The warning for a last step on a grid from `--nodes` whose intervals
/// are on average more than [`COARSE_MESH_FACTOR`] times the spacing of the
/// track file's points: the checker's `coarse-mesh` warning, for a grid the
/// checker did not see.
pub(super) fn spacing_warning(spec: &OcpSpec) -> Option<String> {
    let sp = spec.spatial.as_ref()?;
    let FinalTime::Fixed(horizon) = spec.final_time else {
        return None;
    };
    let points = sp.track.points()?.points.len();
    let (length, spacing) = coarse_mesh(horizon, spec.intervals, sp.track.length(), points)?;
    Some(format!(
        "the grid's {} intervals are {length:.1} m long on average, and the track file's \
             points {spacing:.1} m apart: the curvature between the nodes is not seen, and the \
             result is a lap of a simpler track (use intervals of at most {:.0} m)",
        spec.intervals,
        COARSE_MESH_FACTOR * spacing
    ))
}

/// A state whose node values reverse at least this much of their change
/// at every node on average (the mean second difference over the mean
/// first difference: 2 for a pure alternation, 0 for a straight line) ...
const RINGING_RATIO: f64 = 1.8;

/// ... with a mean change between neighbours of at least this part of its
/// range: a stiff mode ringing from node to node, not rounding. The
/// trapezoidal scheme's last iterates on the four-wheel laps of Brands
/// Hatch and Catalunya have the yaw rate at 1.97 / 1.96 and 0.23 / 0.22;
/// the solved laps and corner90 results measured (midpoint, Hermite-Simpson,
/// Radau, and corner90 in the trapezoidal scheme) stay at or below 1.49
/// (Monza, midpoint) with changes of 1-2 % of the range. The chains' coarse
/// first steps may ring (Catalunya's single-track step on 20 m: the yaw
/// rate at 1.88 and 0.10), which is one more reason to check the last step
/// alone.
const RINGING_STEP: f64 = 0.05;

/// The warning for a last step whose solution rings: the states of `sol`
/// (of `model`) that alternate from node to node, the worst first.
pub(super) fn ringing_warning(model: &dyn Model, sol: &OcpSolution) -> Option<String> {
    let mut ringing: Vec<(f64, &str)> = model
        .info()
        .vars
        .iter()
        .filter(|v| v.kind == VarKind::State)
        .filter_map(|v| {
            let x = sol.trajectory(&v.name)?;
            let (ratio, step) = alternation(x)?;
            (ratio > RINGING_RATIO && step > RINGING_STEP).then_some((ratio, v.name.as_ref()))
        })
        .collect();
    ringing.sort_by(|a, b| b.0.total_cmp(&a.0));
    let names: Vec<String> = ringing.iter().map(|(_, n)| format!("`{n}`")).collect();
    let (verb, most) = match names.len() {
        0 => return None,
        1 => ("alternates", String::new()),
        _ => ("alternate", format!(" ({} most)", names[0])),
    };
    Some(format!(
        "the solution rings: {} {verb} from node to node{most}, a stiff mode that the {} \
         scheme does not damp on intervals this long (the radau3 scheme, L-stable, damps it; \
         shorter intervals resolve it)",
        names.join(", "),
        sol.scheme
    ))
}

/// The mean second difference of `x` over its mean first difference, and
/// the mean first difference over the range; `None` for fewer than three
/// values or a constant.
fn alternation(x: &[f64]) -> Option<(f64, f64)> {
    if x.len() < 3 {
        return None;
    }
    let range = x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        - x.iter().copied().fold(f64::INFINITY, f64::min);
    let d1: f64 = x.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (x.len() - 1) as f64;
    let d2: f64 = x
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .sum::<f64>()
        / (x.len() - 2) as f64;
    (range > 0.0 && d1 > 0.0 && range.is_finite()).then(|| (d2 / d1, d1 / range))
}

#[cfg(test)]
mod tests {
    use super::alternation;

    #[test]
    fn an_alternation_is_two_and_a_line_zero() {
        let zigzag: Vec<f64> = (0..20)
            .map(|k| if k % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let (ratio, step) = alternation(&zigzag).unwrap();
        assert!((ratio - 2.0).abs() < 1e-12 && (step - 1.0).abs() < 1e-12);
        let line: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let (ratio, step) = alternation(&line).unwrap();
        assert!(ratio.abs() < 1e-12 && (step - 1.0 / 19.0).abs() < 1e-12);
        assert_eq!(alternation(&[1.0, 1.0, 1.0]), None);
    }
}
