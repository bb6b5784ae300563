//! The long rows of a factor, computed together.
//!
//! A periodic lap couples its first and last intervals: with the stage
//! order, the periodic conditions' rows come last and fill across the whole
//! horizon (Catalunya on 930 intervals: 9 rows of about 12,100 entries each,
//! against 12.8 an average row). Row by row, the up-looking factorisation
//! walks nearly all of L once for each of them, a third of its time. Here
//! their entries in the columns before the short rows that follow them are
//! computed in one pass over those columns, the work vectors of all long
//! rows side by side (`W` values a row of the matrix, one vector operation
//! each); each long row then finishes in the factorisation's own loop. The
//! arithmetic is the row-by-row one, operation for operation and in the
//! same order, so the factor is the same to the bit.
//!
//! In a split factor (`ldlt.rs`) the pass over each half's columns runs on
//! its own thread: the second half's updates of the rows after both are
//! summed apart and added to the first half's, in that order whatever the
//! threads.
//!
//! This module knows the factor's arrays only through [`Columns`]; the
//! factorisation's loop and its pivots live in `ldlt.rs`.

use super::{both, PAIR_FIRST, SINGLE};

/// Rows at least this long (and [`LONG_ROW_FACTOR`] times the average) are long.
const LONG_ROW_MIN: usize = 256;
/// How many times the average row a long row is at least.
const LONG_ROW_FACTOR: usize = 16;
/// The most long rows computed together.
const MAX_ROWS: usize = 16;

/// The factor's arrays that the pass reads and writes.
pub(super) struct Columns<'a> {
    pub a_ptr: &'a [u32],
    pub a_row: &'a [u32],
    pub a_val: &'a [f64],
    pub l_ptr: &'a [u32],
    pub l_row: &'a [u32],
    pub l_val: &'a mut [f64],
    pub kind: &'a [u8],
    pub d_inv: &'a [f64],
    pub d_inv_off: &'a [f64],
    pub shift: &'a [f64],
}

/// The long rows of a pattern and the work vectors of their pass.
pub(super) struct Border {
    /// The first long row: the rows before it are factorised before the pass.
    pub first_row: usize,
    /// Columns below this hold no entry of a row from `first_row` on except
    /// the long rows' (and no 2x2 pivot straddles it).
    cut: usize,
    /// The long rows, ascending.
    rows: Vec<u32>,
    /// For each row from `first_row` on, its index among the long rows
    /// (`u8::MAX`: not long).
    index: Vec<u8>,
    /// The columns below `cut` of every long row's structure, ascending.
    cols: Vec<u32>,
    /// For each long row, where its entries at columns from `cut` on start
    /// (an index into the rows' structure, `r_col`).
    resume: Vec<u32>,
    /// Values a row of the matrix in `y`: 4, 8, 12 or 16, at least the number of long rows.
    width: usize,
    /// The long rows' work vectors: entry `i` of row `b`'s at `y[i * width + b]`.
    y: Vec<f64>,
    /// Each long row's pivot before its entries from `cut` on.
    d: Vec<f64>,
    /// A pass began and its rows did not all finish (a failed
    /// factorisation): `y` must be cleared before the next.
    dirty: bool,
    /// The cuts of a split factor (`ldlt.rs`): the pass over the columns of
    /// each half runs on its own thread, the second half's updates of the
    /// rows after both halves summed apart in `y_split` and added after.
    split: Option<(usize, usize)>,
    /// The second half's work vectors of the rows from the separator on.
    y_split: Vec<f64>,
}

/// The work vectors that one sweep over columns updates: rows below
/// `hi_base` in `lo` (from row `lo_base`), the others in `hi`; L's values
/// from slot `lbase` in `l_val`.
struct Target<'a> {
    lo: &'a mut [f64],
    lo_base: usize,
    hi: &'a mut [f64],
    hi_base: usize,
    l_val: &'a mut [f64],
    lbase: usize,
}

impl<'a> Target<'a> {
    /// Every row's work vector (`y`, `n` rows) and all of L's values.
    fn whole(y: &'a mut [f64], l_val: &'a mut [f64], n: usize) -> Self {
        Target {
            lo: y,
            lo_base: 0,
            hi: &mut [],
            hi_base: n,
            l_val,
            lbase: 0,
        }
    }
}

impl Border {
    /// The long rows of the factor whose rows' structures are `r_col`
    /// (columns ascending, `r_ptr` the rows' starts) and whose pivots are
    /// `kind`; `None` when fewer than two rows are long, more than
    /// [`MAX_ROWS`], or the rows after them leave no columns to share.
    pub fn find(n: usize, r_ptr: &[u32], r_col: &[u32], kind: &[u8]) -> Option<Border> {
        let len = |k: usize| (r_ptr[k + 1] - r_ptr[k]) as usize;
        let average = r_col.len() / n.max(1);
        let threshold = LONG_ROW_MIN.max(LONG_ROW_FACTOR * average);
        let rows: Vec<u32> = (0..n)
            .filter(|&k| len(k) >= threshold)
            .map(|k| k as u32)
            .collect();
        if rows.len() < 2 || rows.len() > MAX_ROWS {
            return None;
        }
        let first_row = rows[0] as usize;
        // A long row is a 1x1 pivot (no pair's second position).
        if rows.iter().any(|&k| kind[k as usize] != SINGLE) {
            return None;
        }
        let mut index = vec![u8::MAX; n - first_row];
        for (b, &k) in rows.iter().enumerate() {
            index[k as usize - first_row] = b as u8;
        }
        let mut cut = first_row;
        for k in first_row..n {
            if index[k - first_row] == u8::MAX && len(k) > 0 {
                cut = cut.min(r_col[r_ptr[k] as usize] as usize);
            }
        }
        if cut > 0 && kind[cut - 1] == PAIR_FIRST {
            cut -= 1;
        }
        if cut == 0 {
            return None;
        }
        let mut cols: Vec<u32> = Vec::new();
        let mut resume = Vec::with_capacity(rows.len());
        for &k in &rows {
            let (r0, r1) = (r_ptr[k as usize] as usize, r_ptr[k as usize + 1] as usize);
            let below = r_col[r0..r1].partition_point(|&j| (j as usize) < cut);
            cols.extend_from_slice(&r_col[r0..r0 + below]);
            resume.push((r0 + below) as u32);
        }
        cols.sort_unstable();
        cols.dedup();
        let width = [4, 8, 12, 16].into_iter().find(|&w| w >= rows.len())?;
        Some(Border {
            first_row,
            cut,
            rows,
            index,
            cols,
            resume,
            width,
            y: vec![0.0; n * width],
            d: vec![0.0; width],
            dirty: false,
            split: None,
            y_split: Vec::new(),
        })
    }

    /// Runs the pass over each half of a split factor on its own thread
    /// (`first`, `separator`: the cuts, both at or before `first_row`).
    pub fn set_split(&mut self, first: usize, separator: usize) {
        let n = self.y.len() / self.width;
        if 0 < first && first < separator && separator <= self.first_row {
            self.split = Some((first, separator));
            self.y_split = vec![0.0; (n - separator) * self.width];
        }
    }

    /// The index of `k` among the long rows, if it is one.
    pub fn long_index(&self, k: usize) -> Option<usize> {
        let i = *self.index.get(k.checked_sub(self.first_row)?)?;
        (i != u8::MAX).then_some(i as usize)
    }

    /// The pass: every long row's entries of L at columns below `cut` and
    /// its work vector and pivot as they stand there. The rows before
    /// `first_row` must be factorised.
    pub fn pass(&mut self, f: Columns<'_>) {
        match self.width {
            4 => self.pass_fixed::<4>(f),
            8 => self.pass_fixed::<8>(f),
            12 => self.pass_fixed::<12>(f),
            _ => self.pass_fixed::<16>(f),
        }
    }

    fn pass_fixed<const W: usize>(&mut self, f: Columns<'_>) {
        if self.dirty {
            self.y.iter_mut().for_each(|v| *v = 0.0);
        }
        self.dirty = true;
        let n = self.y.len() / W;
        let y = &mut self.y;
        let mut d = [0.0f64; W];
        // Each long row's column of the matrix (its upper triangle), its
        // diagonal plus the shift as the pivot to reduce.
        for (b, &k) in self.rows.iter().enumerate() {
            let k = k as usize;
            let (a0, a1) = (f.a_ptr[k] as usize, f.a_ptr[k + 1] as usize);
            for (&i, &v) in f.a_row[a0..a1].iter().zip(&f.a_val[a0..a1]) {
                y[i as usize * W + b] += v;
            }
            d[b] = y[k * W + b] + f.shift[k];
            y[k * W + b] = 0.0;
        }
        let read = Read {
            l_ptr: f.l_ptr,
            l_row: f.l_row,
            kind: f.kind,
            d_inv: f.d_inv,
            d_inv_off: f.d_inv_off,
            index: &self.index,
            first_row: self.first_row,
        };
        let Some((first, separator)) = self.split else {
            sweep::<W>(&read, &self.cols, Target::whole(y, f.l_val, n), &mut d);
            self.d[..W].copy_from_slice(&d);
            return;
        };
        let cols = &self.cols;
        let ca = cols.partition_point(|&j| (j as usize) < first);
        let cb = cols.partition_point(|&j| (j as usize) < separator);
        let (lf, ls) = (f.l_ptr[first] as usize, f.l_ptr[separator] as usize);
        {
            let (ya, rest) = y.split_at_mut(first * W);
            let (yb, yt) = rest.split_at_mut((separator - first) * W);
            let (la, rest) = f.l_val.split_at_mut(lf);
            let lb = &mut rest[..ls - lf];
            let ys = &mut self.y_split[..];
            let mut ds = [0.0f64; W];
            let (read, d, ds_ref) = (&read, &mut d, &mut ds);
            both(
                || {
                    let t = Target {
                        lo: ya,
                        lo_base: 0,
                        hi: &mut *yt,
                        hi_base: separator,
                        l_val: la,
                        lbase: 0,
                    };
                    sweep::<W>(read, &cols[..ca], t, d)
                },
                || {
                    let t = Target {
                        lo: yb,
                        lo_base: first,
                        hi: &mut *ys,
                        hi_base: separator,
                        l_val: lb,
                        lbase: lf,
                    };
                    sweep::<W>(read, &cols[ca..cb], t, ds_ref)
                },
            );
            for (a, b) in yt.iter_mut().zip(self.y_split.iter_mut()) {
                *a += *b;
                *b = 0.0;
            }
            for b in 0..W {
                d[b] += ds[b];
            }
        }
        sweep::<W>(&read, &cols[cb..], Target::whole(y, f.l_val, n), &mut d);
        self.d[..W].copy_from_slice(&d);
    }

    /// Loads long row `b` (row `k`) into the factorisation's work vector
    /// `x` as the pass left it (its entries from `cut` to `k`, the rest of
    /// its vector cleared), and returns its pivot so far and where its
    /// entries from `cut` on start.
    pub fn load(&mut self, b: usize, k: usize, x: &mut [f64]) -> (f64, usize) {
        let w = self.width;
        for i in self.cut..self.y.len() / w {
            let v = &mut self.y[i * w + b];
            if i < k {
                x[i] = *v;
            }
            *v = 0.0;
        }
        if b + 1 == self.rows.len() {
            self.dirty = false;
        }
        (self.d[b], self.resume[b] as usize)
    }
}

/// What a sweep over columns reads of the factor.
struct Read<'a> {
    l_ptr: &'a [u32],
    l_row: &'a [u32],
    kind: &'a [u8],
    d_inv: &'a [f64],
    d_inv_off: &'a [f64],
    index: &'a [u8],
    first_row: usize,
}

/// Row `i`'s work vectors minus `lij` times `yj`: in `lo` (from its row
/// `lo.1`) below row `hi.1`, in `hi` from there.
fn update<const W: usize>(
    lo: (&mut [f64], usize),
    hi: (&mut [f64], usize),
    i: usize,
    lij: f64,
    yj: &[f64; W],
) {
    let (v, at) = if i < hi.1 {
        (lo.0, i - lo.1)
    } else {
        (hi.0, i - hi.1)
    };
    let yi: &mut [f64; W] = (&mut v[at * W..(at + 1) * W]).try_into().expect("W values");
    for b in 0..W {
        yi[b] -= lij * yj[b];
    }
}

/// The pass over `cols` (ascending): each column's entries of the long
/// rows from their work vectors, then its updates of the later rows' work
/// vectors and of the pivots `d`.
fn sweep<const W: usize>(f: &Read<'_>, cols: &[u32], t: Target<'_>, d: &mut [f64; W]) {
    let Target {
        lo,
        lo_base,
        hi,
        hi_base,
        l_val,
        lbase,
    } = t;
    fn at<const W: usize>(v: &mut [f64], i: usize) -> &mut [f64; W] {
        (&mut v[i * W..(i + 1) * W]).try_into().expect("W values")
    }
    let first_row = f.first_row as u32;
    let mut pending = [0.0f64; W];
    for &j in cols {
        let j = j as usize;
        let yj = *at::<W>(lo, j - lo_base);
        *at::<W>(lo, j - lo_base) = [0.0; W];
        let mut l = [0.0f64; W];
        match f.kind[j] {
            SINGLE => {
                for b in 0..W {
                    l[b] = yj[b] * f.d_inv[j];
                }
            }
            PAIR_FIRST => {
                let yn = *at::<W>(lo, j + 1 - lo_base);
                for b in 0..W {
                    pending[b] = f.d_inv_off[j] * yj[b] + f.d_inv[j + 1] * yn[b];
                    l[b] = f.d_inv[j] * yj[b] + f.d_inv_off[j] * yn[b];
                }
            }
            _ => l = pending,
        }
        let (p0, p1) = (f.l_ptr[j] as usize, f.l_ptr[j + 1] as usize);
        let tail = f.l_row[p0..p1].partition_point(|&i| i < first_row);
        for (&i, &lij) in f.l_row[p0..p0 + tail]
            .iter()
            .zip(&l_val[p0 - lbase..p0 + tail - lbase])
        {
            update::<W>((lo, lo_base), (hi, hi_base), i as usize, lij, &yj);
        }
        // The long rows of this column: their entries are this column's
        // l, and each updates the later long rows' work vectors (its
        // own and the earlier rows' positions are never read).
        for s in p0 + tail..p1 {
            let i = f.l_row[s] as usize;
            let bi = f.index[i - f.first_row] as usize;
            let lij = l[bi];
            l_val[s - lbase] = lij;
            update::<W>((lo, lo_base), (hi, hi_base), i, lij, &yj);
        }
        for b in 0..W {
            d[b] -= l[b] * yj[b];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::setup_pairs;

    /// A block-tridiagonal matrix of `blocks` dense blocks of 3 (each block's
    /// first two unknowns a 2x2 pivot every fourth block), 5 rows coupled to
    /// the first and the last block (they fill across the whole band), and
    /// 20 short rows coupled to the last two blocks and to the long rows;
    /// diagonally dominant. The pivot pairs' first positions with it.
    fn periodic_like(blocks: usize) -> (Vec<Vec<f64>>, Vec<usize>) {
        let nb = 3 * blocks;
        let n = nb + 25;
        let mut a = vec![vec![0.0; n]; n];
        let mut state = 7u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let couple = |a: &mut [Vec<f64>], i: usize, j: usize, v: f64| {
            if i != j {
                a[i][j] = v;
                a[j][i] = v;
            }
        };
        for b in 0..blocks {
            for i in 3 * b..3 * b + 3 {
                for j in 3 * b..(3 * b + 6).min(nb) {
                    couple(&mut a, i, j, rnd());
                }
            }
        }
        for r in nb..nb + 5 {
            for j in (0..3).chain(nb - 3..nb).chain(nb..nb + 5) {
                couple(&mut a, r, j, rnd());
            }
        }
        for r in nb + 5..n {
            for j in (nb - 6..nb).chain([nb + (r % 5)]).chain(nb + 5..n) {
                if rnd() > 0.3 {
                    couple(&mut a, r, j, rnd());
                }
            }
        }
        for i in 0..n {
            a[i][i] = 1.0 + a[i].iter().map(|v| v.abs()).sum::<f64>();
        }
        let pairs = (0..blocks).step_by(4).map(|b| 3 * b).collect();
        (a, pairs)
    }

    #[test]
    fn long_rows_computed_together_give_the_same_factor_to_the_bit() {
        let (a, pairs) = periodic_like(120);
        let n = a.len();
        let (mut together, vals) = setup_pairs(&a, &pairs);
        let border = together
            .border
            .as_ref()
            .expect("the 5 coupled rows are long");
        assert_eq!((border.rows.len(), border.width), (5, 8));
        assert!(border.cut < border.first_row && border.cols.len() > 300);
        let mut alone = setup_pairs(&a, &pairs).0.without_border();
        let shift: Vec<f64> = (0..n).map(|i| 0.01 * (i % 7) as f64).collect();
        let same = |x: &super::super::Ldlt, y: &super::super::Ldlt| {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            bits(&x.l_val) == bits(&y.l_val)
                && bits(&x.d) == bits(&y.d)
                && bits(&x.d_inv_off) == bits(&y.d_inv_off)
        };
        alone.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        together.factorize(&vals, &shift, 0.0, 0.0).unwrap();
        assert!(same(&together, &alone));
        // A factorisation that fails after the pass (a NaN on a short row's
        // diagonal) leaves the work vectors as they were; the next one is
        // still the same.
        let mut bad = vals.clone();
        let last = bad.len() - 1;
        bad[last] = f64::NAN;
        assert!(together.factorize(&bad, &shift, 0.0, 0.0).is_err());
        let shift2: Vec<f64> = shift.iter().map(|s| 2.0 * s + 0.5).collect();
        alone.factorize(&vals, &shift2, 0.0, 0.0).unwrap();
        together.factorize(&vals, &shift2, 0.0, 0.0).unwrap();
        assert!(same(&together, &alone));
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let (mut x, mut y) = (b.clone(), b);
        together.solve_in_place(&mut x);
        alone.solve_in_place(&mut y);
        assert_eq!(x, y);
    }

    #[test]
    fn a_pattern_without_long_rows_has_no_border() {
        let (mut a, _) = periodic_like(10);
        let n = a.len();
        a.truncate(n - 25);
        a.iter_mut().for_each(|r| r.truncate(n - 25));
        assert!(setup_pairs(&a, &[]).0.border.is_none());
        let (a, _) = periodic_like(10);
        // 5 rows of about 40 entries: below the length of a long row.
        assert!(setup_pairs(&a, &[]).0.border.is_none());
    }
}
