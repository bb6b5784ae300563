//! vdm as a library: `vdm::solve` with a registry runs the same chain as
//! `vdm solve` (same steps, same iterations, same optimum), says which
//! model evaluator each step used, and reports bad input as typed errors.

use std::path::PathBuf;
use std::process::Command;

use vdm::{Error, NoModels, Options, Start};

fn corner90() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm")
}

#[test]
fn the_library_solves_corner90_lsd_as_the_command_line_does() {
    let lib = vdm::solve(
        corner90(),
        "corner90_lsd",
        &vdm_models::Models,
        &Options::default(),
    )
    .expect("corner90_lsd");
    let dir = std::env::temp_dir().join(format!("vdm-library-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("c.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(corner90())
        .args(["--problem", "corner90_lsd", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cli = vdm::OcpSolution::read_json(&out).unwrap();
    assert_eq!(lib.steps.len(), 4);
    assert_eq!(cli.chain.len(), lib.steps.len());
    for (a, b) in lib.steps.iter().zip(&cli.chain) {
        assert_eq!(
            (&a.problem, a.intervals, a.iterations, a.start, a.compiled),
            (&b.problem, b.intervals, b.iterations, b.start, b.compiled)
        );
        assert_eq!(a.final_time.to_bits(), b.final_time.to_bits());
    }
    assert!(lib
        .steps
        .iter()
        .all(|s| s.compiled && s.status == vdm::SolveStatus::Solved));
    assert_eq!(lib.steps[0].start, Start::DefaultGuess);
    assert_eq!(lib.steps[1].start, Start::Solution);
    assert_eq!(lib.steps[3].start, Start::SolutionAndMultipliers);
    let sol = lib.solution.unwrap();
    assert_eq!(sol.chain, lib.steps);
    assert!((sol.final_time - 4.4331).abs() < 1e-3, "{}", sol.final_time);
}

#[test]
fn without_a_registry_every_step_is_interpreted_to_the_same_optimum() {
    let opts = Options::default();
    let a = vdm::solve(corner90(), "corner90_kinematic", &NoModels, &opts).unwrap();
    let b = vdm::solve(corner90(), "corner90_kinematic", &vdm_models::Models, &opts).unwrap();
    assert!(!a.steps[0].compiled && b.steps[0].compiled);
    assert_eq!(a.steps[0].iterations, b.steps[0].iterations);
    let (ta, tb) = (a.steps[0].final_time, b.steps[0].final_time);
    assert!((ta - tb).abs() <= 1e-9 * tb, "{ta} {tb}");
}

#[test]
fn runs_sharing_a_kkt_cache_analyse_once_and_give_the_same_results() {
    let cache = vdm::KktCache::default();
    let shared = Options {
        kkt: Some(cache.clone()),
        ..Options::default()
    };
    let alone = vdm::solve(
        corner90(),
        "corner90_lsd",
        &vdm_models::Models,
        &Options::default(),
    )
    .unwrap();
    let key = |s: &vdm::ChainStep| {
        (
            s.intervals,
            s.iterations,
            s.final_time.to_bits(),
            s.objective.to_bits(),
        )
    };
    for run in 0..2 {
        let r = vdm::solve(corner90(), "corner90_lsd", &vdm_models::Models, &shared).unwrap();
        let (a, b): (Vec<_>, Vec<_>) = (
            r.steps.iter().map(key).collect(),
            alone.steps.iter().map(key).collect(),
        );
        assert_eq!(a, b, "run {run}");
    }
    // Each chain reuses its 200-interval analysis once (the stated step
    // after the relaxed one); the second chain's first 40-interval step
    // does not match the kept 200-interval system, its later steps do as
    // in the first.
    assert_eq!(cache.hits(), 2);
}

#[test]
fn bad_input_is_a_typed_error() {
    let opts = Options::default();
    match vdm::solve(corner90(), "no_such_problem", &NoModels, &opts) {
        Err(Error::UnknownProblem { name, known, .. }) => {
            assert_eq!(name, "no_such_problem");
            assert!(known.iter().any(|k| k == "corner90_lsd"));
        }
        other => panic!("{other:?}"),
    }
    let dir = std::env::temp_dir().join(format!("vdm-library-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.vdm");
    std::fs::write(
        &bad,
        "model m {\n    state x: m;\n    equation der(x) = y;\n}\n",
    )
    .unwrap();
    match vdm::solve(&bad, "p", &NoModels, &opts) {
        Err(Error::Check { rendered }) => assert!(rendered.contains("bad.vdm:3:"), "{rendered}"),
        other => panic!("{other:?}"),
    }
}
