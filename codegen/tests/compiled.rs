//! The emitted code, compiled: `tests/generated/*.rs` (kept up to date by
//! `tests/emit.rs`) implement `Model` with exactly the patterns and metadata of
//! the tape and the same values at random points (to 1e-14 relative); their
//! derivatives, with respect to the variables and to the parameters, also pass
//! the finite-difference checks.

mod common;

#[allow(missing_docs)]
mod generated {
    include!("generated/models.rs");
}

#[allow(missing_docs)]
mod flat {
    include!("generated/models_flat.rs");
}

use common::{fd, Rng};
use vdm_codegen::ir::ModelIr;
use vdm_codegen::tape::Tape;
use vdm_model::Model;

fn close(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| (x - y).abs() <= 1e-14 * (1.0 + y.abs()))
}

fn compare(ir: &ModelIr, compiled: &dyn Model, point: fn(&mut Rng) -> Vec<f64>) {
    let tape = Tape::from_ir(ir).unwrap();
    assert_eq!(compiled.info(), tape.info());
    assert_eq!(compiled.jacobian_pattern(), tape.jacobian_pattern());
    assert_eq!(compiled.hessian_pattern(), tape.hessian_pattern());
    assert_eq!(
        compiled.param_jacobian_pattern(),
        tape.param_jacobian_pattern()
    );
    assert_eq!(
        compiled.mixed_hessian_pattern(),
        tape.mixed_hessian_pattern()
    );
    let (npj, nmh) = (
        tape.param_jacobian_pattern().len(),
        tape.mixed_hessian_pattern().len(),
    );
    let info = tape.info();
    let p = info.default_params();
    let (nr, nj, nh, no) = (
        info.n_rows(),
        tape.jacobian_pattern().len(),
        tape.hessian_pattern().len(),
        info.n_out(),
    );
    let mut rng = Rng::new(99);
    for _ in 0..100 {
        let v = point(&mut rng);
        let lambda = common::lambdas(&mut rng, nr);
        let mut a = (vec![0.0; nr], vec![0.0; nj], vec![0.0; nh], vec![0.0; no]);
        let mut b = a.clone();
        for (m, out) in [(&tape as &dyn Model, &mut a), (compiled, &mut b)] {
            m.evaluate(&v, &p, &mut out.0, &mut out.1, Some((&lambda, &mut out.2)))
                .unwrap();
            m.outputs(&v, &p, &mut out.3).unwrap();
        }
        assert!(
            close(&b.0, &a.0) && close(&b.1, &a.1),
            "{}: rows or Jacobian differ at {v:?}",
            info.name
        );
        assert!(
            close(&b.2, &a.2) && close(&b.3, &a.3),
            "{}: Hessian or outputs differ at {v:?}",
            info.name
        );
        fd::check_jacobian(compiled, &v, &p).unwrap();
        fd::check_hessian(compiled, &v, &p, &lambda).unwrap();
        fd::check_evaluate(compiled, &v, &p, &lambda).unwrap();
        let mut pa = (vec![0.0; npj], vec![0.0; nmh]);
        let mut pb = pa.clone();
        for (m, out) in [(&tape as &dyn Model, &mut pa), (compiled, &mut pb)] {
            m.param_jacobian(&v, &p, &mut out.0).unwrap();
            m.mixed_hessian(&v, &p, &lambda, &mut out.1).unwrap();
        }
        assert!(
            close(&pb.0, &pa.0) && close(&pb.1, &pa.1),
            "{}: parameter derivatives differ at {v:?}",
            info.name
        );
        fd::check_param_jacobian(compiled, &v, &p).unwrap();
        fd::check_mixed_hessian(compiled, &v, &p, &lambda).unwrap();
    }
}

#[test]
fn compiled_tyre_matches_tape() {
    compare(&common::tyre(), &generated::Tyre, common::tyre_point);
    compare(&common::tyre(), &flat::Tyre, common::tyre_point);
}

#[test]
fn compiled_small_matches_tape() {
    compare(&common::small(), &generated::Small, common::small_point);
    compare(&common::small(), &flat::Small, common::small_point);
}

#[test]
fn compiled_all_ops_matches_tape() {
    compare(
        &common::all_ops(),
        &generated::AllOps,
        common::all_ops_point,
    );
    compare(&common::all_ops(), &flat::AllOps, common::all_ops_point);
}

#[test]
fn compiled_param_ops_matches_tape() {
    compare(
        &common::param_ops(),
        &generated::ParamOps,
        common::param_ops_point,
    );
    compare(
        &common::param_ops(),
        &flat::ParamOps,
        common::param_ops_point,
    );
}

#[test]
fn compiled_untaken_matches_tape() {
    compare(
        &common::untaken(),
        &generated::Untaken,
        common::untaken_point,
    );
    compare(&common::untaken(), &flat::Untaken, common::untaken_point);
}

/// A point `[der(x), der(v), x, v, a]` of a car of `tests/fixtures/untaken.vdm`
/// where every branch is finite.
fn car_point(rng: &mut Rng) -> Vec<f64> {
    vec![
        rng.range(-1.0, 1.0),
        rng.range(-1.0, 1.0),
        rng.range(0.0, 100.0),
        rng.range(0.5, 30.0),
        rng.range(0.0, 1.0),
    ]
}

#[test]
fn compiled_fixture_cars_match_tape_and_leave_out_their_untaken_branches_at_rest() {
    let compiled: [(&str, &dyn Model, &dyn Model); 5] = [
        ("car_if", &generated::CarIf, &flat::CarIf),
        ("car_min", &generated::CarMin, &flat::CarMin),
        ("car_nested", &generated::CarNested, &flat::CarNested),
        ("car_min_max", &generated::CarMinMax, &flat::CarMinMax),
        ("car_pow", &generated::CarPow, &flat::CarPow),
    ];
    let irs = common::untaken_fixture_models();
    assert_eq!(irs.len(), compiled.len());
    for ir in &irs {
        let &(_, split, flat) = compiled
            .iter()
            .find(|c| c.0 == ir.name)
            .unwrap_or_else(|| panic!("no compiled `{}`", ir.name));
        compare(ir, split, car_point);
        compare(ir, flat, car_point);
        let tape = Tape::from_ir(ir).unwrap();
        let info = tape.info();
        let p = info.default_params();
        // At rest on full throttle: 5000 W / v is infinite, and not taken.
        let v = [0.0, 0.0, 0.0, 0.0, 1.0];
        let lambda = vec![1.0; info.n_rows()];
        for m in [&tape as &dyn Model, split, flat] {
            let (mut r, mut j) = (
                vec![0.0; info.n_rows()],
                vec![0.0; m.jacobian_pattern().len()],
            );
            let mut h = vec![0.0; m.hessian_pattern().len()];
            m.evaluate(&v, &p, &mut r, &mut j, Some((&lambda, &mut h)))
                .unwrap();
            assert!(
                r.iter().chain(&j).all(|x| x.is_finite()),
                "{}: {r:?} {j:?}",
                ir.name
            );
            // v^1.5 has an infinite second derivative at rest.
            let finite = h.iter().all(|x| x.is_finite());
            assert_eq!(finite, ir.name != "car_pow", "{}: {h:?}", ir.name);
        }
    }
}

#[test]
fn compiled_wrong_lengths_are_errors() {
    let m = generated::Small;
    let v = [0.0; generated::Small::N_V];
    let p = [0.0; generated::Small::N_P];
    let mut out = [5.0; generated::Small::N_ROWS];
    assert!(m.residual(&v[1..], &p, &mut out).is_err());
    assert!(m.residual(&v, &p, &mut out[1..]).is_err());
    let mut jac = [5.0; generated::Small::N_JAC];
    let mut hess = [5.0; generated::Small::N_HESS];
    let lam = [1.0; generated::Small::N_ROWS];
    assert!(m
        .evaluate(&v, &p, &mut out, &mut jac, Some((&lam[1..], &mut hess)))
        .is_err());
    assert!(out.iter().chain(&jac).chain(&hess).all(|&x| x == 5.0));
    let mut pjac = [5.0; generated::Small::N_PJAC];
    let mut mixed = [5.0; generated::Small::N_MIXED];
    assert!(m.param_jacobian(&v, &p, &mut pjac[1..]).is_err());
    assert!(m.param_jacobian(&v, &p[1..], &mut pjac).is_err());
    assert!(m.mixed_hessian(&v, &p, &lam[1..], &mut mixed).is_err());
    assert!(m.mixed_hessian(&v, &p, &lam, &mut mixed[1..]).is_err());
    assert!(pjac.iter().chain(&mixed).all(|&x| x == 5.0));
    assert_eq!(generated::small::PARAM_JACOBIAN_PATTERN, [(1, 0), (1, 1)]);
    assert_eq!(generated::small::MIXED_HESSIAN_PATTERN, [(2, 0), (3, 1)]);
    assert_eq!(generated::Small::V_DER_X, 0);
    let renamed: &dyn Model = &generated::ModelModel;
    assert_eq!(renamed.info().name, "model");
    assert_eq!(renamed.jacobian_pattern(), m.jacobian_pattern());
    assert_eq!(generated::Small::ROW_EFFORT, 4);
}
