//! Cubic splines on a knot sequence, open (natural: zero second derivative
//! at the two ends) or periodic: interpolating, and smoothing in the sense of
//! Reinsch (1967).
//!
//! The smoothing spline `g` of data `y_i` at knots `t_i` minimises
//! `sum_i (y_i - g(t_i))^2 + alpha * integral g''(t)^2 dt`. With the values
//! `g_i` and second derivatives `gamma_i` at the knots it satisfies
//! `(R + alpha Q^T Q) gamma = Q^T y` and `g = y - alpha Q gamma` (Green and
//! Silverman, *Nonparametric Regression and Generalized Linear Models*,
//! 1994, ch. 2), where `Q` is the tridiagonal second-difference matrix and
//! `R` the tridiagonal matrix of the spline's continuity conditions (both
//! cyclic for a periodic spline). `R + alpha Q^T Q` is symmetric positive
//! definite and pentadiagonal, cyclic for a periodic spline: it is solved in
//! O(n) by [`crate::banded`]. Several data vectors (x and y of a curve) share
//! `alpha`, so the curve is smoothed as a whole. `alpha = 0` interpolates.
//!
//! [`smooth`] chooses `alpha` so that the root-mean-square distance of the
//! smoothed points from the data is a given tolerance (Reinsch's criterion),
//! by a safeguarded secant search (Illinois) on `ln alpha`.

use crate::banded::SymBand;

/// A piecewise cubic: on piece `i`, `f(t) = a + b u + c u^2 + d u^3` with
/// `u = t - knots[i]`.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Cubic {
    /// `[a, b, c, d]` of each piece.
    pub coef: Vec<[f64; 4]>,
}

impl Cubic {
    /// Value and first three derivatives on piece `i` at local `u`.
    pub fn eval(&self, i: usize, u: f64) -> [f64; 4] {
        let [a, b, c, d] = self.coef[i.min(self.coef.len().saturating_sub(1))];
        [
            a + u * (b + u * (c + u * d)),
            b + u * (2.0 * c + u * 3.0 * d),
            2.0 * c + u * 6.0 * d,
            6.0 * d,
        ]
    }
}

/// The knot spacings of a spline and whether it is periodic.
#[derive(Clone, Debug)]
pub(crate) struct Knots {
    /// `h[j] = t[j + 1] - t[j]` for every piece (n pieces if periodic, n - 1 if not).
    pub h: Vec<f64>,
    /// Periodic.
    pub closed: bool,
}

impl Knots {
    /// The spacings of knots `t` (for a periodic spline `t` has one more
    /// entry than there are data: the first knot plus the period).
    pub fn new(t: &[f64], closed: bool) -> Knots {
        Knots {
            h: t.windows(2).map(|w| w[1] - w[0]).collect(),
            closed,
        }
    }

    /// Number of data (nodes).
    fn nodes(&self) -> usize {
        if self.closed {
            self.h.len()
        } else {
            self.h.len() + 1
        }
    }

    /// Spacing before node `j` (`h[j - 1]`, cyclic).
    fn before(&self, j: usize) -> f64 {
        let p = self.h.len();
        self.h[(j + p - 1) % p]
    }

    /// Spacing after node `j` (`h[j]`, cyclic).
    fn after(&self, j: usize) -> f64 {
        self.h[j % self.h.len()]
    }

    /// Nodes whose second derivative is free (all if periodic, the interior otherwise).
    fn unknowns(&self) -> std::ops::Range<usize> {
        let n = self.nodes();
        if self.closed {
            0..n
        } else {
            1..n - 1
        }
    }

    /// The node `c` as an index into the unknowns, if it is one.
    fn unknown(&self, c: isize) -> Option<usize> {
        let n = self.nodes() as isize;
        if self.closed {
            Some(c.rem_euclid(n) as usize)
        } else if c >= 1 && c <= n - 2 {
            Some(c as usize - 1)
        } else {
            None
        }
    }

    /// Row `i` of `Q`: (unknown index, node, value) of its nonzeros.
    fn q_row(&self, i: usize) -> Vec<(usize, usize, f64)> {
        let n = self.nodes();
        let mut out = Vec::with_capacity(3);
        let ii = i as isize;
        for c in [ii - 1, ii, ii + 1] {
            let Some(u) = self.unknown(c) else { continue };
            let node = c.rem_euclid(n as isize) as usize;
            let v = if c == ii {
                -(1.0 / self.before(node) + 1.0 / self.after(node))
            } else if c == ii + 1 {
                1.0 / self.after(i)
            } else {
                1.0 / self.before(i)
            };
            out.push((u, node, v));
        }
        out
    }

    /// `(Q^T y)` over the unknowns.
    fn qt(&self, y: &[f64]) -> Vec<f64> {
        let n = self.nodes();
        self.unknowns()
            .map(|c| {
                let (hb, ha) = (self.before(c), self.after(c));
                y[(c + n - 1) % n] / hb - (1.0 / hb + 1.0 / ha) * y[c] + y[(c + 1) % n] / ha
            })
            .collect()
    }

    /// Second derivatives at every node for `alpha` and each data vector.
    fn gammas(&self, alpha: f64, ys: &[&[f64]]) -> Result<Vec<Vec<f64>>, String> {
        let n = self.nodes();
        let unknowns: Vec<usize> = self.unknowns().collect();
        let m = unknowns.len();
        if m == 0 {
            return Ok(ys.iter().map(|_| vec![0.0; n]).collect());
        }
        let mut a = SymBand::new(m, 2, self.closed);
        for (u, &c) in unknowns.iter().enumerate() {
            a.add(u, u, (self.before(c) + self.after(c)) / 3.0);
            if let Some(v) = self.unknown(c as isize + 1) {
                let r = self.after(c) / 6.0;
                a.add(u, v, r);
                a.add(v, u, r);
            }
        }
        if alpha > 0.0 {
            for i in 0..n {
                let row = self.q_row(i);
                for &(p, _, vp) in &row {
                    for &(q, _, vq) in &row {
                        a.add(p, q, alpha * vp * vq);
                    }
                }
            }
        }
        let f = a.factor()?;
        Ok(ys
            .iter()
            .map(|y| {
                let g = f.solve(&self.qt(y));
                let mut full = vec![0.0; n];
                for (u, &c) in unknowns.iter().enumerate() {
                    full[c] = g[u];
                }
                full
            })
            .collect())
    }

    /// `Q gamma` at every node.
    fn q_times(&self, gamma: &[f64]) -> Vec<f64> {
        (0..self.nodes())
            .map(|i| {
                self.q_row(i)
                    .iter()
                    .map(|&(_, node, v)| v * gamma[node])
                    .sum()
            })
            .collect()
    }

    /// The cubic pieces of the spline with values `g` and second derivatives `gamma`.
    pub fn pieces(&self, g: &[f64], gamma: &[f64]) -> Cubic {
        let n = self.nodes();
        let coef = self
            .h
            .iter()
            .enumerate()
            .map(|(j, &h)| {
                let k = (j + 1) % n;
                [
                    g[j],
                    (g[k] - g[j]) / h - h * (2.0 * gamma[j] + gamma[k]) / 6.0,
                    gamma[j] / 2.0,
                    (gamma[k] - gamma[j]) / (6.0 * h),
                ]
            })
            .collect();
        Cubic { coef }
    }
}

/// The interpolating spline of `y` at knots `t` (natural, or periodic when
/// `closed`; `t` has one more entry than `y` then).
pub(crate) fn interpolate(t: &[f64], y: &[f64], closed: bool) -> Result<Cubic, String> {
    let k = Knots::new(t, closed);
    let gamma = k.gammas(0.0, &[y])?;
    Ok(k.pieces(y, &gamma[0]))
}

/// A smoothing spline of several data vectors sharing `alpha`.
pub(crate) struct Smoothed {
    /// One spline per data vector.
    pub splines: Vec<Cubic>,
    /// The root-mean-square distance of the smoothed points from the data.
    pub rms: f64,
}

/// Smooths `ys` at knots `t` so that the root-mean-square distance between
/// the data points and the smoothed points (over all vectors together, as
/// points in the plane for x and y) is `tol` (0: interpolation). If even
/// the smoothest spline (a straight line for an open spline) is closer than
/// `tol`, the smoothest one within `alpha <= 1e15 h^3` is returned.
pub(crate) fn smooth(t: &[f64], ys: &[&[f64]], closed: bool, tol: f64) -> Result<Smoothed, String> {
    let k = Knots::new(t, closed);
    let n = k.nodes();
    let fit = |alpha: f64| -> Result<(Vec<Cubic>, f64), String> {
        let gammas = k.gammas(alpha, ys)?;
        let mut sum = 0.0;
        let mut splines = Vec::with_capacity(ys.len());
        for (y, gamma) in ys.iter().zip(&gammas) {
            let r = k.q_times(gamma);
            let g: Vec<f64> = y
                .iter()
                .zip(&r)
                .map(|(yi, ri)| {
                    sum += (alpha * ri) * (alpha * ri);
                    yi - alpha * ri
                })
                .collect();
            splines.push(k.pieces(&g, gamma));
        }
        Ok((splines, (sum / n as f64).sqrt()))
    };
    if tol <= 0.0 {
        let (splines, rms) = fit(0.0)?;
        return Ok(Smoothed { splines, rms });
    }
    let hbar = k.h.iter().sum::<f64>() / k.h.len().max(1) as f64;
    let a0 = hbar.powi(3);
    let phi = |rms: f64| (rms.max(1e-300) / tol).ln();
    // Bracket ln(alpha) between a too-close and a too-far fit.
    let mut t = a0.ln();
    let (first, rms) = fit(a0)?;
    let mut f = phi(rms);
    let mut best = (first, rms, a0);
    let (mut lo, mut hi) = (None, None);
    if f < 0.0 {
        lo = Some((t, f));
    } else {
        hi = Some((t, f));
    }
    let step = 10f64.ln();
    while lo.is_none() || hi.is_none() {
        t += if lo.is_none() { -step } else { step };
        let alpha = t.exp();
        if alpha > a0 * 1e15 || alpha < a0 * 1e-20 {
            break;
        }
        let (s, rms) = fit(alpha)?;
        f = phi(rms);
        best = (s, rms, alpha);
        if f < 0.0 {
            lo = Some((t, f));
        } else {
            hi = Some((t, f));
        }
    }
    let (Some(mut lo), Some(mut hi)) = (lo, hi) else {
        return Ok(Smoothed {
            splines: best.0,
            rms: best.1,
        });
    };
    // Illinois: regula falsi that halves the weight of a stale end.
    let mut side = 0;
    for _ in 0..100 {
        let tm = if (hi.1 - lo.1).abs() > 1e-300 {
            lo.0 - lo.1 * (hi.0 - lo.0) / (hi.1 - lo.1)
        } else {
            0.5 * (lo.0 + hi.0)
        };
        let alpha = tm.exp();
        let (s, rms) = fit(alpha)?;
        let fm = phi(rms);
        best = (s, rms, alpha);
        if fm.abs() < 1e-6 || (hi.0 - lo.0).abs() < 1e-12 {
            break;
        }
        if fm < 0.0 {
            lo = (tm, fm);
            if side == -1 {
                hi.1 *= 0.5;
            }
            side = -1;
        } else {
            hi = (tm, fm);
            if side == 1 {
                lo.1 *= 0.5;
            }
            side = 1;
        }
    }
    Ok(Smoothed {
        splines: best.0,
        rms: best.1,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_reproduces_a_cubic_inside_and_closes_periodically() {
        // Natural spline through a straight line is the line.
        let t: Vec<f64> = (0..6).map(|i| i as f64 * 1.5 + (i as f64).sqrt()).collect();
        let y: Vec<f64> = t.iter().map(|x| 2.0 * x - 1.0).collect();
        let c = interpolate(&t, &y, false).unwrap();
        for (i, co) in c.coef.iter().enumerate() {
            assert!((co[0] - y[i]).abs() < 1e-12 && (co[1] - 2.0).abs() < 1e-12);
        }
        // Periodic spline of cos on a full period: values and C2 at the seam.
        let n = 24;
        let tp: Vec<f64> = (0..=n)
            .map(|i| i as f64 * std::f64::consts::TAU / n as f64)
            .collect();
        let yp: Vec<f64> = tp[..n].iter().map(|x| x.cos()).collect();
        let c = interpolate(&tp, &yp, true).unwrap();
        let h = tp[1];
        let end = c.eval(n - 1, h);
        let start = c.eval(0, 0.0);
        for d in 0..3 {
            assert!((end[d] - start[d]).abs() < 1e-12, "derivative {d}");
        }
        assert!((c.eval(3, 0.1)[0] - (tp[3] + 0.1).cos()).abs() < 1e-4);
    }

    #[test]
    fn smoothing_meets_the_tolerance() {
        let n = 40;
        let t: Vec<f64> = (0..=n).map(|i| i as f64).collect();
        let y: Vec<f64> = (0..n)
            .map(|i| (i as f64 * 0.3).sin() * 5.0 + if i % 2 == 0 { 0.2 } else { -0.2 })
            .collect();
        let s = smooth(&t, &[&y], true, 0.15).unwrap();
        assert!((s.rms - 0.15).abs() < 1e-5, "{}", s.rms);
        let s = smooth(&t, &[&y], true, 0.0).unwrap();
        assert!(s.rms == 0.0);
    }
}
