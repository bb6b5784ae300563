//! Consistent algebraic unknowns and controls for the spatial formulation's
//! default guess.
//!
//! The centre-line guess fixes the states and their derivatives along the
//! track (the speed profile, `w = 0`, `xi = 0`, the time it takes) and the
//! pose's algebraic unknowns (`Xdot`, `Ydot`, `psidot`, `sdot`), but the
//! model's own algebraic unknowns and controls keep their start values: a
//! point mass told to follow a bend with its curvature control at 0, a car
//! accelerating with no longitudinal force. From such a start the first
//! iterations reduce the violation the cheap way, by slowing the car down
//! everywhere, and the steps back up to speed leave the linearisation's
//! range. Here each point's algebraic unknowns and the controls it alone
//! owns move, by damped Gauss-Newton steps of least scaled change, until
//! the model's equations at the point hold: the states and derivatives, and
//! so the guessed lap, stay as they are. A control that several points
//! share (several collocation points in an interval, linear interpolation)
//! moves with each of its points in turn. The guess is replaced only if
//! every point's equations then hold: where the model cannot follow the
//! guessed profile (a car asked to brake harder than it can), a guess
//! consistent at some points and not at others started the reference laps
//! and the spatial corner no better, and the corner's first step worse
//! (docs/solver.md, "Cases that do not solve"). This module writes nothing
//! but the guess it is given.

use super::transcribe::Transcription;

/// Gauss-Newton steps per point.
const MAX_STEPS: usize = 20;
/// The scaled violation of a point's equations below which it stops.
const TOLERANCE: f64 = 1e-10;
/// The scaled violation of a point's equations that counts as consistent.
const CONSISTENT: f64 = 1e-6;

impl Transcription<'_> {
    /// Moves the algebraic unknowns and controls of `x` towards the model's
    /// equations at every point (see the module docs); whether they then
    /// hold at every point (if not, `x` is partly moved and to be dropped).
    pub(crate) fn make_points_consistent(&self, x: &mut [f64]) -> bool {
        let lay = &self.layout;
        let info = self.model.info();
        let (n_x, n_v, n_eq) = (lay.n_x, lay.n_v, info.n_eq());
        if n_eq == 0 {
            return true;
        }
        let pattern = self.model.jacobian_pattern();
        let mut v = vec![0.0; n_v];
        let mut rows = vec![0.0; lay.n_rows];
        let mut jac = vec![0.0; pattern.len()];
        for p in 0..lay.n_pt {
            // The unknowns of the point: v entries that are one free NLP
            // column each (algebraic unknowns, controls of this point).
            let cols: Vec<Option<usize>> = (0..n_v)
                .map(|i| {
                    if i < 2 * n_x {
                        return None;
                    }
                    let k = p * n_v + i;
                    match self.v_columns[self.v_columns_start[k]..self.v_columns_start[k + 1]] {
                        [(g, a)] if a == 1.0 && self.x_lower[g] < self.x_upper[g] => Some(g),
                        _ => None,
                    }
                })
                .collect();
            let unknowns: Vec<(usize, usize)> = cols
                .iter()
                .enumerate()
                .filter_map(|(i, c)| c.map(|g| (i, g)))
                .collect();
            // The unknown each entry of v is, if any.
            let mut slot = vec![None; n_v];
            for (u, &(i, _)) in unknowns.iter().enumerate() {
                slot[i] = Some(u);
            }
            let row_scale: Vec<f64> = (0..n_eq)
                .map(|r| self.g_scale[lay.point_row(p) + r])
                .collect();
            let violation = |x: &[f64], v: &mut [f64], rows: &mut [f64]| -> Option<f64> {
                self.point_v(p, x, v);
                self.model.residual(v, &self.params, rows).ok()?;
                let s = (0..n_eq)
                    .map(|r| (rows[r] * row_scale[r]).powi(2))
                    .sum::<f64>();
                s.is_finite().then_some(s)
            };
            let Some(mut norm) = violation(x, &mut v, &mut rows) else {
                return false;
            };
            if unknowns.is_empty() && norm.sqrt() > CONSISTENT {
                return false;
            }
            for _ in 0..MAX_STEPS {
                if norm.sqrt() < TOLERANCE {
                    break;
                }
                if self.model.jacobian(&v, &self.params, &mut jac).is_err() {
                    break;
                }
                let r: Vec<f64> = (0..n_eq).map(|r| rows[r] * row_scale[r]).collect();
                // J in scaled rows and scaled columns (x_scale = 1/nominal).
                let mut j = vec![0.0; n_eq * unknowns.len()];
                for (&(row, col), &val) in pattern.iter().zip(&jac) {
                    let (row, col) = (row as usize, col as usize);
                    if row >= n_eq {
                        continue;
                    }
                    if let Some(u) = slot[col] {
                        let g = unknowns[u].1;
                        j[row * unknowns.len() + u] = val * row_scale[row] / self.x_scale[g];
                    }
                }
                let Some(step) = least_change_step(&j, &r, n_eq, unknowns.len()) else {
                    break;
                };
                let old: Vec<f64> = unknowns.iter().map(|&(_, g)| x[g]).collect();
                let mut alpha = 1.0;
                let mut improved = false;
                while alpha > 1e-4 {
                    for (u, &(_, g)) in unknowns.iter().enumerate() {
                        let t = old[u] + alpha * step[u] / self.x_scale[g];
                        x[g] = t.clamp(self.x_lower[g], self.x_upper[g]);
                    }
                    match violation(x, &mut v, &mut rows) {
                        Some(n) if n < norm => {
                            norm = n;
                            improved = true;
                            break;
                        }
                        _ => alpha *= 0.5,
                    }
                }
                if !improved {
                    for (u, &(_, g)) in unknowns.iter().enumerate() {
                        x[g] = old[u];
                    }
                    break;
                }
            }
            if norm.sqrt() > CONSISTENT {
                return false;
            }
        }
        true
    }
}

/// The least-norm `d` with `J d = -r` (`J` is `m x n`, row-major), through
/// `(J J^T + eps I) y = r`, `d = -J^T y`; `None` if that system is not
/// positive definite.
fn least_change_step(j: &[f64], r: &[f64], m: usize, n: usize) -> Option<Vec<f64>> {
    let mut a = vec![0.0; m * m];
    let mut trace = 0.0f64;
    for i in 0..m {
        for k in 0..=i {
            let s: f64 = (0..n).map(|c| j[i * n + c] * j[k * n + c]).sum();
            a[i * m + k] = s;
        }
        trace = trace.max(a[i * m + i]);
    }
    // A row the unknowns do not reach has a zero diagonal: damp it, so that
    // the other rows still get their step.
    let eps = 1e-10 * trace.max(1e-300);
    for i in 0..m {
        a[i * m + i] += eps;
    }
    // Cholesky of the lower triangle, in place.
    for i in 0..m {
        for k in 0..=i {
            let mut s = a[i * m + k];
            for c in 0..k {
                s -= a[i * m + c] * a[k * m + c];
            }
            if i == k {
                if s.is_nan() || s <= 0.0 {
                    return None;
                }
                a[i * m + i] = s.sqrt();
            } else {
                a[i * m + k] = s / a[k * m + k];
            }
        }
    }
    let mut y = r.to_vec();
    for i in 0..m {
        for c in 0..i {
            y[i] -= a[i * m + c] * y[c];
        }
        y[i] /= a[i * m + i];
    }
    for i in (0..m).rev() {
        for c in i + 1..m {
            y[i] -= a[c * m + i] * y[c];
        }
        y[i] /= a[i * m + i];
    }
    let d: Vec<f64> = (0..n)
        .map(|c| -(0..m).map(|i| j[i * n + c] * y[i]).sum::<f64>())
        .collect();
    d.iter().all(|v| v.is_finite()).then_some(d)
}

#[cfg(test)]
mod tests {
    use super::least_change_step;

    #[test]
    fn the_step_is_the_least_change_that_zeroes_the_linear_rows() {
        // x1 + x2 = 2 from r = -2 (J d = 2): the least change is (1, 1).
        let d = least_change_step(&[1.0, 1.0], &[-2.0], 1, 2).unwrap();
        assert!(
            (d[0] - 1.0).abs() < 1e-9 && (d[1] - 1.0).abs() < 1e-9,
            "{d:?}"
        );
        // Two rows, three unknowns: J d = -r exactly.
        let j = [1.0, 2.0, 0.0, 0.0, 1.0, 3.0];
        let r = [1.0, -4.0];
        let d = least_change_step(&j, &r, 2, 3).unwrap();
        for i in 0..2 {
            let jd: f64 = (0..3).map(|c| j[i * 3 + c] * d[c]).sum();
            assert!((jd + r[i]).abs() < 1e-9, "row {i}: {jd}");
        }
        // A row that no unknown reaches gets no step, the others theirs.
        let d = least_change_step(&[0.0, 0.0, 1.0, 0.0], &[5.0, -1.0], 2, 2).unwrap();
        assert!((d[0] - 1.0).abs() < 1e-9 && d[1].abs() < 1e-12, "{d:?}");
    }
}
