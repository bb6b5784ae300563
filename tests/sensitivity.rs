//! Sensitivities of the optimum (dJ*/dp from the KKT point) against
//! central differences of re-solves, on corner90_lsd: the model's
//! parameters (mass, grip, power, drag) and one that enters the problem's
//! boundary conditions too (the wheel radius: `initial omega = u / R`).

use std::path::PathBuf;

use vdm::{OcpSolution, Options};

fn corner90() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm")
}

/// The optimal objective of corner90_lsd with `key` at `value`, solved from
/// `from` (the stated problem alone, warm).
fn objective_at(from: &OcpSolution, key: &str, value: f64, dir: &std::path::Path) -> f64 {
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
    sol.objective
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
        let up = objective_at(&sol, key, s.value + h, &dir);
        let down = objective_at(&sol, key, s.value - h, &dir);
        let fd = (up - down) / (2.0 * h);
        let rel = (s.d_objective - fd).abs() / fd.abs();
        eprintln!(
            "{key}: dJ/dp {:.6e}, central difference {fd:.6e}, {rel:.1e}",
            s.d_objective
        );
        assert!(
            rel < 1e-3,
            "{key}: {} against {fd} ({rel:e})",
            s.d_objective
        );
    }
}
