//! The structural rank of a problem's equality rows: a maximum matching of
//! the equality rows to the free variables that appear in them.
//!
//! An equality row that no maximum matching can give a free variable of its
//! own belongs to a part of the problem with more equations than unknowns:
//! the Jacobian of the equality rows has less than full row rank at *every*
//! point (its sparsity pattern bounds its rank), so the constraint
//! qualification an interior-point method relies on (LICQ) fails everywhere
//! and the KKT matrix is singular but for its delta_c regularisation.
//! Variables fixed by equal bounds are constants here, as in the solver;
//! inequality rows have slacks of their own and never lack an unknown.
//! This module reads the problem's pattern and bounds only.

use super::Problem;

const NONE: u32 = u32::MAX;

/// The equality rows of `prob` (`g_L = g_U`) left without a variable by a
/// maximum matching of equality rows to free variables (`x_L != x_U`),
/// ascending; empty when the equality rows have full structural rank.
/// Which rows of an over-determined part are named depends on the
/// matching; how many there are does not.
pub fn unmatched_equalities<P: Problem + ?Sized>(prob: &P) -> Vec<usize> {
    let (n, m) = (prob.num_variables(), prob.num_constraints());
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    prob.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; m], vec![0.0; m]);
    prob.constraint_bounds(&mut gl, &mut gu);
    let free: Vec<bool> = xl.iter().zip(&xu).map(|(l, u)| l != u).collect();
    let equality: Vec<bool> = gl.iter().zip(&gu).map(|(l, u)| l == u).collect();
    let mut entries: Vec<(u32, u32)> = prob
        .jacobian_pattern()
        .into_iter()
        .filter(|&(r, c)| r < m && c < n && equality[r] && free[c])
        .map(|(r, c)| (r as u32, c as u32))
        .collect();
    entries.sort_unstable();
    entries.dedup();
    let mut ptr = vec![0u32; m + 1];
    for &(r, _) in &entries {
        ptr[r as usize + 1] += 1;
    }
    for r in 0..m {
        ptr[r + 1] += ptr[r];
    }
    let adj: Vec<u32> = entries.iter().map(|&(_, c)| c).collect();
    let row_match = maximum_matching(m, n, &ptr, &adj, &equality);
    (0..m)
        .filter(|&r| equality[r] && row_match[r] == NONE)
        .collect()
}

/// A maximum matching of the rows with `active[r]` to `n` columns (row
/// `r`'s edges are `adj[ptr[r]..ptr[r + 1]]`): each row's column, or `NONE`. A greedy pass,
/// then an augmenting-path search (iterative depth-first) from every row
/// it left unmatched. A search that fails leaves its columns marked for
/// the searches after it until one succeeds: no augmenting path runs
/// through them while the matching is unchanged, so the failures between
/// two successes cost one pass over the graph in all.
fn maximum_matching(m: usize, n: usize, ptr: &[u32], adj: &[u32], active: &[bool]) -> Vec<u32> {
    let mut row_match = vec![NONE; m];
    let mut col_match = vec![NONE; n];
    for r in (0..m).filter(|&r| active[r]) {
        let edges = &adj[ptr[r] as usize..ptr[r + 1] as usize];
        if let Some(&c) = edges.iter().find(|&&c| col_match[c as usize] == NONE) {
            row_match[r] = c;
            col_match[c as usize] = r as u32;
        }
    }
    let mut seen = vec![0u32; n];
    let mut stamp = 1u32;
    // (row, next edge position) of the current alternating path.
    let mut stack: Vec<(u32, u32)> = Vec::new();
    let unmatched: Vec<usize> = (0..m)
        .filter(|&r| active[r] && row_match[r] == NONE)
        .collect();
    for r in unmatched {
        stack.clear();
        stack.push((r as u32, ptr[r]));
        let mut found = false;
        while let Some(top) = stack.last_mut() {
            let (row, e) = (top.0 as usize, top.1);
            if e == ptr[row + 1] {
                stack.pop();
                continue;
            }
            top.1 += 1;
            let c = adj[e as usize] as usize;
            if seen[c] == stamp {
                continue;
            }
            seen[c] = stamp;
            match col_match[c] {
                NONE => {
                    found = true;
                    break;
                }
                next => stack.push((next, ptr[next as usize])),
            }
        }
        if found {
            // Each row on the path takes the column its last edge reached.
            for &(row, e) in &stack {
                let c = adj[e as usize - 1];
                row_match[row as usize] = c;
                col_match[c as usize] = row;
            }
            stamp += 1;
        }
    }
    row_match
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::ClosureProblem;

    /// A problem with `n` variables, the given fixed ones, and equality
    /// rows with the given patterns (an inequality row where `ineq`).
    fn problem(
        n: usize,
        fixed: &[usize],
        rows: &[&[usize]],
        ineq: &[usize],
    ) -> ClosureProblem<'static> {
        let m = rows.len();
        let (mut xl, mut xu) = (vec![-1.0; n], vec![1.0; n]);
        for &j in fixed {
            (xl[j], xu[j]) = (0.5, 0.5);
        }
        let (mut gl, gu) = (vec![0.0; m], vec![0.0; m]);
        for &r in ineq {
            gl[r] = -1.0;
        }
        let pattern: Vec<(usize, usize)> = rows
            .iter()
            .enumerate()
            .flat_map(|(r, cols)| cols.iter().map(move |&c| (r, c)))
            .collect();
        let nnz = pattern.len();
        ClosureProblem::new(n, m)
            .with_bounds(xl, xu)
            .with_constraint_bounds(gl, gu)
            .with_constraints(|_, g| g.fill(0.0), pattern, move |_, v| v[..nnz].fill(1.0))
    }

    #[test]
    fn a_square_chain_has_full_structural_rank() {
        // Rows 0..4 over a chain of variables: every row matches (a
        // greedy pass alone would leave the last row without a column).
        let p = problem(4, &[], &[&[0, 1], &[0], &[1, 2], &[2, 3]], &[]);
        assert!(unmatched_equalities(&p).is_empty());
    }

    #[test]
    fn three_rows_on_two_free_variables_leave_one_unmatched() {
        // x2 fixed: rows 0, 1, 2 see only x0 and x1.
        let p = problem(3, &[2], &[&[0, 2], &[1, 2], &[0, 1, 2]], &[]);
        assert_eq!(unmatched_equalities(&p).len(), 1);
        // Freed, x2 gives the third row its unknown.
        let p = problem(3, &[], &[&[0, 2], &[1, 2], &[0, 1, 2]], &[]);
        assert!(unmatched_equalities(&p).is_empty());
    }

    #[test]
    fn a_row_on_fixed_variables_only_is_unmatched_and_inequalities_are_not_counted() {
        let p = problem(3, &[0, 1], &[&[0, 1], &[2], &[0, 2]], &[2]);
        assert_eq!(unmatched_equalities(&p), vec![0]);
    }

    #[test]
    fn augmenting_paths_reroute_earlier_matches() {
        // Greedy gives row 0 column 0; rows 1 and 2 then need the path
        // 2 -> 0 -> 1 -> ... to find a column each.
        let p = problem(3, &[], &[&[0, 1, 2], &[0], &[0, 1]], &[]);
        assert!(unmatched_equalities(&p).is_empty());
        // Four rows on three columns: exactly one is left over.
        let p = problem(3, &[], &[&[0, 1, 2], &[0], &[0, 1], &[1]], &[]);
        assert_eq!(unmatched_equalities(&p).len(), 1);
    }
}
