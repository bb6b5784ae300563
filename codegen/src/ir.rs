//! The model IR: what the front-end lowering produces and what emission and the tape consume.
//!
//! A [`ModelIr`] is a [`Dag`] plus metadata: the variables of the evaluation point
//! `v = [xdot; x; z; u]` in order, the parameters, and the rows (equations,
//! constraints, objective terms) and outputs as roots in the DAG. The metadata
//! types are the runtime's ([`VarInfo`], [`ParamInfo`]), so they pass to the
//! generated code unchanged. [`ModelIr::compile`] checks the IR and runs
//! differentiation, sparsity and scheduling once, giving a [`CompiledIr`] that
//! [`crate::emit`] and [`crate::tape`] share. This module knows nothing of the
//! `.vdm` language.

use std::collections::HashSet;
use std::fmt;

use vdm_model::{ModelInfo, OutputInfo, ParamInfo, RowInfo, RowKind, VarInfo, VarKind};

use crate::dag::{Dag, ExprId, Node};
use crate::diff::Entry;
use crate::forward;
use crate::print::{self, Names};
use crate::schedule::Schedule;
use crate::sparsity;

/// An equation (`expr = 0`) or an objective integrand term (`expr`).
#[derive(Clone, Debug, PartialEq)]
pub struct RowIr {
    /// Name from the model.
    pub name: String,
    /// Unit of the value; empty when dimensionless.
    pub unit: String,
    /// Nominal magnitude (scaling), positive.
    pub nominal: f64,
    /// Free description.
    pub description: String,
    /// The row's expression.
    pub expr: ExprId,
}

impl RowIr {
    /// A row with no unit, nominal 1 and no description.
    pub fn new(name: impl Into<String>, expr: ExprId) -> Self {
        RowIr {
            name: name.into(),
            unit: String::new(),
            nominal: 1.0,
            description: String::new(),
            expr,
        }
    }
}

/// A path constraint `lower <= expr <= upper` (bounds may be infinite).
#[derive(Clone, Debug, PartialEq)]
pub struct ConstraintIr {
    /// Name from the model.
    pub name: String,
    /// Unit of the value; empty when dimensionless.
    pub unit: String,
    /// Nominal magnitude (scaling), positive.
    pub nominal: f64,
    /// Free description.
    pub description: String,
    /// The constrained expression.
    pub expr: ExprId,
    /// Lower bound (may be `-inf`).
    pub lower: f64,
    /// Upper bound (may be `+inf`).
    pub upper: f64,
}

impl ConstraintIr {
    /// `lower <= expr <= upper` with no unit, nominal 1 and no description.
    pub fn new(name: impl Into<String>, expr: ExprId, lower: f64, upper: f64) -> Self {
        ConstraintIr {
            name: name.into(),
            unit: String::new(),
            nominal: 1.0,
            description: String::new(),
            expr,
            lower,
            upper,
        }
    }

    /// The constraint as a row (name, unit, nominal, description, expression).
    pub fn row(&self) -> RowIr {
        RowIr {
            name: self.name.clone(),
            unit: self.unit.clone(),
            nominal: self.nominal,
            description: self.description.clone(),
            expr: self.expr,
        }
    }
}

impl OutputIr {
    /// An output with no unit and no description.
    pub fn new(name: impl Into<String>, expr: ExprId) -> Self {
        OutputIr {
            name: name.into(),
            unit: String::new(),
            description: String::new(),
            expr,
        }
    }
}

/// An output: a reported quantity, not differentiated.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputIr {
    /// Name from the model.
    pub name: String,
    /// Unit; empty when dimensionless.
    pub unit: String,
    /// Free description.
    pub description: String,
    /// The output's expression.
    pub expr: ExprId,
}

/// A model in symbolic form. `Var(i)` nodes index `vars`, `Param(i)` nodes index `params`.
#[derive(Clone, Debug, Default)]
pub struct ModelIr {
    /// Name of the model (becomes the generated type's name).
    pub name: String,
    /// The expressions.
    pub dag: Dag,
    /// The entries of `v`, in order: `n_x` derivatives (`Derivative { state: 0 }`,
    /// `{ state: 1 }`, ...), the `n_x` states in the same order, the algebraic unknowns, the controls.
    pub vars: Vec<VarInfo>,
    /// The entries of `p`, in order.
    pub params: Vec<ParamInfo>,
    /// The DAE residuals (`n_x + n_z` of them).
    pub equations: Vec<RowIr>,
    /// The path constraints.
    pub constraints: Vec<ConstraintIr>,
    /// The objective integrand terms.
    pub objectives: Vec<RowIr>,
    /// The outputs.
    pub outputs: Vec<OutputIr>,
}

/// Why a [`ModelIr`] was rejected.
#[derive(Clone, Debug, PartialEq)]
pub enum IrError {
    /// `vars[index]` is not where its kind belongs in `[xdot; x; z; u]`.
    VarOrder {
        /// Index in `vars`.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The number of equations is not `n_x + n_z`.
    EquationCount {
        /// `n_x + n_z`.
        expected: usize,
        /// Number of equations given.
        found: usize,
    },
    /// Two variables or two parameters have the same name (parameters: the same key).
    Duplicate {
        /// The name.
        name: String,
    },
    /// A node refers to an operand, variable or parameter that does not exist, or is a `Lambda`.
    BadNode {
        /// The node's id.
        id: u32,
    },
    /// A row or output is not a node of the DAG.
    BadRoot {
        /// The row's or output's name.
        name: String,
    },
    /// A bound or nominal value is invalid (NaN bound, `lower > upper`, nominal not finite and positive).
    BadNumber {
        /// The variable's or row's name.
        name: String,
    },
}

impl fmt::Display for IrError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IrError::VarOrder { index, name } => write!(
                f,
                "variable {index} `{name}` is out of order: v must be [der(x) in state order; x; z; u]"
            ),
            IrError::EquationCount { expected, found } => {
                write!(f, "the model has {found} equations, expected n_x + n_z = {expected}")
            }
            IrError::Duplicate { name } => write!(f, "`{name}` is declared twice"),
            IrError::BadNode { id } => write!(f, "expression node {id} refers to nothing"),
            IrError::BadRoot { name } => write!(f, "row or output `{name}` has no expression"),
            IrError::BadNumber { name } => write!(f, "`{name}` has an invalid bound or nominal value"),
        }
    }
}

impl std::error::Error for IrError {}

/// The counts `(n_x, n_z, n_u)` implied by the kinds of `vars`.
fn dims(vars: &[VarInfo]) -> (usize, usize, usize) {
    let count = |k: fn(&VarKind) -> bool| vars.iter().filter(|v| k(&v.kind)).count();
    (
        count(|k| matches!(k, VarKind::State)),
        count(|k| matches!(k, VarKind::Algebraic)),
        count(|k| matches!(k, VarKind::Control)),
    )
}

impl ModelIr {
    /// An empty model called `name`.
    pub fn new(name: impl Into<String>) -> Self {
        ModelIr {
            name: name.into(),
            ..ModelIr::default()
        }
    }

    /// All rows' expressions in order: equations, constraints, objective terms.
    pub fn row_exprs(&self) -> Vec<ExprId> {
        self.equations
            .iter()
            .map(|r| r.expr)
            .chain(self.constraints.iter().map(|c| c.expr))
            .chain(self.objectives.iter().map(|r| r.expr))
            .collect()
    }

    /// The names used to print expressions of this model.
    pub fn names(&self) -> Names {
        Names {
            vars: self.vars.iter().map(|v| v.name.to_string()).collect(),
            params: self.params.iter().map(|p| p.name.to_string()).collect(),
            rows: self
                .equations
                .iter()
                .map(|r| r.name.clone())
                .chain(self.constraints.iter().map(|c| c.name.clone()))
                .chain(self.objectives.iter().map(|r| r.name.clone()))
                .collect(),
        }
    }

    /// `expr` in readable infix form, with the model's names.
    pub fn print(&self, expr: ExprId) -> String {
        print::infix(&self.dag, expr, &self.names())
    }

    /// Checks the ordering of `vars`, the equation count, names, numbers and every node.
    pub fn validate(&self) -> Result<(), IrError> {
        let (n_x, n_z, n_u) = dims(&self.vars);
        for (index, v) in self.vars.iter().enumerate() {
            let ok = match v.kind {
                VarKind::Derivative { state } => index < n_x && state as usize == index,
                VarKind::State => (n_x..2 * n_x).contains(&index),
                VarKind::Algebraic => (2 * n_x..2 * n_x + n_z).contains(&index),
                VarKind::Control => (2 * n_x + n_z..2 * n_x + n_z + n_u).contains(&index),
            };
            if !ok || self.vars.len() != 2 * n_x + n_z + n_u {
                return Err(IrError::VarOrder {
                    index,
                    name: v.name.to_string(),
                });
            }
            let bounds_ok = !(v.lower.is_nan() || v.upper.is_nan() || v.lower > v.upper);
            if !(bounds_ok && v.nominal.is_finite() && v.nominal > 0.0) {
                return Err(IrError::BadNumber {
                    name: v.name.to_string(),
                });
            }
        }
        if self.equations.len() != n_x + n_z {
            return Err(IrError::EquationCount {
                expected: n_x + n_z,
                found: self.equations.len(),
            });
        }
        let mut seen = HashSet::new();
        for name in self.vars.iter().map(|v| &v.name) {
            if !seen.insert(name.as_ref()) {
                return Err(IrError::Duplicate {
                    name: name.to_string(),
                });
            }
        }
        let mut seen = HashSet::new();
        for key in self.params.iter().map(|p| &p.key) {
            if !seen.insert(key.as_ref()) {
                return Err(IrError::Duplicate {
                    name: key.to_string(),
                });
            }
        }
        for (k, node) in self.dag.nodes().iter().enumerate() {
            let ok = match *node {
                Node::Var(i) => (i as usize) < self.vars.len(),
                Node::Param(i) => (i as usize) < self.params.len(),
                Node::Lambda(_) => false,
                _ => node.children().all(|c| c.index() < k),
            };
            if !ok {
                return Err(IrError::BadNode { id: k as u32 });
            }
        }
        let constraint_rows: Vec<RowIr> = self.constraints.iter().map(ConstraintIr::row).collect();
        let rows = self
            .equations
            .iter()
            .chain(&constraint_rows)
            .chain(&self.objectives);
        for r in rows {
            if r.expr.index() >= self.dag.len() {
                return Err(IrError::BadRoot {
                    name: r.name.clone(),
                });
            }
            if !(r.nominal.is_finite() && r.nominal > 0.0) {
                return Err(IrError::BadNumber {
                    name: r.name.clone(),
                });
            }
        }
        for c in &self.constraints {
            if c.lower.is_nan() || c.upper.is_nan() || c.lower > c.upper {
                return Err(IrError::BadNumber {
                    name: c.name.clone(),
                });
            }
        }
        if let Some(o) = self
            .outputs
            .iter()
            .find(|o| o.expr.index() >= self.dag.len())
        {
            return Err(IrError::BadRoot {
                name: o.name.clone(),
            });
        }
        Ok(())
    }

    /// The runtime metadata of the model.
    pub fn info(&self) -> ModelInfo {
        let (n_x, n_z, n_u) = dims(&self.vars);
        let row = |r: &RowIr, kind| RowInfo {
            name: r.name.clone().into(),
            unit: r.unit.clone().into(),
            nominal: r.nominal,
            kind,
            description: r.description.clone().into(),
        };
        let rows: Vec<RowInfo> = self
            .equations
            .iter()
            .map(|r| row(r, RowKind::Equation))
            .chain(self.constraints.iter().map(|c| {
                row(
                    &c.row(),
                    RowKind::Constraint {
                        lower: c.lower,
                        upper: c.upper,
                    },
                )
            }))
            .chain(self.objectives.iter().map(|r| row(r, RowKind::Objective)))
            .collect();
        let outputs: Vec<OutputInfo> = self
            .outputs
            .iter()
            .map(|o| OutputInfo {
                name: o.name.clone().into(),
                unit: o.unit.clone().into(),
                description: o.description.clone().into(),
            })
            .collect();
        ModelInfo {
            name: self.name.clone().into(),
            n_x,
            n_z,
            n_u,
            n_con: self.constraints.len(),
            n_obj: self.objectives.len(),
            vars: self.vars.clone().into(),
            params: self.params.clone().into(),
            rows: rows.into(),
            outputs: outputs.into(),
        }
    }

    /// Validates, then differentiates (forward-mode Jacobian, forward-over-reverse
    /// Hessian, and both with respect to the parameters, see [`crate::forward`]),
    /// finds the sparsity and schedules every function.
    pub fn compile(&self) -> Result<CompiledIr, IrError> {
        self.validate()?;
        let mut dag = self.dag.clone();
        let rows = self.row_exprs();
        let jac = forward::jacobian(&mut dag, &rows);
        let jacobian = sparsity::structural(&mut dag, jac);
        let hess = forward::hessian(&mut dag, &rows);
        let hessian = sparsity::structural(&mut dag, hess);
        let pjac = forward::param_jacobian(&mut dag, &rows);
        let param_jacobian = sparsity::structural(&mut dag, pjac);
        let mixed = forward::mixed_hessian(&mut dag, &rows);
        let mixed_hessian = sparsity::structural(&mut dag, mixed);
        let outputs: Vec<ExprId> = self.outputs.iter().map(|o| o.expr).collect();
        let jac_roots: Vec<ExprId> = jacobian.iter().map(|e| e.expr).collect();
        let hess_roots: Vec<ExprId> = hessian.iter().map(|e| e.expr).collect();
        let pjac_roots: Vec<ExprId> = param_jacobian.iter().map(|e| e.expr).collect();
        let mixed_roots: Vec<ExprId> = mixed_hessian.iter().map(|e| e.expr).collect();
        let eval_roots: Vec<ExprId> = rows.iter().chain(&jac_roots).copied().collect();
        let all_roots: Vec<ExprId> = eval_roots.iter().chain(&hess_roots).copied().collect();
        let schedules = Schedules {
            residual: Schedule::new(&dag, &rows),
            jacobian: Schedule::new(&dag, &jac_roots),
            hessian: Schedule::new(&dag, &hess_roots),
            outputs: Schedule::new(&dag, &outputs),
            eval: Schedule::new(&dag, &eval_roots),
            eval_all: Schedule::new(&dag, &all_roots),
            param_jacobian: Schedule::new(&dag, &pjac_roots),
            mixed_hessian: Schedule::new(&dag, &mixed_roots),
        };
        Ok(CompiledIr {
            info: self.info(),
            names: self.names(),
            dag,
            rows,
            outputs,
            jacobian,
            hessian,
            param_jacobian,
            mixed_hessian,
            schedules,
        })
    }
}

/// The schedules of the eight functions of a model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedules {
    /// Rows (residual, constraints, objective terms).
    pub residual: Schedule,
    /// Jacobian values.
    pub jacobian: Schedule,
    /// Hessian values.
    pub hessian: Schedule,
    /// Outputs.
    pub outputs: Schedule,
    /// Rows then Jacobian values.
    pub eval: Schedule,
    /// Rows, Jacobian values, then Hessian values.
    pub eval_all: Schedule,
    /// Parameter Jacobian values.
    pub param_jacobian: Schedule,
    /// Mixed (`v`, `p`) Hessian values.
    pub mixed_hessian: Schedule,
}

/// A model ready for emission or interpretation: its DAG extended by the
/// derivatives, the structural entries and the schedules.
#[derive(Clone, Debug)]
pub struct CompiledIr {
    /// Runtime metadata.
    pub info: ModelInfo,
    /// Names for printing.
    pub names: Names,
    /// The model's DAG with the derivative nodes added.
    pub dag: Dag,
    /// Row expressions: equations, constraints, objective terms.
    pub rows: Vec<ExprId>,
    /// Output expressions.
    pub outputs: Vec<ExprId>,
    /// Structural Jacobian entries, sorted by `(row, col)`.
    pub jacobian: Vec<Entry>,
    /// Structural lower-triangle Hessian entries of `sum_i lambda_i row_i`, sorted by `(row, col)`.
    pub hessian: Vec<Entry>,
    /// Structural entries `d row / d p[col]` of the parameter Jacobian, sorted by `(row, col)`.
    pub param_jacobian: Vec<Entry>,
    /// Structural entries `d^2 L / (d v[row] d p[col])` of the mixed Hessian of
    /// `sum_i lambda_i row_i`, sorted by `(row, col)`.
    pub mixed_hessian: Vec<Entry>,
    /// Evaluation orders.
    pub schedules: Schedules,
}

impl CompiledIr {
    /// The Jacobian's `(row, col)` pattern.
    pub fn jacobian_pattern(&self) -> Vec<(u32, u32)> {
        sparsity::pattern(&self.jacobian)
    }

    /// The Hessian's `(row, col)` pattern (lower triangle).
    pub fn hessian_pattern(&self) -> Vec<(u32, u32)> {
        sparsity::pattern(&self.hessian)
    }

    /// The parameter Jacobian's `(row, parameter)` pattern.
    pub fn param_jacobian_pattern(&self) -> Vec<(u32, u32)> {
        sparsity::pattern(&self.param_jacobian)
    }

    /// The mixed Hessian's `(variable, parameter)` pattern.
    pub fn mixed_hessian_pattern(&self) -> Vec<(u32, u32)> {
        sparsity::pattern(&self.mixed_hessian)
    }

    /// `expr` in readable infix form, with the model's names.
    pub fn print(&self, expr: ExprId) -> String {
        print::infix(&self.dag, expr, &self.names)
    }

    /// `expr` as `let` bindings of its shared subexpressions followed by the result.
    pub fn print_shared(&self, expr: ExprId) -> String {
        print::with_bindings(&self.dag, &[expr], &self.names)
    }
}
