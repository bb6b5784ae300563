//! The KKT matrix's pattern, stored once in the fill-reducing order.
//!
//! The AMD ordering is computed once from the pattern of the lower triangle;
//! the matrix is then stored already permuted, as the upper triangle of a
//! compressed-column matrix (the layout faer's simplicial LDL^T reads), so
//! that the numeric factorisation and the solves of every iteration run with
//! the identity ordering: no per-iteration permutation or copy of the matrix,
//! and no re-check of the pattern. Index maps send every Hessian, Jacobian and
//! diagonal entry of the unpermuted system to its slot. This module only
//! builds patterns; values live in `kkt.rs`.

use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering,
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
    /// Symbolic LDL^T of the permuted matrix (identity ordering).
    pub symbolic: SymbolicCholesky<usize>,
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
    threshold: SupernodalThreshold,
) -> Result<SymbolicCholesky<usize>, KktError> {
    factorize_symbolic_cholesky(
        a,
        side,
        ordering,
        CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: threshold,
            ..Default::default()
        },
    )
    .map_err(|_| KktError::Symbolic)
}

impl KktPattern {
    /// The pattern of the KKT matrix of `n` primal and `m` dual unknowns with
    /// Hessian entries `(hess_rows[k], hess_cols[k])` (either triangle) and
    /// Jacobian entries `(jac_rows[k], jac_cols[k])` (row < m, col < n);
    /// faer chooses simplicial or supernodal by `threshold`.
    pub fn new(
        n: usize,
        m: usize,
        hess: (&[usize], &[usize]),
        jac: (&[usize], &[usize]),
        threshold: SupernodalThreshold,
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
        let amd = symbolic(
            lower.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            threshold,
        )?;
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
        let symbolic = symbolic(
            upper.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            threshold,
        )?;
        let dual_positions = (n..dim).map(|i| inv[i]).collect();
        Ok(Self {
            upper,
            hess_slot,
            jac_slot,
            diag_slot,
            fwd,
            dual_positions,
            symbolic,
        })
    }
}
