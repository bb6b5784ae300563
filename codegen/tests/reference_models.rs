//! The reference models of `models/` (PROBLEMS.md section 2), through the whole
//! pipeline: checked, lowered, differentiated, interpreted; every Jacobian and
//! Hessian entry is checked against finite differences at random points around
//! the models' start values, and the emitted code parses.

mod common;

use std::path::PathBuf;
use std::time::Instant;

use common::{fd, Rng};
use vdm_codegen::emit::{emit, EmitOptions};
use vdm_codegen::lower;
use vdm_codegen::tape::Tape;
use vdm_model::Model;

fn model_files() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("models/ exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "vdm"))
        .collect();
    files.sort();
    files
}

/// A random point around the start values: each entry moves by up to 10% of its nominal value.
fn point(tape: &Tape, rng: &mut Rng) -> Vec<f64> {
    tape.info()
        .vars
        .iter()
        .map(|v| v.start + 0.1 * v.nominal * rng.range(-1.0, 1.0))
        .collect()
}

#[test]
fn reference_models_have_exact_derivatives() {
    let checked = vdm_dsl::check_files(&model_files());
    assert!(!checked.has_errors(), "{}", checked.render());
    let program = checked.program.expect("a checked program");
    let mut done = Vec::new();
    for m in &program.models {
        if done.contains(&m.name) {
            continue;
        }
        done.push(m.name.clone());
        let ir =
            lower::lower(&program, m, None).unwrap_or_else(|e| panic!("lowering {}: {e}", m.name));
        let t0 = Instant::now();
        let c = ir
            .compile()
            .unwrap_or_else(|e| panic!("compiling {}: {e}", m.name));
        let took = t0.elapsed();
        assert!(took.as_secs() < 60, "{}: compile took {took:?}", m.name);
        let tape = Tape::new(&c);
        let p = tape.info().default_params();
        let n_rows = tape.info().n_rows();
        let mut rng = Rng::new(17);
        let mut checked_points = 0;
        for _ in 0..40 {
            let v = point(&tape, &mut rng);
            let mut r = vec![0.0; n_rows];
            tape.residual(&v, &p, &mut r).unwrap();
            if r.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let lambda = common::lambdas(&mut rng, n_rows);
            fd::check_jacobian(&tape, &v, &p)
                .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", m.name));
            fd::check_hessian(&tape, &v, &p, &lambda)
                .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", m.name));
            checked_points += 1;
            if checked_points == 5 {
                break;
            }
        }
        assert!(
            checked_points > 0,
            "{}: no point with finite residuals",
            m.name
        );
        let code = emit(&c, &EmitOptions::default()).unwrap();
        syn::parse_file(&code).unwrap_or_else(|e| panic!("{}: {e}", m.name));
        eprintln!(
            "{}: n_v {} rows {} jac {} hess {} nodes {} eval_all {} (compiled in {took:?})",
            m.name,
            c.info.n_v(),
            n_rows,
            c.jacobian.len(),
            c.hessian.len(),
            c.dag.len(),
            c.schedules.eval_all.len()
        );
    }
    assert!(done.len() >= 3, "models found: {done:?}");
}
