//! The crate's own model: its derivatives as emitted (an insta snapshot
//! through `vdm_codegen::snapshot`), and the hairpin solved with the
//! compiled model, which must take the same iterations to the same optimum
//! as the interpreter.

use vdm::Options;

const FILE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/hairpin.vdm");

#[test]
fn derivatives_of_the_car() {
    let text = vdm::codegen::snapshot::derivatives(FILE, "car").expect("the model compiles");
    insta::assert_snapshot!("car_derivatives", text);
}

#[test]
fn the_compiled_model_solves_the_hairpin_as_the_interpreter_does() {
    let compiled = vdm::solve(FILE, "hairpin", &own_model::Models, &Options::default()).unwrap();
    let interpreted = vdm::solve(
        FILE,
        "hairpin",
        &own_model::Models,
        &Options {
            interpreted: true,
            ..Options::default()
        },
    )
    .unwrap();
    let (c, i) = (&compiled.steps[0], &interpreted.steps[0]);
    assert!(
        c.compiled,
        "the registry's model is used (fingerprint matches)"
    );
    assert!(!i.compiled);
    assert_eq!(c.status, vdm::SolveStatus::Solved);
    assert_eq!(c.iterations, i.iterations);
    assert!((c.final_time - i.final_time).abs() <= 1e-9 * i.final_time);
    // The slowest point is in the hairpin, where the friction circle
    // (mu g = 14.7 m/s^2) gives u^2 |c| <= mu g: at most sqrt(mu g r) for a
    // path whose tightest radius r is at most 16 m (the widest half circle
    // between the straights' outer edges), at least sqrt(mu g / 0.2 1/m)
    // (the bound on c).
    let sol = compiled.solution.unwrap();
    let slowest = sol
        .trajectory("u")
        .unwrap()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let mu_g = 1.5 * 9.81;
    assert!(
        slowest > (mu_g / 0.2f64).sqrt() && slowest < (mu_g * 16.0f64).sqrt(),
        "{slowest}"
    );
}
