//! The factorisation and the solves of a matrix with two independent parts
//! (`stage_split.rs`): positions `[0, b1)` and `[b1, b2)` share no entry of
//! L, so their rows are computed on two threads (`rayon::join`; inside a
//! sweep that already fills every core, the second half simply runs after
//! the first), then the separator `[b2, n)` on one.
//!
//! Each part owns a contiguous share of every array it writes: the
//! positions of its rows (work vector, D) and the slots of its columns (L's
//! values), so the split is `split_at_mut` and needs no synchronisation.
//! Every row's arithmetic is the sequential one, in the same order: the
//! factor is the same to the last bit. The solves differ from the
//! sequential ones only in the order in which the parts' updates of the
//! separator's entries are summed.

use super::{factor_rows, Ldlt, LdltError, Out};

/// The split (kept only if it is valid for L's columns `ptr`/`rows`,
/// diagonal dropped, and no pair straddles a boundary) and, for every column
/// before `b2`, its first slot whose row is at or after `b2`.
pub(super) fn columns(
    ptr: &[u32],
    rows: &[u32],
    pair_first: &[bool],
    split: Option<(usize, usize)>,
) -> (Option<(usize, usize)>, Vec<u32>) {
    let n = pair_first.len();
    let Some((b1, b2)) = split.filter(|&(b1, b2)| 0 < b1 && b1 < b2 && b2 <= n) else {
        return (None, Vec::new());
    };
    let straddles = |b: usize| b < n && b > 0 && pair_first[b - 1];
    let mut mid = Vec::with_capacity(b2);
    for j in 0..b2 {
        let col = &rows[ptr[j] as usize..ptr[j + 1] as usize];
        let k = col.partition_point(|&r| (r as usize) < b2);
        // A column of the first part with a row in the second: not a split.
        if j < b1 && col[..k].iter().any(|&r| r as usize >= b1) {
            return (None, Vec::new());
        }
        mid.push(ptr[j] + k as u32);
    }
    if straddles(b1) || straddles(b2) {
        return (None, Vec::new());
    }
    (Some((b1, b2)), mid)
}

impl Ldlt {
    /// [`Ldlt::factorize`] with the parts on two threads (work vector zero).
    pub(super) fn factorize_split(
        &mut self,
        a_val: &[f64],
        shift: &[f64],
        eps: f64,
        delta: f64,
    ) -> Result<(), LdltError> {
        let Some((b1, b2)) = self.split else {
            return Err(LdltError::Pattern);
        };
        let (s1, s2) = (self.l_ptr[b1] as usize, self.l_ptr[b2] as usize);
        let (rows, mut all) = self.views();
        {
            let (l0, l_rest) = all.l_val.split_at_mut(s1);
            let l1 = &mut l_rest[..s2 - s1];
            let (x0, x_rest) = all.x.split_at_mut(b1);
            let x1 = &mut x_rest[..b2 - b1];
            let (d0, d_rest) = all.d.split_at_mut(b1);
            let d1 = &mut d_rest[..b2 - b1];
            let (i0, i_rest) = all.d_inv.split_at_mut(b1);
            let i1 = &mut i_rest[..b2 - b1];
            let (o0, o_rest) = all.d_inv_off.split_at_mut(b1);
            let o1 = &mut o_rest[..b2 - b1];
            let mut first = Out {
                col0: 0,
                slot0: 0,
                l_val: l0,
                x: x0,
                d: d0,
                d_inv: i0,
                d_inv_off: o0,
            };
            let mut second = Out {
                col0: b1,
                slot0: s1,
                l_val: l1,
                x: x1,
                d: d1,
                d_inv: i1,
                d_inv_off: o1,
            };
            let rows = &rows;
            let (r0, r1) = rayon::join(
                || factor_rows(rows, &mut first, 0..b1, a_val, shift, eps, delta),
                || factor_rows(rows, &mut second, b1..b2, a_val, shift, eps, delta),
            );
            r0?;
            r1?;
        }
        let n = rows.n;
        factor_rows(&rows, &mut all, b2..n, a_val, shift, eps, delta)
    }

    /// [`Ldlt::solve_in_place`] with the parts on two threads.
    pub(super) fn solve_split(&self, x: &mut [f64], (b1, b2): (usize, usize)) {
        let n = self.n;
        // Forward: each part's columns, their separator updates summed apart.
        {
            let (x0, rest) = x.split_at_mut(b1);
            let (x1, xs) = rest.split_at_mut(b2 - b1);
            let (t0, t1) = rayon::join(
                || self.forward_part(x0, 0, 0..b1, n - b2, b2),
                || self.forward_part(x1, b1, b1..b2, n - b2, b2),
            );
            for ((v, a), b) in xs.iter_mut().zip(&t0).zip(&t1) {
                *v += a + b;
            }
        }
        self.forward(x, b2..n);
        self.diagonal(x);
        self.backward(x, b2..n);
        let (x0, rest) = x.split_at_mut(b1);
        let (x1, xs) = rest.split_at_mut(b2 - b1);
        let xs = &*xs;
        rayon::join(
            || self.backward_part(x0, 0, 0..b1, xs, b2),
            || self.backward_part(x1, b1, b1..b2, xs, b2),
        );
    }

    /// Forward substitution over the columns `cols` of one part, whose
    /// entries are `xp` from position `off`; returns the updates of the
    /// separator (`len` entries from position `b2`).
    fn forward_part(
        &self,
        xp: &mut [f64],
        off: usize,
        cols: std::ops::Range<usize>,
        len: usize,
        b2: usize,
    ) -> Vec<f64> {
        let mut sep = vec![0.0; len];
        for j in cols {
            let xj = xp[j - off];
            if xj == 0.0 {
                continue;
            }
            let (p0, pm, p1) = (
                self.l_ptr[j] as usize,
                self.l_mid[j] as usize,
                self.l_ptr[j + 1] as usize,
            );
            for (&i, &l) in self.l_row[p0..pm].iter().zip(&self.l_val[p0..pm]) {
                xp[i as usize - off] -= l * xj;
            }
            for (&i, &l) in self.l_row[pm..p1].iter().zip(&self.l_val[pm..p1]) {
                sep[i as usize - b2] -= l * xj;
            }
        }
        sep
    }

    /// Backward substitution over the rows `rows` of one part (entries `xp`
    /// from position `off`), the separator's entries `xs` (from `b2`) known.
    fn backward_part(
        &self,
        xp: &mut [f64],
        off: usize,
        rows: std::ops::Range<usize>,
        xs: &[f64],
        b2: usize,
    ) {
        for j in rows.rev() {
            let (p0, pm, p1) = (
                self.l_ptr[j] as usize,
                self.l_mid[j] as usize,
                self.l_ptr[j + 1] as usize,
            );
            let mut acc = 0.0;
            for (&i, &l) in self.l_row[p0..pm].iter().zip(&self.l_val[p0..pm]) {
                acc += l * xp[i as usize - off];
            }
            for (&i, &l) in self.l_row[pm..p1].iter().zip(&self.l_val[pm..p1]) {
                acc += l * xs[i as usize - b2];
            }
            xp[j - off] -= acc;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::factor_of as factor;

    /// Two tridiagonal blocks of `k` unknowns joined only through `s` last
    /// unknowns (dense among themselves and with every unknown): an arrow.
    fn arrow(k: usize, s: usize) -> (Vec<usize>, Vec<usize>, Vec<f64>) {
        let n = 2 * k + s;
        let (mut ptr, mut rows, mut vals) = (vec![0], Vec::new(), Vec::new());
        for j in 0..n {
            let mut col = Vec::new();
            if j < 2 * k {
                if j % k > 0 {
                    col.push((j - 1, 0.3 + 0.01 * j as f64));
                }
            } else {
                col.extend((0..j).map(|i| (i, 0.05 + 0.001 * ((i * 7 + j) % 11) as f64)));
            }
            // Alternating signs: an indefinite but regular matrix.
            let sign = if j % 3 == 0 { -1.0 } else { 1.0 };
            col.push((j, sign * (4.0 + 0.1 * (j % 5) as f64)));
            for (i, v) in col {
                rows.push(i);
                vals.push(v);
            }
            ptr.push(rows.len());
        }
        (ptr, rows, vals)
    }

    #[test]
    fn the_split_factor_is_the_sequential_one_and_solves_alike() {
        let (k, s) = (40, 5);
        let (ptr, rows, vals) = arrow(k, s);
        let n = 2 * k + s;
        let shift = vec![0.0; n];
        let mut seq = factor(&ptr, &rows, None);
        let mut par = factor(&ptr, &rows, Some((k, 2 * k)));
        assert_eq!(par.split, Some((k, 2 * k)));
        seq.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        par.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        assert_eq!(seq.l_val, par.l_val);
        assert_eq!(seq.d, par.d);
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let (mut x1, mut x2) = (b.clone(), b.clone());
        seq.solve_in_place(&mut x1);
        par.solve_in_place(&mut x2);
        for (a, c) in x1.iter().zip(&x2) {
            assert!((a - c).abs() <= 1e-13 * a.abs().max(1.0), "{a} {c}");
        }
    }

    #[test]
    fn a_split_that_is_not_independent_is_dropped() {
        let (k, s) = (10, 2);
        let (ptr, rows, _) = arrow(k, s);
        // The first part's columns reach rows of [k - 1, 2k): not independent.
        assert_eq!(factor(&ptr, &rows, Some((k - 1, 2 * k))).split, None);
        assert_eq!(factor(&ptr, &rows, Some((k, 2 * k + s + 1))).split, None);
        assert_eq!(
            factor(&ptr, &rows, Some((k, 2 * k))).split,
            Some((k, 2 * k))
        );
    }
}
