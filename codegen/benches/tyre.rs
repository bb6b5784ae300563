//! Residual, Jacobian and Hessian of the Magic Formula tyre model, through the
//! tape and through the compiled code emitted for it (`tests/generated/models.rs`).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use vdm_codegen::tape::Tape;
use vdm_model::Model;

#[path = "../tests/common/mod.rs"]
mod common;

#[allow(missing_docs)]
mod generated {
    include!("../tests/generated/models.rs");
}

fn bench_model(c: &mut Criterion, label: &str, m: &dyn Model) {
    let info = m.info();
    let p = info.default_params();
    let mut rng = common::Rng::new(5);
    let v = common::tyre_point(&mut rng);
    let lambda = common::lambdas(&mut rng, info.n_rows());
    let mut r = vec![0.0; info.n_rows()];
    let mut j = vec![0.0; m.jacobian_pattern().len()];
    let mut h = vec![0.0; m.hessian_pattern().len()];
    c.bench_function(&format!("{label}/residual"), |b| {
        b.iter(|| m.residual(black_box(&v), &p, &mut r))
    });
    c.bench_function(&format!("{label}/jacobian"), |b| {
        b.iter(|| m.jacobian(black_box(&v), &p, &mut j))
    });
    c.bench_function(&format!("{label}/hessian"), |b| {
        b.iter(|| m.hessian(black_box(&v), &p, &lambda, &mut h))
    });
    c.bench_function(&format!("{label}/evaluate_all"), |b| {
        b.iter(|| m.evaluate(black_box(&v), &p, &mut r, &mut j, Some((&lambda, &mut h))))
    });
}

fn tyre(c: &mut Criterion) {
    let tape = Tape::from_ir(&common::tyre()).expect("valid model");
    bench_model(c, "tape", &tape);
    bench_model(c, "compiled", &generated::Tyre);
}

criterion_group!(benches, tyre);
criterion_main!(benches);
