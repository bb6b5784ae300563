//! The KKT matrix's pattern, stored once in the fill-reducing order.
//!
//! The fill-reducing ordering is computed once from the pattern of the
//! lower triangle (stage by stage, `stage_order.rs`, when the problem gives
//! its unknowns' stages; AMD otherwise), then adjusted so that no unknown of structurally zero diagonal is
//! eliminated alone before its neighbours (it is paired with one into a 2x2
//! pivot; see `paired_order`); the matrix is then stored already permuted,
//! as the upper triangle of a compressed-column matrix, so that the numeric
//! factorisation and the solves (`ldlt.rs`) of every iteration run with the
//! identity ordering: no per-iteration permutation or copy of the matrix,
//! and no re-check of the pattern. Index maps send every Hessian, Jacobian
//! and diagonal entry of the unpermuted system to its slot. faer's
//! simplicial symbolic analysis gives the structure of L, widened at each
//! pair. The analysis runs once per solve and costs about as much as seven
//! to ten factorisations, so every step is linear in the
//! number of entries (counting sorts, no comparison sort of all entries).
//! Systems of [`SPLIT_MIN_DIM`] unknowns or more get a split stage order:
//! two halves of the horizon that no entry of L joins, which `ldlt.rs`
//! factorises on two threads.
//! This module only builds patterns; values live in `kkt.rs`.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::{amd, SupernodalThreshold};
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::Side;

use super::kkt::KktError;
use super::stage_order::{staged_order, Split};

/// The permuted pattern, the index maps and the symbolic factorisation.
pub(crate) struct KktPattern {
    /// Upper triangle of the permuted matrix, rows sorted within a column.
    pub upper: SymbolicSparseColMat<usize>,
    /// Slot of Hessian entry k.
    pub hess_slot: Vec<u32>,
    /// Slot of Jacobian entry k.
    pub jac_slot: Vec<u32>,
    /// Slot of the diagonal entry of unknown i (unpermuted index).
    pub diag_slot: Vec<u32>,
    /// `fwd[p]`: the unknown at permuted position p.
    pub fwd: Vec<usize>,
    /// Permuted positions of the m constraint rows.
    pub dual_positions: Vec<usize>,
    /// Column pointers and rows of faer's simplicial L of the permuted
    /// matrix (identity ordering; each column's diagonal first).
    pub l_ptr: Vec<usize>,
    /// See `l_ptr`.
    pub l_row: Vec<usize>,
    /// `pair_first[p]`: positions p and p + 1 are a constraint row and a
    /// variable of it, factorised together as one 2x2 pivot.
    pub pair_first: Vec<bool>,
    /// The two halves of a split order (`stage_order.rs`), checked on L:
    /// no entry of L joins them, and no 2x2 pivot straddles a cut.
    pub split: Option<Split>,
}

/// Systems of at least this dimension with stages get a split order, whose
/// two halves the factorisation and the solves may treat in parallel
/// (`ldlt.rs`). It depends on the pattern alone, never on the machine, so
/// that a solve gives the same bits on one core or two. Below it, the
/// whole factorisation takes about a millisecond.
pub(crate) const SPLIT_MIN_DIM: usize = 20_000;

/// The entries of one triangle of the system, column and row of each, in
/// source order: an entry's index is its source, diagonal entries first
/// (`0..dim`), then Hessian entries (`dim..dim + nh`), then Jacobian ones.
struct Entries {
    col: Vec<usize>,
    row: Vec<usize>,
}

/// A compressed-column pattern of `dim` columns from `entries` (in source
/// order), rows sorted and duplicates merged; returns it and the slot of
/// every source. Linear in the number of entries: a counting sort by column,
/// then each column's few rows sorted in place.
fn compress(dim: usize, entries: &Entries) -> (SymbolicSparseColMat<usize>, Vec<usize>) {
    let total = entries.col.len();
    let mut start = vec![0usize; dim + 1];
    for &c in &entries.col {
        start[c + 1] += 1;
    }
    for c in 0..dim {
        start[c + 1] += start[c];
    }
    // (row, source) of every entry, bucketed by column.
    let mut next = start.clone();
    let mut bucket = vec![(0usize, 0usize); total];
    for (src, (&c, &r)) in entries.col.iter().zip(&entries.row).enumerate() {
        bucket[next[c]] = (r, src);
        next[c] += 1;
    }
    let mut col_ptr = Vec::with_capacity(dim + 1);
    let mut row_idx = Vec::with_capacity(total);
    let mut slots = vec![0usize; total];
    col_ptr.push(0);
    for c in 0..dim {
        let col = &mut bucket[start[c]..start[c + 1]];
        col.sort_unstable();
        let mut last = None;
        for &(r, src) in col.iter() {
            if last != Some(r) {
                row_idx.push(r);
                last = Some(r);
            }
            slots[src] = row_idx.len() - 1;
        }
        col_ptr.push(row_idx.len());
    }
    let pattern = SymbolicSparseColMat::new_checked(dim, dim, col_ptr, None, row_idx);
    (pattern, slots)
}

fn symbolic(
    a: SymbolicSparseColMatRef<'_, usize>,
    side: Side,
    ordering: SymmetricOrdering<'_, usize>,
) -> Result<SymbolicCholesky<usize>, KktError> {
    factorize_symbolic_cholesky(
        a,
        side,
        ordering,
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        },
    )
    .map_err(|_| KktError::Symbolic)
}

/// Row-wise pattern of the whole symmetric matrix of which `upper` stores one
/// triangle (either): row pointers, columns, the slot in `upper` of each
/// entry, and the position of each row's diagonal (the ordering's graph).
fn full_rows(upper: &SymbolicSparseColMat<usize>) -> Result<[Vec<u32>; 4], KktError> {
    let dim = upper.ncols();
    let (ptr, rows) = (upper.col_ptr(), upper.row_idx());
    let mut count = vec![0usize; dim + 1];
    for j in 0..dim {
        for &i in &rows[ptr[j]..ptr[j + 1]] {
            count[i + 1] += 1;
            if i != j {
                count[j + 1] += 1;
            }
        }
    }
    for i in 0..dim {
        count[i + 1] += count[i];
    }
    let total = count[dim];
    let mut next = count.clone();
    let (mut col, mut slot) = (vec![0u32; total], vec![0u32; total]);
    let mut diag = vec![0u32; dim];
    let u = |v: usize| u32::try_from(v).map_err(|_| KktError::Pattern);
    for j in 0..dim {
        for (p, &i) in rows.iter().enumerate().take(ptr[j + 1]).skip(ptr[j]) {
            col[next[i]] = u(j)?;
            slot[next[i]] = u(p)?;
            if i == j {
                diag[i] = u(next[i])?;
            }
            next[i] += 1;
            if i != j {
                col[next[j]] = u(i)?;
                slot[next[j]] = u(p)?;
                next[j] += 1;
            }
        }
    }
    let ptr = count.into_iter().map(u).collect::<Result<Vec<_>, _>>()?;
    Ok([ptr, col, slot, diag])
}

/// The elimination order, the first positions of the 2x2 pivots, and the
/// cuts of a split order.
type PairedOrder = (Vec<usize>, Vec<bool>, Option<Split>);

/// The fill-reducing order of the unknowns of the unpermuted pattern `lower`
/// and whether each position starts a 2x2 pivot (and the cuts of a split
/// stage order, `split`).
///
/// AMD orders the whole pattern. The factorisation does not pivot, so an
/// unknown whose diagonal is structurally zero (`zero_diag`: a constraint
/// row, whose diagonal is -delta_c, or a variable without a Hessian
/// diagonal or a bound) and that comes before all its neighbours would be
/// eliminated with a zero (replaced) pivot, and its neighbours with
/// pivots of order 1 / pivot: element growth of 1e11 on corner90, a factor
/// that GMRES must correct at every solve. Such an unknown is paired with
/// its first neighbour not yet eliminated (of the other kind if there is
/// one: a variable with one of its rows, a row with one of its variables),
/// moved to just after it, and the two are one 2x2 pivot of determinant
/// about -J^2. The walk tracks which unknowns have received an update from
/// an eliminated neighbour (then their pivot is no longer structurally zero).
fn paired_order(
    n: usize,
    lower: &SymbolicSparseColMat<usize>,
    zero_diag: &[bool],
    stages: Option<&[Option<u32>]>,
    split: bool,
) -> Result<PairedOrder, KktError> {
    let dim = lower.ncols();
    // Neighbours of every unknown: its row of the whole symmetric pattern.
    let [ptr, col, _, _] = full_rows(lower)?;
    let (mut fwd, mut inv) = (vec![0usize; dim], vec![0usize; dim]);
    let mut cut = None;
    match stages {
        Some(stage) if stage.len() == dim => {
            (fwd, cut) = staged_order(&ptr, &col, stage, split);
            for (p, &u) in fwd.iter().enumerate() {
                inv[u] = p;
            }
        }
        _ => {
            let nnz = lower.row_idx().len();
            let mut mem = MemBuffer::try_new(amd::order_scratch::<usize>(dim, nnz))
                .map_err(|_| KktError::Symbolic)?;
            amd::order(
                &mut fwd,
                &mut inv,
                lower.as_ref(),
                amd::Control::default(),
                MemStack::new(&mut mem),
            )
            .map_err(|_| KktError::Symbolic)?;
        }
    }
    let neighbours = |u: usize| {
        col[ptr[u] as usize..ptr[u + 1] as usize]
            .iter()
            .map(|&v| v as usize)
            .filter(move |&v| v != u)
    };
    let mut done = vec![false; dim];
    let (mut order, mut first) = (Vec::with_capacity(dim), Vec::with_capacity(dim));
    for &u in &fwd {
        if done[u] {
            continue;
        }
        // An eliminated neighbour has updated u's pivot: it is no longer
        // structurally zero.
        let partner = if zero_diag[u] && !neighbours(u).any(|v| done[v]) {
            neighbours(u).min_by_key(|&v| ((v < n) == (u < n), inv[v]))
        } else {
            None
        };
        for w in std::iter::once(u).chain(partner) {
            done[w] = true;
            order.push(w);
        }
        first.push(partner.is_some());
        if partner.is_some() {
            first.push(false);
        }
    }
    // The cuts where the paired order leaves each half (a partner may have
    // moved in); `split_holds` checks them on L.
    let cut = cut.map(|c| {
        let part = |u: usize| (inv[u] >= c.first) as usize + (inv[u] >= c.separator) as usize;
        let first = order.iter().take_while(|&&u| part(u) == 0).count();
        let separator = first + order[first..].iter().take_while(|&&u| part(u) == 1).count();
        Split { first, separator }
    });
    Ok((order, first, cut))
}

/// Whether no entry of L (`l_ptr`, `l_row`) joins the two halves of `split`
/// and no pair straddles a cut: then each half's rows of L need no column
/// of the other, and its columns no row of the other.
fn split_holds(split: Split, l_ptr: &[usize], l_row: &[usize], pair_first: &[bool]) -> bool {
    let Split { first, separator } = split;
    let straddles = |c: usize| c > 0 && pair_first.get(c - 1).copied().unwrap_or(false);
    0 < first
        && first < separator
        && separator <= pair_first.len()
        && !straddles(first)
        && !straddles(separator)
        && (0..first).all(|j| {
            l_row[l_ptr[j]..l_ptr[j + 1]]
                .iter()
                .all(|&i| i < first || i >= separator)
        })
}

/// L's column structure with the first column of every pair given the
/// second's rows as well: a 2x2 pivot makes both columns of L as full as
/// their union (the first's structure is contained in it already, by the
/// elimination tree, save the pair's own entry).
fn pair_columns(l_ptr: &[usize], l_row: &[usize], first: &[bool]) -> (Vec<usize>, Vec<usize>) {
    let dim = first.len();
    let mut ptr = Vec::with_capacity(dim + 1);
    let mut rows = Vec::with_capacity(l_row.len() + dim);
    ptr.push(0);
    for j in 0..dim {
        let own = &l_row[l_ptr[j]..l_ptr[j + 1]];
        if first[j] {
            let second = &l_row[l_ptr[j + 1] + 1..l_ptr[j + 2]];
            let mut merged: Vec<usize> = own.iter().chain(second).copied().collect();
            merged.push(j + 1);
            merged.sort_unstable();
            merged.dedup();
            rows.extend(merged);
        } else {
            rows.extend_from_slice(own);
        }
        ptr.push(rows.len());
    }
    (ptr, rows)
}

impl KktPattern {
    /// The pattern of the KKT matrix of `n` primal and `m` dual unknowns with
    /// Hessian entries `(hess_rows[k], hess_cols[k])` (either triangle) and
    /// Jacobian entries `(jac_rows[k], jac_cols[k])` (row < m, col < n);
    /// `stages`: the stage of every primal unknown for the stage-wise
    /// ordering (`stage_order.rs`; a row takes the latest of its
    /// variables'), `None` (or of another length than n) for AMD.
    pub fn new(
        n: usize,
        m: usize,
        hess: (&[usize], &[usize]),
        jac: (&[usize], &[usize]),
        bounded: &[bool],
        stages: Option<&[Option<u32>]>,
    ) -> Result<Self, KktError> {
        let dim = n + m;
        let (hess_rows, hess_cols) = hess;
        let (jac_rows, jac_cols) = jac;
        if hess_rows.len() != hess_cols.len() || jac_rows.len() != jac_cols.len() {
            return Err(KktError::Pattern);
        }
        let (nh, nj) = (hess_rows.len(), jac_rows.len());
        // (col, row) of the unpermuted lower triangle, in source order.
        let total = dim + nh + nj;
        let mut entries = Entries {
            col: Vec::with_capacity(total),
            row: Vec::with_capacity(total),
        };
        entries.col.extend(0..dim);
        entries.row.extend(0..dim);
        for (&r, &c) in hess_rows.iter().zip(hess_cols) {
            if r >= n || c >= n {
                return Err(KktError::Pattern);
            }
            entries.col.push(r.min(c));
            entries.row.push(r.max(c));
        }
        for (&r, &c) in jac_rows.iter().zip(jac_cols) {
            if r >= m || c >= n {
                return Err(KktError::Pattern);
            }
            entries.col.push(c);
            entries.row.push(n + r);
        }
        // Structurally zero diagonals: rows, and variables with neither a
        // barrier term nor a Hessian diagonal entry.
        let mut zero_diag: Vec<bool> = (0..dim)
            .map(|u| u >= n || !bounded.get(u).copied().unwrap_or(false))
            .collect();
        for (&r, &c) in hess_rows.iter().zip(hess_cols) {
            if r == c {
                zero_diag[r] = false;
            }
        }
        let (lower, _) = compress(dim, &entries);
        let split = dim >= SPLIT_MIN_DIM;
        let stages = stages.filter(|s| s.len() == n).map(|s| {
            // A row takes the latest stage of its variables.
            let mut all = s.to_vec();
            all.resize(dim, None);
            let mut earliest = vec![u32::MAX; m];
            for (&r, &c) in jac_rows.iter().zip(jac_cols) {
                all[n + r] = all[n + r].max(s[c]);
                earliest[r] = earliest[r].min(s[c].unwrap_or(u32::MAX));
            }
            // In a split order, a row that spans more than two stages (a
            // periodic condition joins the first and the last) has none:
            // it would join the halves.
            if split {
                for (r, &e) in earliest.iter().enumerate() {
                    if all[n + r].is_some_and(|l| l > e.saturating_add(2)) {
                        all[n + r] = None;
                    }
                }
            }
            all
        });
        let (fwd, pair_first, split) =
            paired_order(n, &lower, &zero_diag, stages.as_deref(), split)?;
        let mut inv = vec![0usize; dim];
        for (p, &u) in fwd.iter().enumerate() {
            inv[u] = p;
        }
        // Entry (r, c) moves to (inv[r], inv[c]); keep the upper triangle.
        for (c, r) in entries.col.iter_mut().zip(entries.row.iter_mut()) {
            let (pc, pr) = (inv[*c], inv[*r]);
            (*c, *r) = (pc.max(pr), pc.min(pr));
        }
        let (upper, slots) = compress(dim, &entries);
        // 32-bit slots: half the index traffic of every assembly.
        let to32 = |v: &[usize]| {
            v.iter()
                .map(|&x| u32::try_from(x).map_err(|_| KktError::Pattern))
                .collect::<Result<Vec<u32>, _>>()
        };
        let diag_slot = to32(&slots[..dim])?;
        let hess_slot = to32(&slots[dim..dim + nh])?;
        let jac_slot = to32(&slots[dim + nh..])?;
        let symbolic = symbolic(upper.as_ref(), Side::Upper, SymmetricOrdering::Identity)?;
        let (l_ptr, l_row) = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                pair_columns(s.col_ptr(), s.row_idx(), &pair_first)
            }
            SymbolicCholeskyRaw::Supernodal(_) => return Err(KktError::Symbolic),
        };
        let split = split.filter(|&c| split_holds(c, &l_ptr, &l_row, &pair_first));
        let dual_positions = (n..dim).map(|i| inv[i]).collect();
        Ok(Self {
            upper,
            hess_slot,
            jac_slot,
            diag_slot,
            fwd,
            dual_positions,
            l_ptr,
            l_row,
            pair_first,
            split,
        })
    }
}
