//! The stage-wise ordering of the KKT matrix on corner90_lsd's NLP: the
//! transcription's stages are local (every constraint row spans at most
//! two neighbouring mesh intervals), in every scheme; the factor in the
//! stage-wise order is no larger than AMD's by more than a few percent, has
//! the same inertia, and solves the same system to the same solution, on
//! a grid small enough for one order and on one large enough for the order
//! split in two halves.

use std::path::PathBuf;

use vdm_runtime::collocation::{Scheme, Transcription};
use vdm_runtime::model::Model;
use vdm_runtime::nlp::{KktMatrix, Problem, Settings};

/// corner90_lsd's model (compiled when it matches the file) and problem
/// on `n_int` intervals of `scheme`.
fn transcription_parts(
    n_int: usize,
    scheme: Option<Scheme>,
) -> (Box<dyn Model>, vdm_runtime::collocation::OcpSpec) {
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm");
    vdm::load::problem(
        &file,
        "corner90_lsd",
        &vdm_models::Models,
        Some(n_int),
        scheme,
    )
    .expect("corner90_lsd")
}

#[test]
fn every_row_spans_at_most_two_neighbouring_stages() {
    for scheme in Scheme::ALL {
        let (model, spec) = transcription_parts(20, Some(scheme));
        let tr = Transcription::new(model.as_ref(), &spec).expect("transcription");
        let stages = tr
            .variable_stages()
            .expect("the transcription gives stages");
        assert_eq!(stages.len(), tr.num_variables());
        // Only the final time is global.
        assert_eq!(stages.iter().filter(|s| s.is_none()).count(), 1);
        let last = stages.iter().flatten().max().copied();
        assert_eq!(last, Some(19), "{scheme:?}: one stage per interval");
        let m = tr.num_constraints();
        let (mut lo, mut hi) = (vec![u32::MAX; m], vec![0u32; m]);
        for (r, c) in tr.jacobian_pattern() {
            if let Some(s) = stages[c] {
                lo[r] = lo[r].min(s);
                hi[r] = hi[r].max(s);
            }
        }
        for r in 0..m {
            assert!(
                lo[r] == u32::MAX || hi[r] - lo[r] <= 1,
                "{scheme:?}: row {r} spans stages {} ... {}",
                lo[r],
                hi[r]
            );
        }
    }
}

/// The KKT matrix of `tr` at its initial point in the solver's form (a
/// slack for every inequality row, barrier diagonal 1 on bounded unknowns),
/// ordered stage-wise (`staged`) or by AMD.
fn kkt(tr: &mut Transcription, staged: bool) -> KktMatrix {
    let (nx, m) = (tr.num_variables(), tr.num_constraints());
    let mut x = vec![0.0; nx];
    tr.initial_point(&mut x);
    let (mut xl, mut xu) = (vec![0.0; nx], vec![0.0; nx]);
    tr.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    tr.constraint_bounds(&mut gl, &mut gu);
    let slack_rows: Vec<usize> = (0..m).filter(|&i| gl[i] != gu[i]).collect();
    let n = nx + slack_rows.len();
    let hp = tr.hessian_pattern();
    let mut jp = tr.jacobian_pattern();
    let mut h = vec![0.0; hp.len()];
    let mut j = vec![0.0; jp.len()];
    let y = vec![1.0; m];
    tr.hessian_values(&x, 1.0, &y, &mut h).expect("hessian");
    tr.jacobian_values(&x, &mut j).expect("jacobian");
    let mut stages = tr.variable_stages().expect("stages");
    let mut row = vec![None; m];
    for &(r, c) in &jp {
        row[r] = row[r].max(stages[c]);
    }
    stages.extend(slack_rows.iter().map(|&i| row[i]));
    for (k, &i) in slack_rows.iter().enumerate() {
        jp.push((i, nx + k));
        j.push(-1.0);
    }
    let mut bounded: Vec<bool> = (0..nx)
        .map(|k| xl[k].is_finite() || xu[k].is_finite())
        .collect();
    bounded.resize(n, true);
    let diag: Vec<f64> = bounded.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
    let mut k = KktMatrix::new(n, m, &hp, &jp, &bounded, staged.then_some(&stages[..]))
        .expect("KKT pattern");
    k.set_pivot_regularization(1e-12, 1e-7);
    k.assemble(&h, &diag, &j);
    k
}

#[test]
fn the_stage_wise_factor_is_as_small_and_solves_the_same_system() {
    same_system(100, None, false, true);
}

#[test]
fn a_large_system_is_split_in_two_halves_and_solves_the_same_system() {
    // At the default point the other schemes' matrices on 400 intervals are
    // singular to working precision: AMD's and the stage-wise solutions,
    // each refined to the tolerance, differ by 1e10-1e11 (the trapezoidal
    // and Hermite-Simpson ones as much with the order unsplit). Their split
    // factors are checked for inertia and the refined residual.
    for scheme in Scheme::ALL {
        same_system(400, Some(scheme), true, scheme == Scheme::Midpoint);
    }
}

/// corner90_lsd's KKT matrix on `n_int` intervals of `scheme` in the
/// stage-wise order (split in two halves or not, `split`) and in AMD's:
/// factors of about the same size, the same inertia, refined solves that
/// reach the tolerance, and (with `compare`) the same solution.
fn same_system(n_int: usize, scheme: Option<Scheme>, split: bool, compare: bool) {
    let (model, spec) = transcription_parts(n_int, scheme);
    let mut tr = Transcription::new(model.as_ref(), &spec).expect("transcription");
    let mut staged = kkt(&mut tr, true);
    let mut amd = kkt(&mut tr, false);
    assert_eq!(
        (staged.is_split(), amd.is_split()),
        (split, false),
        "{scheme:?}"
    );
    let (ls, la) = (staged.factor_len(), amd.factor_len());
    eprintln!("factor entries at N = {n_int} ({scheme:?}): stage-wise {ls}, AMD {la}");
    assert!(
        (ls as f64) < 1.05 * la as f64,
        "stage-wise factor {ls} entries against AMD's {la}"
    );
    let inertia = staged.factorize(1e-4, 1e-8);
    assert_eq!(inertia, amd.factorize(1e-4, 1e-8));
    assert_eq!(inertia.2, 0, "no zero pivot");
    let rhs: Vec<f64> = (0..staged.dim()).map(|i| 1.0 + (i % 7) as f64).collect();
    let settings = Settings::default();
    let (mut xs, mut xa) = (vec![0.0; rhs.len()], vec![0.0; rhs.len()]);
    assert!(staged.solve_refined(&rhs, &mut xs, &settings));
    assert!(amd.solve_refined(&rhs, &mut xa, &settings));
    if !compare {
        return;
    }
    let scale = xa.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let diff = xs
        .iter()
        .zip(&xa)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(
        diff <= 1e-6 * scale,
        "solutions differ by {diff:e} (scale {scale:e})"
    );
}
