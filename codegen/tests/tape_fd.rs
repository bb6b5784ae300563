//! Finite-difference checks of every Jacobian and Hessian entry, with respect
//! to the variables and to the parameters, of hand-built models through the
//! tape, at many random points; structural completeness of the patterns; the
//! combined evaluation; wrong lengths.

mod common;

use common::{fd, Rng};
use vdm_codegen::ir::ModelIr;
use vdm_codegen::sparsity;
use vdm_codegen::tape::Tape;
use vdm_model::{Arg, EvalError, Model};

fn check_model(ir: &ModelIr, point: fn(&mut Rng) -> Vec<f64>, points: usize) {
    let tape = Tape::from_ir(ir).expect("valid model");
    let p = tape.info().default_params();
    let n_rows = tape.info().n_rows();
    let mut rng = Rng::new(42);
    let (mut nj, mut nh, mut npj, mut nmh) = (0, 0, 0, 0);
    for _ in 0..points {
        let v = point(&mut rng);
        let lambda = common::lambdas(&mut rng, n_rows);
        npj += fd::check_param_jacobian(&tape, &v, &p)
            .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", ir.name));
        nmh += fd::check_mixed_hessian(&tape, &v, &p, &lambda)
            .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", ir.name));
        nj += fd::check_jacobian(&tape, &v, &p)
            .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", ir.name));
        nh += fd::check_hessian(&tape, &v, &p, &lambda)
            .unwrap_or_else(|e| panic!("{}: {e} at {v:?}", ir.name));
        fd::check_evaluate(&tape, &v, &p, &lambda).unwrap_or_else(|e| panic!("{}: {e}", ir.name));
    }
    assert!(nj > 0 && nh > 0, "{}: nothing checked", ir.name);
    assert!(
        npj > 0 && nmh > 0,
        "{}: no parameter derivative checked",
        ir.name
    );
}

#[test]
fn tyre_derivatives_match_finite_differences() {
    check_model(&common::tyre(), common::tyre_point, 200);
}

#[test]
fn small_model_derivatives_match_finite_differences() {
    check_model(&common::small(), common::small_point, 200);
}

#[test]
fn every_operator_derivative_matches_finite_differences() {
    check_model(&common::all_ops(), common::all_ops_point, 300);
}

#[test]
fn parameter_derivatives_through_every_operator_match_finite_differences() {
    check_model(&common::param_ops(), common::param_ops_point, 300);
}

#[test]
fn small_parameter_derivatives_are_exact_and_sorted() {
    // v = [der_x, der_w, x, w, z, u], p = [k, c]; rows kin, dyn, alg, power, effort.
    let tape = Tape::from_ir(&common::small()).unwrap();
    assert_eq!(tape.param_jacobian_pattern(), &[(1, 0), (1, 1)]);
    assert_eq!(tape.mixed_hessian_pattern(), &[(2, 0), (3, 1)]);
    let (v, p) = ([0.1, 0.2, 0.7, -0.4, 1.5, 0.3], [9.81, 0.5]);
    let mut jp = [0.0; 2];
    tape.param_jacobian(&v, &p, &mut jp).unwrap();
    assert_eq!(jp, [0.7f64.sin(), -0.4]);
    let lambda = [0.5, -2.0, 3.0, 1.0, 1.0];
    let mut mh = [0.0; 2];
    tape.mixed_hessian(&v, &p, &lambda, &mut mh).unwrap();
    assert_eq!(mh, [-2.0 * 0.7f64.cos(), -2.0]);
}

#[test]
fn cancelling_parameters_have_no_entries() {
    // `cos_only = cos(x) * e + y * (a - a)`: only `e`, and only through `x`.
    let c = common::param_ops().compile().unwrap();
    let row = c.info.obj_range().end as u32 - 1;
    let entries: Vec<(u32, u32)> = c
        .param_jacobian_pattern()
        .into_iter()
        .filter(|&(r, _)| r == row)
        .collect();
    assert_eq!(entries, vec![(row, 2)]);
}

#[test]
fn tyre_values_match_direct_evaluation() {
    let ir = common::tyre();
    let tape = Tape::from_ir(&ir).unwrap();
    let p = tape.info().default_params();
    let mut rng = Rng::new(3);
    let v = common::tyre_point(&mut rng);
    let (fx, fy, sx, sy, fz) = (v[0], v[1], v[2], v[3], v[4]);
    let s = (sx * sx + sy * sy + 1e-10f64).sqrt();
    let bs = 12.0 * s;
    let ft = (1.75 - 1.5e-4 * fz) * fz * (1.6 * (bs - 0.3 * (bs - bs.atan())).atan()).sin();
    let mut r = vec![0.0; 4];
    tape.residual(&v, &p, &mut r).unwrap();
    let want = [
        fx + sx / s * ft,
        fy + 0.9 * (sy / s) * ft,
        fx * fx + fy * fy,
        1e-6 * fx * fx + sy * sy,
    ];
    for (a, b) in r.iter().zip(want) {
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
    let mut out = vec![0.0; 2];
    tape.outputs(&v, &p, &mut out).unwrap();
    assert!((out[0] - ft).abs() <= 1e-9 * ft.abs().max(1.0));
    assert!((out[1] - s).abs() <= 1e-15);
}

#[test]
fn tyre_patterns_are_exact_and_sorted() {
    let c = common::tyre().compile().unwrap();
    let jp = c.jacobian_pattern();
    assert!(jp.windows(2).all(|w| w[0] < w[1]));
    assert!(c.hessian_pattern().windows(2).all(|w| w[0] < w[1]));
    assert_eq!(jp, sparsity::dependency_pattern(&c.dag, &c.rows));
    // v = [Fx, Fy, sx, sy, Fz]; fx does not reach Fy, friction does not reach the slips.
    assert!(!jp.contains(&(0, 1)));
    assert!(!jp.contains(&(2, 2)));
    let hp = c.hessian_pattern();
    assert!(hp.contains(&(0, 0)) && hp.contains(&(1, 1)));
    assert!(!hp.contains(&(1, 0)), "Fx and Fy are separable");
    assert!(
        !hp.contains(&(2, 0)),
        "no row couples Fx and sx nonlinearly"
    );
    assert!(hp.contains(&(4, 2)) && hp.contains(&(3, 2)) && hp.contains(&(4, 4)));
}

#[test]
fn wrong_lengths_are_errors_and_write_nothing() {
    let tape = Tape::from_ir(&common::small()).unwrap();
    let info = tape.info().clone();
    let (nv, nr) = (info.n_v(), info.n_rows());
    let (nj, nh) = (tape.jacobian_pattern().len(), tape.hessian_pattern().len());
    let p = info.default_params();
    let v = vec![0.5; nv];
    let mut out = vec![7.0; nr + 1];
    assert_eq!(
        tape.residual(&v, &p, &mut out),
        Err(EvalError::Length {
            arg: Arg::Residual,
            expected: nr,
            found: nr + 1
        })
    );
    assert!(out.iter().all(|&x| x == 7.0));
    let mut out = vec![7.0; nr];
    assert!(matches!(
        tape.residual(&v[1..], &p, &mut out),
        Err(EvalError::Length { arg: Arg::V, .. })
    ));
    assert!(matches!(
        tape.residual(&v, &[], &mut out),
        Err(EvalError::Length { arg: Arg::P, .. })
    ));
    let mut jac = vec![7.0; nj];
    let mut hess = vec![7.0; nh];
    let lam = vec![1.0; nr];
    assert!(tape.hessian(&v, &p, &lam[1..], &mut hess).is_err());
    assert!(tape.hessian(&v, &p, &lam, &mut hess[1..]).is_err());
    assert!(tape.jacobian(&v, &p, &mut jac[1..]).is_err());
    assert!(tape
        .evaluate(&v, &p, &mut out, &mut jac, Some((&lam, &mut hess[1..])))
        .is_err());
    assert!(tape
        .evaluate(&v, &p, &mut out, &mut jac[1..], None)
        .is_err());
    assert!(tape.outputs(&v, &p, &mut []).is_err());
    assert!(out.iter().chain(&jac).chain(&hess).all(|&x| x == 7.0));
    let (npj, nmh) = (
        tape.param_jacobian_pattern().len(),
        tape.mixed_hessian_pattern().len(),
    );
    let mut pjac = vec![7.0; npj];
    let mut mixed = vec![7.0; nmh];
    assert_eq!(
        tape.param_jacobian(&v, &p, &mut pjac[1..]),
        Err(EvalError::Length {
            arg: Arg::ParamJacobian,
            expected: npj,
            found: npj - 1
        })
    );
    assert!(matches!(
        tape.param_jacobian(&v, &p[1..], &mut pjac),
        Err(EvalError::Length { arg: Arg::P, .. })
    ));
    assert!(matches!(
        tape.mixed_hessian(&v, &p, &lam, &mut mixed[1..]),
        Err(EvalError::Length {
            arg: Arg::MixedHessian,
            ..
        })
    ));
    assert!(matches!(
        tape.mixed_hessian(&v, &p, &lam[1..], &mut mixed),
        Err(EvalError::Length {
            arg: Arg::Lambda,
            ..
        })
    ));
    assert!(tape.mixed_hessian(&v[1..], &p, &lam, &mut mixed).is_err());
    assert!(pjac.iter().chain(&mixed).all(|&x| x == 7.0));
}

#[test]
fn foreign_workspace_is_replaced() {
    let a = Tape::from_ir(&common::small()).unwrap();
    let b = Tape::from_ir(&common::tyre()).unwrap();
    let mut ws = b.workspace();
    let v = vec![0.25; a.info().n_v()];
    let p = a.info().default_params();
    let (mut r1, mut r2) = (vec![0.0; a.info().n_rows()], vec![0.0; a.info().n_rows()]);
    a.residual_with(&mut ws, &v, &p, &mut r1).unwrap();
    a.residual(&v, &p, &mut r2).unwrap();
    assert_eq!(r1, r2);
}

#[test]
fn tape_is_usable_from_threads() {
    let tape = std::sync::Arc::new(Tape::from_ir(&common::tyre()).unwrap());
    let handles: Vec<_> = (0..4)
        .map(|k| {
            let t = tape.clone();
            std::thread::spawn(move || {
                let mut rng = Rng::new(k + 1);
                let p = t.info().default_params();
                let mut r = vec![0.0; t.info().n_rows()];
                let mut s = r.clone();
                for _ in 0..200 {
                    let v = common::tyre_point(&mut rng);
                    t.residual(&v, &p, &mut r).unwrap();
                    let mut ws = t.workspace();
                    t.residual_with(&mut ws, &v, &p, &mut s).unwrap();
                    assert_eq!(r, s);
                }
            })
        })
        .collect();
    for h in handles {
        h.join().unwrap();
    }
}
