//! The order of a program's instructions: long runs of one operation.
//!
//! The interpreter ([`crate::interp`]) dispatches once per run of equal
//! operations (a batch), and a batch costs about as much as one or two
//! instructions, so the order should have few batches. Finding the order with
//! the fewest is hard; [`by_runs`] builds orders greedily (each step runs one
//! operation for as long as it has ready instructions, including those that
//! become ready meanwhile) under several policies for choosing that operation,
//! each also with [`JITTERS`] pseudo-random perturbations of its scores (the
//! greedy choice is short-sighted, and small changes often find fewer batches),
//! and keeps the order with the fewest batches. The perturbations are a fixed
//! hash, so the order is deterministic. Used by [`crate::program`] only.

use crate::fuse::Pending;
use crate::program::N_OPS;

/// How the greedy step chooses the next operation, among those with ready
/// instructions; `run` is the number of instructions the batch would have, `left`
/// the number of instructions of the operation not yet ordered.
#[derive(Clone, Copy, Debug)]
struct Policy {
    /// Prefer an operation whose batch would order all its remaining instructions.
    finish: bool,
    /// Weight of `run`.
    run: u64,
    /// Weight of `1000 * run / left`.
    share: u64,
    /// Weight of the number of instructions ready now (not counting those the batch would make ready).
    ready_now: u64,
    /// Between equal scores, prefer the later operation (else the earlier).
    later: bool,
    /// The perturbation of the scores: none when 0 (see [`jitter`]).
    seed: u64,
}

/// Number of perturbed variants of each policy tried.
const JITTERS: u64 = 16;

/// A pseudo-random number below 6 from `seed`, the operation `k` and the step `step`.
fn jitter(seed: u64, k: usize, step: usize) -> u64 {
    let mut h = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (k as u64).wrapping_mul(0xBF58_476D_1CE4_E5B9)
        ^ step as u64;
    h ^= h >> 31;
    h = h.wrapping_mul(0x94D0_49BB_1331_11EB);
    h ^= h >> 29;
    h % 6
}

/// The policies tried: the first is the plain "most ready instructions" rule.
const POLICIES: [Policy; 7] = [
    Policy {
        finish: false,
        run: 0,
        share: 0,
        ready_now: 1,
        later: false,
        seed: 0,
    },
    Policy {
        finish: true,
        run: 0,
        share: 0,
        ready_now: 1,
        later: false,
        seed: 0,
    },
    Policy {
        finish: true,
        run: 1,
        share: 0,
        ready_now: 0,
        later: false,
        seed: 0,
    },
    Policy {
        finish: true,
        run: 1,
        share: 0,
        ready_now: 0,
        later: true,
        seed: 0,
    },
    Policy {
        finish: true,
        run: 0,
        share: 1,
        ready_now: 0,
        later: false,
        seed: 0,
    },
    Policy {
        finish: true,
        run: 1,
        share: 1,
        ready_now: 0,
        later: false,
        seed: 0,
    },
    Policy {
        finish: false,
        run: 1,
        share: 1,
        ready_now: 0,
        later: true,
        seed: 0,
    },
];

/// The dependencies between the instructions of a program.
struct Deps<'a> {
    pending: &'a [Pending],
    /// For each instruction, the number of operands computed by earlier instructions.
    waiting: Vec<u32>,
    /// For each instruction, the instructions reading its result.
    users: Vec<Vec<usize>>,
}

impl Deps<'_> {
    fn op(&self, i: usize) -> usize {
        self.pending[i].op as usize
    }

    /// The instructions in the greedy order of `policy`, and its number of batches.
    fn order(&self, policy: Policy) -> (Vec<usize>, usize) {
        let n = self.pending.len();
        let mut waiting = self.waiting.clone();
        let mut ready: Vec<Vec<usize>> = vec![Vec::new(); N_OPS];
        let mut left = [0usize; N_OPS];
        for i in 0..n {
            left[self.op(i)] += 1;
            if waiting[i] == 0 {
                ready[self.op(i)].push(i);
            }
        }
        let (mut scratch, mut touched) = (waiting.clone(), Vec::new());
        let mut order = Vec::with_capacity(n);
        let mut batches = 0;
        loop {
            let mut best: Option<(bool, u64, usize)> = None;
            for k in (0..N_OPS).filter(|&k| !ready[k].is_empty()) {
                let run = self.run(k, &ready[k], &waiting, &mut scratch, &mut touched);
                let share = 1000 * run as u64 / left[k].max(1) as u64;
                let score = policy.run * run as u64
                    + policy.share * share
                    + policy.ready_now * ready[k].len() as u64;
                let score = match policy.seed {
                    0 => score,
                    seed => 4 * score + jitter(seed, k, order.len()),
                };
                let key = (policy.finish && run == left[k], score, k);
                let better = match best {
                    None => true,
                    Some((f, s, j)) => {
                        (key.0, key.1) > (f, s)
                            || ((key.0, key.1) == (f, s) && policy.later && k > j)
                    }
                };
                if better {
                    best = Some(key);
                }
            }
            let Some((_, _, k)) = best else { break };
            batches += 1;
            while !ready[k].is_empty() {
                for i in std::mem::take(&mut ready[k]) {
                    order.push(i);
                    left[k] -= 1;
                    for &u in &self.users[i] {
                        waiting[u] -= 1;
                        scratch[u] -= 1;
                        if waiting[u] == 0 {
                            ready[self.op(u)].push(u);
                        }
                    }
                }
            }
        }
        (order, batches)
    }

    /// How many instructions a batch of operation `k` would run now: `ready` and
    /// those of operation `k` they make ready, transitively. `scratch` equals
    /// `waiting` on entry and on return.
    fn run(
        &self,
        k: usize,
        ready: &[usize],
        waiting: &[u32],
        scratch: &mut [u32],
        touched: &mut Vec<usize>,
    ) -> usize {
        let mut stack = ready.to_vec();
        let mut count = 0;
        while let Some(i) = stack.pop() {
            count += 1;
            for &u in self.users[i].iter().filter(|&&u| self.op(u) == k) {
                scratch[u] -= 1;
                touched.push(u);
                if scratch[u] == 0 {
                    stack.push(u);
                }
            }
        }
        for u in touched.drain(..) {
            scratch[u] = waiting[u];
        }
        count
    }
}

/// Orders `pending` (in a topological order, nodes below `n`) in runs of one
/// operation, with the fewest batches found (see the module documentation);
/// instructions of one batch run in order, so they may depend on each other.
pub(crate) fn by_runs(pending: Vec<Pending>, n: usize) -> Vec<Pending> {
    let mut producer = vec![usize::MAX; n];
    for (i, p) in pending.iter().enumerate() {
        if let Some(slot) = producer.get_mut(p.dst.index()) {
            *slot = i;
        }
    }
    let mut deps = Deps {
        pending: &pending,
        waiting: vec![0; pending.len()],
        users: vec![Vec::new(); pending.len()],
    };
    for (i, p) in pending.iter().enumerate() {
        for a in p.args.iter().flatten() {
            let j = producer.get(a.index()).copied().unwrap_or(usize::MAX);
            if j < i {
                deps.waiting[i] += 1;
                deps.users[j].push(i);
            }
        }
    }
    let best = POLICIES
        .iter()
        .flat_map(|&policy| (0..=JITTERS).map(move |seed| Policy { seed, ..policy }))
        .map(|policy| deps.order(policy))
        .min_by_key(|(_, batches)| *batches)
        .map(|(order, _)| order)
        .unwrap_or_default();
    best.into_iter().map(|i| pending[i]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dag::ExprId;
    use crate::program::Op;

    fn ins(op: Op, dst: u32, args: &[u32]) -> Pending {
        let mut a = [None; 5];
        for (slot, &x) in a.iter_mut().zip(args) {
            *slot = Some(ExprId(x));
        }
        Pending {
            op,
            dst: ExprId(dst),
            args: a,
            imm: 0,
        }
    }

    #[test]
    fn the_order_is_topological_and_groups_operations() {
        // The sines and the cosine before the products, one sine after: 4 batches at least.
        let pending = vec![
            ins(Op::Sin, 10, &[0]),
            ins(Op::Sin, 11, &[1]),
            ins(Op::Cos, 12, &[2]),
            ins(Op::Mul, 13, &[10, 12]),
            ins(Op::Mul, 14, &[11, 1]),
            ins(Op::Sin, 15, &[13]),
        ];
        let ordered = by_runs(pending.clone(), 16);
        assert_eq!(ordered.len(), pending.len());
        let pos = |d: u32| ordered.iter().position(|p| p.dst == ExprId(d)).unwrap();
        for p in &pending {
            for a in p.args.iter().flatten().filter(|a| a.0 >= 10) {
                assert!(pos(a.0) < pos(p.dst.0), "{a:?} before {:?}", p.dst);
            }
        }
        let batches = 1 + ordered.windows(2).filter(|w| w[0].op != w[1].op).count();
        assert_eq!(batches, 4, "{ordered:?}");
    }
}
