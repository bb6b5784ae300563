//! Validation of the IR: each kind of bad input is an error, never a panic, and
//! degenerate models (no rows, no parameters) compile, emit and run.

mod common;

use vdm_codegen::dag::{ExprId, Node};
use vdm_codegen::emit::{emit, EmitOptions};
use vdm_codegen::ir::{ConstraintIr, IrError, ModelIr, OutputIr, RowIr};
use vdm_codegen::ops::UnaryOp;
use vdm_codegen::tape::Tape;
use vdm_model::{Model, ParamInfo, VarInfo, VarKind};

#[test]
fn out_of_order_variables_are_rejected() {
    let mut ir = common::small();
    ir.vars.swap(0, 2);
    assert!(matches!(
        ir.validate(),
        Err(IrError::VarOrder { index: 0, .. })
    ));
    let mut ir = common::small();
    ir.vars[1].kind = VarKind::Derivative { state: 0 };
    assert!(matches!(ir.validate(), Err(IrError::VarOrder { .. })));
    let mut ir = common::small();
    ir.vars.push(VarInfo::new("late", VarKind::State));
    assert!(matches!(ir.validate(), Err(IrError::VarOrder { .. })));
}

#[test]
fn wrong_equation_count_is_rejected() {
    let mut ir = common::small();
    ir.equations.pop();
    assert_eq!(
        ir.validate(),
        Err(IrError::EquationCount {
            expected: 3,
            found: 2
        })
    );
    assert!(ir.compile().is_err());
    assert!(Tape::from_ir(&ir).is_err());
}

#[test]
fn duplicates_are_rejected() {
    let mut ir = common::small();
    ir.vars[5].name = "x".into();
    assert_eq!(ir.validate(), Err(IrError::Duplicate { name: "x".into() }));
    let mut ir = common::small();
    ir.params.push(ParamInfo::new("k2", "test.k", 1.0));
    assert_eq!(
        ir.validate(),
        Err(IrError::Duplicate {
            name: "test.k".into()
        })
    );
}

#[test]
fn bad_nodes_and_roots_are_rejected() {
    let mut ir = common::small();
    ir.dag.intern(Node::Var(99));
    assert!(matches!(ir.validate(), Err(IrError::BadNode { .. })));
    let mut ir = common::small();
    ir.dag.intern(Node::Param(99));
    assert!(matches!(ir.validate(), Err(IrError::BadNode { .. })));
    let mut ir = common::small();
    ir.dag.intern(Node::Lambda(0));
    assert!(matches!(ir.validate(), Err(IrError::BadNode { .. })));
    let mut ir = common::small();
    let bogus = ir.dag.sin(ExprId(10_000));
    ir.dag.intern(Node::Unary(UnaryOp::Cos, ExprId(20_000)));
    ir.objectives.push(RowIr::new("bogus", bogus));
    assert!(matches!(ir.validate(), Err(IrError::BadNode { .. })));
    let mut ir = common::small();
    ir.objectives.push(RowIr::new("missing", ExprId(50_000)));
    assert_eq!(
        ir.validate(),
        Err(IrError::BadRoot {
            name: "missing".into()
        })
    );
    let mut ir = common::small();
    ir.outputs.push(OutputIr::new("missing", ExprId(50_000)));
    assert_eq!(
        ir.validate(),
        Err(IrError::BadRoot {
            name: "missing".into()
        })
    );
}

#[test]
fn bad_numbers_are_rejected() {
    let mut ir = common::small();
    ir.vars[2].lower = 2.0;
    ir.vars[2].upper = 1.0;
    assert_eq!(ir.validate(), Err(IrError::BadNumber { name: "x".into() }));
    let mut ir = common::small();
    ir.vars[2].nominal = 0.0;
    assert!(matches!(ir.validate(), Err(IrError::BadNumber { .. })));
    let mut ir = common::small();
    ir.constraints[0].upper = f64::NAN;
    assert_eq!(
        ir.validate(),
        Err(IrError::BadNumber {
            name: "power".into()
        })
    );
    let mut ir = common::small();
    ir.equations[0].nominal = f64::INFINITY;
    assert!(matches!(ir.validate(), Err(IrError::BadNumber { .. })));
    assert!(IrError::BadNumber { name: "x".into() }
        .to_string()
        .contains("`x`"));
}

#[test]
fn empty_and_constant_models_work() {
    let empty = ModelIr::new("empty");
    let c = empty.compile().unwrap();
    assert!(c.jacobian.is_empty() && c.hessian.is_empty());
    syn::parse_file(&emit(&c, &EmitOptions::default()).unwrap()).unwrap();
    let tape = Tape::new(&c);
    tape.residual(&[], &[], &mut []).unwrap();
    tape.evaluate(&[], &[], &mut [], &mut [], Some((&[], &mut [])))
        .unwrap();

    let mut ir = ModelIr::new("constant");
    ir.vars.push(VarInfo::new("u", VarKind::Control));
    let two = ir.dag.constant(2.0);
    let u = ir.dag.var(0);
    ir.constraints
        .push(ConstraintIr::new("const", two, 0.0, 3.0));
    ir.objectives.push(RowIr::new("u", u));
    let tape = Tape::from_ir(&ir).unwrap();
    assert_eq!(tape.jacobian_pattern(), &[(1, 0)]);
    assert!(tape.hessian_pattern().is_empty());
    let mut r = [0.0; 2];
    tape.residual(&[5.0], &[], &mut r).unwrap();
    assert_eq!(r, [2.0, 5.0]);
    let mut j = [0.0; 1];
    tape.jacobian(&[5.0], &[], &mut j).unwrap();
    assert_eq!(j, [1.0]);
}
