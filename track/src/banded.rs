//! Symmetric positive definite banded systems, plain or cyclic (entries
//! also in the corners, as periodic splines give), solved in O(n b^2):
//! a band Cholesky factorisation, and for the cyclic case the last `b`
//! unknowns as a border (block elimination, the Sherman-Morrison-Woodbury
//! identity written out): `A x1 + B x2 = f1`, `B^T x1 + C x2 = f2` with `A`
//! banded, solved through `A^{-1}` and the `b x b` Schur complement
//! `C - B^T A^{-1} B`. Cyclic systems too small for a border are factored
//! densely (n < 2b + 2, at most a 5 x 5 matrix).

/// A symmetric matrix with entries within `b` of the diagonal (cyclically
/// when `cyclic`), assembled by [`SymBand::add`].
#[derive(Clone, Debug)]
pub(crate) struct SymBand {
    n: usize,
    b: usize,
    cyclic: bool,
    /// Stored half-bandwidth: `b`, or `n - 1` for a small cyclic matrix stored densely.
    w: usize,
    /// `upper[i * (w + 1) + k]` is the entry `(i, i + k)` (indices mod `n` when cyclic).
    upper: Vec<f64>,
}

/// The factorisation of a [`SymBand`], for solving with several right-hand sides.
#[derive(Clone, Debug)]
pub(crate) struct Factor {
    n: usize,
    /// Band Cholesky factor of the leading block (the whole matrix if not bordered).
    chol: BandCholesky,
    /// The border: `X = A^{-1} B` (m x nb, by column) and the Cholesky factor of the Schur complement.
    border: Option<Border>,
}

#[derive(Clone, Debug)]
struct Border {
    /// `B` by column (each of length m).
    b: Vec<Vec<f64>>,
    /// `A^{-1} B` by column.
    x: Vec<Vec<f64>>,
    /// Cholesky factor of `C - B^T A^{-1} B` (dense, nb x nb).
    schur: BandCholesky,
}

/// A band Cholesky factor `L` (lower, half-bandwidth `w`).
#[derive(Clone, Debug)]
struct BandCholesky {
    m: usize,
    w: usize,
    /// `l[i * (w + 1) + (i - k)]` is `L[i][k]` for `i - w <= k <= i`.
    l: Vec<f64>,
}

impl SymBand {
    /// A zero `n x n` matrix of half-bandwidth `b`.
    pub fn new(n: usize, b: usize, cyclic: bool) -> SymBand {
        let small = cyclic && n < 2 * b + 2;
        let w = if small { n.saturating_sub(1) } else { b };
        SymBand {
            n,
            b,
            cyclic: cyclic && !small,
            w,
            upper: vec![0.0; n * (w + 1)],
        }
    }

    /// Adds `v` to entry `(i, j)`. Callers add both `(i, j)` and `(j, i)`
    /// of an off-diagonal entry; the matrix keeps one of the two.
    pub fn add(&mut self, i: usize, j: usize, v: f64) {
        let n = self.n;
        if i >= n || j >= n {
            return;
        }
        if self.cyclic {
            let k = (j + n - i) % n;
            if k <= self.w {
                self.upper[i * (self.w + 1) + k] += v;
            }
        } else if i <= j && j - i <= self.w {
            self.upper[i * (self.w + 1) + (j - i)] += v;
        }
    }

    /// Entry `(i, j)`.
    fn get(&self, i: usize, j: usize) -> f64 {
        let n = self.n;
        if self.cyclic {
            let k = (j + n - i) % n;
            if k <= self.w {
                return self.upper[i * (self.w + 1) + k];
            }
            let k = (i + n - j) % n;
            if k <= self.w {
                return self.upper[j * (self.w + 1) + k];
            }
            0.0
        } else {
            let (a, c) = if i <= j { (i, j) } else { (j, i) };
            if c - a <= self.w {
                self.upper[a * (self.w + 1) + (c - a)]
            } else {
                0.0
            }
        }
    }

    /// Factors the matrix; an error if it is not (numerically) positive definite.
    pub fn factor(&self) -> Result<Factor, String> {
        let n = self.n;
        if !self.cyclic {
            let chol = BandCholesky::new(n, self.w, |i, j| self.get(i, j))?;
            return Ok(Factor {
                n,
                chol,
                border: None,
            });
        }
        let nb = self.b;
        let m = n - nb;
        let chol = BandCholesky::new(m, self.b, |i, j| {
            // Only the non-wrapping band belongs to the leading block.
            if i.abs_diff(j) <= self.b {
                self.get(i, j)
            } else {
                0.0
            }
        })?;
        let b: Vec<Vec<f64>> = (0..nb)
            .map(|c| (0..m).map(|i| self.get(i, m + c)).collect())
            .collect();
        let x: Vec<Vec<f64>> = b.iter().map(|col| chol.solve(col)).collect();
        let schur = BandCholesky::new(nb, nb.saturating_sub(1), |r, c| {
            let btx: f64 = b[r].iter().zip(&x[c]).map(|(p, q)| p * q).sum();
            self.get(m + r, m + c) - btx
        })?;
        Ok(Factor {
            n,
            chol,
            border: Some(Border { b, x, schur }),
        })
    }
}

impl Factor {
    /// Solves `A x = f`.
    pub fn solve(&self, f: &[f64]) -> Vec<f64> {
        let Some(border) = &self.border else {
            return self.chol.solve(f);
        };
        let m = self.chol.m;
        let nb = self.n - m;
        let z = self.chol.solve(&f[..m]);
        let rhs: Vec<f64> = (0..nb)
            .map(|r| f[m + r] - border.b[r].iter().zip(&z).map(|(p, q)| p * q).sum::<f64>())
            .collect();
        let x2 = border.schur.solve(&rhs);
        let mut x: Vec<f64> = z;
        for (c, xc) in x2.iter().enumerate() {
            for (xi, xci) in x.iter_mut().zip(&border.x[c]) {
                *xi -= xci * xc;
            }
        }
        x.extend_from_slice(&x2);
        x
    }
}

impl BandCholesky {
    /// Factors the `m x m` matrix of entries `a(i, j)` (half-bandwidth `w`).
    fn new(m: usize, w: usize, a: impl Fn(usize, usize) -> f64) -> Result<BandCholesky, String> {
        let mut l = vec![0.0; m * (w + 1)];
        let idx = |i: usize, k: usize| i * (w + 1) + (i - k);
        for i in 0..m {
            for j in i.saturating_sub(w)..=i {
                let mut sum = a(i, j);
                for k in i.saturating_sub(w)..j {
                    sum -= l[idx(i, k)] * l[idx(j, k)];
                }
                if i == j {
                    if !(sum > 0.0 && sum.is_finite()) {
                        return Err(format!(
                            "the spline system is not positive definite at row {i}"
                        ));
                    }
                    l[idx(i, i)] = sum.sqrt();
                } else {
                    l[idx(i, j)] = sum / l[idx(j, j)];
                }
            }
        }
        Ok(BandCholesky { m, w, l })
    }

    /// Solves `L L^T x = f`.
    fn solve(&self, f: &[f64]) -> Vec<f64> {
        let (m, w) = (self.m, self.w);
        let idx = |i: usize, k: usize| i * (w + 1) + (i - k);
        let mut y = vec![0.0; m];
        for i in 0..m {
            let lo = i.saturating_sub(w);
            let s: f64 = (lo..i).map(|k| self.l[idx(i, k)] * y[k]).sum();
            y[i] = (f.get(i).copied().unwrap_or(0.0) - s) / self.l[idx(i, i)];
        }
        for i in (0..m).rev() {
            let hi = (i + w + 1).min(m);
            let s: f64 = (i + 1..hi).map(|k| self.l[idx(k, i)] * y[k]).sum();
            y[i] = (y[i] - s) / self.l[idx(i, i)];
        }
        y
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dense product of the matrix `a(i, j)` with `x`.
    fn mul(n: usize, a: &dyn Fn(usize, usize) -> f64, x: &[f64]) -> Vec<f64> {
        (0..n)
            .map(|i| (0..n).map(|j| a(i, j) * x[j]).sum())
            .collect()
    }

    fn check(n: usize, b: usize, cyclic: bool) {
        // A diagonally dominant symmetric matrix with distinct entries.
        let entry = |i: usize, j: usize| -> f64 {
            let d = if cyclic {
                let k = (j + n - i) % n;
                k.min(n - k)
            } else {
                i.abs_diff(j)
            };
            if d == 0 {
                10.0 + (i % 3) as f64
            } else if d <= b {
                -1.0 / (1.0 + (i + j) as f64 * 0.1) / d as f64
            } else {
                0.0
            }
        };
        let mut m = SymBand::new(n, b, cyclic);
        // Assemble through `add` from the off-diagonal offsets, both orders.
        for i in 0..n {
            for j in 0..n {
                let v = entry(i, j);
                if v != 0.0 {
                    m.add(i, j, v);
                }
            }
        }
        let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 0.3).collect();
        let f = mul(n, &entry, &x);
        let sol = m.factor().unwrap().solve(&f);
        for (a, e) in sol.iter().zip(&x) {
            assert!((a - e).abs() < 1e-12, "n = {n}, b = {b}, cyclic = {cyclic}");
        }
    }

    #[test]
    fn solves_plain_and_cyclic_bands() {
        for n in [1, 2, 3, 4, 5, 6, 7, 12, 50] {
            for b in [1, 2] {
                check(n, b, false);
                if n >= 3 {
                    check(n, b, true);
                }
            }
        }
    }
}
