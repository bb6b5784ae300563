//! Evaluation order of the nodes a function needs, shared by emission and the tape.
//!
//! A [`Schedule`] lists, in topological (id) order, every non-leaf node reachable
//! from a function's roots, each once: a subexpression common to several roots
//! (e.g. to the residual, the Jacobian and the Hessian in the combined
//! evaluation) is computed once. Each scheduled node gets a slot of a flat
//! temporaries array; a slot is reused once the last reader of its value has run
//! (roots are never overwritten), so the array stays small. Leaves (constants and
//! inputs) get no slot: they are read where they are. This module reads the DAG
//! and builds nothing in it.

use crate::dag::{Dag, ExprId};

/// Marks a node that has no slot.
pub const NO_SLOT: u32 = u32::MAX;

/// The order and temporaries of one function of the model.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schedule {
    /// The function's results, in output order (may be leaves, may repeat).
    pub roots: Vec<ExprId>,
    /// The non-leaf nodes to compute, in topological order.
    pub order: Vec<ExprId>,
    /// For every node of the DAG, its slot in the temporaries array, or [`NO_SLOT`].
    pub slots: Vec<u32>,
    /// Number of slots of the temporaries array.
    pub n_slots: u32,
}

impl Schedule {
    /// Schedules the nodes needed by `roots` (ids outside the DAG are ignored).
    pub fn new(dag: &Dag, roots: &[ExprId]) -> Schedule {
        let n = dag.len();
        let mut needed = vec![false; n];
        let mut stack: Vec<ExprId> = roots.iter().copied().filter(|r| r.index() < n).collect();
        while let Some(id) = stack.pop() {
            let k = id.index();
            if needed[k] {
                continue;
            }
            let Some(node) = dag.get(id) else { continue };
            if node.is_leaf() {
                continue;
            }
            needed[k] = true;
            stack.extend(
                node.children()
                    .filter(|c| c.index() < n && !needed[c.index()]),
            );
        }
        let order: Vec<ExprId> = (0..n)
            .filter(|&k| needed[k])
            .map(|k| ExprId(k as u32))
            .collect();

        const FOREVER: usize = usize::MAX;
        let mut last_use = vec![0usize; n];
        for (pos, &id) in order.iter().enumerate() {
            if let Some(node) = dag.get(id) {
                for c in node.children() {
                    if c.index() < n && needed[c.index()] {
                        last_use[c.index()] = pos;
                    }
                }
            }
        }
        for r in roots {
            if r.index() < n {
                last_use[r.index()] = FOREVER;
            }
        }

        let mut slots = vec![NO_SLOT; n];
        let mut free: Vec<u32> = Vec::new();
        let mut n_slots = 0u32;
        let mut expiring: Vec<u32> = Vec::new();
        for (pos, &id) in order.iter().enumerate() {
            expiring.clear();
            if let Some(node) = dag.get(id) {
                for c in node.children() {
                    let ck = c.index();
                    let expires =
                        ck < n && needed[ck] && last_use[ck] == pos && slots[ck] != NO_SLOT;
                    if expires && !expiring.contains(&slots[ck]) {
                        expiring.push(slots[ck]);
                    }
                }
            }
            free.extend(expiring.iter().copied());
            let slot = free.pop().unwrap_or_else(|| {
                n_slots += 1;
                n_slots - 1
            });
            slots[id.index()] = slot;
        }
        Schedule {
            roots: roots.to_vec(),
            order,
            slots,
            n_slots,
        }
    }

    /// Splits `roots` into consecutive ranges whose schedules each compute at most
    /// `limit` nodes (a root that alone needs more is a range of its own). The
    /// ranges cover `roots` in order; a node several ranges need counts in each.
    pub fn split(dag: &Dag, roots: &[ExprId], limit: usize) -> Vec<std::ops::Range<usize>> {
        let n = dag.len();
        let mut needed = vec![false; n];
        let (mut part, mut stack) = (Vec::new(), Vec::new());
        // Marks the unmarked non-leaf nodes `root` needs; returns how many.
        let mut mark = |root: ExprId, needed: &mut Vec<bool>, part: &mut Vec<usize>| {
            let before = part.len();
            stack.push(root);
            while let Some(id) = stack.pop() {
                let k = id.index();
                match dag.get(id) {
                    Some(node) if !needed[k] && !node.is_leaf() => {
                        needed[k] = true;
                        part.push(k);
                        stack.extend(node.children());
                    }
                    _ => {}
                }
            }
            part.len() - before
        };
        let mut ranges = Vec::new();
        let mut start = 0;
        for (k, &root) in roots.iter().enumerate() {
            let before = part.len();
            let added = mark(root, &mut needed, &mut part);
            if k > start && before + added > limit {
                ranges.push(start..k);
                start = k;
                for &i in &part {
                    needed[i] = false;
                }
                part.clear();
                mark(root, &mut needed, &mut part);
            }
        }
        if start < roots.len() {
            ranges.push(start..roots.len());
        }
        ranges
    }

    /// The slot of `id`, if it is scheduled.
    pub fn slot(&self, id: ExprId) -> Option<u32> {
        self.slots
            .get(id.index())
            .copied()
            .filter(|&s| s != NO_SLOT)
    }

    /// Number of nodes computed.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Whether the function computes no node (all its roots are leaves).
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_and_reuses_slots() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let a = d.mul(x, y);
        let s = d.sin(a);
        let c = d.cos(a);
        let r1 = d.add(s, c);
        let e = d.exp(r1);
        let l = d.log(e);
        let sched = Schedule::new(&d, &[l, x, r1]);
        assert_eq!(sched.order, vec![a, s, c, r1, e, l]);
        assert_eq!(sched.len(), 6);
        assert!(sched.slot(x).is_none());
        assert!(sched.n_slots < 6);
        let (sr, se, sl) = (sched.slot(r1), sched.slot(e), sched.slot(l));
        assert_ne!(sr, se);
        assert_ne!(sr, sl);
    }

    #[test]
    fn split_bounds_the_nodes_of_each_range() {
        let mut d = Dag::new();
        let x = d.var(0);
        let y = d.var(1);
        let a = d.mul(x, y);
        let s = d.sin(a);
        let c = d.cos(a);
        let e = d.exp(x);
        let roots = [s, c, e, x];
        // s and c need 2 nodes each (a shared), e needs 1, x none.
        assert_eq!(Schedule::split(&d, &roots, 3), vec![0..2, 2..4]);
        assert_eq!(Schedule::split(&d, &roots, 2), vec![0..1, 1..2, 2..4]);
        assert_eq!(Schedule::split(&d, &roots, 1), vec![0..1, 1..2, 2..4]);
        assert_eq!(Schedule::split(&d, &roots, 100), vec![0..4]);
        assert!(Schedule::split(&d, &[], 3).is_empty());
    }

    #[test]
    fn bad_ids_are_ignored() {
        let mut d = Dag::new();
        let x = d.var(0);
        let s = d.sin(x);
        let sched = Schedule::new(&d, &[ExprId(77), s]);
        assert_eq!(sched.order, vec![s]);
    }
}
