//! Forward-mode (tangent) differentiation on the DAG, and the Jacobian and
//! Hessian built with it, with respect to `v` and to the parameters `p`.
//!
//! A forward sweep in the direction of `v[k]` visits, in id order, the nodes that
//! some roots need and that depend on a `Var`, and builds for each node that
//! depends on `v[k]` its tangent: the sum over its operands of the operand's
//! term. That term is the operand's local adjoint of [`crate::diff`] with the
//! operand's tangent as the adjoint (it is linear in it), so both modes use one
//! set of rules. The tangent of a node in direction `k` does not depend on the
//! roots of the sweep: hash-consing gives every sweep that reaches a node the
//! same id for its tangent.
//!
//! That is what the combined evaluation exploits. The Jacobian is
//! `J[i][k] = tangent_k(row_i)` and the Hessian of the Lagrangian is
//! forward-over-reverse, `H[j][k] = tangent_k(dL/dv_j)` with the gradient from
//! one reverse sweep seeded with the `Lambda`s. The gradient contains the
//! model's nodes, so the Hessian's sweeps build the tangents of the model's
//! nodes again, and get the Jacobian's nodes: evaluating the rows, the Jacobian
//! and the Hessian together costs little more than the Hessian alone.
//!
//! The parameter Jacobian is the same sweeps in the direction of a `Param`
//! (over the nodes that depend on a parameter): `Jp[i][j] = tangent_pj(row_i)`.
//! The mixed Hessian is forward in `v` over reverse in `p`,
//! `Hvp[k][j] = tangent_vk(dL/dp_j)`: the reverse sweep seeded with the
//! `Lambda`s, carried on into the nodes that depend on parameters only, gives
//! `dL/dp` with the adjoints of the gradient `dL/dv` (the same nodes), and the
//! sweeps in the directions of `v` then reuse the tangents that the Jacobian
//! and the Hessian built. (Forward in `p` over reverse in `v` gives the same
//! values but, on the vehicle models, about 1.6 times the nodes: a model has
//! more parameters than variables, and the tangents in `p` share nothing with
//! the Jacobian.) This module builds nodes in the DAG and knows nothing of
//! models or code.

use crate::dag::{Dag, ExprId, Node};
use crate::diff::{self, Contributions, Entry};
use crate::sparsity::{cone, param_cone};

/// Reusable state of forward sweeps (tangent slots).
#[derive(Debug, Default)]
pub struct Forward {
    tan: Vec<Option<ExprId>>,
    touched: Vec<usize>,
    contrib: Contributions,
}

impl Forward {
    /// Fresh sweep state.
    pub fn new() -> Self {
        Forward::default()
    }

    /// The tangent of `node` (= `id`) from its operands' tangents; `None` if zero.
    fn tangent(&mut self, dag: &mut Dag, id: ExprId, node: Node) -> Option<ExprId> {
        let mut sum: Option<ExprId> = None;
        let children: Vec<ExprId> = node.children().collect();
        for (n, &c) in children.iter().enumerate() {
            let Some(Some(t)) = self.tan.get(c.index()).copied() else {
                continue;
            };
            if children[..n].contains(&c) {
                continue;
            }
            self.contrib.only = Some(c);
            self.contrib.list.clear();
            diff::local_adjoints(dag, id, node, t, &mut self.contrib);
            for term in self.contrib.list.iter().map(|c| c.value) {
                sum = Some(match sum {
                    Some(s) => dag.add(s, term),
                    None => term,
                });
            }
        }
        sum.filter(|&s| !dag.is_const(s, 0.0))
    }

    /// Runs one forward sweep in the direction of `v[var]` over `cone` (from
    /// [`cone`]) and returns the tangent of each of `roots` (`None` where it is zero).
    pub fn sweep(
        &mut self,
        dag: &mut Dag,
        cone: &[ExprId],
        var: u32,
        roots: &[ExprId],
    ) -> Vec<Option<ExprId>> {
        self.sweep_from(dag, cone, Node::Var(var), roots)
    }

    /// Runs one forward sweep in the direction of `p[param]` over `cone` (from
    /// [`param_cone`]) and returns the tangent of each of `roots` (`None` where it is zero).
    pub fn sweep_param(
        &mut self,
        dag: &mut Dag,
        cone: &[ExprId],
        param: u32,
        roots: &[ExprId],
    ) -> Vec<Option<ExprId>> {
        self.sweep_from(dag, cone, Node::Param(param), roots)
    }

    /// A sweep whose tangent is 1 at the leaf `seed` and 0 at every other leaf.
    fn sweep_from(
        &mut self,
        dag: &mut Dag,
        cone: &[ExprId],
        seed: Node,
        roots: &[ExprId],
    ) -> Vec<Option<ExprId>> {
        self.tan.clear();
        self.tan.resize(dag.len(), None);
        self.touched.clear();
        let one = dag.constant(1.0);
        for &id in cone {
            let Some(node) = dag.get(id).copied() else {
                continue;
            };
            let t = match node {
                n if n == seed => Some(one),
                n if n.is_leaf() => None,
                _ => self.tangent(dag, id, node),
            };
            if let (Some(t), Some(slot)) = (t, self.tan.get_mut(id.index())) {
                *slot = Some(t);
                self.touched.push(id.index());
            }
        }
        let out = roots
            .iter()
            .map(|r| self.tan.get(r.index()).copied().flatten())
            .collect();
        for &k in &self.touched {
            self.tan[k] = None;
        }
        out
    }
}

/// The indices of the `Var`s in `cone`, in increasing order.
fn vars_of(dag: &Dag, cone: &[ExprId]) -> Vec<u32> {
    let mut vars: Vec<u32> = cone
        .iter()
        .filter_map(|&id| match dag.get(id) {
            Some(Node::Var(i)) => Some(*i),
            _ => None,
        })
        .collect();
    vars.sort_unstable();
    vars
}

/// The Jacobian of `rows` w.r.t. `v` by forward sweeps: one entry per row and
/// var with a nonzero tangent, in column then row order.
pub fn jacobian(dag: &mut Dag, rows: &[ExprId]) -> Vec<Entry> {
    let cone = cone(dag, rows);
    let mut fwd = Forward::new();
    let mut entries = Vec::new();
    for col in vars_of(dag, &cone) {
        for (row, t) in fwd.sweep(dag, &cone, col, rows).into_iter().enumerate() {
            if let Some(expr) = t {
                entries.push(Entry {
                    row: row as u32,
                    col,
                    expr,
                });
            }
        }
    }
    entries
}

/// The lower triangle (`row >= col`) of the Hessian w.r.t. `v` of the Lagrangian
/// `sum_i lambda_i rows[i]`, forward over reverse, in column then row order.
pub fn hessian(dag: &mut Dag, rows: &[ExprId]) -> Vec<Entry> {
    let grad = diff::lagrangian_gradient(dag, rows);
    let roots: Vec<ExprId> = grad.iter().map(|&(_, g)| g).collect();
    let cone = cone(dag, &roots);
    let mut fwd = Forward::new();
    let mut entries = Vec::new();
    for col in vars_of(dag, &cone) {
        let tangents = fwd.sweep(dag, &cone, col, &roots);
        for (&(row, _), t) in grad.iter().zip(tangents) {
            if let (true, Some(expr)) = (row >= col, t) {
                entries.push(Entry { row, col, expr });
            }
        }
    }
    entries
}

/// The indices of the `Param`s in `cone`, in increasing order.
fn params_of(dag: &Dag, cone: &[ExprId]) -> Vec<u32> {
    let mut params: Vec<u32> = cone
        .iter()
        .filter_map(|&id| match dag.get(id) {
            Some(Node::Param(i)) => Some(*i),
            _ => None,
        })
        .collect();
    params.sort_unstable();
    params
}

/// The Jacobian of `rows` w.r.t. `p` by forward sweeps: one entry (`row`, `col` =
/// parameter index) per row and parameter with a nonzero tangent, in parameter
/// then row order.
pub fn param_jacobian(dag: &mut Dag, rows: &[ExprId]) -> Vec<Entry> {
    let cone = param_cone(dag, rows);
    let mut fwd = Forward::new();
    let mut entries = Vec::new();
    for col in params_of(dag, &cone) {
        let tangents = fwd.sweep_param(dag, &cone, col, rows);
        for (row, t) in tangents.into_iter().enumerate() {
            if let Some(expr) = t {
                entries.push(Entry {
                    row: row as u32,
                    col,
                    expr,
                });
            }
        }
    }
    entries
}

/// The mixed second derivatives `d^2 L / (d v[row] d p[col])` of the Lagrangian
/// `sum_i lambda_i rows[i]`, forward in `v` over reverse in `p`: one entry per
/// variable and parameter with a nonzero tangent, in variable then parameter order.
pub fn mixed_hessian(dag: &mut Dag, rows: &[ExprId]) -> Vec<Entry> {
    let grad = diff::lagrangian_param_gradient(dag, rows);
    let roots: Vec<ExprId> = grad.iter().map(|&(_, g)| g).collect();
    let cone = cone(dag, &roots);
    let mut fwd = Forward::new();
    let mut entries = Vec::new();
    for row in vars_of(dag, &cone) {
        let tangents = fwd.sweep(dag, &cone, row, &roots);
        for (&(col, _), t) in grad.iter().zip(tangents) {
            if let Some(expr) = t {
                entries.push(Entry { row, col, expr });
            }
        }
    }
    entries
}
