//! One row of the numeric factorisation: row k of L and its pivot, from
//! the matrix's column k and the rows before it, into the part of the
//! factor that a range of rows writes ([`Part`]). The whole factor is one
//! part; a split factor's two halves are two, factorised on two threads.
//!
//! This module is the arithmetic alone: which rows run where, the long
//! rows' pass and the pattern live in `ldlt.rs` and `border.rs`.

use super::{invert_block, LdltError, PAIR_FIRST, SINGLE};

/// The pattern's arrays that a range of rows of the factorisation reads.
pub(super) struct Rows<'a> {
    pub a_ptr: &'a [u32],
    pub a_row: &'a [u32],
    pub a_val: &'a [f64],
    pub shift: &'a [f64],
    pub l_ptr: &'a [u32],
    pub l_row: &'a [u32],
    pub r_ptr: &'a [u32],
    pub r_col: &'a [u32],
    pub r_slot: &'a [u32],
    pub kind: &'a [u8],
    pub eps: f64,
    pub delta: f64,
}

/// The part of the factor that a range of rows writes: positions from
/// `base` on (D, D^{-1} and the work vector) and L's values from
/// `l_ptr[base]` on (`lbase`).
pub(super) struct Part<'a> {
    pub base: usize,
    pub lbase: usize,
    pub l_val: &'a mut [f64],
    pub d: &'a mut [f64],
    pub d_inv: &'a mut [f64],
    pub d_inv_off: &'a mut [f64],
    pub x: &'a mut [f64],
}

/// Row `k` of L and its pivot, into `part` (which holds every position
/// the row reads: its columns and their rows above `k`); `started`: the
/// pivot and the first entry still to compute of a long row that the
/// border's pass began (its work vector loaded), else the row starts from
/// the matrix.
pub(super) fn factor_row(
    r: &Rows<'_>,
    p: &mut Part<'_>,
    k: usize,
    started: Option<(f64, usize)>,
) -> Result<(), LdltError> {
    let (b, lb) = (p.base, p.lbase);
    let x = &mut *p.x;
    let (mut d, r0) = match started {
        Some(started) => started,
        None => {
            let (a0, a1) = (r.a_ptr[k] as usize, r.a_ptr[k + 1] as usize);
            for (&i, &v) in r.a_row[a0..a1].iter().zip(&r.a_val[a0..a1]) {
                x[i as usize - b] += v;
            }
            let d = x[k - b] + r.shift[k];
            x[k - b] = 0.0;
            (d, r.r_ptr[k] as usize)
        }
    };
    // Row k of the second position of a pair: its last entry, at the
    // first position, is the block's off-diagonal, not an entry of L.
    let partner = (k > 0 && r.kind[k - 1] == PAIR_FIRST).then(|| k - 1);
    // L[k, j + 1] of a pair starting at j, computed with L[k, j].
    let mut pending = 0.0;
    let mut r1 = r.r_ptr[k + 1] as usize;
    let mut off = 0.0;
    if partner.is_some() {
        r1 -= 1;
        let j = r.r_col[r1] as usize;
        off = x[j - b];
        x[j - b] = 0.0;
        p.l_val[r.r_slot[r1] as usize - lb] = 0.0;
    }
    for (&j, &slot) in r.r_col[r0..r1].iter().zip(&r.r_slot[r0..r1]) {
        let (j, slot) = (j as usize, slot as usize);
        let xj = x[j - b];
        x[j - b] = 0.0;
        let lkj = match r.kind[j] {
            SINGLE => xj * p.d_inv[j - b],
            PAIR_FIRST => {
                let xn = x[j + 1 - b];
                pending = p.d_inv_off[j - b] * xj + p.d_inv[j + 1 - b] * xn;
                p.d_inv[j - b] * xj + p.d_inv_off[j - b] * xn
            }
            _ => pending,
        };
        let p0 = r.l_ptr[j] as usize;
        for (&i, &lij) in r.l_row[p0..slot].iter().zip(&p.l_val[p0 - lb..slot - lb]) {
            x[i as usize - b] -= lij * xj;
        }
        d -= lkj * xj;
        p.l_val[slot - lb] = lkj;
    }
    let (eps, delta) = (r.eps, r.delta);
    if let Some(q) = partner {
        let (inv, lambda) = invert_block(p.d[q - b], off, d, eps, delta).ok_or(LdltError::Pivot)?;
        p.d_inv[q - b] = inv[0];
        p.d_inv[k - b] = inv[1];
        p.d_inv_off[q - b] = inv[2];
        p.d[q - b] = lambda[0];
        p.d[k - b] = lambda[1];
        return Ok(());
    }
    if r.kind[k] == PAIR_FIRST {
        // The block's first diagonal entry; inverted with the next row.
        p.d[k - b] = d;
        return Ok(());
    }
    if delta > 0.0 && d.abs() <= eps {
        d = if d < 0.0 { -delta } else { delta };
    }
    if d == 0.0 || !d.is_finite() {
        return Err(LdltError::Pivot);
    }
    p.d[k - b] = d;
    p.d_inv[k - b] = d.recip();
    p.d_inv_off[k - b] = 0.0;
    Ok(())
}
