//! Sensitivities of the optimum (dJ*/dp from the KKT point, dT*/dp from
//! the first-order change of the solution) against central differences of
//! re-solves, on corner90_lsd: the model's parameters (mass, grip, power,
//! drag) and one that enters the problem's boundary conditions too (the
//! wheel radius: `initial omega = u / R`); and dT*/dp against its exact
//! value on a cart whose J != T (tests/fixtures/cart_reg.vdm). None at the
//! last iterate of a solve that did not converge (they would be
//! derivatives of nothing), and none, said so, for a model without
//! parameters.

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

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vdm-sensitivity-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `vdm ARGS`: exit code, standard output, standard error.
fn vdm_cli(args: &[&std::ffi::OsStr]) -> (Option<i32>, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `vdm solve FIXTURE --problem P --sensitivities --quiet --out OUT EXTRA...`.
fn solve_cli(
    file: &str,
    problem: &str,
    out: &std::path::Path,
    extra: &[&str],
) -> (Option<i32>, String, String) {
    let f = fixture(file);
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "solve".as_ref(),
        f.as_os_str(),
        "--problem".as_ref(),
        problem.as_ref(),
        "--sensitivities".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(std::ffi::OsStr::new));
    vdm_cli(&args)
}

fn read_json(p: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

#[test]
fn a_solve_that_does_not_converge_has_no_sensitivities() {
    let dir = scratch("failed");
    let out = dir.join("fail.json");
    let (code, stdout, stderr) = solve_cli("cart_reg.vdm", "cart_reg", &out, &["--max-iter", "2"]);
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    assert!(
        stderr.contains(
            "warning: no sensitivities: the solve ended max_iterations, not at an optimum"
        ),
        "{stderr}"
    );
    assert!(!stdout.contains("at the optimum"), "{stdout}");
    let j = read_json(&out);
    assert_eq!(j["status"], "max_iterations");
    assert!(j.get("sensitivities").is_none(), "{}", j["sensitivities"]);
    let (code, _, stderr) = vdm_cli(&["sensitivity".as_ref(), out.as_os_str()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("has no sensitivities: its solve ended max_iterations"),
        "{stderr}"
    );

    // A file with sensitivities of a solve that did not converge (as an
    // older vdm wrote them): printed as what they are, exit code 2.
    let solved = dir.join("solved.json");
    let (code, stdout, stderr) = solve_cli("cart_reg.vdm", "cart_reg", &solved, &[]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains("cart_reg: dJ*/dp and dT*/dp at the optimum"),
        "{stdout}"
    );
    let mut j = read_json(&solved);
    j["status"] = "max_iterations".into();
    let old = dir.join("old.json");
    std::fs::write(&old, j.to_string()).unwrap();
    let (code, stdout, stderr) = vdm_cli(&["sensitivity".as_ref(), old.as_os_str()]);
    assert_eq!(code, Some(2), "{stdout}{stderr}");
    assert!(
        stdout.contains("NOT AN OPTIMUM: dJ/dp and dT/dp at the last iterate of a solve that ended max_iterations"),
        "{stdout}"
    );
    assert!(!stdout.contains("at the optimum"), "{stdout}");
    assert!(
        stderr.contains("these are not sensitivities of an optimum"),
        "{stderr}"
    );
    // Its tornado chart says so too.
    let (code, stdout, stderr) = vdm_cli(&[
        "plot".as_ref(),
        old.as_os_str(),
        "--out".as_ref(),
        dir.join("figs").as_os_str(),
        "--format".as_ref(),
        "svg".as_ref(),
    ]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains("its solve ended max_iterations: the sensitivities of its tornado chart are derivatives at the last iterate, not at an optimum"),
        "{stdout}"
    );
    let svg = std::fs::read_to_string(dir.join("figs/sensitivity.svg")).unwrap();
    assert!(svg.contains("NOT AN OPTIMUM"), "the chart's title");
}

#[test]
fn a_model_without_parameters_says_so() {
    let dir = scratch("no_params");
    let out = dir.join("ft.json");
    let (code, stdout, stderr) =
        solve_cli("free_time.vdm", "double_integrator_min_time", &out, &[]);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(
        stdout.contains(
            "double_integrator_min_time: no sensitivities: model `double_integrator` has no parameters"
        ),
        "{stdout}"
    );
    let (code, _, stderr) = vdm_cli(&["sensitivity".as_ref(), out.as_os_str()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("or its model `double_integrator` has no parameters"),
        "{stderr}"
    );
}
