//! The triangular solves with a factor: one right-hand side (a split
//! factor's halves on two threads) or several interleaved.
//!
//! This module reads the factor only; `ldlt.rs` computes it.

use super::{both, sparse_dot, Ldlt, PAIR_FIRST};

impl Ldlt {
    /// [`Ldlt::solve_in_place`] for `k` right-hand sides at once, `x`
    /// interleaved (entry `i` of right-hand side `c` at `x[i * k + c]`): L is
    /// read once for all of them.
    pub fn solve_block_in_place(&self, x: &mut [f64], k: usize) {
        match k {
            1 => return self.solve_in_place(x),
            8 => return self.solve_block_fixed::<8>(x),
            4 => return self.solve_block_fixed::<4>(x),
            _ => {}
        }
        let mut xj = vec![0.0; k];
        for j in 0..self.n {
            xj.copy_from_slice(&x[j * k..(j + 1) * k]);
            if xj.iter().all(|v| *v == 0.0) {
                continue;
            }
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            for (&i, &l) in self.l_row[p0..p1].iter().zip(&self.l_val[p0..p1]) {
                let xi = &mut x[i as usize * k..(i as usize + 1) * k];
                for (a, b) in xi.iter_mut().zip(&xj) {
                    *a -= l * b;
                }
            }
        }
        let mut j = 0;
        while j < self.n {
            if self.kind[j] == PAIR_FIRST {
                let off = self.d_inv_off[j];
                for c in 0..k {
                    let (a, b) = (x[j * k + c], x[(j + 1) * k + c]);
                    x[j * k + c] = self.d_inv[j] * a + off * b;
                    x[(j + 1) * k + c] = off * a + self.d_inv[j + 1] * b;
                }
                j += 2;
            } else {
                let d = self.d_inv[j];
                x[j * k..(j + 1) * k].iter_mut().for_each(|v| *v *= d);
                j += 1;
            }
        }
        for j in (0..self.n).rev() {
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            xj.iter_mut().for_each(|v| *v = 0.0);
            for (&i, &l) in self.l_row[p0..p1].iter().zip(&self.l_val[p0..p1]) {
                let xi = &x[i as usize * k..(i as usize + 1) * k];
                for (a, b) in xj.iter_mut().zip(xi) {
                    *a += l * b;
                }
            }
            for (a, b) in x[j * k..(j + 1) * k].iter_mut().zip(&xj) {
                *a -= b;
            }
        }
    }

    /// [`Ldlt::solve_block_in_place`] for `K` known at compile time: the
    /// right-hand sides of one row are a `[f64; K]`, so each update of a
    /// row is one vector operation.
    fn solve_block_fixed<const K: usize>(&self, x: &mut [f64]) {
        fn row<const K: usize>(x: &mut [f64], i: usize) -> &mut [f64; K] {
            (&mut x[i * K..(i + 1) * K]).try_into().expect("K entries")
        }
        for j in 0..self.n {
            let xj = *row::<K>(x, j);
            if xj.iter().all(|v| *v == 0.0) {
                continue;
            }
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            for (&i, &l) in self.l_row[p0..p1].iter().zip(&self.l_val[p0..p1]) {
                let xi = row::<K>(x, i as usize);
                for c in 0..K {
                    xi[c] -= l * xj[c];
                }
            }
        }
        let mut j = 0;
        while j < self.n {
            if self.kind[j] == PAIR_FIRST {
                let (off, d0, d1) = (self.d_inv_off[j], self.d_inv[j], self.d_inv[j + 1]);
                let (a, b) = (*row::<K>(x, j), *row::<K>(x, j + 1));
                for c in 0..K {
                    row::<K>(x, j)[c] = d0 * a[c] + off * b[c];
                    row::<K>(x, j + 1)[c] = off * a[c] + d1 * b[c];
                }
                j += 2;
            } else {
                let d = self.d_inv[j];
                row::<K>(x, j).iter_mut().for_each(|v| *v *= d);
                j += 1;
            }
        }
        for j in (0..self.n).rev() {
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            let mut acc = [0.0; K];
            for (&i, &l) in self.l_row[p0..p1].iter().zip(&self.l_val[p0..p1]) {
                let xi = row::<K>(x, i as usize);
                for c in 0..K {
                    acc[c] += l * xi[c];
                }
            }
            let xj = row::<K>(x, j);
            for c in 0..K {
                xj[c] -= acc[c];
            }
        }
    }

    /// Overwrites `x` with the solution of L D L^T x = x. With a split
    /// factor, the two halves' columns are solved on two threads, the
    /// second half's updates of the rows after both summed apart and added
    /// after the first's (the same bits on one thread or two).
    pub fn solve_in_place(&self, x: &mut [f64]) {
        let n = self.n;
        let x = &mut x[..n];
        let Some((first, separator)) = self.split else {
            self.forward(0..n, x, 0, &mut [], n);
            self.scale(x);
            self.backward(0..n, x);
            return;
        };
        {
            let (xa, rest) = x.split_at_mut(first);
            let (xb, xt) = rest.split_at_mut(separator - first);
            let mut tb = vec![0.0; xt.len()];
            both(
                || self.forward(0..first, xa, 0, xt, separator),
                || self.forward(first..separator, xb, first, &mut tb, separator),
            );
            for (a, b) in xt.iter_mut().zip(&tb) {
                *a += b;
            }
        }
        self.forward(separator..n, x, 0, &mut [], n);
        self.scale(x);
        self.backward(separator..n, x);
        // Each half reads its own entries and the rows after both.
        let (xa, rest) = x.split_at_mut(first);
        let (xb, xt) = rest.split_at_mut(separator - first);
        let xt = &*xt;
        both(
            || self.backward_part(0..first, xa, 0, xt, separator),
            || self.backward_part(first..separator, xb, first, xt, separator),
        );
    }

    /// x = D^{-1} x.
    fn scale(&self, x: &mut [f64]) {
        let mut j = 0;
        while j < self.n {
            if self.kind[j] == PAIR_FIRST {
                let (a, b) = (x[j], x[j + 1]);
                let off = self.d_inv_off[j];
                x[j] = self.d_inv[j] * a + off * b;
                x[j + 1] = off * a + self.d_inv[j + 1] * b;
                j += 2;
            } else {
                x[j] *= self.d_inv[j];
                j += 1;
            }
        }
    }

    /// The forward substitution of `cols`: each column's updates of the rows
    /// below `hi_base` in `lo` (from row `lo_base`), of the others in `hi`.
    fn forward(
        &self,
        cols: std::ops::Range<usize>,
        lo: &mut [f64],
        lo_base: usize,
        hi: &mut [f64],
        hi_base: usize,
    ) {
        for j in cols {
            let xj = lo[j - lo_base];
            if xj != 0.0 {
                let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
                let rows = &self.l_row[p0..p1];
                // Unsplit (`hi` empty), every row is in `lo`.
                let cut = if hi.is_empty() {
                    rows.len()
                } else {
                    rows.partition_point(|&i| (i as usize) < hi_base)
                };
                for (&i, &l) in rows[..cut].iter().zip(&self.l_val[p0..p0 + cut]) {
                    lo[i as usize - lo_base] -= l * xj;
                }
                for (&i, &l) in rows[cut..].iter().zip(&self.l_val[p0 + cut..p1]) {
                    hi[i as usize - hi_base] -= l * xj;
                }
            }
        }
    }

    /// The backward substitution of `cols` (descending) over all of `x`.
    fn backward(&self, cols: std::ops::Range<usize>, x: &mut [f64]) {
        for j in cols.rev() {
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            x[j] -= sparse_dot(&self.l_row[p0..p1], &self.l_val[p0..p1], x);
        }
    }

    /// The backward substitution of one half's `cols`: its own entries in
    /// `own` (from row `base`), the rows from `hi_base` on, already solved,
    /// in `hi`.
    fn backward_part(
        &self,
        cols: std::ops::Range<usize>,
        own: &mut [f64],
        base: usize,
        hi: &[f64],
        hi_base: usize,
    ) {
        for j in cols.rev() {
            let (p0, p1) = (self.l_ptr[j] as usize, self.l_ptr[j + 1] as usize);
            let rows = &self.l_row[p0..p1];
            let cut = rows.partition_point(|&i| (i as usize) < hi_base);
            let mut acc = 0.0;
            for (&i, &l) in rows[cut..].iter().zip(&self.l_val[p0 + cut..p1]) {
                acc += l * hi[i as usize - hi_base];
            }
            let (r, v) = (&rows[..cut], &self.l_val[p0..p0 + cut]);
            let mut sum = [0.0f64; 4];
            let (rc, vc) = (r.chunks_exact(4), v.chunks_exact(4));
            let (rr, vr) = (rc.remainder(), vc.remainder());
            for (i, v) in rc.zip(vc) {
                for k in 0..4 {
                    sum[k] += v[k] * own[i[k] as usize - base];
                }
            }
            for (&i, &v) in rr.iter().zip(vr) {
                sum[0] += v * own[i as usize - base];
            }
            own[j - base] -= ((sum[0] + sum[1]) + (sum[2] + sum[3])) + acc;
        }
    }
}
