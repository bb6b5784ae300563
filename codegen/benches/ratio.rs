//! Tape-to-compiled time ratios on the tyre model, robust to a loaded machine:
//! the two are timed in alternating batches and the fastest batch of each is
//! compared. Run with `cargo bench -p vdm-codegen --bench ratio`.

use std::hint::black_box;
use std::time::{Duration, Instant};

use vdm_codegen::tape::Tape;
use vdm_model::Model;

#[path = "../tests/common/mod.rs"]
mod common;

#[allow(missing_docs)]
mod generated {
    include!("../tests/generated/models.rs");
}

/// The fastest of `rounds` batches of `n` calls of `f`, per call.
fn best(rounds: usize, n: u32, f: &mut dyn FnMut()) -> Duration {
    (0..rounds)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed() / n
        })
        .min()
        .unwrap_or_default()
}

fn main() {
    let tape = Tape::from_ir(&common::tyre()).expect("valid model");
    let compiled = generated::Tyre;
    let info = tape.info().clone();
    let p = info.default_params();
    let mut rng = common::Rng::new(5);
    let v = common::tyre_point(&mut rng);
    let lambda = common::lambdas(&mut rng, info.n_rows());
    let mut r = vec![0.0; info.n_rows()];
    let mut j = vec![0.0; tape.jacobian_pattern().len()];
    let mut h = vec![0.0; tape.hessian_pattern().len()];
    let kinds = ["residual", "jacobian", "hessian", "evaluate_all"];
    for (k, name) in kinds.iter().enumerate() {
        let mut call = |m: &dyn Model| {
            let _ = match k {
                0 => m.residual(black_box(&v), &p, &mut r),
                1 => m.jacobian(black_box(&v), &p, &mut j),
                2 => m.hessian(black_box(&v), &p, &lambda, &mut h),
                _ => m.evaluate(black_box(&v), &p, &mut r, &mut j, Some((&lambda, &mut h))),
            };
        };
        let (mut t_tape, mut t_comp) = (Duration::MAX, Duration::MAX);
        for _ in 0..20 {
            t_tape = t_tape.min(best(5, 2000, &mut || call(&tape)));
            t_comp = t_comp.min(best(5, 2000, &mut || call(&compiled)));
        }
        let ratio = t_tape.as_secs_f64() / t_comp.as_secs_f64().max(1e-12);
        println!("{name:>13}: tape {t_tape:>9.1?}  compiled {t_comp:>9.1?}  ratio {ratio:.2}");
    }
    let mut ws = tape.workspace();
    let mut t_ws = Duration::MAX;
    for _ in 0..20 {
        t_ws = t_ws.min(best(5, 2000, &mut || {
            let _ = tape.evaluate_with(
                &mut ws,
                black_box(&v),
                &p,
                &mut r,
                &mut j,
                Some((&lambda, &mut h)),
            );
        }));
    }
    println!("evaluate_all with the caller's workspace: tape {t_ws:.1?}");
}
