//! A fill-reducing order that eliminates the KKT matrix stage by stage.
//!
//! A transcribed optimal-control problem is a chain: every unknown belongs
//! to one mesh interval (its *stage*) save a few global ones (the final
//! time). AMD on the whole matrix leaves the dynamics' relation rows in a
//! long spine eliminated last, after the unknowns they pin: each node's
//! track cluster (arc length, offset, position) is then eliminated while
//! moving along the track costs only the offset's barrier term and the
//! track's curvature, which vanish with the barrier parameter, and gives
//! pivots of 1e-12 that the refinement must correct (docs/solver.md,
//! "Linear algebra"). Here the stages are eliminated one after the other, from
//! the last to the first, so that every unknown of an interval is
//! eliminated after the next interval has passed its stiffness on through
//! the shared states; within a stage, by exact minimum degree on the
//! elimination graph (which counts the fill the later stages left). The
//! unknowns of no stage come last, in their own order, and are left out of
//! the graph (as AMD leaves out dense rows). Split, the order cuts the
//! horizon at its middle stage into two halves that no entry of L joins, so
//! that they can be factorised in parallel. The pattern is all this
//! module sees; pairing and the symbolic analysis stay in `kkt_pattern.rs`.

/// The elimination order of the `dim` unknowns of the symmetric pattern
/// given by rows (`ptr`, `col`: the whole matrix, diagonal included, no
/// duplicates) with `stage[u]` the stage of unknown u (`None`: none):
/// stages in descending order, minimum degree within a stage, the
/// unstaged last.
///
/// With `split`, the horizon is cut at its middle stage m into two halves
/// that are eliminated independently of each other ([`Split`]): the stages
/// after m in descending order, then the stages before m in ascending
/// order, then stage m (the separator), then the unstaged. Descending, a
/// stage hands the one before it only the states they share; ascending, an
/// unknown with a neighbour in a later stage (the state node that ends an
/// interval) waits for that stage, so that the interface stays as small.
pub(crate) fn staged_order(
    ptr: &[u32],
    col: &[u32],
    stage: &[Option<u32>],
    split: bool,
) -> (Vec<usize>, Option<Split>) {
    let dim = stage.len();
    let mut adj: Vec<Vec<u32>> = (0..dim)
        .map(|u| {
            if stage[u].is_none() {
                return Vec::new();
            }
            let row = &col[ptr[u] as usize..ptr[u + 1] as usize];
            row.iter()
                .copied()
                .filter(|&v| v as usize != u && stage[v as usize].is_some())
                .collect()
        })
        .collect();
    // The staged unknowns bucketed by stage, each bucket in index order.
    let mut by_stage: Vec<(u32, usize)> =
        (0..dim).filter_map(|u| stage[u].map(|s| (s, u))).collect();
    by_stage.sort_unstable_by_key(|&(s, u)| (std::cmp::Reverse(s), u));
    let mut buckets: Vec<(u32, Vec<usize>)> = Vec::new();
    for &(s, u) in &by_stage {
        match buckets.last_mut() {
            Some((t, b)) if *t == s => b.push(u),
            _ => buckets.push((s, vec![u])),
        }
    }
    // The separator's index among the buckets (descending), when the
    // halves on either side have at least two stages each.
    let sep = split
        .then_some(buckets.len() / 2)
        .filter(|&m| m >= 2 && buckets.len() - m >= 3);
    if let Some(m) = sep {
        // After the separator in descending order: the stages before it.
        let mut earlier = buckets.split_off(m);
        let middle = earlier.remove(0);
        earlier.reverse();
        buckets.append(&mut earlier);
        buckets.push(middle);
    }
    // The buckets of the earlier half, ascending; the separator after them.
    let ascending = sep.map(|m| m..buckets.len() - 1);
    let mut order = Vec::with_capacity(dim);
    let mut mark = vec![u32::MAX; dim];
    let mut mass = Vec::new();
    let mut gone = vec![false; dim];
    let mut member = vec![usize::MAX; dim];
    let mut carry: Vec<usize> = Vec::new();
    let mut cut = (0, 0);
    for (b, (s, bucket)) in buckets.iter().enumerate() {
        if let Some(r) = &ascending {
            if b == r.start {
                cut.0 = order.len();
            }
            if b == r.end {
                cut.1 = order.len();
            }
        }
        let mut cand: Vec<usize> = std::mem::take(&mut carry);
        cand.extend(bucket.iter().copied());
        if ascending.as_ref().is_some_and(|r| r.contains(&b)) {
            // Ascending: what touches a later stage waits for it.
            let later = |u: usize| {
                col[ptr[u] as usize..ptr[u + 1] as usize]
                    .iter()
                    .any(|&v| stage[v as usize].is_some_and(|t| t > *s))
            };
            let (wait, now): (Vec<usize>, Vec<usize>) = cand.into_iter().partition(|&u| later(u));
            carry = wait;
            cand = now;
        }
        for &u in &cand {
            member[u] = b;
        }
        while !cand.is_empty() {
            let k = (0..cand.len())
                .min_by_key(|&k| (adj[cand[k]].len(), cand[k]))
                .unwrap_or(0);
            let v = cand.swap_remove(k);
            let nbrs = std::mem::take(&mut adj[v]);
            for &a in &nbrs {
                join(&mut adj[a as usize], &nbrs, a, v as u32, &mut mark);
            }
            order.push(v);
            // Mass elimination: a neighbour of this stage whose neighbours
            // are now exactly v's others is indistinguishable from v; it
            // is eliminated next, without fill and without updating the
            // graph for it one by one.
            mass.clear();
            mass.extend(
                nbrs.iter()
                    .map(|&a| a as usize)
                    .filter(|&a| member[a] == b && !gone[a] && adj[a].len() + 1 == nbrs.len()),
            );
            if !mass.is_empty() {
                for &a in &mass {
                    gone[a] = true;
                    adj[a].clear();
                    order.push(a);
                }
                cand.retain(|&u| !gone[u]);
                for &b in &nbrs {
                    if !gone[b as usize] {
                        adj[b as usize].retain(|&x| !gone[x as usize]);
                    }
                }
            }
        }
    }
    order.extend((0..dim).filter(|&u| stage[u].is_none()));
    let split = sep.map(|_| Split {
        first: cut.0,
        separator: cut.1,
    });
    (order, split)
}

/// Where a split order's parts begin: positions `0..first` are the later
/// half, `first..separator` the earlier one (no unknown of either is a
/// neighbour of the other's), the rest the separator and the unstaged.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Split {
    /// The first position of the earlier half.
    pub first: usize,
    /// The first position after both halves.
    pub separator: usize,
}

/// Makes `list`, the neighbours of `a`, into (`list` ∪ `nbrs`) without `a`
/// and `v` (the unknown being eliminated); `mark` is scratch, left with
/// `a` at the entries of the result.
fn join(list: &mut Vec<u32>, nbrs: &[u32], a: u32, v: u32, mark: &mut [u32]) {
    if let Some(p) = list.iter().position(|&x| x == v) {
        list.swap_remove(p);
    }
    for &x in list.iter() {
        mark[x as usize] = a;
    }
    mark[a as usize] = a;
    for &x in nbrs {
        if x != v && mark[x as usize] != a {
            mark[x as usize] = a;
            list.push(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows of the symmetric pattern of `edges` on `dim` unknowns.
    fn rows(dim: usize, edges: &[(u32, u32)]) -> (Vec<u32>, Vec<u32>) {
        let mut lists = vec![Vec::new(); dim];
        for (u, l) in lists.iter_mut().enumerate() {
            l.push(u as u32);
        }
        for &(a, b) in edges {
            lists[a as usize].push(b);
            lists[b as usize].push(a);
        }
        let mut ptr = vec![0u32];
        let mut col = Vec::new();
        for l in lists {
            col.extend(l);
            ptr.push(col.len() as u32);
        }
        (ptr, col)
    }

    #[test]
    fn stages_descend_and_unstaged_come_last() {
        // A path 0 - 1 - 2 - 3 - 4 with 5 joined to all.
        let mut edges = vec![(0, 1), (1, 2), (2, 3), (3, 4)];
        edges.extend((0..5).map(|u| (u, 5)));
        let (ptr, col) = rows(6, &edges);
        let stage = [Some(0), Some(0), Some(1), Some(1), Some(2), None];
        assert_eq!(
            staged_order(&ptr, &col, &stage, false).0,
            vec![4, 3, 2, 0, 1, 5]
        );
    }

    #[test]
    fn minimum_degree_counts_fill() {
        // A star centred at 0 with a tail 3 - 4; one stage.
        let (ptr, col) = rows(5, &[(0, 1), (0, 2), (0, 3), (3, 4)]);
        // The leaves 1 and 2, then the centre (degree 1 by then), then
        // the tail; the centre first would join its leaves.
        assert_eq!(
            staged_order(&ptr, &col, &[Some(0); 5], false).0,
            vec![1, 2, 0, 3, 4]
        );
    }

    #[test]
    fn a_split_order_eliminates_both_halves_towards_the_middle_stage() {
        // A chain of 7 stages: unknown 2s is the stage's own, 2s + 1 the
        // node that ends it (a neighbour of the next stage's own unknown).
        let mut edges = vec![];
        for s in 0..7u32 {
            edges.push((2 * s, 2 * s + 1));
            if s < 6 {
                edges.push((2 * s + 1, 2 * s + 2));
            }
        }
        edges.push((14, 0));
        edges.push((14, 13));
        let (ptr, col) = rows(15, &edges);
        let mut stage: Vec<Option<u32>> = (0..14).map(|u| Some(u / 2)).collect();
        stage.push(None);
        let (order, split) = staged_order(&ptr, &col, &stage, true);
        // Stages 6, 5, 4 descending; then 0, 1, 2 ascending, each node
        // waiting for the next stage; then stage 3 with the node of stage 2;
        // the unstaged last.
        assert_eq!(
            split,
            Some(Split {
                first: 6,
                separator: 11
            })
        );
        assert_eq!(&order[..6], &[13, 12, 11, 10, 9, 8]);
        assert_eq!(&order[6..11], &[0, 1, 2, 3, 4]);
        let mut middle = order[11..14].to_vec();
        middle.sort_unstable();
        assert_eq!((middle, order[14]), (vec![5, 6, 7], 14));
        // Too short a chain is not split.
        assert_eq!(staged_order(&ptr, &col, &[Some(0); 15], true).1, None);
    }

    #[test]
    fn join_skips_both() {
        let mut list = vec![1, 3, 2, 7];
        join(&mut list, &[2, 3, 5, 6, 7], 5, 2, &mut [u32::MAX; 8]);
        list.sort_unstable();
        assert_eq!(list, vec![1, 3, 6, 7]);
    }
}
