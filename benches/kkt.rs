//! The KKT matrix of corner90_lsd's NLP at N = 200 intervals (the stated
//! problem of `models/corner90.vdm`, compiled model, at its default guess):
//! the symbolic analysis done once per solve (pattern, ordering, index maps,
//! structure of L, workspace), the numeric LDL^T factorisation the solver
//! does every iteration, one solve with the factor, the solver's
//! GMRES-refined solve, and for comparison one evaluation of the rows,
//! Jacobian and Hessian. The same at N =
//! 400 ... 3200 shows how each grows with the grid (the scaling study of
//! `vdm bench --nodes`, docs/performance.md).
//!
//! The matrix is the one the solver factorises: the transcription's Hessian
//! and Jacobian pattern plus a slack for every inequality row (as
//! `runtime/src/nlp/formulation.rs` adds them), values in the nominal scaling
//! (`x / nominal`, rows times their scale), a barrier diagonal for mu = 0.1,
//! and vdm solve's pivot regularisation with delta_c at its floor. The
//! pattern decides the cost (the factorisation does not pivot).
//!
//! ```text
//! cargo bench --bench kkt                 # N = 200 ... 3200
//! cargo bench --bench kkt -- 'N200/'      # N = 200 alone
//! ```

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion};
use vdm_runtime::collocation::{OcpSpec, Transcription};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::{KktMatrix, Problem, Settings};
use vdm_runtime::nlp::{
    COLLOCATION_PIVOT_DELTA, COLLOCATION_PIVOT_TOL, COLLOCATION_STATIC_DELTA_C,
};

/// Intervals of the grids.
const GRIDS: [usize; 5] = [200, 400, 800, 1600, 3200];
/// Barrier parameter of the diagonal Sigma.
const MU: f64 = 0.1;

/// Barrier term `mu / d^2` of a distance to a bound (none if infinite).
fn barrier(d: f64) -> f64 {
    if d.is_finite() {
        MU / d.max(1e-2).powi(2)
    } else {
        0.0
    }
}

/// corner90_lsd's model (compiled when it matches the file) and its problem
/// at `n_int` intervals.
fn problem(n_int: usize) -> (Box<dyn Model>, OcpSpec) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm");
    vdm::load::problem(
        &file,
        "corner90_lsd",
        &vdm_models::Models,
        Some(n_int),
        None,
    )
    .expect("corner90_lsd")
}

/// What the solver's symbolic analysis starts from: n, m, the Hessian and
/// Jacobian patterns and which primal unknowns have a barrier term.
type Analysis = (
    usize,
    usize,
    Vec<(usize, usize)>,
    Vec<(usize, usize)>,
    Vec<bool>,
    Option<Vec<Option<u32>>>,
);

/// The assembled KKT matrix of `tr` at its initial point, a right-hand
/// side, the point, and the inputs of the analysis.
fn kkt(tr: &mut Transcription) -> (KktMatrix, Vec<f64>, Vec<f64>, Analysis) {
    let (nx, m) = (tr.num_variables(), tr.num_constraints());
    let mut x = vec![0.0; nx];
    tr.initial_point(&mut x);
    let (mut xl, mut xu) = (vec![0.0; nx], vec![0.0; nx]);
    tr.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    tr.constraint_bounds(&mut gl, &mut gu);
    let dx = tr.variable_scaling().unwrap_or_else(|| vec![1.0; nx]);
    let dg = tr.constraint_scaling().unwrap_or_else(|| vec![1.0; m]);
    let slack_rows: Vec<usize> = (0..m).filter(|&i| gl[i] != gu[i]).collect();
    let n = nx + slack_rows.len();

    let hp = tr.hessian_pattern();
    let mut jp = tr.jacobian_pattern();
    let mut h = vec![0.0; hp.len()];
    let mut j = vec![0.0; jp.len()];
    tr.hessian_values(&x, 1.0, &dg, &mut h).expect("hessian");
    tr.jacobian_values(&x, &mut j).expect("jacobian");
    let mut g = vec![0.0; m];
    tr.constraints(&x, &mut g).expect("constraints");
    for (v, &(r, c)) in h.iter_mut().zip(&hp) {
        *v /= dx[r] * dx[c];
    }
    for (v, &(r, c)) in j.iter_mut().zip(&jp) {
        *v *= dg[r] / dx[c];
    }
    // The solver's stages: the transcription's, a slack its row's latest.
    let mut stages = tr.variable_stages();
    if let Some(st) = stages.as_mut() {
        let mut row = vec![None; m];
        for &(r, c) in &jp {
            row[r] = row[r].max(st[c]);
        }
        st.extend(slack_rows.iter().map(|&i| row[i]));
    }
    let mut sigma: Vec<f64> = (0..nx)
        .map(|k| barrier(dx[k] * (x[k] - xl[k])) + barrier(dx[k] * (xu[k] - x[k])))
        .collect();
    for (k, &i) in slack_rows.iter().enumerate() {
        jp.push((i, nx + k));
        j.push(-1.0);
        let s = dg[i] * g[i];
        sigma.push(barrier(s - dg[i] * gl[i]) + barrier(dg[i] * gu[i] - s));
    }
    let mut bounded: Vec<bool> = (0..nx)
        .map(|k| xl[k].is_finite() || xu[k].is_finite())
        .collect();
    bounded.resize(n, true);
    let mut k = KktMatrix::new(n, m, &hp, &jp, &bounded, stages.as_deref()).expect("KKT pattern");
    k.set_pivot_regularization(COLLOCATION_PIVOT_TOL, COLLOCATION_PIVOT_DELTA);
    k.assemble(&h, &sigma, &j);
    let inertia = k.factorize(0.0, COLLOCATION_STATIC_DELTA_C);
    eprintln!(
        "corner90_lsd N = {}: n = {n} ({nx} + {} slacks), m = {m}, KKT dim {}, \
         nnz(lower) {}, factor values {}, inertia {inertia:?}",
        tr.spec().intervals,
        slack_rows.len(),
        k.dim(),
        k.nnz(),
        k.factor_len()
    );
    let rhs: Vec<f64> = (0..k.dim()).map(|i| 1.0 + (i % 7) as f64).collect();
    (k, rhs, x, (n, m, hp, jp, bounded, stages))
}

fn bench(c: &mut Criterion) {
    for n_int in GRIDS {
        bench_grid(c, n_int);
    }
}

fn bench_grid(c: &mut Criterion, n_int: usize) {
    let (model, spec) = problem(n_int);
    let mut tr = Transcription::new(model.as_ref(), &spec).expect("transcription");
    let (mut k, rhs, x0, (n, m, hp, jp, bounded, stages)) = kkt(&mut tr);
    let settings = Settings::collocation();
    let mut group = c.benchmark_group(format!("kkt_corner90_lsd/N{n_int}"));
    group.sample_size(20);
    group.bench_function("analyse", |b| {
        b.iter(|| {
            KktMatrix::new(n, m, black_box(&hp), &jp, &bounded, stages.as_deref())
                .expect("KKT pattern")
        })
    });
    group.bench_function("factorize", |b| {
        b.iter(|| k.factorize(black_box(0.0), black_box(COLLOCATION_STATIC_DELTA_C)))
    });
    let mut work = rhs.clone();
    group.bench_function("solve", |b| {
        b.iter(|| {
            work.copy_from_slice(&rhs);
            assert!(k.solve_in_place(black_box(&mut work)));
        })
    });
    let mut sol = vec![0.0; rhs.len()];
    group.bench_function("solve_refined", |b| {
        b.iter(|| assert!(k.solve_refined(black_box(&rhs), &mut sol, &settings)))
    });
    let lambda = vec![1.0; tr.num_constraints()];
    let mut g = vec![0.0; tr.num_constraints()];
    let mut j = vec![0.0; tr.jacobian_pattern().len()];
    let mut h = vec![0.0; tr.hessian_pattern().len()];
    let mut y = x0.clone();
    group.bench_function("evaluate", |b| {
        b.iter(|| {
            // Two points in turn, so that no cached model value is reused.
            y[0] = if y[0] == x0[0] { x0[0] + 1e-9 } else { x0[0] };
            tr.constraints(black_box(&y), &mut g).expect("constraints");
            tr.jacobian_values(&y, &mut j).expect("jacobian");
            tr.hessian_values(&y, 1.0, &lambda, &mut h)
                .expect("hessian");
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    // No plots: criterion's plotters backend needs system fonts.
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
