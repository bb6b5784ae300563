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
//! the graph (as AMD leaves out dense rows). The pattern is all this
//! module sees; pairing and the symbolic analysis stay in `kkt_pattern.rs`.

/// The elimination order of the `dim` unknowns of the symmetric pattern
/// given by rows (`ptr`, `col`: the whole matrix, diagonal included, no
/// duplicates) with `stage[u]` the stage of unknown u (`None`: none):
/// stages in descending order, minimum degree within a stage, the
/// unstaged last.
pub(crate) fn staged_order(ptr: &[u32], col: &[u32], stage: &[Option<u32>]) -> Vec<usize> {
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
    let mut order = Vec::with_capacity(dim);
    let mut mark = vec![u32::MAX; dim];
    let mut mass = Vec::new();
    let mut gone = vec![false; dim];
    let mut begin = 0;
    while begin < by_stage.len() {
        let s = by_stage[begin].0;
        let end = begin + by_stage[begin..].partition_point(|e| e.0 == s);
        let mut cand: Vec<usize> = by_stage[begin..end].iter().map(|e| e.1).collect();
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
                    .filter(|&a| stage[a] == Some(s) && adj[a].len() + 1 == nbrs.len()),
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
        begin = end;
    }
    order.extend((0..dim).filter(|&u| stage[u].is_none()));
    order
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
        assert_eq!(staged_order(&ptr, &col, &stage), vec![4, 3, 2, 0, 1, 5]);
    }

    #[test]
    fn minimum_degree_counts_fill() {
        // A star centred at 0 with a tail 3 - 4; one stage.
        let (ptr, col) = rows(5, &[(0, 1), (0, 2), (0, 3), (3, 4)]);
        // The leaves 1 and 2, then the centre (degree 1 by then), then
        // the tail; the centre first would join its leaves.
        assert_eq!(staged_order(&ptr, &col, &[Some(0); 5]), vec![1, 2, 0, 3, 4]);
    }

    #[test]
    fn join_skips_both() {
        let mut list = vec![1, 3, 2, 7];
        join(&mut list, &[2, 3, 5, 6, 7], 5, 2, &mut [u32::MAX; 8]);
        list.sort_unstable();
        assert_eq!(list, vec![1, 3, 6, 7]);
    }
}
