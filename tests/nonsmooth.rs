//! Selects whose untaken branch is not finite where the solve starts: the
//! cars of `codegen/tests/fixtures/untaken.vdm` start at rest, where
//! `5000 W / v` is infinite, behind an `if`, a `min`, nested `if`s and
//! `min`/`max`. They solve, compiled (the models of
//! `codegen/tests/generated/`, emitted from that file) and interpreted, to
//! the same answer, which is scipy's for the power-limited car. A model whose
//! second derivative is not finite there ends `evaluation_error` with a
//! message naming its `let`, line, column and operation.

use std::path::PathBuf;
use std::process::Command;

use vdm::model::Model;
use vdm::{NoModels, Options, Registry, SolveStatus};

#[allow(missing_docs, dead_code)]
mod generated {
    include!("../codegen/tests/generated/models.rs");
}

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("codegen/tests/fixtures/untaken.vdm")
}

/// The fixture's models compiled, each served only for the fingerprint of
/// the fixture's model of that name as it lowers now.
struct Emitted {
    prints: Vec<(&'static str, u64)>,
}

impl Emitted {
    fn new() -> Emitted {
        let checked = vdm::dsl::check_files(&[fixture()]);
        assert!(!checked.has_errors(), "{}", checked.render());
        let program = checked.program.unwrap();
        let names = ["car_if", "car_min", "car_nested", "car_min_max", "car_pow"];
        let prints = names
            .iter()
            .map(|&n| {
                let m = program.model(n).unwrap();
                let ir = vdm::codegen::lower::lower(&program, m, None).unwrap();
                (n, vdm::codegen::build::fingerprint(&ir))
            })
            .collect();
        Emitted { prints }
    }
}

impl Registry for Emitted {
    fn entries(&self) -> &[(&'static str, u64)] {
        &self.prints
    }

    fn model(&self, name: &str, fingerprint: u64) -> Option<Box<dyn Model>> {
        if !self.prints.contains(&(name, fingerprint)) {
            return None;
        }
        Some(match name {
            "car_if" => Box::new(generated::CarIf),
            "car_min" => Box::new(generated::CarMin),
            "car_nested" => Box::new(generated::CarNested),
            "car_min_max" => Box::new(generated::CarMinMax),
            "car_pow" => Box::new(generated::CarPow),
            _ => return None,
        })
    }
}

/// `x` at the end of `problem`'s solve with `registry`, checking that it
/// solved, compiled or not as `compiled` says.
fn distance(problem: &str, registry: &dyn Registry, compiled: bool) -> f64 {
    let out = vdm::solve(fixture(), problem, registry, &Options::default())
        .unwrap_or_else(|e| panic!("{problem}: {e}"));
    let step = &out.steps[0];
    assert_eq!(
        (step.status, step.compiled),
        (SolveStatus::Solved, compiled),
        "{problem}: {:?}",
        step.warnings
    );
    let sol = out.solution.unwrap();
    let x = sol.trajectories.iter().find(|c| c.name == "x").unwrap();
    *x.values.last().unwrap()
}

#[test]
fn an_untaken_branch_infinite_at_the_start_solves_compiled_and_interpreted() {
    let emitted = Emitted::new();
    let mut ends = Vec::new();
    for problem in [
        "car_if_30s",
        "car_min_30s",
        "car_nested_30s",
        "car_min_max_30s",
    ] {
        let interpreted = distance(problem, &NoModels, false);
        let compiled = distance(problem, &emitted, true);
        assert!(
            (compiled - interpreted).abs() <= 1e-9 * interpreted,
            "{problem}: compiled {compiled}, interpreted {interpreted}"
        );
        ends.push(interpreted);
    }
    // scipy (solve_ivp, rtol 1e-10) of m v' = min(500 N, 5 kW / v) - c v |v|
    // gives x(30) = 578.2916 m; the midpoint scheme on 300 intervals is
    // within 3e-3 m of it.
    assert!((ends[0] - 578.2916).abs() < 3e-3, "{}", ends[0]);
    assert!((ends[1] - ends[0]).abs() < 1e-9 * ends[0], "{ends:?}");
    // The nested force is the same below 20 m/s and smaller above it.
    assert!((ends[3] - ends[2]).abs() < 1e-9 * ends[2], "{ends:?}");
    assert!(ends[2] < ends[0] && ends[2] > 560.0, "{ends:?}");
}

#[test]
fn the_command_line_solves_it_interpreted() {
    let dir = std::env::temp_dir().join(format!("vdm-nonsmooth-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("car_if.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(fixture())
        .args([
            "--problem",
            "car_if_30s",
            "--interpreted",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sol = vdm::OcpSolution::read_json(&out).unwrap();
    assert_eq!(sol.status, SolveStatus::Solved);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_second_derivative_that_is_not_finite_names_its_let_line_and_operation() {
    let expected = "untaken.vdm:64:9: `let drag` (in equation `motion`): its second \
                    derivative with respect to `v` is not finite in `0 ^ 1.5`, at collocation \
                    point 0 (t = 0.050000 s); there (SI) x = 0.000000, v = 0.000000, a = 1.000000";
    for (registry, compiled) in [(&NoModels as &dyn Registry, false), (&Emitted::new(), true)] {
        let out = vdm::solve(fixture(), "car_pow_30s", registry, &Options::default()).unwrap();
        let step = &out.steps[0];
        assert_eq!(
            (step.status, step.compiled),
            (SolveStatus::EvaluationError, compiled)
        );
        assert!(
            step.warnings.iter().any(|w| w.ends_with(expected)),
            "{:?}",
            step.warnings
        );
    }
}
