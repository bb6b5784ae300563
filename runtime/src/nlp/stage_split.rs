//! Two independent halves of a staged KKT matrix, so that its factorisation
//! can run on two threads.
//!
//! The stages of a transcribed optimal-control problem form a chain (an
//! open horizon) or a ring (a periodic lap): stage k couples only to its
//! neighbours. Removing one stage from the middle of a chain, or two
//! opposite stages of a ring, leaves two parts that share no entry of the
//! matrix. Eliminated part after part, each stage by stage as before (from
//! its last stage to its first), and the removed stages (the separator)
//! last, the two parts are independent subtrees of the elimination tree:
//! their rows of L can be computed at the same time (`ldlt.rs`). On a ring
//! the fill is what the stage order gives anyway (each part carries the
//! states of one separator stage along, as the whole ring carries those of
//! its periodic rows); on a chain one part carries the separator's states,
//! the price of the second thread.
//!
//! This module sees only the pattern and the stages; it chooses the order
//! of the stages and nothing else.

use rustc_hash::FxHashSet;

/// Fewest staged unknowns for which a split is worth its second thread
/// (a smaller factorisation is cheaper than the hand-over).
pub(crate) const SPLIT_MIN_UNKNOWNS: usize = 16_384;

/// Widest window of consecutive stages tried as a separator.
const MAX_WINDOW: usize = 4;

/// The elimination buckets and the part of every unknown, when the pattern
/// splits into two parts of at least a quarter of the staged unknowns each.
pub(crate) struct StageSplit {
    /// Bucket of every unknown (`None`: unstaged), eliminated in ascending
    /// order: part 0's stages descending, part 1's, then the separator's.
    pub bucket: Vec<Option<u32>>,
    /// Part of every unknown (0 or 1; `None`: the separator, the unstaged).
    pub part: Vec<Option<u8>>,
}

/// The split of the symmetric pattern given by rows (`ptr`, `col`: the whole
/// matrix) with `stage[u]` the stage of unknown u; `None` when the problem is
/// small or no stage (or pair of stages) separates it into balanced parts.
pub(crate) fn split_stages(ptr: &[u32], col: &[u32], stage: &[Option<u32>]) -> Option<StageSplit> {
    let staged = stage.iter().filter(|s| s.is_some()).count();
    if staged < SPLIT_MIN_UNKNOWNS {
        return None;
    }
    let mut ids: Vec<u32> = stage.iter().flatten().copied().collect();
    ids.sort_unstable();
    ids.dedup();
    let ns = ids.len();
    if ns < 8 {
        return None;
    }
    let index = |s: u32| ids.binary_search(&s).unwrap_or(0);
    let mut count = vec![0usize; ns];
    let mut edges = FxHashSet::default();
    for (u, su) in stage.iter().enumerate() {
        let Some(su) = su.map(index) else { continue };
        count[su] += 1;
        for &v in &col[ptr[u] as usize..ptr[u + 1] as usize] {
            if let Some(sv) = stage[v as usize].map(index) {
                if sv != su {
                    edges.insert((su.min(sv), su.max(sv)));
                }
            }
        }
    }
    let mut adj = vec![Vec::new(); ns];
    for &(a, b) in &edges {
        adj[a].push(b);
        adj[b].push(a);
    }
    // The weighted median stage.
    let mut acc = 0;
    let mid = (0..ns)
        .find(|&s| {
            acc += count[s];
            2 * acc >= staged
        })
        .unwrap_or(ns / 2);
    // A window of w stages at the median (terms that couple stages two
    // apart, such as time-weighted control rates, need w = 2); on a ring
    // also one at either end of the horizon, where the periodic rows close
    // it.
    let windows = (1..=MAX_WINDOW).flat_map(|w| {
        let at_mid: Vec<usize> = (mid..(mid + w).min(ns)).collect();
        let start: Vec<usize> = at_mid.iter().copied().chain(0..w).collect();
        let end: Vec<usize> = at_mid.iter().copied().chain(ns - w..ns).collect();
        [at_mid, start, end]
    });
    let comp = windows
        .map(|sep| components(&adj, &sep))
        .find(|c| c.1 >= 2 && balanced(c, &count, staged))?;
    let group = groups(&comp, &count).0;
    let stage_part: Vec<Option<u8>> = comp.0.iter().map(|l| l.map(|c| group[c])).collect();
    let mut part: Vec<Option<u8>> = stage
        .iter()
        .map(|s| s.and_then(|s| stage_part[index(s)]))
        .collect();
    let window: Vec<usize> = (0..stage.len())
        .filter(|&u| stage[u].is_some_and(|s| stage_part[index(s)].is_none()))
        .collect();
    min_separator(ptr, col, &window, &mut part);
    // Buckets: (part, stage descending), the separator (part 2) last.
    let key = |u: usize| stage[u].map(|s| (part[u].unwrap_or(2), std::cmp::Reverse(s)));
    let mut keys: Vec<_> = (0..stage.len()).filter_map(key).collect();
    keys.sort_unstable();
    keys.dedup();
    let bucket = (0..stage.len())
        .map(|u| key(u).map(|k| keys.binary_search(&k).unwrap_or(0) as u32))
        .collect();
    Some(StageSplit { bucket, part })
}

/// Narrows the separator to a minimum vertex cut: of the unknowns `window`
/// (the separating stages' unknowns, `part` `None`), the fewest whose
/// removal still leaves no path from part 0 to part 1 (augmenting paths on
/// the window's graph, each unknown split into an edge of capacity one);
/// the others join the part on their side of the cut. Whole stages would
/// be a separator too, but each part would then carry all of a stage's
/// rows along its elimination (2.3 times the flops on a lap); a node's
/// states (and the few terms that reach across it) are what really
/// separates a chain.
fn min_separator(ptr: &[u32], col: &[u32], window: &[usize], part: &mut [Option<u8>]) {
    let nw = window.len();
    let local: rustc_hash::FxHashMap<usize, usize> =
        window.iter().enumerate().map(|(i, &u)| (u, i)).collect();
    // Nodes: in = 2i, out = 2i + 1, source 2nw, sink 2nw + 1.
    let (src, snk) = (2 * nw, 2 * nw + 1);
    let mut g = Flow::new(2 * nw + 2);
    const INF: u32 = u32::MAX / 2;
    for (i, &u) in window.iter().enumerate() {
        g.edge(2 * i, 2 * i + 1, 1);
        let (mut to0, mut to1) = (false, false);
        for &v in &col[ptr[u] as usize..ptr[u + 1] as usize] {
            let v = v as usize;
            match (local.get(&v), part[v]) {
                (Some(&j), _) if j != i => g.edge(2 * i + 1, 2 * j, INF),
                (None, Some(0)) => to0 = true,
                (None, Some(1)) => to1 = true,
                _ => {}
            }
        }
        if to0 {
            g.edge(src, 2 * i, INF);
        }
        if to1 {
            g.edge(2 * i + 1, snk, INF);
        }
    }
    while g.augment(src, snk) {}
    let reached = g.reachable(src);
    for (i, &u) in window.iter().enumerate() {
        part[u] = match (reached[2 * i], reached[2 * i + 1]) {
            (true, false) => None,
            (true, true) => Some(0),
            _ => Some(1),
        };
    }
}

/// A flow network with integer capacities (residual edges paired).
struct Flow {
    head: Vec<Vec<usize>>,
    to: Vec<usize>,
    cap: Vec<u32>,
}

impl Flow {
    fn new(n: usize) -> Self {
        Flow {
            head: vec![Vec::new(); n],
            to: Vec::new(),
            cap: Vec::new(),
        }
    }

    /// An edge a -> b of capacity c and its residual b -> a (edge index ^ 1).
    fn edge(&mut self, a: usize, b: usize, c: u32) {
        for (x, y, c) in [(a, b, c), (b, a, 0)] {
            self.head[x].push(self.to.len());
            self.to.push(y);
            self.cap.push(c);
        }
    }

    /// One shortest augmenting path from s to t, pushed one unit (every
    /// path crosses an edge of capacity one); false when none is left.
    fn augment(&mut self, s: usize, t: usize) -> bool {
        let mut via = vec![usize::MAX; self.head.len()];
        let mut queue = std::collections::VecDeque::from([s]);
        let mut seen = vec![false; self.head.len()];
        seen[s] = true;
        while let Some(a) = queue.pop_front() {
            for &e in &self.head[a] {
                let b = self.to[e];
                if self.cap[e] > 0 && !seen[b] {
                    seen[b] = true;
                    via[b] = e;
                    queue.push_back(b);
                }
            }
        }
        if !seen[t] {
            return false;
        }
        let mut b = t;
        while b != s {
            let e = via[b];
            self.cap[e] -= 1;
            self.cap[e ^ 1] += 1;
            b = self.to[e ^ 1];
        }
        true
    }

    /// Nodes reachable from s in the residual network.
    fn reachable(&self, s: usize) -> Vec<bool> {
        let mut seen = vec![false; self.head.len()];
        seen[s] = true;
        let mut stack = vec![s];
        while let Some(a) = stack.pop() {
            for &e in &self.head[a] {
                let b = self.to[e];
                if self.cap[e] > 0 && !seen[b] {
                    seen[b] = true;
                    stack.push(b);
                }
            }
        }
        seen
    }
}

/// The components of `comp` (stage labels and their number) into two
/// groups, the largest first into the lighter group: each component's
/// group and the two groups' numbers of unknowns.
fn groups(comp: &(Vec<Option<usize>>, usize), count: &[usize]) -> (Vec<u8>, [usize; 2]) {
    let (label, n_comp) = comp;
    let mut size = vec![0usize; *n_comp];
    for (s, l) in label.iter().enumerate() {
        if let Some(c) = l {
            size[*c] += count[s];
        }
    }
    let mut by_size: Vec<usize> = (0..*n_comp).collect();
    by_size.sort_by_key(|&c| (std::cmp::Reverse(size[c]), c));
    let mut group = vec![0u8; *n_comp];
    let mut weight = [0usize; 2];
    for c in by_size {
        let g = usize::from(weight[1] < weight[0]);
        group[c] = g as u8;
        weight[g] += size[c];
    }
    (group, weight)
}

/// Whether each group of `comp` holds at least a quarter of the staged
/// unknowns.
fn balanced(comp: &(Vec<Option<usize>>, usize), count: &[usize], staged: usize) -> bool {
    let weight = groups(comp, count).1;
    4 * weight[0].min(weight[1]) >= staged
}

/// Connected components of the stage graph without the stages `sep`: the
/// component of every stage (`None` for `sep`) and their number.
fn components(adj: &[Vec<usize>], sep: &[usize]) -> (Vec<Option<usize>>, usize) {
    let mut label = vec![None; adj.len()];
    let mut n = 0;
    let mut stack = Vec::new();
    for start in 0..adj.len() {
        if label[start].is_some() || sep.contains(&start) {
            continue;
        }
        label[start] = Some(n);
        stack.push(start);
        while let Some(s) = stack.pop() {
            for &t in &adj[s] {
                if label[t].is_none() && !sep.contains(&t) {
                    label[t] = Some(n);
                    stack.push(t);
                }
            }
        }
        n += 1;
    }
    (label, n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of the symmetric pattern of `k` unknowns per stage on `ns` stages,
    /// each stage joined to the next (and the last to the first on a ring).
    fn staged(ns: u32, k: u32, ring: bool) -> (Vec<u32>, Vec<u32>, Vec<Option<u32>>) {
        let dim = (ns * k) as usize;
        let mut lists: Vec<Vec<u32>> = (0..dim as u32).map(|u| vec![u]).collect();
        let mut link = |a: u32, b: u32| {
            lists[a as usize].push(b);
            lists[b as usize].push(a);
        };
        for s in 0..ns {
            for i in 1..k {
                link(s * k, s * k + i);
            }
            if s + 1 < ns {
                link(s * k + k - 1, (s + 1) * k);
            } else if ring {
                link(s * k + k - 1, 0);
            }
        }
        let mut ptr = vec![0u32];
        let mut col = Vec::new();
        for l in lists {
            col.extend(l);
            ptr.push(col.len() as u32);
        }
        let stage = (0..dim as u32).map(|u| Some(u / k)).collect();
        (ptr, col, stage)
    }

    fn check(ns: u32, k: u32, ring: bool, seps: usize) {
        let (ptr, col, stage) = staged(ns, k, ring);
        let split = split_stages(&ptr, &col, &stage).expect("a split");
        // The separator is the minimum cut: one unknown per crossing.
        let n_sep = split.part.iter().filter(|p| p.is_none()).count();
        assert_eq!(n_sep, seps);
        // No entry joins part 0 to part 1.
        for u in 0..stage.len() {
            for &v in &col[ptr[u] as usize..ptr[u + 1] as usize] {
                let (a, b) = (split.part[u], split.part[v as usize]);
                assert!(!(a.is_some() && b.is_some() && a != b), "{u} {v}");
            }
        }
        // Buckets: part 0's, then part 1's, then the separator's; within a
        // part, stages descend.
        let mut by_bucket: Vec<(u32, usize)> = (0..stage.len())
            .map(|u| (split.bucket[u].unwrap(), u))
            .collect();
        by_bucket.sort_unstable();
        let seq: Vec<(u8, u32)> = by_bucket
            .iter()
            .map(|&(_, u)| (split.part[u].unwrap_or(2), stage[u].unwrap()))
            .collect();
        assert!(seq
            .windows(2)
            .all(|w| w[0].0 < w[1].0 || (w[0].0 == w[1].0 && w[0].1 >= w[1].1)));
        let sizes = [0, 1].map(|p| split.part.iter().filter(|q| **q == Some(p)).count());
        assert!(4 * sizes[0].min(sizes[1]) >= stage.len(), "{sizes:?}");
    }

    #[test]
    fn a_chain_splits_at_one_stage_and_a_ring_at_two() {
        check(64, 300, false, 1);
        check(64, 300, true, 2);
    }

    #[test]
    fn small_problems_are_not_split() {
        let (ptr, col, stage) = staged(64, 10, false);
        assert!(split_stages(&ptr, &col, &stage).is_none());
    }
}
