//! Parameters as decision variables (`optimize p in [lo, hi];`): the cart of
//! tests/fixtures/optimize.vdm has a known best acceleration capacity
//! (amax = 2 m/s^2, T = sqrt(2) s, J = 2 sqrt(2) s); at that optimum the
//! objective's sensitivity to the parameter, fixed there, is zero.

use std::path::PathBuf;

use vdm::{NoModels, Options, SolveStatus};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/optimize.vdm")
}

#[test]
fn the_best_capacity_is_found_with_the_trajectory() {
    let out = vdm::solve(fixture(), "cart_capacity", &NoModels, &Options::default()).unwrap();
    let sol = out.solution.unwrap();
    assert_eq!(sol.status, SolveStatus::Solved);
    assert_eq!(sol.model, "cart_optimize_amax");
    let amax = sol
        .trajectory("amax")
        .expect("the freed parameter is a trajectory");
    // Constant over the horizon, at the optimum.
    assert!(amax.iter().all(|a| (a - amax[0]).abs() < 1e-9), "{amax:?}");
    assert!((amax[0] - 2.0).abs() < 1e-4, "{}", amax[0]);
    assert!(
        (sol.final_time - 2f64.sqrt()).abs() < 1e-4,
        "{}",
        sol.final_time
    );
    assert!(
        (sol.objective - 2.0 * 2f64.sqrt()).abs() < 1e-5,
        "{}",
        sol.objective
    );
}

#[test]
fn at_the_optimum_the_fixed_parameter_has_no_sensitivity() {
    let found = vdm::solve(fixture(), "cart_capacity", &NoModels, &Options::default()).unwrap();
    let amax = found.solution.unwrap().trajectory("amax").unwrap()[0];
    let dir = std::env::temp_dir().join(format!("vdm-optimize-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The fixed problem (without `optimize`), at the optimum and 10 % above.
    let text = std::fs::read_to_string(fixture())
        .unwrap()
        .replace("    optimize amax in [0.1 m/s^2, 10 m/s^2];\n", "");
    let file = dir.join("fixed.vdm");
    std::fs::write(&file, text).unwrap();
    let at = |value: f64| {
        let params = dir.join(format!("amax-{value}.toml"));
        std::fs::write(&params, format!("amax = {value:e}\n")).unwrap();
        let opts = Options {
            params: Some(params),
            sensitivities: true,
            ..Options::default()
        };
        let sol = vdm::solve(&file, "cart_capacity", &NoModels, &opts)
            .unwrap()
            .solution
            .unwrap();
        assert_eq!(sol.status, SolveStatus::Solved);
        let s = sol.sensitivities.iter().find(|s| s.key == "amax").unwrap();
        assert!(!s.optimized && !s.set_by_problem);
        s.d_objective
    };
    let zero = at(amax);
    assert!(zero.abs() < 1e-4, "dJ/damax at the optimum: {zero}");
    // Away from it, the analytic dJ/da = sqrt(D) (k a^-1/2 - a^-3/2).
    let a = 1.1 * amax;
    let exact = 0.5 * a.powf(-0.5) - a.powf(-1.5);
    let away = at(a);
    assert!(
        (away - exact).abs() < 2e-3 * exact.abs().max(1e-2),
        "{away} against {exact}"
    );
}
