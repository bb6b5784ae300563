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

#[test]
fn the_best_gear_of_corner90_lsd_is_interior_and_has_no_sensitivity() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("vdm-optimize-gear-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("gear.vdm");
    let corner90 = root.join("models/corner90.vdm");
    std::fs::write(
        &file,
        format!(
            "import \"{}\";\n\nproblem corner90_lsd_gear extends corner90_lsd {{\n    optimize gear in [3, 6];\n}}\n",
            corner90.display()
        ),
    )
    .unwrap();
    let opts = Options::default();
    let out = vdm::solve(&file, "corner90_lsd_gear", &vdm_models::Models, &opts).unwrap();
    let sol = out.solution.unwrap();
    assert_eq!(sol.status, SolveStatus::Solved);
    let gear = sol.trajectory("gear").unwrap()[0];
    assert!(gear > 3.1 && gear < 5.9, "an interior optimum: {gear}");
    // Better than the default gear's 4.433101 s.
    assert!(sol.final_time < 4.4331, "{}", sol.final_time);
    // The fixed problem at that gear: its sensitivity to the gear vanishes
    // (against -2.9e-2 s per unit at the default 4.4).
    let params = dir.join("gear.toml");
    std::fs::write(&params, format!("[engine]\ngear = {gear:e}\n")).unwrap();
    let opts = Options {
        params: Some(params),
        sensitivities: true,
        ..Options::default()
    };
    let fixed = vdm::solve(&corner90, "corner90_lsd", &vdm_models::Models, &opts)
        .unwrap()
        .solution
        .unwrap();
    let d = fixed
        .sensitivities
        .iter()
        .find(|s| s.key == "engine.gear")
        .unwrap()
        .d_objective;
    assert!(d.abs() < 1e-5, "dJ/dgear at the optimum gear: {d}");
    // The same optimum to the level at which the pedal complementarity's
    // local optima differ (docs/studies.md: 1.3e-5 relative, median).
    assert!(
        (fixed.objective - sol.objective).abs() < 1e-5 * sol.objective,
        "{} against {}",
        fixed.objective,
        sol.objective
    );
}

#[test]
fn a_freed_parameter_starts_from_the_fixed_problems_values_and_multipliers() {
    // The chain solves the fixed cart at the best capacity first, then the
    // problem that frees it, on the same grid: the freed model extends the
    // fixed one (a state `amax` more), so its step starts from the fixed
    // solution and its multipliers, copied by name, at the optimum already.
    let dir = std::env::temp_dir().join(format!("vdm-optimize-warm-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("chain.vdm");
    std::fs::write(
        &file,
        format!(
            "import \"{}\";\n\nproblem cart_capacity_chain extends cart_capacity {{\n    guess from cart_fixed;\n}}\n",
            fixture().display()
        ),
    )
    .unwrap();
    let out = vdm::solve(&file, "cart_capacity_chain", &NoModels, &Options::default()).unwrap();
    let [fixed, freed] = &out.steps[..] else {
        panic!("two steps: {:?}", out.steps)
    };
    assert_eq!(
        (fixed.model.as_str(), freed.model.as_str()),
        ("cart", "cart_optimize_amax")
    );
    assert_eq!(freed.start, vdm::Start::SolutionAndMultipliers);
    assert_eq!(freed.status, SolveStatus::Solved);
    // From the optimum (the freed state at the value the fixed problem
    // set) with its multipliers: a few iterations.
    assert!(freed.iterations <= 4, "{} iterations", freed.iterations);
    let sol = out.solution.unwrap();
    assert!((sol.trajectory("amax").unwrap()[0] - 2.0).abs() < 1e-4);
}
