//! Minimum-time problems with `time free` (no lower bound on the final time
//! above 0) solved by `vdm solve` from the default guess on several grids and
//! schemes: status `solved` and T against the closed-form optimum of
//! tests/fixtures/free_time.vdm, within a tolerance that shrinks with the
//! grid. A free final time once collapsed towards 0 s in the second
//! iteration on most of these grids (ending `infeasible` or
//! `restoration_failed`).

use std::path::PathBuf;
use std::process::Command;

const SCHEMES: [&str; 4] = ["midpoint", "trapezoidal", "hermite_simpson", "radau3"];

/// Solves `problem` of the fixture with `intervals` and `scheme` (a problem
/// that extends it, appended to a copy of the file); returns (status, T).
fn solve(problem: &str, intervals: usize, scheme: &str) -> (String, f64) {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let fixture = std::fs::read_to_string(root.join("tests/fixtures/free_time.vdm")).unwrap();
    let dir = std::env::temp_dir().join(format!(
        "vdm-free-time-{}-{problem}-{scheme}-{intervals}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("free_time.vdm");
    let text = format!(
        "{fixture}\nproblem grid_run extends {problem} {{\n    intervals {intervals};\n    scheme {scheme};\n}}\n"
    );
    std::fs::write(&file, text).unwrap();
    let out = dir.join("grid_run.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(&file)
        .args(["--problem", "grid_run", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = std::fs::read_to_string(&out)
        .unwrap_or_else(|_| panic!("no result: {}", String::from_utf8_lossy(&o.stderr)));
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (
        j["status"].as_str().unwrap().to_string(),
        j["final_time"].as_f64().unwrap(),
    )
}

/// Every (scheme, intervals) run ends `solved` with |T - t_exact| <= c / N.
fn check(problem: &str, grids: &[usize], t_exact: f64, c: f64) {
    let mut bad = Vec::new();
    for scheme in SCHEMES {
        for &n in grids {
            let (status, t) = solve(problem, n, scheme);
            let tol = c / n as f64;
            let err = (t - t_exact).abs();
            if status != "solved" || err.is_nan() || err > tol {
                bad.push(format!(
                    "{scheme} N={n}: {status}, T = {t} (want {t_exact} +- {tol:.1e})"
                ));
            }
        }
    }
    assert!(bad.is_empty(), "{problem}:\n{}", bad.join("\n"));
}

#[test]
fn double_integrator_reaches_two_seconds_on_every_grid() {
    // Piecewise-constant controls switch at a grid node: T = 2 s on every
    // even grid up to the solver's tolerance.
    check(
        "double_integrator_min_time",
        &[10, 20, 50, 100, 200, 400],
        2.0,
        1e-3,
    );
}

#[test]
fn speed_limited_double_integrator_reaches_seven_seconds() {
    // The discretisation error of T: 0.0326 s at N = 10, 0.0020 s at N = 50.
    check("speed_limited_min_time", &[10, 50, 200], 7.0, 0.5);
}

#[test]
fn brachistochrone_reaches_the_cycloid_time() {
    let t_exact = std::f64::consts::FRAC_PI_2 * (10.0f64 / 9.81).sqrt();
    // The discretisation error of T: 4.1e-4 s at N = 10, 1.6e-5 s at N = 50.
    check("brachistochrone", &[10, 50, 100], t_exact, 1e-2);
}

#[test]
fn a_cart_with_a_speed_constraint_reaches_fifteen_seconds() {
    // The midpoint scheme imposes the speed constraint at the midpoints
    // only (T = 14.988 s at N = 20); the others at their points (15.026 s).
    check("cart_min_time", &[20, 40, 60, 100, 200], 15.0, 1.0);
}
