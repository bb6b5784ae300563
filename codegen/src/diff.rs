//! Symbolic differentiation on the DAG, by reverse mode over the DAG, and the
//! local derivative rules that forward mode ([`crate::forward`]) shares.
//!
//! A reverse sweep starts from seeded roots and visits every node that depends
//! on a `Var`, once, in decreasing id order, pushing to each operand its adjoint
//! contribution (built with the simplifying constructors, so the new nodes are
//! shared with the existing ones). A gradient therefore costs a small multiple of
//! the function. [`jacobian`] is one sweep per row; [`lagrangian_gradient`], the
//! gradient of the Lagrangian `sum_i lambda_i row_i` (with `lambda_i` the
//! symbolic [`crate::dag::Node::Lambda`] inputs), is one sweep. (Compilation
//! uses [`crate::forward`]'s Jacobian and Hessian, which share their nodes; its
//! Hessian is forward mode over that gradient.) [`Reverse::sweep_all`] also
//! runs through the nodes that depend on parameters only, for the gradient of
//! the Lagrangian with respect to `p` ([`lagrangian_param_gradient`]).
//!
//! A division by a denominator `d` in a rule (of `/`, `log`, `atan`, `sqrt`) is
//! a product with the reciprocal `1 / d`, one node shared by every sweep through
//! the node: the derivatives then divide once per denominator, not once per
//! derivative entry.
//!
//! Piecewise operators (`if`, `min`, `max`, `abs`) differentiate to the derivative
//! of the active branch, as an `if` node; comparisons and logical operators have
//! derivative zero. The branch that is not taken may be undefined at the point
//! (`if v < 1 then 1 else 1 / v` at `v = 0`): it must not reach the derivative,
//! so the select is applied to the branch's whole derivative, never to an
//! adjoint that is then multiplied by the branch's local derivatives (which would
//! give `0 * inf`). A forward sweep selects between the operands' tangents. A
//! reverse sweep carries an adjoint that reaches a node through selected operands
//! together with its *guard*, the conditions (with the truth values) of the
//! selects on the way, and wraps it in those selects only where it is added to
//! adjoints of other guards and at the inputs. Where a node has an adjoint of a
//! guard contained in another's (the empty guard in particular), the node is on a
//! path that the point takes whenever that guard holds, so the other adjoint
//! (wrapped in its extra conditions) is added to it and the two go on as one;
//! two guards that differ only in the truth value of one condition merge the
//! same way into an `if` of the two adjoints. Other guards go on separately.
//! This module builds nodes in the DAG and knows nothing of models, sparsity
//! patterns or code.

use std::collections::{BinaryHeap, HashMap};

use crate::dag::{Dag, ExprId, Node};
use crate::ops::{BinaryOp, TernaryOp, UnaryOp};

/// One derivative: `d row / d v[col]` (Jacobian), `d^2 L / d v[row] d v[col]`
/// (Hessian), `d row / d p[col]` (parameter Jacobian) or `d^2 L / d v[row] d p[col]`
/// (mixed Hessian).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Entry {
    /// Row index (row of the model, or `v` index for the Hessians).
    pub row: u32,
    /// Column index (`v` index, or `p` index for the parameter derivatives).
    pub col: u32,
    /// The derivative expression.
    pub expr: ExprId,
}

/// `(index, expression)` pairs sorted by index: the adjoints (the derivatives)
/// of the `Var`s or of the `Param`s that a sweep reaches.
pub type Adjoints = Vec<(u32, ExprId)>;

/// A condition of a selecting operator (`if`, `min`, `max`) and the truth value
/// under which it selects an operand.
pub(crate) type Guard = (ExprId, bool);

/// The guard with no condition (the adjoint of a node on a path without selects).
const UNGUARDED: u32 = 0;

/// Interned sets of guards, each sorted by condition: the guard of an adjoint
/// is the conjunction of its conditions.
#[derive(Debug)]
struct GuardSets {
    sets: Vec<Vec<Guard>>,
    index: HashMap<Vec<Guard>, u32>,
}

impl Default for GuardSets {
    fn default() -> Self {
        GuardSets {
            sets: vec![Vec::new()],
            index: HashMap::from([(Vec::new(), UNGUARDED)]),
        }
    }
}

impl GuardSets {
    fn get(&self, id: u32) -> &[Guard] {
        self.sets.get(id as usize).map_or(&[], Vec::as_slice)
    }

    fn intern(&mut self, set: Vec<Guard>) -> u32 {
        if let Some(&id) = self.index.get(&set) {
            return id;
        }
        let id = self.sets.len() as u32;
        self.sets.push(set.clone());
        self.index.insert(set, id);
        id
    }

    /// The set `id` with `guard` added; `None` when it holds the opposite truth
    /// value of the same condition (the adjoint is zero everywhere).
    fn with(&mut self, id: u32, guard: Guard) -> Option<u32> {
        let set = self.get(id);
        match set.iter().find(|g| g.0 == guard.0) {
            Some(g) if g.1 == guard.1 => return Some(id),
            Some(_) => return None,
            None => {}
        }
        let mut set = set.to_vec();
        let at = set.partition_point(|g| g.0 < guard.0);
        set.insert(at, guard);
        Some(self.intern(set))
    }
}

/// `g` where `guard` holds, else zero.
fn select(dag: &mut Dag, (cond, taken): Guard, g: ExprId) -> ExprId {
    let zero = dag.constant(0.0);
    if taken {
        dag.if_(cond, g, zero)
    } else {
        dag.if_(cond, zero, g)
    }
}

/// `g` where every guard of `guards` holds, else zero (the first guard outermost).
fn select_all(dag: &mut Dag, guards: &[Guard], g: ExprId) -> ExprId {
    guards
        .iter()
        .rev()
        .fold(g, |g, &guard| select(dag, guard, g))
}

/// Reusable state of reverse sweeps (adjoint slots and the work queue).
#[derive(Debug, Default)]
pub struct Reverse {
    /// The unguarded adjoint of each node.
    adj: Vec<Option<ExprId>>,
    /// The guarded adjoints of a node (by index): `(guard set, adjoint)`, one per set.
    guarded: HashMap<u32, Vec<(u32, ExprId)>>,
    sets: GuardSets,
    heap: BinaryHeap<u32>,
    contrib: Contributions,
    /// Whether the sweep also propagates into the nodes that depend on a `Param`
    /// only, and reports the adjoints of the `Param`s (see [`Reverse::sweep_all`]).
    params: bool,
    param_grads: Adjoints,
}

impl Reverse {
    /// Fresh sweep state.
    pub fn new() -> Self {
        Reverse::default()
    }

    fn accumulate(&mut self, dag: &mut Dag, node: ExprId, set: u32, value: ExprId) {
        let depends = dag.depends_on_var(node) || (self.params && dag.depends_on_param(node));
        if !depends || dag.is_const(value, 0.0) {
            return;
        }
        let k = node.index();
        if k >= self.adj.len() {
            return;
        }
        let fresh = self.adj[k].is_none() && !self.guarded.contains_key(&node.0);
        if set == UNGUARDED {
            self.adj[k] = Some(match self.adj[k] {
                Some(old) => dag.add(old, value),
                None => value,
            });
        } else {
            let list = self.guarded.entry(node.0).or_default();
            match list.iter_mut().find(|(s, _)| *s == set) {
                Some((_, old)) => *old = dag.add(*old, value),
                None => list.push((set, value)),
            }
        }
        if fresh {
            self.heap.push(node.0);
        }
    }

    /// Merges the adjoints of one node (see the module documentation): a guard
    /// that contains another is added to it, wrapped in its extra conditions; two
    /// guards that differ in one condition's truth value become an `if` under the
    /// rest. The result's guards are pairwise neither contained nor complementary.
    fn merge(&mut self, dag: &mut Dag, mut adjoints: Vec<(u32, ExprId)>) -> Vec<(u32, ExprId)> {
        'again: loop {
            adjoints.sort_by_key(|&(s, _)| (self.sets.get(s).len(), s));
            for j in 1..adjoints.len() {
                for i in 0..j {
                    let (si, gi) = adjoints[i];
                    let (sj, gj) = adjoints[j];
                    let (a, b) = (self.sets.get(si), self.sets.get(sj));
                    if a.iter().all(|g| b.contains(g)) {
                        let extra: Vec<Guard> =
                            b.iter().filter(|g| !a.contains(g)).copied().collect();
                        let w = select_all(dag, &extra, gj);
                        adjoints[i].1 = dag.add(gi, w);
                        adjoints.remove(j);
                        continue 'again;
                    }
                    if a.len() != b.len() {
                        continue;
                    }
                    let differ: Vec<usize> = (0..a.len()).filter(|&n| a[n] != b[n]).collect();
                    if let [n] = differ[..] {
                        if a[n].0 == b[n].0 {
                            let (cond, taken) = a[n];
                            let (yes, no) = if taken { (gi, gj) } else { (gj, gi) };
                            let mut rest = a.to_vec();
                            rest.remove(n);
                            let set = self.sets.intern(rest);
                            adjoints[i] = (set, dag.if_(cond, yes, no));
                            adjoints.remove(j);
                            continue 'again;
                        }
                    }
                }
            }
            return adjoints;
        }
    }

    /// Runs one reverse sweep from `seeds` (`(root, seed)` pairs: the adjoint of
    /// `root` starts at `seed`) and returns `(var index, adjoint)` for every `Var`
    /// reached, sorted by var index. Adjoints that simplify to zero are left out.
    pub fn sweep(&mut self, dag: &mut Dag, seeds: &[(ExprId, ExprId)]) -> Adjoints {
        self.adj.clear();
        self.adj.resize(dag.len(), None);
        self.guarded.clear();
        self.heap.clear();
        for &(root, seed) in seeds {
            self.accumulate(dag, root, UNGUARDED, seed);
        }
        let mut grads = Vec::new();
        while let Some(k) = self.heap.pop() {
            let id = ExprId(k);
            let mut adjoints = self.guarded.remove(&k).unwrap_or_default();
            if let Some(g) = self.adj.get_mut(k as usize).and_then(Option::take) {
                adjoints.push((UNGUARDED, g));
            }
            let Some(node) = dag.get(id).copied() else {
                continue;
            };
            let adjoints = self.merge(dag, adjoints);
            if let Node::Var(i) | Node::Param(i) = node {
                let mut total: Option<ExprId> = None;
                for (set, g) in adjoints {
                    let guards = self.sets.get(set).to_vec();
                    let w = select_all(dag, &guards, g);
                    total = Some(match total {
                        Some(t) => dag.add(t, w),
                        None => w,
                    });
                }
                match (node, total) {
                    (_, Some(g)) if dag.is_const(g, 0.0) => {}
                    (Node::Var(_), Some(g)) => grads.push((i, g)),
                    (_, Some(g)) => self.param_grads.push((i, g)),
                    (_, None) => {}
                }
                continue;
            }
            let mut contrib = std::mem::take(&mut self.contrib);
            for (set, g) in adjoints {
                contrib.list.clear();
                contrib.params = self.params;
                contrib.defer = true;
                local_adjoints(dag, id, node, g, &mut contrib);
                for c in &contrib.list {
                    let set = match c.guard {
                        Some(guard) => self.sets.with(set, guard),
                        None => Some(set),
                    };
                    if let Some(set) = set {
                        self.accumulate(dag, c.operand, set, c.value);
                    }
                }
            }
            self.contrib = contrib;
        }
        grads.sort_by_key(|&(i, _)| i);
        grads
    }

    /// [`Reverse::sweep`] through the nodes that depend on a `Var` or on a
    /// `Param`: the adjoints of the `Var`s and those of the `Param`s, each sorted
    /// by index. The adjoints of the nodes that depend on a `Var` are those of
    /// [`Reverse::sweep`] (the same nodes, by hash-consing).
    pub fn sweep_all(&mut self, dag: &mut Dag, seeds: &[(ExprId, ExprId)]) -> (Adjoints, Adjoints) {
        self.params = true;
        self.param_grads.clear();
        let grads = self.sweep(dag, seeds);
        self.params = false;
        let mut param_grads = std::mem::take(&mut self.param_grads);
        param_grads.sort_by_key(|&(i, _)| i);
        (grads, param_grads)
    }
}

/// The contribution of a node's adjoint to one operand's.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Contribution {
    /// The operand.
    pub(crate) operand: ExprId,
    /// The contribution (where `guard` holds, if there is one).
    pub(crate) value: ExprId,
    /// With [`Contributions::defer`], for an operand of `if`, `min` or `max`:
    /// the condition under which the operand is selected; the contribution is
    /// zero where it does not hold. Without it, the select is in `value`.
    pub(crate) guard: Option<Guard>,
}

/// The local adjoint contributions of one node, for the operands they are wanted
/// for: every operand that depends on a `Var` (reverse sweeps), or one given
/// operand (forward sweeps, [`crate::forward`]).
#[derive(Debug, Default)]
pub(crate) struct Contributions {
    /// `None` for all `Var`-dependent operands, `Some(c)` for the operand `c` only.
    pub(crate) only: Option<ExprId>,
    /// The contributions, in operand order.
    pub(crate) list: Vec<Contribution>,
    /// With `only = None`: whether the operands that depend on a `Param` (and
    /// on no `Var`) are wanted too.
    pub(crate) params: bool,
    /// Whether the contribution to a selected operand is given unselected with
    /// its guard (reverse sweeps) instead of as an `if` node (forward sweeps).
    pub(crate) defer: bool,
}

impl Contributions {
    /// Reverse sweeps want every operand that depends on a `Var`; a forward sweep
    /// wants its one operand with a nonzero tangent, whatever input (a `Var` or,
    /// for the parameter derivatives, a `Param`) that tangent comes from.
    fn wants(&self, dag: &Dag, c: ExprId) -> bool {
        match self.only {
            Some(o) => o == c,
            None => dag.depends_on_var(c) || (self.params && dag.depends_on_param(c)),
        }
    }

    fn push(&mut self, (operand, value): (ExprId, ExprId)) {
        self.list.push(Contribution {
            operand,
            value,
            guard: None,
        });
    }

    fn extend(&mut self, pair: Option<(ExprId, ExprId)>) {
        if let Some(pair) = pair {
            self.push(pair);
        }
    }

    /// The contribution `g` to `operand`, which the node selects where `guard` holds.
    fn selected(&mut self, dag: &mut Dag, operand: ExprId, g: ExprId, guard: Guard) {
        if self.defer {
            self.list.push(Contribution {
                operand,
                value: g,
                guard: Some(guard),
            });
        } else {
            let value = select(dag, guard, g);
            self.push((operand, value));
        }
    }
}

/// `g / d` as `g * (1 / d)`: the reciprocal is one node, shared by every sweep
/// that passes through a node with denominator `d`.
fn over(dag: &mut Dag, g: ExprId, d: ExprId) -> ExprId {
    let one = dag.constant(1.0);
    let r = dag.div(one, d);
    dag.mul(g, r)
}

/// Pushes `(operand, adjoint contribution)` of node `id` (= `node`) with adjoint `g`
/// for every operand that depends on a `Var` and that `out` wants. The contribution
/// is linear in `g`: with `g` the tangent of an operand, it is that operand's term
/// of the node's tangent.
pub(crate) fn local_adjoints(
    dag: &mut Dag,
    id: ExprId,
    node: Node,
    g: ExprId,
    out: &mut Contributions,
) {
    match node {
        Node::Const(_) | Node::Var(_) | Node::Param(_) | Node::Lambda(_) => {}
        Node::Unary(op, a) => {
            if !out.wants(dag, a) {
                return;
            }
            let d = match op {
                UnaryOp::Neg => dag.neg(g),
                UnaryOp::Sin => {
                    let c = dag.cos(a);
                    dag.mul(g, c)
                }
                UnaryOp::Cos => {
                    let s = dag.sin(a);
                    let m = dag.mul(g, s);
                    dag.neg(m)
                }
                UnaryOp::Tan => {
                    let one = dag.constant(1.0);
                    let n2 = dag.powi(id, 2);
                    let s = dag.add(one, n2);
                    dag.mul(g, s)
                }
                UnaryOp::Atan => {
                    let one = dag.constant(1.0);
                    let a2 = dag.powi(a, 2);
                    let s = dag.add(one, a2);
                    over(dag, g, s)
                }
                UnaryOp::Exp => dag.mul(g, id),
                UnaryOp::Log => over(dag, g, a),
                UnaryOp::Sqrt => {
                    let half = dag.constant(0.5);
                    let r = dag.div(half, id);
                    dag.mul(g, r)
                }
                UnaryOp::Tanh => {
                    let one = dag.constant(1.0);
                    let n2 = dag.powi(id, 2);
                    let s = dag.sub(one, n2);
                    dag.mul(g, s)
                }
                UnaryOp::Abs => {
                    let zero = dag.constant(0.0);
                    let c = dag.lt(a, zero);
                    let ng = dag.neg(g);
                    dag.if_(c, ng, g)
                }
                UnaryOp::Not => return,
            };
            out.push((a, d));
        }
        Node::PowI(a, n) => {
            if out.wants(dag, a) {
                let k = dag.constant(n as f64);
                let p = dag.powi(a, n.saturating_sub(1));
                let kp = dag.mul(k, p);
                out.push((a, dag.mul(g, kp)));
            }
        }
        Node::Binary(op, a, b) => binary_adjoints(dag, id, op, a, b, g, out),
        Node::Ternary(op, a, b, c) => ternary_adjoints(dag, op, a, b, c, g, out),
    }
}

/// The condition under which `min(a, b)` or `max(a, b)` (`op`) is `a`: `a <= b`
/// (`a >= b`), or `b` is NaN, since `f64::min` and `f64::max` then give the
/// other operand (the derivative follows the operand the value takes). `b != b`
/// is stored as given: the constructor's rule `x != x -> 0` holds for numbers only.
fn min_max_takes_first(dag: &mut Dag, op: BinaryOp, a: ExprId, b: ExprId) -> ExprId {
    let b_value = dag.as_const(b);
    if b_value.is_some_and(f64::is_nan) {
        return dag.constant(1.0);
    }
    let order = if op == BinaryOp::Min {
        dag.le(a, b)
    } else {
        dag.ge(a, b)
    };
    if b_value.is_some() {
        return order;
    }
    let b_nan = dag.intern(Node::Binary(BinaryOp::Ne, b, b));
    dag.or(order, b_nan)
}

fn binary_adjoints(
    dag: &mut Dag,
    id: ExprId,
    op: BinaryOp,
    a: ExprId,
    b: ExprId,
    g: ExprId,
    out: &mut Contributions,
) {
    let (da, db) = (out.wants(dag, a), out.wants(dag, b));
    match op {
        BinaryOp::Add => {
            out.extend(da.then_some((a, g)));
            out.extend(db.then_some((b, g)));
        }
        BinaryOp::Sub => {
            out.extend(da.then_some((a, g)));
            if db {
                out.push((b, dag.neg(g)));
            }
        }
        BinaryOp::Mul => {
            if da {
                out.push((a, dag.mul(g, b)));
            }
            if db {
                out.push((b, dag.mul(g, a)));
            }
        }
        BinaryOp::Div => {
            if da {
                out.push((a, over(dag, g, b)));
            }
            if db {
                let q = dag.div(id, b);
                let m = dag.mul(g, q);
                out.push((b, dag.neg(m)));
            }
        }
        BinaryOp::Pow => {
            if da {
                let one = dag.constant(1.0);
                let bm1 = dag.sub(b, one);
                let p = dag.pow(a, bm1);
                let bp = dag.mul(b, p);
                out.push((a, dag.mul(g, bp)));
            }
            if db {
                let l = dag.log(a);
                let nl = dag.mul(id, l);
                out.push((b, dag.mul(g, nl)));
            }
        }
        BinaryOp::Atan2 => {
            let a2 = dag.powi(a, 2);
            let b2 = dag.powi(b, 2);
            let r = dag.add(b2, a2);
            if da {
                let q = dag.div(b, r);
                out.push((a, dag.mul(g, q)));
            }
            if db {
                let q = dag.div(a, r);
                let m = dag.mul(g, q);
                out.push((b, dag.neg(m)));
            }
        }
        BinaryOp::Min | BinaryOp::Max => {
            let c = min_max_takes_first(dag, op, a, b);
            if da {
                out.selected(dag, a, g, (c, true));
            }
            if db {
                out.selected(dag, b, g, (c, false));
            }
        }
        BinaryOp::Lt
        | BinaryOp::Le
        | BinaryOp::Gt
        | BinaryOp::Ge
        | BinaryOp::Eq
        | BinaryOp::Ne
        | BinaryOp::And
        | BinaryOp::Or => {}
    }
}

fn ternary_adjoints(
    dag: &mut Dag,
    op: TernaryOp,
    a: ExprId,
    b: ExprId,
    c: ExprId,
    g: ExprId,
    out: &mut Contributions,
) {
    let (da, db, dc) = (out.wants(dag, a), out.wants(dag, b), out.wants(dag, c));
    match op {
        TernaryOp::If => {
            if db {
                out.selected(dag, b, g, (a, true));
            }
            if dc {
                out.selected(dag, c, g, (a, false));
            }
        }
        TernaryOp::Smin | TernaryOp::Smax => {
            let sign = if op == TernaryOp::Smin { -1.0 } else { 1.0 };
            let d = dag.sub(a, b);
            let d2 = dag.powi(d, 2);
            let e2 = dag.powi(c, 2);
            let s = dag.add(d2, e2);
            let r = dag.sqrt(s);
            let q = dag.div(d, r);
            let half = dag.constant(0.5);
            let one = dag.constant(1.0);
            let plus = dag.add(one, q);
            let minus = dag.sub(one, q);
            let (wa, wb) = if sign < 0.0 {
                (minus, plus)
            } else {
                (plus, minus)
            };
            if da {
                let w = dag.mul(half, wa);
                out.push((a, dag.mul(g, w)));
            }
            if db {
                let w = dag.mul(half, wb);
                out.push((b, dag.mul(g, w)));
            }
            if dc {
                let two = dag.constant(2.0);
                let tr = dag.mul(two, r);
                let w = dag.div(c, tr);
                let gw = dag.mul(g, w);
                out.push((c, if sign < 0.0 { dag.neg(gw) } else { gw }));
            }
        }
    }
}

/// The derivative of `expr` w.r.t. `v[var]` (zero constant if it does not depend on it).
pub fn derivative(dag: &mut Dag, expr: ExprId, var: u32) -> ExprId {
    let one = dag.constant(1.0);
    let grads = Reverse::new().sweep(dag, &[(expr, one)]);
    match grads.iter().find(|&&(i, _)| i == var) {
        Some(&(_, g)) => g,
        None => dag.constant(0.0),
    }
}

/// The Jacobian of `rows` w.r.t. `v`: one entry per row and reached var, in row then column order.
pub fn jacobian(dag: &mut Dag, rows: &[ExprId]) -> Vec<Entry> {
    let mut rev = Reverse::new();
    let one = dag.constant(1.0);
    let mut entries = Vec::new();
    for (i, &root) in rows.iter().enumerate() {
        for (col, expr) in rev.sweep(dag, &[(root, one)]) {
            entries.push(Entry {
                row: i as u32,
                col,
                expr,
            });
        }
    }
    entries
}

/// The gradient w.r.t. `v` of the Lagrangian `sum_i lambda_i rows[i]`, with
/// `lambda_i = Lambda(i)`, as `(var index, expression)` sorted by var index.
pub fn lagrangian_gradient(dag: &mut Dag, rows: &[ExprId]) -> Adjoints {
    let seeds: Vec<(ExprId, ExprId)> = rows
        .iter()
        .enumerate()
        .map(|(i, &r)| (r, dag.lambda(i as u32)))
        .collect();
    Reverse::new().sweep(dag, &seeds)
}

/// The gradient w.r.t. `p` of the Lagrangian `sum_i lambda_i rows[i]`, with
/// `lambda_i = Lambda(i)`, as `(parameter index, expression)` sorted by index.
/// Its nodes that depend on a `Var` are adjoints of [`lagrangian_gradient`].
pub fn lagrangian_param_gradient(dag: &mut Dag, rows: &[ExprId]) -> Adjoints {
    let seeds: Vec<(ExprId, ExprId)> = rows
        .iter()
        .enumerate()
        .map(|(i, &r)| (r, dag.lambda(i as u32)))
        .collect();
    Reverse::new().sweep_all(dag, &seeds).1
}
