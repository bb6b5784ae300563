//! The factorisation and the solves of a matrix with two independent parts
//! (`stage_split.rs`): positions `[0, b1)` and `[b1, b2)` share no entry of
//! L, so their rows are computed on two threads (`rayon::join`; inside a
//! sweep that already fills every core, the second half simply runs after
//! the first), then the separator `[b2, n)` on one.
//!
//! Each part owns a contiguous share of every array it writes: the
//! positions of its rows (work vector, D) and the slots of its columns (L's
//! values), so the split is `split_at_mut` and needs no synchronisation.
//! The separator's rows reach into every column that carries them along
//! (on a lap, most of both parts'), so each part also computes its share of
//! them: their entries in its columns and its contribution to the rest of
//! each row (a dense block of the separator's size, the Schur complement's
//! part); the separator's rows then only subtract both and eliminate their
//! own columns. Left to the separator's rows, that share was most of the
//! work, on one thread. Every row of a part is computed as the sequential
//! factorisation computes it; the separator's rows differ from it only in
//! the order in which the two parts' contributions are summed, and so do
//! the solves.

use super::{factor_rows, Ldlt, LdltError, Out, Rows, Schur, PAIR_FIRST, SINGLE};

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

/// One part's share of the separator's rows (the part's positions `range`,
/// its arrays in `o`, its rows already factorised): for every separator row
/// k (from `b2`), its entries in the part's columns, stored in the part's
/// slots, and the part's contribution to the rest of the row, written to
/// row `k - b2` of the dense block `c` (`sum_j L[i, j] y_j` at every
/// separator position i <= k, y_j the row's solved entry at column j, the
/// diagonal's `sum_j L[k, j] y_j` included): what the up-looking step for
/// row k would subtract while it passes the part's columns.
fn separator_share(
    s: &Rows<'_>,
    o: &mut Out<'_>,
    l_mid: &[u32],
    range: std::ops::Range<usize>,
    b2: usize,
    a_val: &[f64],
    c: &mut [f64],
) {
    let (c0, s0) = (o.col0, o.slot0);
    let w = s.n - b2;
    let x = &mut *o.x;
    for k in b2..s.n {
        let row_c = &mut c[(k - b2) * w..(k - b2 + 1) * w];
        row_c.fill(0.0);
        let (a0, a1) = (s.a_ptr[k] as usize, s.a_ptr[k + 1] as usize);
        for (&i, &v) in s.a_row[a0..a1].iter().zip(&a_val[a0..a1]) {
            if range.contains(&(i as usize)) {
                x[i as usize - c0] += v;
            }
        }
        let (r0, r1) = (s.r_ptr[k] as usize, s.r_ptr[k + 1] as usize);
        let mut pending = 0.0;
        for (&j, &slot) in s.r_col[r0..r1].iter().zip(&s.r_slot[r0..r1]) {
            let (j, slot) = (j as usize, slot as usize);
            if j < range.start {
                continue;
            }
            if j >= range.end {
                break;
            }
            let xj = x[j - c0];
            x[j - c0] = 0.0;
            let lkj = match s.kind[j] {
                SINGLE => xj * o.d_inv[j - c0],
                PAIR_FIRST => {
                    let xn = x[j + 1 - c0];
                    pending = o.d_inv_off[j - c0] * xj + o.d_inv[j + 1 - c0] * xn;
                    o.d_inv[j - c0] * xj + o.d_inv_off[j - c0] * xn
                }
                _ => pending,
            };
            let (p0, pm) = (s.l_ptr[j] as usize, l_mid[j] as usize);
            for (&i, &lij) in s.l_row[p0..pm].iter().zip(&o.l_val[p0 - s0..pm - s0]) {
                x[i as usize - c0] -= lij * xj;
            }
            for (&i, &lij) in s.l_row[pm..slot].iter().zip(&o.l_val[pm - s0..slot - s0]) {
                row_c[i as usize - b2] += lij * xj;
            }
            row_c[k - b2] += lkj * xj;
            o.l_val[slot - s0] = lkj;
        }
    }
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
        let l_mid = std::mem::take(&mut self.l_mid);
        let (mut c0, mut c1) = (Vec::new(), Vec::new());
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
            let (rows, l_mid) = (&rows, &l_mid[..]);
            let w = rows.n - b2;
            let part = |o: &mut Out<'_>, range: std::ops::Range<usize>, c: &mut Vec<f64>| {
                factor_rows(rows, o, range.clone(), a_val, shift, eps, delta, None)?;
                c.resize(w * w, 0.0);
                separator_share(rows, o, l_mid, range, b2, a_val, c);
                Ok::<(), LdltError>(())
            };
            let (r0, r1) = rayon::join(
                || part(&mut first, 0..b1, &mut c0),
                || part(&mut second, b1..b2, &mut c1),
            );
            r0?;
            r1?;
        }
        let n = rows.n;
        let schur = Schur {
            from: b2,
            parts: [&c0, &c1],
        };
        let done = factor_rows(
            &rows,
            &mut all,
            b2..n,
            a_val,
            shift,
            eps,
            delta,
            Some(&schur),
        );
        self.l_mid = l_mid;
        done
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
    fn the_split_factor_and_solves_are_the_sequential_ones() {
        let (k, s) = (40, 5);
        let (ptr, rows, vals) = arrow(k, s);
        let n = 2 * k + s;
        let shift = vec![0.0; n];
        let mut seq = factor(&ptr, &rows, None);
        let mut par = factor(&ptr, &rows, Some((k, 2 * k)));
        assert_eq!(par.split, Some((k, 2 * k)));
        seq.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        par.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        // The parts' rows to the bit; the separator's up to the order of
        // the two parts' sums.
        let s2 = seq.l_ptr[2 * k] as usize;
        assert_eq!(seq.d[..2 * k], par.d[..2 * k]);
        for (a, c) in seq
            .l_val
            .iter()
            .zip(&par.l_val)
            .chain(seq.d.iter().zip(&par.d))
        {
            assert!((a - c).abs() <= 1e-13 * a.abs().max(1.0), "{a} {c}");
        }
        assert_ne!(seq.l_val[..s2], vec![0.0; s2][..]);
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
