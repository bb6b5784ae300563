//! Right-preconditioned restarted GMRES, used to refine KKT solves.
//!
//! The KKT factorisation is done without pivoting on a regularised matrix
//! (delta_c on the constraint block, tiny pivots replaced), so a solve with
//! the factor alone can be inaccurate. Plain iterative refinement diverges
//! when the factor is a poor approximation; GMRES preconditioned by the same
//! factor converges whenever the preconditioned operator is reasonably
//! clustered (Arioli, Duff and Ruiz's FGMRES refinement, as in HSL MA57).
//! The preconditioned vectors are kept (flexible GMRES), so the update is
//! formed from the very products whose residual the iteration tracks.
//! This module knows only vectors: the operator and the preconditioner come
//! from the caller; the workspace is allocated once (the basis vectors on
//! first use, as most solves need only a few) and kept.

/// A linear operator with a preconditioner (an approximate inverse).
pub(crate) trait Preconditioned {
    /// y = A x.
    fn apply(&self, x: &[f64], y: &mut [f64]);
    /// x <- M^{-1} x.
    fn precondition(&mut self, x: &mut [f64]);
}

/// Workspace of GMRES with a fixed restart length (`Default`: empty, for
/// `std::mem::take` while the owner serves as the operator).
#[derive(Default)]
pub(crate) struct Krylov {
    /// Preconditioned operator applications of all solves so far.
    pub products: usize,
    /// Solves that ended above their tolerance.
    pub unconverged: usize,
    restart: usize,
    basis: Vec<Vec<f64>>,
    /// The preconditioned basis vectors M^{-1} v_j (flexible GMRES).
    z: Vec<Vec<f64>>,
    h: Vec<f64>,
    cs: Vec<f64>,
    sn: Vec<f64>,
    g: Vec<f64>,
    y: Vec<f64>,
    w: Vec<f64>,
    r: Vec<f64>,
    prev: Vec<f64>,
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

impl Krylov {
    /// Workspace for vectors of length `dim` and `restart` inner iterations.
    pub fn new(dim: usize, restart: usize) -> Self {
        let k = restart.max(1);
        Self {
            products: 0,
            unconverged: 0,
            restart: k,
            basis: vec![vec![0.0; dim]],
            z: Vec::with_capacity(k),
            h: vec![0.0; (k + 1) * k],
            cs: vec![0.0; k],
            sn: vec![0.0; k],
            g: vec![0.0; k + 1],
            y: vec![0.0; k],
            w: vec![0.0; dim],
            r: vec![0.0; dim],
            prev: vec![0.0; dim],
        }
    }

    fn residual<O: Preconditioned>(&mut self, op: &O, b: &[f64], x: &[f64]) -> f64 {
        op.apply(x, &mut self.r);
        for (r, b) in self.r.iter_mut().zip(b) {
            *r = *b - *r;
        }
        inf_norm(&self.r)
    }

    /// Improves `x` towards A x = b until the infinity norm of the residual is
    /// at most `tol` or `max_iter` operator applications are spent. Keeps the best iterate seen; returns the
    /// infinity norm of the final residual b - A x.
    pub fn solve<O: Preconditioned>(
        &mut self,
        op: &mut O,
        b: &[f64],
        x: &mut [f64],
        tol: f64,
        max_iter: usize,
    ) -> f64 {
        let mut res = self.residual(op, b, x);
        let mut used = 0;
        while used < max_iter && res.is_finite() && res > tol {
            // r is the current residual; start an Arnoldi cycle from it.
            let beta = norm(&self.r);
            if beta == 0.0 || !beta.is_finite() {
                break;
            }
            let k = self.restart;
            self.basis[0]
                .iter_mut()
                .zip(&self.r)
                .for_each(|(v, r)| *v = r / beta);
            self.g.iter_mut().for_each(|g| *g = 0.0);
            self.g[0] = beta;
            let mut j_end = 0;
            for j in 0..k {
                if used >= max_iter {
                    break;
                }
                // z_j = M^{-1} v_j, w = A z_j (the vectors of the basis are
                // allocated when first needed: most solves use a few).
                if self.z.len() == j {
                    self.z.push(vec![0.0; self.w.len()]);
                    self.basis.push(vec![0.0; self.w.len()]);
                }
                self.z[j].copy_from_slice(&self.basis[j]);
                op.precondition(&mut self.z[j]);
                let mut w = std::mem::take(&mut self.r);
                op.apply(&self.z[j], &mut w);
                used += 1;
                for i in 0..=j {
                    let hij = dot(&w, &self.basis[i]);
                    self.h[i * k + j] = hij;
                    w.iter_mut()
                        .zip(&self.basis[i])
                        .for_each(|(a, v)| *a -= hij * v);
                }
                let hn = norm(&w);
                self.h[(j + 1) * k + j] = hn;
                if hn > 0.0 && hn.is_finite() {
                    self.basis[j + 1]
                        .iter_mut()
                        .zip(&w)
                        .for_each(|(v, a)| *v = a / hn);
                }
                self.r = w;
                for i in 0..j {
                    let (a, b) = (self.h[i * k + j], self.h[(i + 1) * k + j]);
                    self.h[i * k + j] = self.cs[i] * a + self.sn[i] * b;
                    self.h[(i + 1) * k + j] = -self.sn[i] * a + self.cs[i] * b;
                }
                let (a, b) = (self.h[j * k + j], self.h[(j + 1) * k + j]);
                let rho = a.hypot(b);
                if rho == 0.0 || !rho.is_finite() {
                    break;
                }
                self.cs[j] = a / rho;
                self.sn[j] = b / rho;
                self.h[j * k + j] = rho;
                self.h[(j + 1) * k + j] = 0.0;
                self.g[j + 1] = -self.sn[j] * self.g[j];
                self.g[j] *= self.cs[j];
                j_end = j + 1;
                if self.g[j + 1].abs() <= 0.1 * tol || hn == 0.0 {
                    break;
                }
            }
            if j_end == 0 {
                break;
            }
            for i in (0..j_end).rev() {
                let mut s = self.g[i];
                for l in i + 1..j_end {
                    s -= self.h[i * k + l] * self.y[l];
                }
                self.y[i] = s / self.h[i * k + i];
            }
            // x_new = x + Z y, with the z_j the products used: the update is
            // the one whose residual the Arnoldi relation A Z = V H
            // predicts. Applying M^{-1} to V y instead (plain right
            // preconditioning) repeats the factor's rounding, which with the
            // growth of a no-pivot factor left explicit residuals 100-1000
            // times the predicted ones at N = 3200.
            self.w.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..j_end {
                let yi = self.y[i];
                self.w
                    .iter_mut()
                    .zip(&self.z[i])
                    .for_each(|(a, v)| *a += yi * v);
            }
            self.prev.copy_from_slice(x);
            x.iter_mut().zip(&self.w).for_each(|(a, d)| *a += d);
            let new_res = self.residual(op, b, x);
            if !(new_res < res) {
                x.copy_from_slice(&self.prev);
                self.residual(op, b, x);
                break;
            }
            res = new_res;
        }
        self.products += used;
        if !(res <= tol) {
            self.unconverged += 1;
        }
        res
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tridiagonal operator with a deliberately poor (diagonal) preconditioner.
    struct Tri {
        n: usize,
    }

    impl Preconditioned for Tri {
        fn apply(&self, x: &[f64], y: &mut [f64]) {
            for i in 0..self.n {
                let mut s = 4.0 * x[i];
                if i > 0 {
                    s -= x[i - 1];
                }
                if i + 1 < self.n {
                    s -= 2.0 * x[i + 1];
                }
                y[i] = s;
            }
        }
        fn precondition(&mut self, x: &mut [f64]) {
            x.iter_mut().for_each(|v| *v /= 4.0);
        }
    }

    /// max_i |(A x - b)_i| of the operator.
    fn max_residual(op: &impl Preconditioned, x: &[f64], b: &[f64]) -> f64 {
        let mut y = vec![0.0; x.len()];
        op.apply(x, &mut y);
        y.iter()
            .zip(b)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()))
    }

    #[test]
    fn gmres_solves_a_nonsymmetric_system_to_tolerance() {
        let n = 50;
        let mut op = Tri { n };
        let b: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut x = vec![0.0; n];
        let mut k = Krylov::new(n, 20);
        let residual = k.solve(&mut op, &b, &mut x, 1e-12, 200);
        assert!(residual <= 1e-12, "{residual:e}");
        let err = max_residual(&op, &x, &b);
        assert!(err <= 1e-12);
    }

    /// The tridiagonal operator with a preconditioner that changes from one
    /// call to the next (as a factor's rounding does, in the limit).
    struct Varying {
        tri: Tri,
        calls: usize,
    }

    impl Preconditioned for Varying {
        fn apply(&self, x: &[f64], y: &mut [f64]) {
            self.tri.apply(x, y);
        }
        fn precondition(&mut self, x: &mut [f64]) {
            self.calls += 1;
            let d = if self.calls % 2 == 0 { 4.0 } else { 3.0 };
            x.iter_mut().for_each(|v| *v /= d);
        }
    }

    #[test]
    fn the_update_uses_the_preconditioned_vectors_of_the_products() {
        // Flexible GMRES: the solution is built from the z_j = M^{-1} v_j the
        // products used, so it converges although M differs between calls;
        // applying M once more to V y would give a different, wrong update.
        let n = 40;
        let mut op = Varying {
            tri: Tri { n },
            calls: 0,
        };
        let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let mut x = vec![0.0; n];
        let mut k = Krylov::new(n, 20);
        let residual = k.solve(&mut op, &b, &mut x, 1e-11, 100);
        assert!(residual <= 1e-11, "{residual:e}");
        let err = max_residual(&op, &x, &b);
        assert!(err <= 1e-11, "{err:e}");
    }

    #[test]
    fn gmres_never_makes_the_residual_worse() {
        let n = 30;
        let mut op = Tri { n };
        let b: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
        let mut x: Vec<f64> = vec![0.3; n];
        let mut k = Krylov::new(n, 5);
        let before = k.residual(&op, &b, &x);
        let residual = k.solve(&mut op, &b, &mut x, 0.0, 3);
        assert!(residual <= before);
    }
}
