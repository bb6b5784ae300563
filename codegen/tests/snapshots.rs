//! insta snapshots of derivative expressions (infix print), with respect to the
//! variables and to the parameters, and of emitted code.
//! Review changes with `cargo insta review` (or `INSTA_UPDATE=always` and `git diff`).

mod common;

use common::parse;
use vdm_codegen::dag::Dag;
use vdm_codegen::diff;
use vdm_codegen::emit::{emit, EmitOptions};
use vdm_codegen::ir::CompiledIr;
use vdm_codegen::print::{infix, Names};

#[test]
fn derivatives_of_small_cases() {
    let names = Names {
        vars: vec!["x".into(), "y".into()],
        params: vec!["k".into()],
        rows: vec![],
    };
    let cases = [
        "sin(x^2)",
        "x^y",
        "x / y",
        "atan2(y, x)",
        "sqrt(x^2 + y^2)",
        "exp(k * x) * log(x)",
        "tanh(x) * tan(x)",
        "abs(x) + min(x, y) + max(x, k)",
        "if(x < y, x^3, -x)",
        "smin(x, y, k)",
        "smax(x^2, 1, k)",
        "(x < y) * x",
    ];
    let mut out = String::new();
    for src in cases {
        let mut dag = Dag::new();
        let f = parse::expr(&mut dag, src, &["x", "y"], &["k"]);
        let d = diff::derivative(&mut dag, f, 0);
        let d2 = diff::derivative(&mut dag, d, 0);
        out += &format!(
            "f       = {}\ndf/dx   = {}\nd2f/dx2 = {}\n\n",
            infix(&dag, f, &names),
            infix(&dag, d, &names),
            infix(&dag, d2, &names)
        );
    }
    insta::assert_snapshot!("small_derivatives", out);
}

fn labelled(c: &CompiledIr, hessian: bool) -> String {
    if hessian {
        vdm_codegen::snapshot::hessian(c)
    } else {
        vdm_codegen::snapshot::jacobian(c)
    }
}

#[test]
fn tyre_jacobian() {
    let c = common::tyre().compile().unwrap();
    insta::assert_snapshot!("tyre_jacobian", labelled(&c, false));
}

#[test]
fn tyre_hessian() {
    let c = common::tyre().compile().unwrap();
    insta::assert_snapshot!("tyre_hessian", labelled(&c, true));
}

#[test]
fn small_parameter_derivatives() {
    let c = common::small().compile().unwrap();
    let text = format!(
        "== Parameter Jacobian ==\n{}\n== Mixed Hessian ==\n{}",
        vdm_codegen::snapshot::param_jacobian(&c),
        vdm_codegen::snapshot::mixed_hessian(&c)
    );
    insta::assert_snapshot!("small_parameter_derivatives", text);
}

#[test]
fn tyre_parameter_jacobian() {
    let c = common::tyre().compile().unwrap();
    insta::assert_snapshot!(
        "tyre_parameter_jacobian",
        vdm_codegen::snapshot::param_jacobian(&c)
    );
}

#[test]
fn tyre_mixed_hessian() {
    let c = common::tyre().compile().unwrap();
    insta::assert_snapshot!(
        "tyre_mixed_hessian",
        vdm_codegen::snapshot::mixed_hessian(&c)
    );
}

#[test]
fn tyre_longitudinal_force_derivative() {
    let c = common::tyre().compile().unwrap();
    let e = c
        .jacobian
        .iter()
        .find(|e| e.row == 0 && e.col == 2)
        .expect("d fx / d sx");
    insta::assert_snapshot!("tyre_dfx_dsx", c.print_shared(e.expr));
}

#[test]
fn emitted_small_model() {
    let c = common::small().compile().unwrap();
    insta::assert_snapshot!("emitted_small", emit(&c, &EmitOptions::default()).unwrap());
}
