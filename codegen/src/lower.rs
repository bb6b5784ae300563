//! Lowering: a checked model of `vdm-dsl` into the symbolic [`ModelIr`].
//!
//! The evaluation point is `v = [der(x); x; z; u]`; parameters are the
//! model's own list. Every `let` is lowered once and shared; every user
//! function is inlined at each call with its arguments bound; `if` stays a
//! node. Equations become residual rows `lhs - rhs`, constraints keep their
//! bounds, and a problem's `integral(...)` terms become objective rows.
//! This is the only module of the compiler that reads `vdm-dsl` types, and it
//! accepts only a checked program.

use std::fmt;

use vdm_dsl::checked::{Builtin, CExpr, Model, Objective, Op, Problem, Program, Ref};
use vdm_model::{ParamInfo, VarInfo, VarKind};

use crate::dag::{Dag, ExprId};
use crate::ir::{ConstraintIr, ModelIr, OutputIr, RowIr};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};

/// Why a checked model cannot be lowered (an internal inconsistency, never bad user input).
#[derive(Clone, Debug, PartialEq)]
pub struct LowerError {
    /// The model.
    pub model: String,
    /// What went wrong.
    pub message: String,
}

impl fmt::Display for LowerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "cannot lower model `{}`: {}", self.model, self.message)
    }
}

impl std::error::Error for LowerError {}

/// Values of a function's arguments and locals while inlining it.
struct Frame {
    args: Vec<ExprId>,
    locals: Vec<ExprId>,
    /// The function, whose `Ref::Param` are program-wide indices.
    function: usize,
}

struct Lowerer<'a> {
    p: &'a Program,
    m: &'a Model,
    dag: Dag,
    lets: Vec<Option<ExprId>>,
    depth: usize,
    /// States: the model's, then one per freed parameter.
    nx: usize,
    /// The variable (index into `v`) of each parameter a problem frees
    /// (`optimize`): its state.
    freed: Vec<Option<u32>>,
}

fn opt(x: Option<f64>, default: f64) -> f64 {
    x.unwrap_or(default)
}

impl<'a> Lowerer<'a> {
    fn err(&self, message: impl Into<String>) -> LowerError {
        LowerError {
            model: self.m.name.clone(),
            message: message.into(),
        }
    }

    fn var_index(&self, r: Ref) -> Option<u32> {
        let (nx, nz) = (self.nx, self.m.algebraics.len());
        Some(match r {
            Ref::Der(i) => i,
            Ref::State(i) => nx + i,
            Ref::Algebraic(j) => 2 * nx + j,
            Ref::Control(k) => 2 * nx + nz + k,
            _ => return None,
        } as u32)
    }

    /// Parameter `i`: its state when the problem frees it, else the parameter.
    fn param(&mut self, i: usize) -> ExprId {
        match self.freed.get(i).copied().flatten() {
            Some(var) => self.dag.var(var),
            None => self.dag.param(i as u32),
        }
    }

    fn expr(&mut self, e: &CExpr, frame: Option<&Frame>) -> Result<ExprId, LowerError> {
        Ok(match e {
            CExpr::Const(v) => self.dag.constant(*v),
            CExpr::Ref(r) => self.reference(*r, frame)?,
            CExpr::Neg(a) => {
                let a = self.expr(a, frame)?;
                self.dag.neg(a)
            }
            CExpr::Not(a) => {
                let a = self.expr(a, frame)?;
                self.dag.unary(UnaryOp::Not, a)
            }
            CExpr::Binary(op, a, b) => {
                if *op == Op::Pow {
                    if let CExpr::Const(n) = **b {
                        if n == n.trunc() && n.abs() <= 64.0 {
                            let a = self.expr(a, frame)?;
                            return Ok(self.dag.powi(a, n as i32));
                        }
                    }
                }
                let (a, b) = (self.expr(a, frame)?, self.expr(b, frame)?);
                let bop = match op {
                    Op::Add => BinaryOp::Add,
                    Op::Sub => BinaryOp::Sub,
                    Op::Mul => BinaryOp::Mul,
                    Op::Div => BinaryOp::Div,
                    Op::Pow => BinaryOp::Pow,
                    Op::Lt => BinaryOp::Lt,
                    Op::Le => BinaryOp::Le,
                    Op::Gt => BinaryOp::Gt,
                    Op::Ge => BinaryOp::Ge,
                    Op::Eq => BinaryOp::Eq,
                    Op::Ne => BinaryOp::Ne,
                    Op::And => BinaryOp::And,
                    Op::Or => BinaryOp::Or,
                };
                self.dag.binary(bop, a, b)
            }
            CExpr::Builtin(b, args) => {
                let xs = args
                    .iter()
                    .map(|a| self.expr(a, frame))
                    .collect::<Result<Vec<_>, _>>()?;
                let arg = |i: usize| xs.get(i).copied();
                let (Some(a), b2, c) = (arg(0), arg(1), arg(2)) else {
                    return Err(self.err(format!("`{}` without arguments", b.name())));
                };
                let two = |s: &Self| {
                    b2.ok_or_else(|| s.err(format!("`{}` needs two arguments", b.name())))
                };
                match b {
                    Builtin::Sin => self.dag.unary(UnaryOp::Sin, a),
                    Builtin::Cos => self.dag.unary(UnaryOp::Cos, a),
                    Builtin::Tan => self.dag.unary(UnaryOp::Tan, a),
                    Builtin::Atan => self.dag.unary(UnaryOp::Atan, a),
                    Builtin::Exp => self.dag.unary(UnaryOp::Exp, a),
                    Builtin::Log => self.dag.unary(UnaryOp::Log, a),
                    Builtin::Sqrt => self.dag.unary(UnaryOp::Sqrt, a),
                    Builtin::Tanh => self.dag.unary(UnaryOp::Tanh, a),
                    Builtin::Abs => self.dag.unary(UnaryOp::Abs, a),
                    Builtin::Min => {
                        let b2 = two(self)?;
                        self.dag.binary(BinaryOp::Min, a, b2)
                    }
                    Builtin::Max => {
                        let b2 = two(self)?;
                        self.dag.binary(BinaryOp::Max, a, b2)
                    }
                    Builtin::Atan2 => {
                        let x = two(self)?;
                        self.dag.atan2(a, x)
                    }
                    Builtin::Smin | Builtin::Smax => {
                        let (b2, c) = (
                            two(self)?,
                            c.ok_or_else(|| self.err("smoothing width missing"))?,
                        );
                        let op = if *b == Builtin::Smin {
                            TernaryOp::Smin
                        } else {
                            TernaryOp::Smax
                        };
                        self.dag.ternary(op, a, b2, c)
                    }
                }
            }
            CExpr::Call(f, args) => {
                let xs = args
                    .iter()
                    .map(|a| self.expr(a, frame))
                    .collect::<Result<Vec<_>, _>>()?;
                let func = self
                    .p
                    .functions
                    .get(*f)
                    .ok_or_else(|| self.err("call of an unknown function"))?;
                self.depth += 1;
                if self.depth > 256 {
                    return Err(self.err("functions nested more than 256 deep"));
                }
                let mut fr = Frame {
                    args: xs,
                    locals: Vec::new(),
                    function: *f,
                };
                for l in &func.lets {
                    let id = self.expr(l, Some(&fr))?;
                    fr.locals.push(id);
                }
                let out = self.expr(&func.body, Some(&fr))?;
                self.depth -= 1;
                out
            }
            CExpr::If(c, a, b) => {
                let (c, a, b) = (
                    self.expr(c, frame)?,
                    self.expr(a, frame)?,
                    self.expr(b, frame)?,
                );
                self.dag.ternary(TernaryOp::If, c, a, b)
            }
        })
    }

    fn reference(&mut self, r: Ref, frame: Option<&Frame>) -> Result<ExprId, LowerError> {
        if let Some(i) = self.var_index(r) {
            return Ok(self.dag.var(i));
        }
        match (r, frame) {
            (Ref::Arg(i), Some(f)) => f
                .args
                .get(i)
                .copied()
                .ok_or_else(|| self.err("argument out of range")),
            (Ref::Local(i), Some(f)) => f
                .locals
                .get(i)
                .copied()
                .ok_or_else(|| self.err("local out of range")),
            (Ref::Param(gi), Some(f)) => {
                // Inside a function: a program-wide parameter, found in the model by key.
                let key = &self
                    .p
                    .params
                    .get(gi)
                    .ok_or_else(|| self.err("parameter out of range"))?
                    .key;
                let i = self
                    .m
                    .params
                    .iter()
                    .position(|q| &q.key == key)
                    .ok_or_else(|| {
                        self.err(format!(
                            "function `{}` uses `{key}`, which the model does not list",
                            self.p.functions[f.function].name
                        ))
                    })?;
                Ok(self.param(i))
            }
            (Ref::Param(i), None) => Ok(self.param(i)),
            (Ref::Let(i), _) => {
                if let Some(Some(id)) = self.lets.get(i) {
                    return Ok(*id);
                }
                let l = self
                    .m
                    .lets
                    .get(i)
                    .ok_or_else(|| self.err("let out of range"))?;
                let id = self.expr(&l.value, None)?;
                if let Some(slot) = self.lets.get_mut(i) {
                    *slot = Some(id);
                }
                Ok(id)
            }
            (Ref::Time, _) => Err(self.err("`time` inside a model")),
            _ => Err(self.err(format!("reference {r:?} outside its function"))),
        }
    }
}

fn var_info(v: &vdm_dsl::checked::Var, kind: VarKind) -> VarInfo {
    let mut vi = VarInfo::new(v.name.clone(), kind);
    vi.unit = v.unit_text.clone().into();
    vi.lower = opt(v.min, f64::NEG_INFINITY);
    vi.upper = opt(v.max, f64::INFINITY);
    vi.nominal = opt(v.nominal, 1.0);
    vi.start = opt(v.start, 0.0);
    vi.description = v.doc.clone().unwrap_or_default().into();
    vi
}

/// The name of a model with the parameters `freed` as decision variables.
pub fn freed_name(model: &str, freed: &[String]) -> String {
    format!("{model}_optimize_{}", freed.join("_"))
}

/// Lowers a model of a checked program. With a problem, its `integral`
/// terms become objective rows, and each parameter it frees (`optimize p
/// in [lo, hi]`) becomes a state `p` with `der(p) = 0` after the model's
/// states (its value a decision variable, constant over the horizon; the
/// range is the problem's bound on it), the model then named by
/// [`freed_name`].
pub fn lower(p: &Program, model: &Model, problem: Option<&Problem>) -> Result<ModelIr, LowerError> {
    let m = model;
    let optimize: &[vdm_dsl::checked::Bound] = problem.map_or(&[], |pr| &pr.optimize);
    let mut freed = vec![None; m.params.len()];
    let mut freed_params = Vec::new();
    for (k, b) in optimize.iter().enumerate() {
        let i = m
            .params
            .iter()
            .position(|q| q.name == b.name)
            .ok_or_else(|| LowerError {
                model: m.name.clone(),
                message: format!("`optimize {}`: no such parameter", b.name),
            })?;
        // The state after the model's states and the other freed ones.
        let nx = m.states.len() + optimize.len();
        freed[i] = Some((nx + m.states.len() + k) as u32);
        freed_params.push(&m.params[i]);
    }
    let name = if freed_params.is_empty() {
        m.name.clone()
    } else {
        let names: Vec<String> = freed_params.iter().map(|q| q.name.clone()).collect();
        freed_name(&m.name, &names)
    };
    let mut ir = ModelIr::new(name);
    let n_states = m.states.len();
    for (i, s) in m.states.iter().enumerate() {
        let mut d = VarInfo::new(
            format!("der({})", s.name),
            VarKind::Derivative { state: i as u32 },
        );
        d.unit = format!("{}/s", s.unit_text).into();
        d.nominal = opt(s.nominal, 1.0);
        ir.vars.push(d);
    }
    for (k, q) in freed_params.iter().enumerate() {
        let mut d = VarInfo::new(
            format!("der({})", q.name),
            VarKind::Derivative {
                state: (n_states + k) as u32,
            },
        );
        d.unit = format!("{}/s", q.unit_text).into();
        ir.vars.push(d);
    }
    ir.vars
        .extend(m.states.iter().map(|v| var_info(v, VarKind::State)));
    for q in &freed_params {
        let mut vi = VarInfo::new(q.name.clone(), VarKind::State);
        vi.unit = q.unit_text.clone().into();
        vi.lower = opt(q.min, f64::NEG_INFINITY);
        vi.upper = opt(q.max, f64::INFINITY);
        vi.nominal = if q.default != 0.0 {
            q.default.abs()
        } else {
            1.0
        };
        vi.start = q.default;
        vi.description = format!("the parameter `{}`, optimised", q.key).into();
        ir.vars.push(vi);
    }
    ir.vars
        .extend(m.algebraics.iter().map(|v| var_info(v, VarKind::Algebraic)));
    ir.vars
        .extend(m.controls.iter().map(|v| var_info(v, VarKind::Control)));
    for q in &m.params {
        let mut pi = ParamInfo::new(q.name.clone(), q.key.clone(), q.default);
        pi.unit = q.unit_text.clone().into();
        pi.description = q.doc.clone().unwrap_or_default().into();
        ir.params.push(pi);
    }
    let mut lw = Lowerer {
        p,
        m,
        dag: Dag::new(),
        lets: vec![None; m.lets.len()],
        depth: 0,
        nx: n_states + freed_params.len(),
        freed,
    };
    for e in &m.equations {
        let (l, r) = (lw.expr(&e.lhs, None)?, lw.expr(&e.rhs, None)?);
        let res = lw.dag.sub(l, r);
        let mut row = RowIr::new(e.name.clone(), res);
        row.unit = e.unit.to_string();
        ir.equations.push(row);
    }
    for (k, q) in freed_params.iter().enumerate() {
        // der(p) = 0: the freed parameter is constant over the horizon.
        let d = lw.dag.var((n_states + k) as u32);
        let mut row = RowIr::new(format!("constant_{}", q.name), d);
        row.unit = format!("{}/s", q.unit_text);
        ir.equations.push(row);
    }
    for c in &m.constraints {
        let id = lw.expr(&c.expr, None)?;
        let mut row = ConstraintIr::new(c.name.clone(), id, c.lower, c.upper);
        row.unit = c.unit.to_string();
        ir.constraints.push(row);
    }
    if let Some(pr) = problem {
        for (k, o) in pr.objective.iter().enumerate() {
            if let Objective::Integral(_, e) = o {
                let id = lw.expr(e, None)?;
                ir.objectives
                    .push(RowIr::new(format!("integral{}", k + 1), id));
            }
        }
    }
    for o in &m.outputs {
        let id = lw.expr(&o.value, None)?;
        let mut out = OutputIr::new(o.name.clone(), id);
        out.unit = o.unit.to_string();
        out.description = o.doc.clone().unwrap_or_default();
        ir.outputs.push(out);
    }
    ir.dag = lw.dag;
    Ok(ir)
}
