//! The KKT matrix's pattern, stored once in the fill-reducing order.
//!
//! The AMD ordering is computed once from the pattern of the lower triangle,
//! then adjusted so that no unknown of structurally zero diagonal is
//! eliminated alone before its neighbours (it is paired with one into a 2x2
//! pivot; see `paired_order`); the matrix is then stored already permuted, as the upper triangle of a
//! compressed-column matrix, so that the numeric factorisation and the
//! solves of every iteration run with the identity ordering: no
//! per-iteration permutation or copy of the matrix, and no re-check of the
//! pattern. Index maps send every Hessian, Jacobian and diagonal entry of the
//! unpermuted system to its slot. faer's simplicial symbolic analysis gives
//! the structure of L, widened at each pair (`ldlt.rs` factorises with it), and a row-wise copy
//! of the whole symmetric pattern serves the refinement's matrix-vector
//! products. This module only builds patterns; values live in `kkt.rs`.

use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SymbolicSparseColMat, SymbolicSparseColMatRef};
use faer::Side;

use super::kkt::KktError;

/// The permuted pattern, the index maps and the symbolic factorisation.
pub(crate) struct KktPattern {
    /// Upper triangle of the permuted matrix, rows sorted within a column.
    pub upper: SymbolicSparseColMat<usize>,
    /// Slot of Hessian entry k.
    pub hess_slot: Vec<usize>,
    /// Slot of Jacobian entry k.
    pub jac_slot: Vec<usize>,
    /// Slot of the diagonal entry of unknown i (unpermuted index).
    pub diag_slot: Vec<usize>,
    /// `fwd[p]`: the unknown at permuted position p.
    pub fwd: Vec<usize>,
    /// Permuted positions of the m constraint rows.
    pub dual_positions: Vec<usize>,
    /// Column pointers and rows of faer's simplicial L of the permuted
    /// matrix (identity ordering; each column's diagonal first).
    pub l_ptr: Vec<usize>,
    /// See `l_ptr`.
    pub l_row: Vec<usize>,
    /// The whole symmetric matrix by rows: row pointers, columns, and the
    /// slot in `upper` of each entry (for a gathering matrix-vector product).
    pub full_ptr: Vec<u32>,
    /// See `full_ptr`.
    pub full_col: Vec<u32>,
    /// See `full_ptr`.
    pub full_slot: Vec<u32>,
    /// Position in `full_col` of each row's diagonal entry.
    pub full_diag: Vec<u32>,
    /// `pair_first[p]`: positions p and p + 1 are a constraint row and a
    /// variable of it, factorised together as one 2x2 pivot.
    pub pair_first: Vec<bool>,
}

/// Where an entry of the unpermuted system came from.
#[derive(Clone, Copy)]
enum Source {
    Diag(usize),
    Hess(usize),
    Jac(usize),
}

/// A compressed-column pattern from (col, row, source) triples, sorted and
/// with duplicates merged; returns it and the slot of every source.
fn compress(
    dim: usize,
    mut entries: Vec<(usize, usize, Source)>,
    nh: usize,
    nj: usize,
) -> (SymbolicSparseColMat<usize>, [Vec<usize>; 3]) {
    entries.sort_unstable_by_key(|e| (e.0, e.1));
    let mut col_ptr = vec![0usize; dim + 1];
    let mut row_idx = Vec::with_capacity(entries.len());
    let mut slots = [vec![0usize; dim], vec![0usize; nh], vec![0usize; nj]];
    let mut last: Option<(usize, usize)> = None;
    for &(c, r, src) in &entries {
        if last != Some((c, r)) {
            row_idx.push(r);
            col_ptr[c + 1] += 1;
            last = Some((c, r));
        }
        let slot = row_idx.len() - 1;
        match src {
            Source::Diag(i) => slots[0][i] = slot,
            Source::Hess(k) => slots[1][k] = slot,
            Source::Jac(k) => slots[2][k] = slot,
        }
    }
    for c in 0..dim {
        col_ptr[c + 1] += col_ptr[c];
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
/// entry, and the position of each row's diagonal.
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

/// The fill-reducing order of the unknowns of the unpermuted pattern `lower`
/// and whether each position starts a 2x2 pivot.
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
) -> Result<(Vec<usize>, Vec<bool>), KktError> {
    let dim = lower.ncols();
    let amd = symbolic(lower.as_ref(), Side::Lower, SymmetricOrdering::Amd)?;
    let (fwd, inv) = match amd.perm() {
        Some(p) => {
            let (f, i) = p.arrays();
            (f.to_vec(), i.to_vec())
        }
        None => ((0..dim).collect(), (0..dim).collect()),
    };
    // Neighbours of every unknown: its row of the whole symmetric pattern.
    let [ptr, col, _, _] = full_rows(lower)?;
    let neighbours = |u: usize| {
        col[ptr[u] as usize..ptr[u + 1] as usize]
            .iter()
            .map(|&v| v as usize)
            .filter(move |&v| v != u)
    };
    let (mut done, mut touched) = (vec![false; dim], vec![false; dim]);
    let (mut order, mut first) = (Vec::with_capacity(dim), Vec::with_capacity(dim));
    for &u in &fwd {
        if done[u] {
            continue;
        }
        let partner = if zero_diag[u] && !touched[u] {
            neighbours(u)
                .filter(|&v| !done[v])
                .min_by_key(|&v| ((v < n) == (u < n), inv[v]))
        } else {
            None
        };
        for w in std::iter::once(u).chain(partner) {
            done[w] = true;
            order.push(w);
            for x in neighbours(w) {
                touched[x] = true;
            }
        }
        first.push(partner.is_some());
        if partner.is_some() {
            first.push(false);
        }
    }
    Ok((order, first))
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
    /// Jacobian entries `(jac_rows[k], jac_cols[k])` (row < m, col < n).
    pub fn new(
        n: usize,
        m: usize,
        hess: (&[usize], &[usize]),
        jac: (&[usize], &[usize]),
        bounded: &[bool],
    ) -> Result<Self, KktError> {
        let dim = n + m;
        let (hess_rows, hess_cols) = hess;
        let (jac_rows, jac_cols) = jac;
        if hess_rows.len() != hess_cols.len() || jac_rows.len() != jac_cols.len() {
            return Err(KktError::Pattern);
        }
        let (nh, nj) = (hess_rows.len(), jac_rows.len());
        // (col, row, source) of the unpermuted lower triangle.
        let mut entries = Vec::with_capacity(dim + nh + nj);
        entries.extend((0..dim).map(|i| (i, i, Source::Diag(i))));
        for (k, (&r, &c)) in hess_rows.iter().zip(hess_cols).enumerate() {
            if r >= n || c >= n {
                return Err(KktError::Pattern);
            }
            entries.push((r.min(c), r.max(c), Source::Hess(k)));
        }
        for (k, (&r, &c)) in jac_rows.iter().zip(jac_cols).enumerate() {
            if r >= m || c >= n {
                return Err(KktError::Pattern);
            }
            entries.push((c, n + r, Source::Jac(k)));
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
        let (lower, _) = compress(dim, entries.clone(), nh, nj);
        let (fwd, pair_first) = paired_order(n, &lower, &zero_diag)?;
        let mut inv = vec![0usize; dim];
        for (p, &u) in fwd.iter().enumerate() {
            inv[u] = p;
        }
        // Entry (r, c) moves to (inv[r], inv[c]); keep the upper triangle.
        for e in entries.iter_mut() {
            let (pc, pr) = (inv[e.0], inv[e.1]);
            *e = (pc.max(pr), pc.min(pr), e.2);
        }
        let (upper, [diag_slot, hess_slot, jac_slot]) = compress(dim, entries, nh, nj);
        let symbolic = symbolic(upper.as_ref(), Side::Upper, SymmetricOrdering::Identity)?;
        let (l_ptr, l_row) = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                pair_columns(s.col_ptr(), s.row_idx(), &pair_first)
            }
            SymbolicCholeskyRaw::Supernodal(_) => return Err(KktError::Symbolic),
        };
        let [full_ptr, full_col, full_slot, full_diag] = full_rows(&upper)?;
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
            full_ptr,
            full_col,
            full_slot,
            full_diag,
            pair_first,
        })
    }
}
