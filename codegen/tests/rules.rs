//! One derivative rule per line, in the spirit of egg's `test_fn!`:
//! `d/dx f == g` builds `f`, differentiates it symbolically w.r.t. `x`, and
//! compares the result with the hand-written `g` at random points of a range
//! (and with a central difference of `f`, so a wrong `g` cannot hide a wrong rule).

mod common;

use common::{parse, Rng};
use vdm_codegen::dag::Dag;
use vdm_codegen::diff;

const VARS: &[&str] = &["x", "y"];
const PARAMS: &[&str] = &["k"];
const K: f64 = 0.7;

/// Checks `d f / d var == g` at 50 random points with `x, y` in `[lo, hi]`.
fn check(f: &str, g: &str, var: u32, lo: f64, hi: f64, order: usize) {
    let mut dag = Dag::new();
    let fe = parse::expr(&mut dag, f, VARS, PARAMS);
    let mut d = fe;
    for _ in 0..order {
        d = diff::derivative(&mut dag, d, var);
    }
    let ge = parse::expr(&mut dag, g, VARS, PARAMS);
    let mut rng = Rng::new(0x5eed ^ f.len() as u64);
    for _ in 0..50 {
        let v = [rng.range(lo, hi), rng.range(lo, hi)];
        let (got, want) = (dag.eval(d, &v, &[K], &[]), dag.eval(ge, &v, &[K], &[]));
        assert!(
            (got - want).abs() <= 1e-12 * (1.0 + want.abs()),
            "d/d{} {f} at {v:?}: symbolic {got}, expected {g} = {want}",
            VARS[var as usize]
        );
        if order == 1 {
            let i = var as usize;
            let h = 1e-6 * v[i].abs().max(1.0);
            let (mut a, mut b) = (v, v);
            a[i] += h;
            b[i] -= h;
            let fd = (dag.eval(fe, &a, &[K], &[]) - dag.eval(fe, &b, &[K], &[])) / (2.0 * h);
            assert!(
                (fd - want).abs() <= 1e-5 * (1.0 + want.abs()),
                "d/d{} {f} at {v:?}: FD {fd}, expected {want}",
                VARS[var as usize]
            );
        }
    }
}

macro_rules! test_fn {
    ($name:ident, d/dx $f:literal == $g:literal) => {
        test_fn!($name, d/dx $f == $g, in -2.0, 2.0);
    };
    ($name:ident, d/dy $f:literal == $g:literal) => {
        #[test]
        fn $name() { check($f, $g, 1, -2.0, 2.0, 1) }
    };
    ($name:ident, d/dx $f:literal == $g:literal, in $lo:expr, $hi:expr) => {
        #[test]
        fn $name() { check($f, $g, 0, $lo, $hi, 1) }
    };
    ($name:ident, d2/dx2 $f:literal == $g:literal, in $lo:expr, $hi:expr) => {
        #[test]
        fn $name() { check($f, $g, 0, $lo, $hi, 2) }
    };
}

test_fn!(sin_of_square, d/dx "sin(x^2)" == "2*x*cos(x^2)");
test_fn!(cos_rule, d/dx "cos(3*x)" == "-3*sin(3*x)");
test_fn!(tan_rule, d/dx "tan(x)" == "1/cos(x)^2", in -1.2, 1.2);
test_fn!(atan_rule, d/dx "atan(x*y)" == "y/(1 + (x*y)^2)");
test_fn!(exp_rule, d/dx "exp(k*x)" == "k*exp(k*x)");
test_fn!(log_rule, d/dx "log(x)" == "1/x", in 0.1, 3.0);
test_fn!(sqrt_rule, d/dx "sqrt(1 + x^2)" == "x/sqrt(1 + x^2)");
test_fn!(tanh_rule, d/dx "tanh(x)" == "1 - tanh(x)^2");
test_fn!(abs_rule, d/dx "abs(x)" == "if(x < 0, -1, 1)");
test_fn!(neg_rule, d/dx "-(x*y)" == "-y");
test_fn!(add_sub_rule, d/dx "x + y - 3*x" == "-2");
test_fn!(mul_rule, d/dx "x*y*x" == "2*x*y");
test_fn!(div_rule, d/dx "y/x" == "-y/x^2", in 0.2, 2.0);
test_fn!(div_num_rule, d/dx "x/(1 + y^2)" == "1/(1 + y^2)");
test_fn!(powi_rule, d/dx "x^5" == "5*x^4");
test_fn!(powi_negative_rule, d/dx "x^(-3)" == "-3*x^(-4)", in 0.3, 2.0);
test_fn!(pow_constant_rule, d/dx "x^1.5" == "1.5*sqrt(x)", in 0.1, 3.0);
test_fn!(pow_half_rule, d/dx "x^0.5" == "0.5/sqrt(x)", in 0.1, 3.0);
test_fn!(pow_general_rule, d/dx "x^y" == "y*x^(y - 1)", in 0.1, 2.0);
test_fn!(pow_exponent_rule, d/dy "2^(x*y)" == "x*log(2)*2^(x*y)");
test_fn!(atan2_y_rule, d/dx "atan2(x, y)" == "y/(x^2 + y^2)");
test_fn!(atan2_x_rule, d/dy "atan2(x, y)" == "-x/(x^2 + y^2)");
test_fn!(min_rule, d/dx "min(x, y)" == "if(x <= y, 1, 0)");
test_fn!(max_rule, d/dx "max(x^2, y)" == "if(x^2 >= y, 2*x, 0)");
test_fn!(smin_rule, d/dx "smin(x, y, k)" == "(1 - (x - y)/sqrt((x - y)^2 + k^2))/2");
test_fn!(smax_rule, d/dy "smax(x, y, k)" == "(1 - (x - y)/sqrt((x - y)^2 + k^2))/2");
test_fn!(smin_eps_rule, d/dx "smin(y, 1, x)" == "-x/(2*sqrt((y - 1)^2 + x^2))");
test_fn!(if_rule, d/dx "if(x < y, x^2, 3*x)" == "if(x < y, 2*x, 3)");
test_fn!(comparison_rule, d/dx "(x < y) + and(x > 0, y > 0) + not(x > 1)" == "0");
test_fn!(chain_rule, d/dx "sin(cos(exp(x)))" == "-cos(cos(exp(x)))*sin(exp(x))*exp(x)");
test_fn!(second_sin, d2/dx2 "sin(x^2)" == "2*cos(x^2) - 4*x^2*sin(x^2)", in -2.0, 2.0);
test_fn!(second_log, d2/dx2 "log(x)*x" == "1/x", in 0.1, 3.0);
test_fn!(second_atan, d2/dx2 "atan(x)" == "-2*x/(1 + x^2)^2", in -2.0, 2.0);
test_fn!(second_smin, d2/dx2 "smin(x, y, k)" == "-k^2/(2*((x - y)^2 + k^2)^1.5)", in -2.0, 2.0);

#[test]
fn mixed_second_derivative() {
    let mut dag = Dag::new();
    let f = parse::expr(&mut dag, "x^2*sin(y) + exp(x*y)", VARS, PARAMS);
    let fx = diff::derivative(&mut dag, f, 0);
    let fxy = diff::derivative(&mut dag, fx, 1);
    let fy = diff::derivative(&mut dag, f, 1);
    let fyx = diff::derivative(&mut dag, fy, 0);
    let want = parse::expr(&mut dag, "2*x*cos(y) + exp(x*y)*(1 + x*y)", VARS, PARAMS);
    let mut rng = Rng::new(7);
    for _ in 0..50 {
        let v = [rng.range(-2.0, 2.0), rng.range(-2.0, 2.0)];
        let w = dag.eval(want, &v, &[K], &[]);
        for got in [dag.eval(fxy, &v, &[K], &[]), dag.eval(fyx, &v, &[K], &[])] {
            assert!((got - w).abs() <= 1e-12 * (1.0 + w.abs()), "{got} vs {w}");
        }
    }
}

#[test]
fn derivative_of_unrelated_expression_is_zero() {
    let mut dag = Dag::new();
    let f = parse::expr(&mut dag, "sin(y) * k", VARS, PARAMS);
    let d = diff::derivative(&mut dag, f, 0);
    assert!(dag.is_const(d, 0.0));
}
