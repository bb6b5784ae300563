//! Property tests on random expressions: simplification never changes a value
//! where every subexpression is defined, and symbolic first and second
//! derivatives match central differences on smooth expressions.

use proptest::prelude::*;
use vdm_codegen::dag::{Dag, ExprId, Node};
use vdm_codegen::diff;
use vdm_codegen::ops::{BinaryOp, TernaryOp, UnaryOp};

/// A random expression in `x` (var 0) and `y` (var 1).
#[derive(Clone, Debug)]
enum E {
    X,
    Y,
    C(f64),
    Un(UnaryOp, Box<E>),
    Bin(BinaryOp, Box<E>, Box<E>),
    PowI(Box<E>, i32),
    Ter(TernaryOp, Box<E>, Box<E>, Box<E>),
}

const UNARY: &[UnaryOp] = &[
    UnaryOp::Neg,
    UnaryOp::Sin,
    UnaryOp::Cos,
    UnaryOp::Tan,
    UnaryOp::Atan,
    UnaryOp::Exp,
    UnaryOp::Log,
    UnaryOp::Sqrt,
    UnaryOp::Tanh,
    UnaryOp::Abs,
    UnaryOp::Not,
];
/// Binary operators of random expressions. Not `Pow`: `x ^ 2` becomes `PowI`, exact only to
/// a few ulps (see `tests/simplify.rs`); not `atan2`, whose value depends on the sign of a
/// zero that `0 * x` → `0` may drop (both are documented in `simplify`).
const BINARY: &[BinaryOp] = &[
    BinaryOp::Add,
    BinaryOp::Sub,
    BinaryOp::Mul,
    BinaryOp::Div,
    BinaryOp::Min,
    BinaryOp::Max,
    BinaryOp::Lt,
    BinaryOp::Le,
    BinaryOp::Gt,
    BinaryOp::Ge,
    BinaryOp::Eq,
    BinaryOp::Ne,
    BinaryOp::And,
    BinaryOp::Or,
];
const TERNARY: &[TernaryOp] = &[TernaryOp::Smin, TernaryOp::Smax, TernaryOp::If];

fn leaf() -> impl Strategy<Value = E> {
    prop_oneof![
        Just(E::X),
        Just(E::Y),
        prop::sample::select(vec![0.0, 1.0, -1.0, 2.0, 0.5, -3.0, 0.25]).prop_map(E::C),
    ]
}

/// Any operator.
fn any_expr() -> impl Strategy<Value = E> {
    leaf().prop_recursive(5, 40, 3, |inner| {
        prop_oneof![
            (prop::sample::select(UNARY), inner.clone()).prop_map(|(o, a)| E::Un(o, Box::new(a))),
            (prop::sample::select(BINARY), inner.clone(), inner.clone())
                .prop_map(|(o, a, b)| E::Bin(o, Box::new(a), Box::new(b))),
            (inner.clone(), -3i32..6).prop_map(|(a, n)| E::PowI(Box::new(a), n)),
            (
                prop::sample::select(TERNARY),
                inner.clone(),
                inner.clone(),
                inner
            )
                .prop_map(|(o, a, b, c)| E::Ter(
                    o,
                    Box::new(a),
                    Box::new(b),
                    Box::new(c)
                )),
        ]
    })
}

/// Smooth operators on their whole domain (operands kept bounded or positive where needed).
fn smooth_expr() -> impl Strategy<Value = E> {
    let un = vec![
        UnaryOp::Neg,
        UnaryOp::Sin,
        UnaryOp::Cos,
        UnaryOp::Atan,
        UnaryOp::Tanh,
    ];
    let bin = vec![BinaryOp::Add, BinaryOp::Sub, BinaryOp::Mul];
    leaf().prop_recursive(5, 30, 3, move |inner| {
        let one = || Box::new(E::C(1.0));
        prop_oneof![
            (prop::sample::select(un.clone()), inner.clone())
                .prop_map(|(o, a)| E::Un(o, Box::new(a))),
            (
                prop::sample::select(bin.clone()),
                inner.clone(),
                inner.clone()
            )
                .prop_map(|(o, a, b)| E::Bin(o, Box::new(a), Box::new(b))),
            (inner.clone(), inner.clone()).prop_map(move |(a, b)| {
                let den = E::Bin(BinaryOp::Add, one(), Box::new(E::PowI(Box::new(b), 2)));
                E::Bin(BinaryOp::Div, Box::new(a), Box::new(den))
            }),
            inner.clone().prop_map(|a| {
                let t = E::Un(UnaryOp::Tanh, Box::new(a));
                E::Un(UnaryOp::Exp, Box::new(t))
            }),
            inner.clone().prop_map(move |a| {
                let s = E::Bin(BinaryOp::Add, one(), Box::new(E::PowI(Box::new(a), 2)));
                E::Un(UnaryOp::Sqrt, Box::new(s))
            }),
            (inner.clone(), 1i32..4)
                .prop_map(|(a, n)| E::PowI(Box::new(E::Un(UnaryOp::Atan, Box::new(a))), n)),
            (inner.clone(), inner).prop_map(|(a, b)| E::Ter(
                TernaryOp::Smin,
                Box::new(a),
                Box::new(b),
                Box::new(E::C(0.5))
            )),
        ]
    })
}

/// Builds `e`, simplifying (`raw = false`) or storing every node as written.
fn build(dag: &mut Dag, e: &E, raw: bool) -> ExprId {
    let node = match e {
        E::X => Node::Var(0),
        E::Y => Node::Var(1),
        E::C(c) => Node::constant(*c),
        E::Un(o, a) => Node::Unary(*o, build(dag, a, raw)),
        E::Bin(o, a, b) => Node::Binary(*o, build(dag, a, raw), build(dag, b, raw)),
        E::PowI(a, n) => Node::PowI(build(dag, a, raw), *n),
        E::Ter(o, a, b, c) => Node::Ternary(
            *o,
            build(dag, a, raw),
            build(dag, b, raw),
            build(dag, c, raw),
        ),
    };
    if raw {
        return dag.intern(node);
    }
    match node {
        Node::Unary(o, a) => dag.unary(o, a),
        Node::Binary(o, a, b) => dag.binary(o, a, b),
        Node::PowI(a, n) => dag.powi(a, n),
        Node::Ternary(o, a, b, c) => dag.ternary(o, a, b, c),
        leaf => dag.intern(leaf),
    }
}

/// Whether every node of a DAG holding one raw expression is finite at `v`.
fn all_finite(dag: &Dag, v: &[f64]) -> bool {
    (0..dag.len()).all(|k| dag.eval(ExprId(k as u32), v, &[], &[]).is_finite())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    #[test]
    fn simplification_keeps_defined_values(e in any_expr(), x in -3.0f64..3.0, y in -3.0f64..3.0) {
        let mut raw = Dag::new();
        let r = build(&mut raw, &e, true);
        let mut simp = Dag::new();
        let s = build(&mut simp, &e, false);
        let v = [x, y];
        if all_finite(&raw, &v) {
            let (a, b) = (raw.eval(r, &v, &[], &[]), simp.eval(s, &v, &[], &[]));
            prop_assert!(a == b, "{e:?} at {v:?}: raw {a} simplified {b}");
        }
    }

    #[test]
    fn derivatives_match_differences(e in smooth_expr(), x in -2.0f64..2.0, y in -2.0f64..2.0) {
        let mut dag = Dag::new();
        let f = build(&mut dag, &e, false);
        let fx = diff::derivative(&mut dag, f, 0);
        let fxy = diff::derivative(&mut dag, fx, 1);
        let fy = diff::derivative(&mut dag, f, 1);
        let fyx = diff::derivative(&mut dag, fy, 0);
        let h = 1e-5;
        let at = |dag: &Dag, id, x: f64, y: f64| dag.eval(id, &[x, y], &[], &[]);
        let fd_x = (at(&dag, f, x + h, y) - at(&dag, f, x - h, y)) / (2.0 * h);
        let fd_xy = (at(&dag, fx, x, y + h) - at(&dag, fx, x, y - h)) / (2.0 * h);
        let scale = 1.0 + at(&dag, f, x, y).abs();
        let dx = at(&dag, fx, x, y);
        let (d_xy, d_yx) = (at(&dag, fxy, x, y), at(&dag, fyx, x, y));
        prop_assert!((dx - fd_x).abs() <= 1e-5 * (scale + dx.abs()), "{e:?}: df/dx {dx} vs FD {fd_x}");
        prop_assert!((d_xy - fd_xy).abs() <= 1e-5 * (scale + d_xy.abs()), "{e:?}: d2f/dxdy {d_xy} vs FD {fd_xy}");
        prop_assert!((d_xy - d_yx).abs() <= 1e-9 * (1.0 + d_xy.abs()), "{e:?}: mixed partials {d_xy} vs {d_yx}");
    }
}
