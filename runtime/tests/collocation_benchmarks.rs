//! Problems with published optima: the brachistochrone (analytic cycloid,
//! minimum time) and Bryson-Denham (state constraint x <= l = 1/9, optimum
//! J = 1/2 int u^2 = 4/(9 l) = 4; Bryson & Ho, Applied Optimal Control,
//! section 3.11). Tolerances follow each scheme's order at the chosen N.

mod collocation_util;

use collocation_util::{double_integrator, eq, vars, Hd, TestModel};
use vdm_runtime::collocation::{
    solve, Condition, ControlInterpolation, FinalTime, ObjectiveTerm, OcpSpec, Scheme,
};
use vdm_runtime::nlp::Settings;

const G: f64 = 9.81;

/// States x, y (down), v; control theta (from the vertical).
fn brachistochrone() -> TestModel {
    fn rows(v: &[Hd], _p: &[Hd]) -> Vec<Hd> {
        let (sp, th) = (v[5], v[6]);
        vec![
            v[0] - sp * th.sin(),
            v[1] - sp * th.cos(),
            v[2] - th.cos() * G,
        ]
    }
    let mut vs = vars(&["x", "y", "v"], &[], &["theta"]);
    vs[6].lower = 0.0;
    vs[6].upper = std::f64::consts::PI;
    vs[6].start = 1.0;
    TestModel::new(
        "brachistochrone",
        (3, 0, 1),
        vs,
        vec![eq("dx"), eq("dy"), eq("dv")],
        vec![],
        rows,
    )
}

/// Analytic minimum time from rest at the origin to (xf, yf): the cycloid
/// x = R (phi - sin phi), y = R (1 - cos phi), T = phi_f sqrt(R / g).
fn cycloid_time(xf: f64, yf: f64) -> f64 {
    let ratio = |phi: f64| (phi - phi.sin()) / (1.0 - phi.cos());
    let (mut lo, mut hi) = (1e-6, 2.0 * std::f64::consts::PI - 1e-6);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ratio(mid) < xf / yf {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let phi = 0.5 * (lo + hi);
    let r = yf / (1.0 - phi.cos());
    phi * (r / G).sqrt()
}

#[test]
fn brachistochrone_matches_the_cycloid() {
    let model = brachistochrone();
    let exact = cycloid_time(2.0, 1.0);
    for (scheme, n, tol) in [
        // Order 2: error ~ C h^2 with h = T/40; orders 4 and 5: far smaller.
        (Scheme::Midpoint, 40, 3e-4),
        (Scheme::Trapezoidal, 40, 3e-4),
        (Scheme::HermiteSimpson, 40, 5e-8),
        (Scheme::Radau3, 40, 5e-8),
    ] {
        let spec = OcpSpec::new("brachistochrone", n, scheme)
            .initial("x", Condition::Fixed(0.0))
            .initial("y", Condition::Fixed(0.0))
            .initial("v", Condition::Fixed(0.0))
            .terminal("x", Condition::Fixed(2.0))
            .terminal("y", Condition::Fixed(1.0))
            .minimize(ObjectiveTerm::FinalTime { weight: 1.0 });
        let spec = OcpSpec {
            controls: ControlInterpolation::PiecewiseLinear,
            ..spec
        };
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
        let rel = (sol.final_time - exact).abs() / exact;
        eprintln!(
            "brachistochrone {scheme:?} N = {n}: T = {} (exact {exact}), rel {rel:e}, {} it",
            sol.final_time, sol.iterations
        );
        assert!(rel < tol, "{scheme:?}: T = {} vs {exact}", sol.final_time);
    }
}

#[test]
fn bryson_denham_reaches_four() {
    // The optimal control reaches -6: the control of this problem has no
    // bounds (a problem's bound narrows a declaration, never widens it).
    let mut model = double_integrator();
    let vars = model.info.vars.to_mut();
    vars[4].lower = f64::NEG_INFINITY;
    vars[4].upper = f64::INFINITY;
    let l = 1.0 / 9.0;
    let exact = 4.0 / (9.0 * l);
    for (scheme, tol) in [
        // N = 60 puts the junctions t = 1/3, 2/3 on nodes; piecewise-linear
        // controls represent the optimal control exactly; the order-2 rules'
        // quadrature of u^2 errs by O(h^2) = O(3e-4), the others by far less.
        (Scheme::Midpoint, 1e-3),
        (Scheme::Trapezoidal, 4e-3),
        (Scheme::HermiteSimpson, 1e-6),
        (Scheme::Radau3, 1e-6),
    ] {
        let spec = OcpSpec::new("bryson_denham", 60, scheme)
            .initial("pos", Condition::Fixed(0.0))
            .initial("vel", Condition::Fixed(1.0))
            .terminal("pos", Condition::Fixed(0.0))
            .terminal("vel", Condition::Fixed(-1.0))
            .bound("pos", f64::NEG_INFINITY, l)
            .minimize(ObjectiveTerm::Integral {
                row: "effort".into(),
                weight: 1.0,
            });
        let spec = OcpSpec {
            final_time: FinalTime::Fixed(1.0),
            controls: ControlInterpolation::PiecewiseLinear,
            ..spec
        };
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
        let rel = (sol.objective - exact).abs() / exact;
        eprintln!(
            "bryson-denham {scheme:?}: J = {}, rel {rel:e}, {} it",
            sol.objective, sol.iterations
        );
        assert!(rel < tol, "{scheme:?}: J = {}", sol.objective);
        let pos = sol.trajectory("pos").unwrap();
        assert!(pos.iter().all(|&p| p <= l + 1e-6));
        let top = pos.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (top - l).abs() < 1e-6,
            "{scheme:?}: the state constraint is active"
        );
    }
}
