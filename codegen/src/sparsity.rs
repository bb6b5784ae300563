//! Exact structural sparsity of the derivatives (Jacobian, Hessian and their
//! parameter counterparts).
//!
//! An entry is structurally present iff its symbolic derivative is not
//! identically zero after simplification (so no dense blocks: the derivative of a
//! row w.r.t. a variable it reaches only through cancelling terms, or through
//! comparisons, is absent). Patterns are sorted by row, then column, without
//! duplicates. Also gives the plain dependency sets of expressions (which `Var`s
//! an expression reaches), an upper bound of the Jacobian pattern used in checks.
//! This module reads the DAG and derivative entries; it builds no nodes except
//! the sums of duplicate entries.

use std::collections::BTreeSet;

use crate::dag::{Dag, ExprId, Node};
use crate::diff::Entry;

/// Drops identically zero entries, sorts by `(row, col)` and merges duplicates (by adding them).
pub fn structural(dag: &mut Dag, mut entries: Vec<Entry>) -> Vec<Entry> {
    entries.sort_by_key(|e| (e.row, e.col));
    let mut out: Vec<Entry> = Vec::with_capacity(entries.len());
    for e in entries {
        match out.last_mut() {
            Some(last) if last.row == e.row && last.col == e.col => {
                last.expr = dag.add(last.expr, e.expr);
            }
            _ => out.push(e),
        }
    }
    out.retain(|e| !dag.is_const(e.expr, 0.0));
    out
}

/// The `(row, col)` pairs of structural entries.
pub fn pattern(entries: &[Entry]) -> Vec<(u32, u32)> {
    entries.iter().map(|e| (e.row, e.col)).collect()
}

/// The nodes that depend on a `Var` and that `roots` need, in id (topological) order.
pub fn cone(dag: &Dag, roots: &[ExprId]) -> Vec<ExprId> {
    cone_by(dag, roots, Dag::depends_on_var)
}

/// The nodes that depend on a `Param` and that `roots` need, in id (topological)
/// order: the nodes a sweep in the direction of a parameter visits.
pub fn param_cone(dag: &Dag, roots: &[ExprId]) -> Vec<ExprId> {
    cone_by(dag, roots, Dag::depends_on_param)
}

/// The nodes that `roots` need and for which `depends` holds (a node for which it
/// does not hold cuts the search: its operands do not depend either).
fn cone_by(dag: &Dag, roots: &[ExprId], depends: fn(&Dag, ExprId) -> bool) -> Vec<ExprId> {
    let mut seen = vec![false; dag.len()];
    let mut stack: Vec<ExprId> = roots.to_vec();
    while let Some(id) = stack.pop() {
        let k = id.index();
        if k >= seen.len() || seen[k] || !depends(dag, id) {
            continue;
        }
        seen[k] = true;
        if let Some(node) = dag.get(id) {
            stack.extend(node.children());
        }
    }
    (0..seen.len())
        .filter(|&k| seen[k])
        .map(|k| ExprId(k as u32))
        .collect()
}

/// The indices of the `Var`s that `root` reaches (ids outside the DAG reach nothing).
pub fn var_dependencies(dag: &Dag, root: ExprId) -> BTreeSet<u32> {
    cone(dag, &[root])
        .into_iter()
        .filter_map(|id| match dag.get(id) {
            Some(Node::Var(i)) => Some(*i),
            _ => None,
        })
        .collect()
}

/// The dependency pattern of `rows`: `(row, var)` for every var a row reaches,
/// an upper bound of the Jacobian pattern.
pub fn dependency_pattern(dag: &Dag, rows: &[ExprId]) -> Vec<(u32, u32)> {
    rows.iter()
        .enumerate()
        .flat_map(|(i, &r)| {
            var_dependencies(dag, r)
                .into_iter()
                .map(move |j| (i as u32, j))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diff;

    #[test]
    fn cancelling_and_piecewise_entries_are_absent() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let z = d.var(2);
        let xy = d.mul(x, y);
        let r0 = d.sub(xy, xy);
        let c = d.lt(z, x);
        let one = d.constant(1.0);
        let two = d.constant(2.0);
        let r1 = d.if_(c, one, two);
        let r2 = d.add(x, z);
        let rows = [r0, r1, r2];
        let jac = diff::jacobian(&mut d, &rows);
        let jac = structural(&mut d, jac);
        assert_eq!(pattern(&jac), vec![(2, 0), (2, 2)]);
        assert_eq!(
            dependency_pattern(&d, &rows),
            vec![(1, 0), (1, 2), (2, 0), (2, 2)]
        );
    }

    #[test]
    fn duplicates_are_merged() {
        let mut d = Dag::new();
        let x = d.var(0);
        let nx = d.neg(x);
        let e = vec![
            Entry {
                row: 0,
                col: 0,
                expr: x,
            },
            Entry {
                row: 0,
                col: 0,
                expr: nx,
            },
            Entry {
                row: 0,
                col: 1,
                expr: x,
            },
        ];
        let s = structural(&mut d, e);
        assert_eq!(pattern(&s), vec![(0, 1)]);
    }
}
