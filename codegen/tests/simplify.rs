//! Each simplification rule: what it produces (printed), and that it does not
//! change the value where the original is defined (the expression stored as
//! written is evaluated beside the simplified one at random points).

mod common;

use common::{parse, Rng};
use vdm_codegen::dag::Dag;
use vdm_codegen::print::{infix, Names};

const VARS: &[&str] = &["x", "y"];

fn names() -> Names {
    Names {
        vars: vec!["x".into(), "y".into()],
        params: vec!["k".into()],
        rows: vec![],
    }
}

/// `src` simplifies to `want` and keeps its value exactly wherever the raw form is finite.
fn rule(src: &str, want: &str) {
    rule_within(src, want, 0.0)
}

/// `src` simplifies to `want` and keeps its value to a relative `tol` wherever the raw form is finite.
fn rule_within(src: &str, want: &str, tol: f64) {
    let mut dag = Dag::new();
    let simplified = parse::expr(&mut dag, src, VARS, &["k"]);
    assert_eq!(infix(&dag, simplified, &names()), want, "simplifying {src}");
    let mut raw_dag = Dag::new();
    let raw = parse::raw_expr(&mut raw_dag, src, VARS, &["k"]);
    let mut rng = Rng::new(11);
    let mut checked = 0;
    for _ in 0..200 {
        let v = [rng.range(-3.0, 3.0), rng.range(-3.0, 3.0)];
        let p = [rng.range(-3.0, 3.0)];
        let a = raw_dag.eval(raw, &v, &p, &[]);
        let b = dag.eval(simplified, &v, &p, &[]);
        if a.is_finite() {
            assert!(
                (a - b).abs() <= tol * a.abs(),
                "{src} at {v:?}: raw {a}, simplified {b}"
            );
            checked += 1;
        }
    }
    assert!(checked > 0, "{src}: never defined");
}

#[test]
fn constant_folding() {
    rule("2 * 3 + sin(0) - 2^3 + atan2(1, 1) * 0", "-2");
    rule("if(1 < 2, x, y)", "x");
    rule("if(2 < 1, x, y)", "y");
    rule("smin(1, 3, 0) + max(2, 5) + abs(-4)", "10");
}

#[test]
fn neutral_elements() {
    rule("x + 0", "x");
    rule("0 + x", "x");
    rule("x - 0", "x");
    rule("0 - x", "-x");
    rule("x * 1", "x");
    rule("1 * x", "x");
    rule("x / 1", "x");
    rule("x ^ 1", "x");
}

#[test]
fn absorbing_elements() {
    rule("x * 0", "0");
    rule("0 * sin(x)", "0");
    rule("0 / (x + 5)", "0");
    rule("x ^ 0", "1");
}

#[test]
fn self_cancellation() {
    rule("sin(x) - sin(x)", "0");
    rule("(x + y) / (x + y)", "1");
    rule("x + x", "2 * x");
    rule("x * x", "x^2");
    rule("x * x * x", "x^3");
    rule("x * (x * x)", "x^3");
}

#[test]
fn signs() {
    rule("-(-x)", "x");
    rule("-(x - y)", "y - x");
    rule("-(3 * x)", "-3 * x");
    rule("x + -y", "x - y");
    rule("-x + y", "y - x");
    rule("x - -y", "x + y");
    rule("x + -2", "x - 2");
    rule("x - -2", "x + 2");
    rule("-x * -y", "x * y");
    rule("-x * y", "-(x * y)");
    rule("3 * -x", "-3 * x");
    rule("y + -3 * x", "y - 3 * x");
    rule("-3 * x + y", "y - 3 * x");
    rule("y - -3 * x", "y + 3 * x");
    rule("y - -3 * x / y", "y + 3 * x / y");
    rule("y - -3 * x * y", "y + y * (3 * x)");
    rule("-x / -y", "x / y");
    rule("-x / y", "-(x / y)");
    rule("x / -y", "-(x / y)");
    rule("x * -1", "-x");
    rule("x / -1", "-x");
    rule_within("(-x)^2", "x^2", 1e-15);
    rule_within("(-x)^3", "-x^3", 1e-15);
    rule("abs(-x)", "abs(x)");
    rule("abs(abs(x))", "abs(x)");
    rule_within("abs(x)^2", "x^2", 1e-15);
}

#[test]
fn powers_and_quotients() {
    rule_within("x ^ 3", "x^3", 1e-15);
    rule_within("x ^ (-2)", "x^(-2)", 1e-15);
    rule_within("x ^ 12", "x^12", 1e-14);
    rule("x ^ 0.5", "x^0.5");
    rule("x ^ 1.5", "x^1.5");
    rule("1 ^ x", "1");
    rule("x / 4", "0.25 * x");
    rule("x / 3", "x / 3");
}

#[test]
fn comparisons_and_logic() {
    rule("min(x, x) + max(y, y)", "x + y");
    rule("(x <= x) + (x >= x) + (x == x)", "3");
    rule("(x < x) + (x > x) + (x != x)", "0");
    rule("and(0, x < y)", "0");
    rule("and(1, x < y)", "x < y");
    rule("or(1, x < y)", "1");
    rule("or(0, x < y)", "x < y");
    rule("or(0, x)", "0 or x");
    rule("if(x < y, sin(x), sin(x))", "sin(x)");
    rule("if(not(x < y), x, y)", "if x < y then y else x");
}

#[test]
fn commutative_operands_are_shared() {
    let mut dag = Dag::new();
    let a = parse::expr(&mut dag, "x * y + sin(x)", VARS, &[]);
    let b = parse::expr(&mut dag, "sin(x) + y * x", VARS, &[]);
    assert_eq!(a, b);
    let c = parse::expr(&mut dag, "x - y", VARS, &[]);
    let d = parse::expr(&mut dag, "y - x", VARS, &[]);
    assert_ne!(c, d);
}

#[test]
fn no_reassociation() {
    rule("(x + y) + 1", "x + y + 1");
    rule("2 * (3 * x)", "2 * (3 * x)");
    rule("x * (y + 1)", "x * (y + 1)");
}
