//! Residual, Jacobian and Hessian of one evaluation point of `four_wheel_lsd`
//! (and the other models), compiled (build.rs) against interpreted (tape).
//! Run: `cargo bench -p vdm-models --bench eval`.

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use vdm_codegen::{lower, tape::Tape};
use vdm_model::Model;

/// One model, compiled and interpreted, and the point it is evaluated at.
struct Setup {
    compiled: Box<dyn Model>,
    tape: Tape,
    v: Vec<f64>,
    p: Vec<f64>,
    lambda: Vec<f64>,
}

fn setup(name: &str) -> Setup {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let files = vdm_codegen::build::vdm_files(&dir).expect("models folder");
    let checked = vdm_dsl::check_files(&files);
    let program = checked.program.expect("models check");
    let m = program.model(name).expect("model exists");
    let tape = Tape::from_ir(&lower::lower(&program, m, None).expect("lowers")).expect("compiles");
    let compiled = vdm_models::model(name).expect("compiled model");
    let info = compiled.info();
    let v: Vec<f64> = info
        .vars
        .iter()
        .map(|x| {
            if x.start != 0.0 {
                x.start
            } else {
                0.01 * x.nominal
            }
        })
        .collect();
    let p: Vec<f64> = info.params.iter().map(|q| q.default).collect();
    let lambda: Vec<f64> = (0..info.n_rows()).map(|i| 1.0 + 0.1 * i as f64).collect();
    Setup {
        compiled,
        tape,
        v,
        p,
        lambda,
    }
}

fn bench(c: &mut Criterion) {
    for name in ["four_wheel_lsd", "single_track_mf"] {
        let Setup {
            compiled,
            tape,
            v,
            p,
            lambda,
        } = setup(name);
        let info = compiled.info().clone();
        let (nr, nj, nh) = (
            info.n_rows(),
            compiled.jacobian_pattern().len(),
            compiled.hessian_pattern().len(),
        );
        let mut r = vec![0.0; nr];
        let mut j = vec![0.0; nj];
        let mut h = vec![0.0; nh];
        for (label, m) in [
            ("compiled", compiled.as_ref() as &dyn Model),
            ("interpreted", &tape as &dyn Model),
        ] {
            c.bench_function(&format!("{name}/{label}/residual"), |b| {
                b.iter(|| m.residual(black_box(&v), &p, &mut r).unwrap())
            });
            c.bench_function(&format!("{name}/{label}/jacobian"), |b| {
                b.iter(|| m.jacobian(black_box(&v), &p, &mut j).unwrap())
            });
            c.bench_function(&format!("{name}/{label}/hessian"), |b| {
                b.iter(|| m.hessian(black_box(&v), &p, &lambda, &mut h).unwrap())
            });
            c.bench_function(&format!("{name}/{label}/all"), |b| {
                b.iter(|| {
                    m.evaluate(black_box(&v), &p, &mut r, &mut j, Some((&lambda, &mut h)))
                        .unwrap()
                })
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
