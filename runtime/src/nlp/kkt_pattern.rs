//! The KKT matrix's pattern, stored once in the fill-reducing order.
//!
//! The AMD ordering is computed once from the pattern of the lower triangle;
//! the matrix is then stored already permuted, as the upper triangle of a
//! compressed-column matrix, so that the numeric factorisation and the
//! solves of every iteration run with the identity ordering: no
//! per-iteration permutation or copy of the matrix, and no re-check of the
//! pattern. Index maps send every Hessian, Jacobian and diagonal entry of the
//! unpermuted system to its slot. faer's simplicial symbolic analysis gives
//! the structure of L (`ldlt.rs` factorises with it), and a row-wise copy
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

/// Row-wise pattern of the whole symmetric matrix whose upper triangle is
/// `upper`: row pointers, columns and the upper slot of each entry.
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

impl KktPattern {
    /// The pattern of the KKT matrix of `n` primal and `m` dual unknowns with
    /// Hessian entries `(hess_rows[k], hess_cols[k])` (either triangle) and
    /// Jacobian entries `(jac_rows[k], jac_cols[k])` (row < m, col < n).
    pub fn new(
        n: usize,
        m: usize,
        hess: (&[usize], &[usize]),
        jac: (&[usize], &[usize]),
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
        let (lower, _) = compress(dim, entries.clone(), nh, nj);
        let amd = symbolic(lower.as_ref(), Side::Lower, SymmetricOrdering::Amd)?;
        let (fwd, inv) = match amd.perm() {
            Some(p) => {
                let (f, i) = p.arrays();
                (f.to_vec(), i.to_vec())
            }
            None => ((0..dim).collect(), (0..dim).collect()),
        };
        // Entry (r, c) moves to (inv[r], inv[c]); keep the upper triangle.
        for e in entries.iter_mut() {
            let (pc, pr) = (inv[e.0], inv[e.1]);
            *e = (pc.max(pr), pc.min(pr), e.2);
        }
        let (upper, [diag_slot, hess_slot, jac_slot]) = compress(dim, entries, nh, nj);
        let symbolic = symbolic(upper.as_ref(), Side::Upper, SymmetricOrdering::Identity)?;
        let (l_ptr, l_row) = match symbolic.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => (s.col_ptr().to_vec(), s.row_idx().to_vec()),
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
        })
    }
}
