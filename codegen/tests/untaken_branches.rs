//! The branch that a select (`if`, `min`, `max`) does not take is left out of
//! the value and of every derivative, also where it is infinite or NaN or
//! its derivatives are: the derivatives of such models are finite there and
//! match finite differences (through the tape; `tests/compiled.rs` checks the
//! emitted code of the same models), with respect to the variables and to the
//! parameters. Also at the DAG: reverse-mode derivatives select whole branch
//! derivatives, a branch that can never be taken has no derivative, and
//! `min`/`max` follow the operand their value takes when the other is NaN.

mod common;

use common::{fd, parse, Rng};
use vdm_codegen::dag::Dag;
use vdm_codegen::diff;
use vdm_codegen::tape::Tape;
use vdm_model::Model;

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|x| x.is_finite())
}

/// The rows, Jacobian, Hessian, parameter Jacobian and mixed Hessian of `m` at `(v, p)`.
fn everything(m: &dyn Model, v: &[f64], p: &[f64], lambda: &[f64]) -> [Vec<f64>; 5] {
    let info = m.info();
    let mut out = [
        vec![0.0; info.n_rows()],
        vec![0.0; m.jacobian_pattern().len()],
        vec![0.0; m.hessian_pattern().len()],
        vec![0.0; m.param_jacobian_pattern().len()],
        vec![0.0; m.mixed_hessian_pattern().len()],
    ];
    m.residual(v, p, &mut out[0]).unwrap();
    m.jacobian(v, p, &mut out[1]).unwrap();
    m.hessian(v, p, lambda, &mut out[2]).unwrap();
    m.param_jacobian(v, p, &mut out[3]).unwrap();
    m.mixed_hessian(v, p, lambda, &mut out[4]).unwrap();
    out
}

#[test]
fn an_untaken_branch_that_is_not_finite_leaves_every_derivative_finite() {
    let tape = Tape::from_ir(&common::untaken()).unwrap();
    let p = tape.info().default_params();
    let lambda = vec![1.0; tape.info().n_rows()];
    for a in [-0.9, -0.3, 0.0, 0.4, 0.8] {
        let v = [a, 0.0];
        for (what, x) in [
            "rows",
            "Jacobian",
            "Hessian",
            "parameter Jacobian",
            "mixed Hessian",
        ]
        .iter()
        .zip(everything(&tape, &v, &p, &lambda))
        {
            assert!(all_finite(&x), "{what} at {v:?}: {x:?}");
        }
    }
}

#[test]
fn derivatives_around_an_untaken_branch_that_is_not_finite_match_finite_differences() {
    let tape = Tape::from_ir(&common::untaken()).unwrap();
    let p = tape.info().default_params();
    let n_rows = tape.info().n_rows();
    let mut rng = Rng::new(7);
    let (mut at_zero, mut entries) = (0, 0);
    for _ in 0..300 {
        let v = common::untaken_point(&mut rng);
        at_zero += usize::from(v[1] == 0.0);
        let lambda = common::lambdas(&mut rng, n_rows);
        let checked = [
            fd::check_jacobian(&tape, &v, &p),
            fd::check_hessian(&tape, &v, &p, &lambda),
            fd::check_param_jacobian(&tape, &v, &p),
            fd::check_mixed_hessian(&tape, &v, &p, &lambda),
            fd::check_evaluate(&tape, &v, &p, &lambda).map(|()| 0),
        ];
        for c in checked {
            entries += c.unwrap_or_else(|e| panic!("{e} at {v:?}"));
        }
    }
    assert!(at_zero > 100 && entries > 0, "{at_zero} points at b = 0");
}

/// `src` over `x, y` and its derivatives along `x` (`[0]`) and `y` (`[1]`),
/// and the second derivative along `y` twice (`[2]`), at `(x, y)`.
fn derivatives(src: &str, x: f64, y: f64) -> [f64; 3] {
    let mut dag = Dag::new();
    let f = parse::expr(&mut dag, src, &["x", "y"], &[]);
    let dx = diff::derivative(&mut dag, f, 0);
    let dy = diff::derivative(&mut dag, f, 1);
    let dyy = diff::derivative(&mut dag, dy, 1);
    [dx, dy, dyy].map(|d| dag.eval(d, &[x, y], &[], &[]))
}

#[test]
fn reverse_mode_selects_the_derivative_of_the_branch_taken() {
    // The other branch and its derivatives are infinite or NaN at y = 0.
    assert_eq!(
        derivatives("if(x < 1, x^2 * y, 1 / y)", 0.5, 0.0),
        [0.0, 0.25, 0.0]
    );
    assert_eq!(
        derivatives("if(x < 1, x * y, sqrt(y))", 0.5, 0.0),
        [0.0, 0.5, 0.0]
    );
    assert_eq!(
        derivatives("min(x * y, 1 / y^2)", 2.0, 0.0),
        [0.0, 2.0, 0.0]
    );
    assert_eq!(derivatives("max(x * y, log(y))", 3.0, 0.0), [0.0, 3.0, 0.0]);
    assert_eq!(
        derivatives("if(x < 1, if(x < 0, 1 / y, y^2 * x), log(y))", 0.5, 0.0),
        [0.0, 0.0, 1.0]
    );
    // One node (1 / y) in the untaken branches of two selects.
    assert_eq!(
        derivatives("if(x < 1, x, 1 / y) + if(x < 2, y^3, 1 / y)", 0.5, 0.0),
        [1.0, 0.0, 0.0]
    );
    // The value of sqrt(y) is finite at 0, its derivative is not.
    assert_eq!(
        derivatives("if(y > 0, sqrt(y), -x * y)", 2.0, 0.0),
        [0.0, -2.0, 0.0]
    );
    assert_eq!(
        derivatives("max(-x * y, sqrt(y))", 2.0, 0.0),
        [0.0, -2.0, 0.0]
    );
}

#[test]
fn a_branch_that_is_never_taken_has_no_derivative() {
    let mut dag = Dag::new();
    let f = parse::expr(
        &mut dag,
        "if(x < 1, if(x < 1, x, 1 / y), 2 * x)",
        &["x", "y"],
        &[],
    );
    let dy = diff::derivative(&mut dag, f, 1);
    assert!(dag.is_const(dy, 0.0));
}

#[test]
fn min_and_max_follow_the_operand_they_take_when_the_other_is_nan() {
    // sqrt(y - 1) is NaN for y < 1: min and max take x, and so do their derivatives.
    for f in ["min(x * y, sqrt(y - 1))", "max(x * y, sqrt(y - 1))"] {
        assert_eq!(derivatives(f, 3.0, 0.5), [0.5, 3.0, 0.0], "{f}");
        let flipped = f.replace("(x * y, sqrt(y - 1))", "(sqrt(y - 1), x * y)");
        assert_eq!(
            derivatives(&flipped, 3.0, 0.5),
            [0.5, 3.0, 0.0],
            "{flipped}"
        );
    }
}
