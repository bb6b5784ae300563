//! Sensitivities of the optimum (dJ*/dp from the KKT point, dT*/dp from
//! the first-order change of the solution) against central differences of
//! re-solves, on corner90_lsd: the model's parameters (mass, grip, power,
//! drag) and one that enters the problem's boundary conditions too (the
//! wheel radius: `initial omega = u / R`); and dT*/dp against its exact
//! value on a cart whose J != T (tests/fixtures/cart_reg.vdm).

use std::path::PathBuf;

use vdm::{OcpSolution, Options};

fn corner90() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm")
}

/// The optimal objective and final time of corner90_lsd with `key` at
/// `value`, solved from `from` (the stated problem alone, warm).
fn optimum_at(from: &OcpSolution, key: &str, value: f64, dir: &std::path::Path) -> (f64, f64) {
    let (group, name) = key.split_once('.').unwrap();
    let file = dir.join(format!("{key}-{value:e}.toml"));
    std::fs::write(&file, format!("[{group}]\n{name} = {value:e}\n")).unwrap();
    let opts = Options {
        params: Some(file),
        guess: Some(from.clone()),
        settings: vdm::runtime::nlp::Settings {
            tol: 1e-10,
            ..Options::default().settings
        },
        ..Options::default()
    };
    let out = vdm::solve(corner90(), "corner90_lsd", &vdm_models::Models, &opts).unwrap();
    let sol = out.solution.unwrap();
    assert_eq!(sol.status, vdm::SolveStatus::Solved, "{key} = {value}");
    (sol.objective, sol.final_time)
}

#[test]
fn sensitivities_of_corner90_lsd_match_central_differences_of_re_solves() {
    let opts = Options {
        sensitivities: true,
        ..Options::default()
    };
    let out = vdm::solve(corner90(), "corner90_lsd", &vdm_models::Models, &opts).unwrap();
    let sol = out.solution.unwrap();
    // One entry per parameter of four_wheel_lsd, each finite.
    assert!(sol.sensitivities.len() > 30, "{}", sol.sensitivities.len());
    assert!(sol.sensitivities.iter().all(|s| s.d_objective.is_finite()));
    let dir = std::env::temp_dir().join(format!("vdm-sens-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for key in ["chassis.m", "tyre.mu_0", "engine.Pn", "aero.Cx", "wheel.R"] {
        let s = sol
            .sensitivities
            .iter()
            .find(|s| s.key == key)
            .unwrap_or_else(|| panic!("{key}"));
        let h = 1e-3 * s.value.abs();
        let up = optimum_at(&sol, key, s.value + h, &dir);
        let down = optimum_at(&sol, key, s.value - h, &dir);
        let fd = (up.0 - down.0) / (2.0 * h);
        let rel = (s.d_objective - fd).abs() / fd.abs();
        let dt = s.d_final_time.expect("dT/dp of a free final time");
        let fd_t = (up.1 - down.1) / (2.0 * h);
        let rel_t = (dt - fd_t).abs() / fd_t.abs();
        eprintln!(
            "{key}: dJ/dp {:.6e}, central difference {fd:.6e}, {rel:.1e}; dT/dp {dt:.6e}, central difference {fd_t:.6e}, {rel_t:.1e}; active-set changes at 1 %: {}",
            s.d_objective, s.active_set_changes
        );
        assert!(
            rel < 1e-3,
            "{key}: {} against {fd} ({rel:e})",
            s.d_objective
        );
        // A step of 0.1 % (the differences') keeps the active set even
        // where 1 % may not: the first-order change holds.
        assert!(rel_t < 1e-3, "{key}: dT/dp {dt} against {fd_t} ({rel_t:e})");
    }
}

/// The cart of tests/fixtures/cart_reg.vdm: T* scales as sqrt(dist /
/// amax) with the control penalty too, so dT*/d(amax) = -T / (2 amax) and
/// dT*/d(dist) = T / (2 dist), where dJ*/dp is J's (J != T).
#[test]
fn final_time_sensitivities_of_a_regularised_cart_are_exact() {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/cart_reg.vdm");
    let opts = Options {
        sensitivities: true,
        ..Options::default()
    };
    let out = vdm::solve(&file, "cart_reg", &vdm::NoModels, &opts).unwrap();
    let sol = out.solution.unwrap();
    assert_eq!(sol.status, vdm::SolveStatus::Solved);
    let (t, j) = (sol.final_time, sol.objective);
    assert!(j - t > 1e-2, "J = {j}, T = {t}: the penalty counts");
    let get = |key: &str| sol.sensitivities.iter().find(|s| s.key == key).unwrap();
    for (key, want_t, want_j) in [("amax", -t / 2.0, -j / 2.0), ("dist", t / 2.0, j / 2.0)] {
        let s = get(key);
        let dt = s.d_final_time.unwrap();
        let (rel_t, rel_j) = (
            (dt - want_t).abs() / want_t.abs(),
            (s.d_objective - want_j).abs() / want_j.abs(),
        );
        eprintln!(
            "cart {key}: dT/dp {dt:.9e} (exact {want_t:.9e}, {rel_t:.1e}), dJ/dp {:.9e} (exact {want_j:.9e}, {rel_j:.1e})",
            s.d_objective
        );
        assert!(rel_t < 1e-5, "{key}: dT/dp {dt} against {want_t}");
        assert!(
            rel_j < 1e-5,
            "{key}: dJ/dp {} against {want_j}",
            s.d_objective
        );
        assert_eq!(
            s.active_set_changes, 0,
            "{key}: scaling keeps the active set"
        );
        assert!(dt != s.d_objective);
    }
}
