//! Minimum-time double integrator (rest to rest over distance 1, |u| <= 1):
//! T = 2 for every scheme, and an unreachable final condition reports
//! infeasibility with the last iterate.

mod collocation_util;

use collocation_util::double_integrator;
use vdm_runtime::collocation::{solve, Condition, FinalTime, ObjectiveTerm, OcpSpec, Scheme};
use vdm_runtime::nlp::Settings;

fn rest_to_rest(scheme: Scheme, n: usize) -> OcpSpec {
    OcpSpec::new("min_time", n, scheme)
        .initial("pos", Condition::Fixed(0.0))
        .initial("vel", Condition::Fixed(0.0))
        .terminal("pos", Condition::Fixed(1.0))
        .terminal("vel", Condition::Fixed(0.0))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 })
}

#[test]
fn minimum_time_is_two_for_every_scheme() {
    let model = double_integrator();
    // N even: the switch at t = 1 falls on a mesh node, so piecewise-constant
    // bang-bang control is exact and every scheme integrates it exactly.
    for scheme in Scheme::ALL {
        let spec = rest_to_rest(scheme, 20);
        let sol = solve(
            &model,
            &spec,
            &Settings::default(),
            None,
            &mut std::io::sink(),
        )
        .unwrap();
        assert_eq!(
            sol.status,
            vdm_runtime::solution::SolveStatus::Solved,
            "{scheme:?}"
        );
        assert!(
            (sol.final_time - 2.0).abs() < 1e-6,
            "{scheme:?}: T = {}",
            sol.final_time
        );
        assert!((sol.objective - 2.0).abs() < 1e-6, "{scheme:?}");
        let u = sol.trajectory("u").unwrap();
        assert_eq!(u.len(), 21);
        assert!(
            u[..10].iter().all(|&v| (v - 1.0).abs() < 1e-4),
            "{scheme:?}: {u:?}"
        );
        assert!(
            u[10..].iter().all(|&v| (v + 1.0).abs() < 1e-4),
            "{scheme:?}: {u:?}"
        );
        let pos = sol.trajectory("pos").unwrap();
        assert!((pos[10] - 0.5).abs() < 1e-6, "{scheme:?}");
        assert_eq!(sol.scheme, scheme);
    }
}

#[test]
fn unreachable_final_condition_reports_infeasibility() {
    let model = double_integrator();
    let mut spec = rest_to_rest(Scheme::Midpoint, 20);
    spec.final_time = FinalTime::Fixed(1.0);
    spec.objective.clear();
    let sol = solve(
        &model,
        &spec,
        &Settings::default(),
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    assert!(
        matches!(sol.status.name(), "infeasible" | "restoration_failed"),
        "status {}",
        sol.status
    );
    assert!(!sol.is_solved());
    assert_eq!(sol.trajectory("pos").map(|p| p.len()), Some(21));
    assert!(sol.statistics.constraint_violation > 1e-3);
    assert!(sol
        .trajectory("u")
        .unwrap()
        .iter()
        .all(|u| u.is_finite() && u.abs() <= 1.0 + 1e-6));
}
