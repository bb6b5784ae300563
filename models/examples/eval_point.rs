//! One evaluation point of a model, as JSON: variable names, parameters, the
//! point v, lambda, the rows, the Jacobian and the Hessian (patterns and
//! values). The point is the one of `benches/eval.rs`: each variable's start,
//! or 0.01 nominal where the start is 0; lambda_i = 1 + 0.1 i.
//!
//! With `--time N`, also the median time per call (ns) of residual, jacobian,
//! hessian and evaluate (all three at once) over N calls, of evaluate without
//! the Hessian (`evaluate_jac`, what the solver's constraint Jacobian uses), and
//! of `Model::evaluate_batch` over 64 points, with and without the Hessian, per
//! point (`batch_evaluate`, `batch_evaluate_jac`). With
//! `--interpreted`, the model evaluated is the interpreted tape instead of the
//! compiled code. A measurement tool, not a test.
//!
//! Run: `cargo run --release -p vdm-models --example eval_point -- four_wheel_lsd [--time N] [--interpreted]`

use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use vdm_codegen::{lower, tape::Tape};
use vdm_model::Model;

/// Calls per timed batch; the reported time is the median over batches of batch time / BATCH.
const BATCH: usize = 100;

/// Points of one `evaluate_batch` call.
const POINTS: usize = 64;

fn interpreted(name: &str) -> Box<dyn Model> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let files = vdm_codegen::build::vdm_files(&dir).expect("models folder");
    let program = vdm_dsl::check_files(&files).program.expect("models check");
    let m = program.model(name).expect("model exists");
    Box::new(Tape::from_ir(&lower::lower(&program, m, None).expect("lowers")).expect("compiles"))
}

/// Median over batches of the time per call (ns) of `f`, about `n` calls in all.
fn median_ns(n: usize, mut f: impl FnMut()) -> f64 {
    for _ in 0..BATCH {
        f(); // warm-up
    }
    let mut t: Vec<f64> = (0..(n / BATCH).max(1))
        .map(|_| {
            let start = Instant::now();
            for _ in 0..BATCH {
                f();
            }
            start.elapsed().as_nanos() as f64 / BATCH as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t[t.len() / 2]
}

fn nums(x: &[f64]) -> String {
    let s: Vec<String> = x.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", s.join(", "))
}

fn pattern(p: &[(u32, u32)]) -> String {
    let s: Vec<String> = p.iter().map(|(r, c)| format!("[{r}, {c}]")).collect();
    format!("[{}]", s.join(", "))
}

fn strings<'a>(x: impl Iterator<Item = &'a str>) -> String {
    let s: Vec<String> = x.map(|v| format!("{v:?}")).collect();
    format!("[{}]", s.join(", "))
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args
        .first()
        .expect("usage: eval_point MODEL [--time N] [--interpreted]");
    let time: Option<usize> = args
        .iter()
        .position(|a| a == "--time")
        .map(|i| args[i + 1].parse().expect("--time N"));
    let is_interp = args.iter().any(|a| a == "--interpreted");

    let model = if is_interp {
        interpreted(name)
    } else {
        vdm_models::model(name).expect("compiled model")
    };
    let m = model.as_ref();
    let info = m.info().clone();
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
    let mut r = vec![0.0; info.n_rows()];
    let mut j = vec![0.0; m.jacobian_pattern().len()];
    let mut h = vec![0.0; m.hessian_pattern().len()];
    m.residual(&v, &p, &mut r).unwrap();
    m.jacobian(&v, &p, &mut j).unwrap();
    m.hessian(&v, &p, &lambda, &mut h).unwrap();

    println!("{{");
    println!("  \"model\": {name:?},");
    println!(
        "  \"evaluator\": {:?},",
        if is_interp { "interpreted" } else { "compiled" }
    );
    println!(
        "  \"var_names\": {},",
        strings(info.vars.iter().map(|x| x.name.as_ref()))
    );
    println!(
        "  \"param_names\": {},",
        strings(info.params.iter().map(|x| x.name.as_ref()))
    );
    println!("  \"params\": {},", nums(&p));
    println!(
        "  \"row_names\": {},",
        strings(info.rows.iter().map(|x| x.name.as_ref()))
    );
    println!("  \"v\": {},", nums(&v));
    println!("  \"lambda\": {},", nums(&lambda));
    println!("  \"residual\": {},", nums(&r));
    println!("  \"jacobian_pattern\": {},", pattern(m.jacobian_pattern()));
    println!("  \"jacobian\": {},", nums(&j));
    println!("  \"hessian_pattern\": {},", pattern(m.hessian_pattern()));
    print!("  \"hessian\": {}", nums(&h));
    if let Some(n) = time {
        let t_res = median_ns(n, || m.residual(black_box(&v), &p, &mut r).unwrap());
        let t_jac = median_ns(n, || m.jacobian(black_box(&v), &p, &mut j).unwrap());
        let t_hes = median_ns(n, || m.hessian(black_box(&v), &p, &lambda, &mut h).unwrap());
        let t_all = median_ns(n, || {
            m.evaluate(black_box(&v), &p, &mut r, &mut j, Some((&lambda, &mut h)))
                .unwrap()
        });
        let t_ej = median_ns(n, || {
            m.evaluate(black_box(&v), &p, &mut r, &mut j, None).unwrap()
        });
        let vs: Vec<f64> = (0..POINTS).flat_map(|_| v.iter().copied()).collect();
        let ls: Vec<f64> = (0..POINTS).flat_map(|_| lambda.iter().copied()).collect();
        let (mut rs, mut js) = (vec![0.0; POINTS * r.len()], vec![0.0; POINTS * j.len()]);
        let mut hs = vec![0.0; POINTS * h.len()];
        let calls = (n / POINTS).max(BATCH);
        let t_b = median_ns(calls, || {
            m.evaluate_batch(black_box(&vs), &p, &mut rs, &mut js, Some((&ls, &mut hs)))
                .unwrap()
        }) / POINTS as f64;
        let t_bj = median_ns(calls, || {
            m.evaluate_batch(black_box(&vs), &p, &mut rs, &mut js, None)
                .unwrap()
        }) / POINTS as f64;
        black_box((&r, &j, &h, &rs, &js, &hs));
        print!(",\n  \"time_ns\": {{\"calls\": {n}, \"batch\": {BATCH}, \"residual\": {t_res:.1}, \"jacobian\": {t_jac:.1}, \"hessian\": {t_hes:.1}, \"evaluate\": {t_all:.1}, \"evaluate_jac\": {t_ej:.1}, \"batch_evaluate\": {t_b:.1}, \"batch_evaluate_jac\": {t_bj:.1}}}");
    }
    println!("\n}}");
}
