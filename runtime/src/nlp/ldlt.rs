//! Sparse LDL^T without pivoting for one fixed pattern, factorised again at
//! every interior-point iteration, with D block diagonal: 1x1 pivots and
//! 2x2 pivots at pairs of positions chosen with the ordering
//! (`kkt_pattern.rs`: an unknown with a structurally zero diagonal and its
//! first neighbour). A 2x2 pivot is inverted through its eigenvalues (a
//! Jacobi rotation; the smaller from the determinant, so that a singular
//! block gives an exact zero), which are what the inertia counts; both
//! columns of a pair have the same structure below the block.
//!
//! The pattern of L comes from faer's simplicial symbolic analysis (the
//! elimination tree and the row structure, computed once in
//! `kkt_pattern.rs`). faer's numeric up-looking factorisation recomputes the
//! row structure of L (its `ereach`, a graph search with a copy of the
//! visited stack) at every call: on corner90 that was a quarter of the
//! factorisation time. Here the row structure is stored once, as the slot of
//! every L entry, so the numeric factorisation is the arithmetic alone, with
//! 32-bit indices (half the index traffic of the solves as well). The 1x1
//! arithmetic is faer's: same pivot rule (`|d| <= eps` replaced by
//! `delta` with its sign, at 2x2 pivots each eigenvalue so; a zero or
//! non-finite pivot fails), same reciprocal-then-multiply, columns of a row
//! visited in increasing order (a valid topological order of the
//! elimination tree).
//!
//! The few long rows of a periodic problem's factor are computed together
//! (`ldlt/border.rs`), to the same bits.
//!
//! A split order (`stage_order.rs`) gives two ranges of rows, the two
//! halves of the horizon, that need no column of each other: they are
//! factorised on two threads (`both`), then the separator and the long rows
//! on one. The arithmetic is fixed by the pattern, not by the threads, so a
//! factor is the same to the bit on one core or two.
//!
//! One row's arithmetic is `ldlt/rows.rs`, the solves `ldlt/solve.rs`.
//! This module knows only a compressed-column upper triangle and vectors;
//! the KKT layout and the inertia correction live in `kkt.rs`.

mod border;
mod rows;
mod solve;

use border::{Border, Columns};
use rows::{factor_row, Part, Rows};

/// Why a factor could not be set up or computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum LdltError {
    /// The pattern has more entries than 32-bit indices address, or the
    /// factor's structure does not match the matrix.
    Pattern,
    /// A pivot was zero or not finite.
    Pivot,
}

/// L (unit lower, strictly lower part stored by columns) and D of a matrix
/// with a fixed pattern, and the work vector of the factorisation.
pub(crate) struct Ldlt {
    n: usize,
    /// Column pointers and rows of the matrix's upper triangle.
    a_ptr: Vec<u32>,
    a_row: Vec<u32>,
    /// Column pointers, rows (ascending) and values of the strictly lower L.
    l_ptr: Vec<u32>,
    l_row: Vec<u32>,
    l_val: Vec<f64>,
    /// Row k of L: its columns (ascending) and the slot of each entry.
    r_ptr: Vec<u32>,
    r_col: Vec<u32>,
    r_slot: Vec<u32>,
    /// Pivot of each position: [`SINGLE`], [`PAIR_FIRST`] or [`PAIR_SECOND`].
    kind: Vec<u8>,
    /// The eigenvalues of D's blocks (D itself at 1x1 pivots).
    d: Vec<f64>,
    /// D^{-1}: its diagonal, and at the first position of each 2x2 block
    /// the block's off-diagonal entry (zero elsewhere).
    d_inv: Vec<f64>,
    d_inv_off: Vec<f64>,
    work: Vec<f64>,
    /// The long rows, computed together (`border.rs`), if the pattern has them.
    border: Option<Border>,
    /// The cuts of a split order (`kkt_pattern.rs`): rows `0..first` and
    /// `first..separator` of L need no column of the other range, so the
    /// two are factorised and solved in parallel, with the same arithmetic.
    split: Option<(usize, usize)>,
}

/// A 1x1 pivot.
const SINGLE: u8 = 0;
/// The first position of a 2x2 pivot.
const PAIR_FIRST: u8 = 1;
/// The second position of a 2x2 pivot.
const PAIR_SECOND: u8 = 2;

/// The inverse of the symmetric 2x2 pivot `[[a, b], [b, c]]` as (diagonal,
/// diagonal, off-diagonal) and its eigenvalues, each with `|lambda| <= eps`
/// replaced by `delta` with its sign when `delta > 0` (as 1x1 pivots are).
fn invert_block(a: f64, b: f64, c: f64, eps: f64, delta: f64) -> Option<([f64; 3], [f64; 2])> {
    // A Jacobi rotation diagonalises the block: Q^T B Q = diag(l1, l2),
    // with l1 = t + r the larger eigenvalue for this angle (b = 0 included).
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let (cs, sn) = (theta.cos(), theta.sin());
    let fix = |l: f64| {
        if delta > 0.0 && l.abs() <= eps {
            if l < 0.0 {
                -delta
            } else {
                delta
            }
        } else {
            l
        }
    };
    // l1 = t + r >= l2 = t - r; the one of smaller magnitude from the
    // determinant, so that an exactly singular block gives an exact zero.
    let (t, r) = (0.5 * (a + c), (0.5 * (a - c)).hypot(b));
    let det = a.mul_add(c, -b * b);
    let (l1, l2) = if t >= 0.0 {
        let l1 = t + r;
        (l1, if l1 == 0.0 { 0.0 } else { det / l1 })
    } else {
        let l2 = t - r;
        (det / l2, l2)
    };
    let (l1, l2) = (fix(l1), fix(l2));
    if l1 == 0.0 || l2 == 0.0 || !l1.is_finite() || !l2.is_finite() {
        return None;
    }
    let (i1, i2) = (l1.recip(), l2.recip());
    let inv = [
        i1 * cs * cs + i2 * sn * sn,
        i1 * sn * sn + i2 * cs * cs,
        (i1 - i2) * cs * sn,
    ];
    Some((inv, [l1, l2]))
}

/// sum_k vals[k] * x[idx[k]], with four partial sums (the sequential sum is
/// bound by the latency of one addition per entry).
pub(crate) fn sparse_dot(idx: &[u32], vals: &[f64], x: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ic, vc) = (idx.chunks_exact(4), vals.chunks_exact(4));
    let (ir, vr) = (ic.remainder(), vc.remainder());
    for (i, v) in ic.zip(vc) {
        acc[0] += v[0] * x[i[0] as usize];
        acc[1] += v[1] * x[i[1] as usize];
        acc[2] += v[2] * x[i[2] as usize];
        acc[3] += v[3] * x[i[3] as usize];
    }
    for (&i, &v) in ir.iter().zip(vr) {
        acc[0] += v * x[i as usize];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3])
}

fn to_u32(v: &[usize]) -> Result<Vec<u32>, LdltError> {
    v.iter()
        .map(|&x| u32::try_from(x).map_err(|_| LdltError::Pattern))
        .collect()
}

/// `a()` and `b()`, on two threads when the machine has them
/// (`RAYON_NUM_THREADS=1` turns this off) and the caller is not already
/// one of a rayon pool's (`vdm sweep` runs solves on every core), else one
/// after the other.
fn both<RA: Send, RB: Send>(
    a: impl FnOnce() -> RA + Send,
    b: impl FnOnce() -> RB + Send,
) -> (RA, RB) {
    // The machine's cores, or RAYON_NUM_THREADS as rayon reads it (0: the
    // cores), read once; rayon's global pool is left alone, for the caller
    // to configure.
    static THREADS: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    let threads = *THREADS.get_or_init(|| {
        std::env::var("RAYON_NUM_THREADS")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    });
    if threads < 2 || rayon::current_thread_index().is_some() {
        let ra = a();
        return (ra, b());
    }
    std::thread::scope(|s| {
        let hb = s.spawn(b);
        let ra = a();
        (
            ra,
            hb.join().unwrap_or_else(|e| std::panic::resume_unwind(e)),
        )
    })
}

impl Ldlt {
    /// The factor of the `n x n` matrix whose upper triangle has column
    /// pointers `a_ptr` and rows `a_row` (sorted, diagonal included), with
    /// L's structure from faer's simplicial symbolic factorisation
    /// (`l_ptr`, `l_row`: each column's diagonal first, then rows ascending).
    /// `pair_first[p]` makes positions p and p + 1 one 2x2 pivot; the
    /// column of p must then hold p + 1 and every row of the column of p + 1.
    /// `split`: the cuts `(first, separator)` of two ranges of rows that
    /// need no column of each other (checked by the caller on L).
    pub fn new(
        a_ptr: &[usize],
        a_row: &[usize],
        l_ptr: &[usize],
        l_row: &[usize],
        pair_first: &[bool],
        split: Option<(usize, usize)>,
    ) -> Result<Self, LdltError> {
        let n = a_ptr.len().saturating_sub(1);
        if l_ptr.len() != n + 1
            || l_row.len() != l_ptr[n]
            || a_row.len() != a_ptr[n]
            || pair_first.len() != n
        {
            return Err(LdltError::Pattern);
        }
        for (j, _) in pair_first.iter().enumerate().filter(|(_, f)| **f) {
            let ok = j + 1 < n && !pair_first[j + 1] && {
                let first = &l_row[l_ptr[j] + 1..l_ptr[j + 1]];
                let second = &l_row[l_ptr[j + 1] + 1..l_ptr[j + 2]];
                first.first() == Some(&(j + 1)) && first[1..] == *second
            };
            if !ok {
                return Err(LdltError::Pattern);
            }
        }
        if l_ptr[n] > u32::MAX as usize || a_ptr[n] > u32::MAX as usize {
            return Err(LdltError::Pattern);
        }
        // Drop the diagonal of every column of L (32-bit indices).
        let mut ptr = Vec::with_capacity(n + 1);
        let mut rows = Vec::with_capacity(l_row.len().saturating_sub(n));
        ptr.push(0u32);
        for j in 0..n {
            let col = &l_row[l_ptr[j]..l_ptr[j + 1]];
            if col.first() != Some(&j) || col.windows(2).any(|w| w[0] >= w[1] || w[1] >= n) {
                return Err(LdltError::Pattern);
            }
            rows.extend(col[1..].iter().map(|&r| r as u32));
            ptr.push(rows.len() as u32);
        }
        // Transpose: row k lists (j, slot) for every L[k, j], j ascending.
        let mut count = vec![0u32; n + 1];
        for &r in &rows {
            count[r as usize + 1] += 1;
        }
        for k in 0..n {
            count[k + 1] += count[k];
        }
        let mut next = count.clone();
        let (mut r_col, mut r_slot) = (vec![0u32; rows.len()], vec![0u32; rows.len()]);
        for j in 0..n {
            let (p0, p1) = (ptr[j] as usize, ptr[j + 1] as usize);
            for (p, &r) in rows.iter().enumerate().take(p1).skip(p0) {
                let q = &mut next[r as usize];
                r_col[*q as usize] = j as u32;
                r_slot[*q as usize] = p as u32;
                *q += 1;
            }
        }
        let kind: Vec<u8> = (0..n)
            .map(|j| {
                if pair_first[j] {
                    PAIR_FIRST
                } else if j > 0 && pair_first[j - 1] {
                    PAIR_SECOND
                } else {
                    SINGLE
                }
            })
            .collect();
        let mut border = Border::find(n, &count, &r_col, &kind);
        // The long rows' pass must come after both ranges.
        let split = split.filter(|&(first, separator)| {
            0 < first
                && first < separator
                && separator <= n
                && border.as_ref().is_none_or(|b| b.first_row >= separator)
        });
        if let (Some(b), Some((first, separator))) = (border.as_mut(), split) {
            b.set_split(first, separator);
        }
        Ok(Self {
            n,
            a_ptr: to_u32(a_ptr)?,
            a_row: to_u32(a_row)?,
            l_val: vec![0.0; rows.len()],
            l_ptr: ptr,
            l_row: rows,
            r_ptr: count,
            r_col,
            r_slot,
            kind,
            d: vec![0.0; n],
            d_inv: vec![0.0; n],
            d_inv_off: vec![0.0; n],
            work: vec![0.0; n],
            border,
            split,
        })
    }

    /// The same factor with its long rows computed one at a time.
    #[cfg(test)]
    fn without_border(mut self) -> Self {
        self.border = None;
        self
    }

    /// Whether the factor is split into two halves factorised in parallel.
    pub fn is_split(&self) -> bool {
        self.split.is_some()
    }

    /// Whether the factor has long rows computed together (`border.rs`).
    #[cfg(test)]
    pub fn has_long_rows(&self) -> bool {
        self.border.is_some()
    }

    /// Stored entries of L, diagonal (D) included.
    pub fn len(&self) -> usize {
        self.l_val.len() + self.n
    }

    /// The eigenvalues of the pivots of the last factorisation (D itself
    /// where all pivots are 1x1): their signs are the matrix's inertia.
    pub fn eigenvalues(&self) -> &[f64] {
        &self.d
    }

    /// Factorises the matrix with upper-triangle values `a_val` (in the
    /// pattern's order) plus `shift` on the diagonal (one per position: the
    /// perturbations are added here, so the matrix is never copied).
    /// Pivots with `|d| <= eps` become `delta` with their sign (zero counts
    /// as positive) when `delta > 0`.
    pub fn factorize(
        &mut self,
        a_val: &[f64],
        shift: &[f64],
        eps: f64,
        delta: f64,
    ) -> Result<(), LdltError> {
        if a_val.len() != self.a_row.len() || shift.len() != self.n {
            return Err(LdltError::Pattern);
        }
        let Self {
            n,
            a_ptr,
            a_row,
            l_ptr,
            l_row,
            l_val,
            r_ptr,
            r_col,
            r_slot,
            kind,
            d,
            d_inv,
            d_inv_off,
            work,
            border,
            split,
        } = self;
        let rows = Rows {
            a_ptr,
            a_row,
            a_val,
            shift,
            l_ptr,
            l_row,
            r_ptr,
            r_col,
            r_slot,
            kind,
            eps: eps.abs(),
            delta: delta.abs(),
        };
        work.iter_mut().for_each(|v| *v = 0.0);
        let mut start = 0;
        if let Some((first, separator)) = *split {
            // Two ranges that need no column of each other, on two threads
            // when the pool has them; the arithmetic is the same either way.
            let (lf, ls) = (l_ptr[first] as usize, l_ptr[separator] as usize);
            let (la, lb) = l_val[..ls].split_at_mut(lf);
            let (da, db) = d[..separator].split_at_mut(first);
            let (ia, ib) = d_inv[..separator].split_at_mut(first);
            let (oa, ob) = d_inv_off[..separator].split_at_mut(first);
            let (xa, xb) = work[..separator].split_at_mut(first);
            let mut pa = Part {
                base: 0,
                lbase: 0,
                l_val: la,
                d: da,
                d_inv: ia,
                d_inv_off: oa,
                x: xa,
            };
            let mut pb = Part {
                base: first,
                lbase: lf,
                l_val: lb,
                d: db,
                d_inv: ib,
                d_inv_off: ob,
                x: xb,
            };
            let (ra, rb) = both(
                || (0..first).try_for_each(|k| factor_row(&rows, &mut pa, k, None)),
                || (first..separator).try_for_each(|k| factor_row(&rows, &mut pb, k, None)),
            );
            ra.and(rb)?;
            start = separator;
        }
        for k in start..*n {
            if let Some(b) = border.as_mut().filter(|b| b.first_row == k) {
                b.pass(Columns {
                    a_ptr,
                    a_row,
                    a_val,
                    l_ptr,
                    l_row,
                    l_val,
                    kind,
                    d_inv,
                    d_inv_off,
                    shift,
                });
            }
            // A long row starts as the border's pass left it.
            let started = border
                .as_mut()
                .and_then(|b| Some(b.load(b.long_index(k)?, k, work)));
            let mut part = Part {
                base: 0,
                lbase: 0,
                l_val,
                d,
                d_inv,
                d_inv_off,
                x: work,
            };
            factor_row(&rows, &mut part, k, started)?;
        }
        Ok(())
    }

    /// y = (A + diag(shift)) x for the symmetric matrix whose upper
    /// triangle has values `a_val` (the pattern's order): each column's
    /// entries scatter to their rows and gather into its own row, so the
    /// matrix is read once, in the order the factorisation reads it.
    pub fn sym_matvec(&self, a_val: &[f64], shift: &[f64], x: &[f64], y: &mut [f64]) {
        let n = self.n;
        let (x, y, shift) = (&x[..n], &mut y[..n], &shift[..n]);
        y.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..n {
            let (a0, a1) = (self.a_ptr[j] as usize, self.a_ptr[j + 1] as usize);
            let xj = x[j];
            let mut acc = shift[j] * xj;
            for (&i, &v) in self.a_row[a0..a1].iter().zip(&a_val[a0..a1]) {
                let i = i as usize;
                if i == j {
                    acc += v * xj;
                } else {
                    y[i] += v * xj;
                    acc += v * x[i];
                }
            }
            y[j] += acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::linalg::cholesky::{
        factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
    };
    use faer::sparse::linalg::SupernodalThreshold;
    use faer::sparse::SymbolicSparseColMat;
    use faer::Side;

    /// A factor for the upper triangle of dense symmetric `a` (entries with
    /// `a[i][j] != 0` or on the diagonal), and the upper values.
    fn setup(a: &[Vec<f64>]) -> (Ldlt, Vec<f64>) {
        setup_pairs(a, &[])
    }

    /// As `setup`, with a 2 x 2 pivot starting at each column of `pairs`.
    pub(super) fn setup_pairs(a: &[Vec<f64>], pairs: &[usize]) -> (Ldlt, Vec<f64>) {
        let n = a.len();
        let (mut ptr, mut rows, mut vals) = (vec![0usize], vec![], vec![]);
        for j in 0..n {
            for (i, row) in a.iter().enumerate().take(j + 1) {
                if row[j] != 0.0 || i == j {
                    rows.push(i);
                    vals.push(row[j]);
                }
            }
            ptr.push(rows.len());
        }
        let upper = SymbolicSparseColMat::new_checked(n, n, ptr.clone(), None, rows.clone());
        let symbolic = factorize_symbolic_cholesky(
            upper.as_ref(),
            Side::Upper,
            SymmetricOrdering::Identity,
            CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
                ..Default::default()
            },
        )
        .unwrap();
        let SymbolicCholeskyRaw::Simplicial(s) = symbolic.raw() else {
            panic!("simplicial")
        };
        let mut first = vec![false; n];
        pairs.iter().for_each(|&j| first[j] = true);
        let f = Ldlt::new(&ptr, &rows, s.col_ptr(), s.row_idx(), &first, None).unwrap();
        (f, vals)
    }

    /// A sparse symmetric quasi-definite matrix: a positive definite block
    /// of `n1` unknowns, a negative definite block after it, couplings.
    fn quasi_definite(n1: usize, n2: usize, seed: u64) -> Vec<Vec<f64>> {
        let n = n1 + n2;
        let mut state = seed;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            for j in 0..i {
                if rnd() > 0.3 {
                    let v = rnd();
                    a[i][j] = v;
                    a[j][i] = v;
                }
            }
        }
        for (i, row) in a.iter_mut().enumerate() {
            let s: f64 = row.iter().map(|v| v.abs()).sum();
            row[i] = if i < n1 { 1.0 + s } else { -1.0 - s };
        }
        a
    }

    fn residual(a: &[Vec<f64>], x: &[f64], b: &[f64]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(row, bi)| (row.iter().zip(x).map(|(v, x)| v * x).sum::<f64>() - bi).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn solves_quasi_definite_systems_and_reports_pivot_signs() {
        for seed in 1..6 {
            let a = quasi_definite(9, 5, seed);
            let (mut f, vals) = setup(&a);
            f.factorize(&vals, &vec![0.0; f.n], 0.0, 0.0).unwrap();
            let d = f.eigenvalues();
            assert_eq!(d.iter().filter(|v| **v > 0.0).count(), 9);
            assert_eq!(d.iter().filter(|v| **v < 0.0).count(), 5);
            let b: Vec<f64> = (0..14).map(|i| (i as f64 * 0.7).sin()).collect();
            let mut x = b.clone();
            f.solve_in_place(&mut x);
            assert!(residual(&a, &x, &b) < 1e-12, "seed {seed}");
            // Refactorising new values with the same pattern gives their solution.
            let scaled: Vec<f64> = vals.iter().map(|v| 2.0 * v).collect();
            f.factorize(&scaled, &vec![0.0; f.n], 0.0, 0.0).unwrap();
            let mut y = b.clone();
            f.solve_in_place(&mut y);
            for (x, y) in x.iter().zip(&y) {
                assert!((x - 2.0 * y).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_shift_perturbs_the_diagonal_and_the_product_is_the_matrix() {
        let a = quasi_definite(6, 3, 7);
        let (mut f, vals) = setup(&a);
        let shift: Vec<f64> = (0..9).map(|i| if i < 6 { 0.5 } else { -0.25 }).collect();
        let mut shifted = a.clone();
        for (i, row) in shifted.iter_mut().enumerate() {
            row[i] += shift[i];
        }
        let x: Vec<f64> = (0..9).map(|i| (i as f64 * 1.3).cos()).collect();
        let mut y = vec![f64::NAN; 9];
        f.sym_matvec(&vals, &shift, &x, &mut y);
        let want: Vec<f64> = shifted
            .iter()
            .map(|row| row.iter().zip(&x).map(|(v, x)| v * x).sum())
            .collect();
        for (y, w) in y.iter().zip(&want) {
            assert!((y - w).abs() < 1e-12, "{y} against {w}");
        }
        f.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        let mut z = want.clone();
        f.solve_in_place(&mut z);
        for (z, x) in z.iter().zip(&x) {
            assert!((z - x).abs() < 1e-10, "{z} against {x}");
        }
    }

    #[test]
    fn small_pivots_are_replaced_and_zero_pivots_fail() {
        // [[1, 1], [1, 1]]: the second pivot is exactly 0.
        let a = vec![vec![1.0, 1.0], vec![1.0, 1.0]];
        let (mut f, vals) = setup(&a);
        assert_eq!(
            f.factorize(&vals, &[0.0; 2], 0.0, 0.0),
            Err(LdltError::Pivot)
        );
        f.factorize(&vals, &[0.0; 2], 1e-12, 1e-7).unwrap();
        assert_eq!(f.eigenvalues(), &[1.0, 1e-7]);
        // [[1, 1], [1, 1 - 1e-14]]: a tiny negative pivot keeps its sign.
        let (mut f, _) = setup(&a);
        f.factorize(&[1.0, 1.0, 1.0 - 1e-14], &[0.0; 2], 1e-12, 1e-7)
            .unwrap();
        assert_eq!(f.eigenvalues(), &[1.0, -1e-7]);
        assert_eq!(
            f.factorize(&[1.0, f64::NAN, 1.0], &[0.0; 2], 0.0, 0.0),
            Err(LdltError::Pivot)
        );
        assert_eq!(
            f.factorize(&[1.0], &[0.0; 2], 0.0, 0.0),
            Err(LdltError::Pattern)
        );
    }

    #[test]
    fn a_pattern_that_is_not_a_factor_is_rejected() {
        // L's structure must start each column with its diagonal.
        assert_eq!(
            Ldlt::new(
                &[0, 1, 3],
                &[0, 0, 1],
                &[0, 1, 2],
                &[1, 1],
                &[false; 2],
                None
            )
            .err(),
            Some(LdltError::Pattern)
        );
        assert_eq!(
            Ldlt::new(&[0, 1], &[0], &[0, 1, 2], &[0, 1], &[false], None).err(),
            Some(LdltError::Pattern)
        );
    }

    #[test]
    fn two_by_two_pivots_invert_and_count_eigenvalues() {
        for &(a, b, c) in &[
            (0.0, 1.0, 0.0),
            (2.0, -0.5, -1e-6),
            (1e-12, 0.022, -1.7e5),
            (3.0, 1.0, 2.0),
            (-4.0, 0.0, -1.0),
        ] {
            let (inv, l) = invert_block(a, b, c, 0.0, 0.0).unwrap();
            // B * B^{-1} = I.
            let (i00, i11, i01) = (inv[0], inv[1], inv[2]);
            let e = [
                a * i00 + b * i01 - 1.0,
                a * i01 + b * i11,
                b * i00 + c * i01,
                b * i01 + c * i11 - 1.0,
            ];
            let scale =
                1.0 + a.abs().max(b.abs()).max(c.abs()) * i00.abs().max(i11.abs()).max(i01.abs());
            assert!(
                e.iter().all(|v| v.abs() < 1e-12 * scale),
                "{a} {b} {c}: {e:?}"
            );
            // Eigenvalues: trace and determinant.
            assert!((l[0] + l[1] - (a + c)).abs() < 1e-12 * (1.0 + a.abs() + c.abs()));
            assert!((l[0] * l[1] - (a * c - b * b)).abs() < 1e-9 * (1.0 + (a * c).abs() + b * b));
        }
        // An exactly singular block has an exact zero eigenvalue and fails,
        // unless small eigenvalues are replaced.
        assert!(invert_block(1.0, 1.0, 1.0, 0.0, 0.0).is_none());
        let (_, l) = invert_block(1.0, 1.0, 1.0, 1e-12, 1e-7).unwrap();
        assert_eq!(l, [2.0, 1e-7]);
    }

    #[test]
    fn block_solves_equal_one_right_hand_side_at_a_time() {
        // A dense indefinite matrix (every L pattern full, so 2 x 2 pivots
        // are allowed anywhere) and a sparse quasi-definite one.
        let mut dense = quasi_definite(5, 4, 3);
        for (i, row) in dense.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                if *v == 0.0 {
                    *v = 0.01 * (1 + i + j) as f64;
                }
            }
        }
        let sparse = quasi_definite(8, 5, 11);
        for (a, pairs) in [(&dense, vec![1usize, 5]), (&sparse, vec![])] {
            let (mut f, vals) = setup_pairs(a, &pairs);
            let n = a.len();
            f.factorize(&vals, &vec![0.0; n], 1e-14, 1e-10).unwrap();
            for k in [1, 3, 4, 8] {
                // Right-hand side c is zero for c = 1 (the skipped rows).
                let b: Vec<f64> = (0..n * k)
                    .map(|q| {
                        if q % k == 1 {
                            0.0
                        } else {
                            (q as f64 * 0.37).sin()
                        }
                    })
                    .collect();
                let mut x = b.clone();
                f.solve_block_in_place(&mut x, k);
                for c in 0..k {
                    let mut one: Vec<f64> = (0..n).map(|i| b[i * k + c]).collect();
                    f.solve_in_place(&mut one);
                    for i in 0..n {
                        assert!(
                            (x[i * k + c] - one[i]).abs() < 1e-12,
                            "k {k} column {c} row {i}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn sparse_dot_matches_the_sequential_sum() {
        let x: Vec<f64> = (0..11).map(|i| 1.0 + i as f64).collect();
        for len in 0..10 {
            let idx: Vec<u32> = (0..len).map(|k| (k * 3 % 11) as u32).collect();
            let vals: Vec<f64> = (0..len).map(|k| 0.5 - k as f64).collect();
            let want: f64 = idx.iter().zip(&vals).map(|(&i, v)| v * x[i as usize]).sum();
            assert!((sparse_dot(&idx, &vals, &x) - want).abs() < 1e-12);
        }
    }
}
