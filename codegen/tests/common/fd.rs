//! Central finite-difference checks of a `Model`'s Jacobian and Hessian, with
//! respect to the variables and to the parameters.

use vdm_model::Model;

/// Step for `x`: scaled to the variable.
fn step(x: f64) -> f64 {
    1e-6 * x.abs().max(1.0)
}

/// Whether a difference `approx` matches `exact`, allowing truncation error and
/// the rounding noise `noise` of the differenced values.
fn close(exact: f64, approx: f64, noise: f64) -> bool {
    (exact - approx).abs() <= 1e-6 * (1.0 + exact.abs()) + noise
}

/// The dense matrix `m[row][col]` of a sparse pattern's values.
fn dense(pattern: &[(u32, u32)], values: &[f64], rows: usize, cols: usize) -> Vec<Vec<f64>> {
    let mut m = vec![vec![0.0; cols]; rows];
    for (&(r, c), &x) in pattern.iter().zip(values) {
        m[r as usize][c as usize] += x;
    }
    m
}

/// Checks every Jacobian entry against central differences of the residual, and
/// that every difference outside the pattern is zero. Returns the number of entries checked.
pub fn check_jacobian(m: &dyn Model, v: &[f64], p: &[f64]) -> Result<usize, String> {
    let info = m.info();
    let (n_v, n_rows) = (info.n_v(), info.n_rows());
    let pattern = m.jacobian_pattern();
    let mut values = vec![0.0; pattern.len()];
    m.jacobian(v, p, &mut values).map_err(|e| e.to_string())?;
    let jac = dense(pattern, &values, n_rows, n_v);
    let mut r0 = vec![0.0; n_rows];
    m.residual(v, p, &mut r0).map_err(|e| e.to_string())?;
    let scale = r0.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    let (mut plus, mut minus) = (vec![0.0; n_rows], vec![0.0; n_rows]);
    for j in 0..n_v {
        let h = step(v[j]);
        let mut w = v.to_vec();
        w[j] = v[j] + h;
        m.residual(&w, p, &mut plus).map_err(|e| e.to_string())?;
        w[j] = v[j] - h;
        m.residual(&w, p, &mut minus).map_err(|e| e.to_string())?;
        for i in 0..n_rows {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            let present = pattern.contains(&(i as u32, j as u32));
            if !present && !close(0.0, fd, 1e-12 * scale / h) {
                return Err(format!("d row {i} / d v{j}: FD {fd} outside the pattern"));
            }
            if !close(jac[i][j], fd, 1e-12 * scale / h) {
                return Err(format!(
                    "d row {i} / d v{j}: exact {} vs FD {fd}",
                    jac[i][j]
                ));
            }
        }
    }
    Ok(values.len())
}

/// Checks every lower-triangle Hessian entry of `sum lambda_i row_i` against central
/// differences of the exact Lagrangian gradient `J^T lambda` (and absent entries
/// against zero). Returns the number of entries checked.
pub fn check_hessian(m: &dyn Model, v: &[f64], p: &[f64], lambda: &[f64]) -> Result<usize, String> {
    let n_v = m.info().n_v();
    let jp = m.jacobian_pattern();
    let hp = m.hessian_pattern();
    if hp.iter().any(|&(r, c)| r < c) {
        return Err("Hessian pattern is not lower-triangular".into());
    }
    let mut hv = vec![0.0; hp.len()];
    m.hessian(v, p, lambda, &mut hv)
        .map_err(|e| e.to_string())?;
    let hess = dense(hp, &hv, n_v, n_v);
    let grad = |w: &[f64]| -> Result<Vec<f64>, String> {
        let mut jv = vec![0.0; jp.len()];
        m.jacobian(w, p, &mut jv).map_err(|e| e.to_string())?;
        let mut g = vec![0.0; n_v];
        for (&(r, c), &x) in jp.iter().zip(&jv) {
            g[c as usize] += lambda[r as usize] * x;
        }
        Ok(g)
    };
    let g0 = grad(v)?;
    let scale = g0.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    for k in 0..n_v {
        let h = step(v[k]);
        let mut w = v.to_vec();
        w[k] = v[k] + h;
        let gp = grad(&w)?;
        w[k] = v[k] - h;
        let gm = grad(&w)?;
        for j in k..n_v {
            let fd = (gp[j] - gm[j]) / (2.0 * h);
            if !close(hess[j][k], fd, 1e-12 * scale / h) {
                return Err(format!("H[{j}][{k}]: exact {} vs FD {fd}", hess[j][k]));
            }
        }
    }
    Ok(hv.len())
}

/// Checks that `evaluate` gives exactly the results of the separate calls.
pub fn check_evaluate(m: &dyn Model, v: &[f64], p: &[f64], lambda: &[f64]) -> Result<(), String> {
    let info = m.info();
    let (nr, nj, nh) = (
        info.n_rows(),
        m.jacobian_pattern().len(),
        m.hessian_pattern().len(),
    );
    let (mut r, mut j, mut h) = (vec![0.0; nr], vec![0.0; nj], vec![0.0; nh]);
    m.residual(v, p, &mut r).map_err(|e| e.to_string())?;
    m.jacobian(v, p, &mut j).map_err(|e| e.to_string())?;
    m.hessian(v, p, lambda, &mut h).map_err(|e| e.to_string())?;
    let (mut r2, mut j2, mut h2) = (vec![f64::NAN; nr], vec![f64::NAN; nj], vec![f64::NAN; nh]);
    m.evaluate(v, p, &mut r2, &mut j2, Some((lambda, &mut h2)))
        .map_err(|e| e.to_string())?;
    if r != r2 || j != j2 || h != h2 {
        return Err("evaluate with Hessian differs from the separate calls".into());
    }
    let (mut r3, mut j3) = (vec![f64::NAN; nr], vec![f64::NAN; nj]);
    m.evaluate(v, p, &mut r3, &mut j3, None)
        .map_err(|e| e.to_string())?;
    if r != r3 || j != j3 {
        return Err("evaluate without Hessian differs from the separate calls".into());
    }
    Ok(())
}

/// Whether a pattern is sorted by its first index, then its second, without duplicates.
fn sorted(pattern: &[(u32, u32)]) -> bool {
    pattern.windows(2).all(|w| w[0] < w[1])
}

/// Checks every parameter Jacobian entry against central differences of the
/// residual in `p`, and that every difference outside the pattern is zero.
/// Returns the number of entries checked.
pub fn check_param_jacobian(m: &dyn Model, v: &[f64], p: &[f64]) -> Result<usize, String> {
    let info = m.info();
    let (n_p, n_rows) = (info.n_p(), info.n_rows());
    let pattern = m.param_jacobian_pattern();
    if !sorted(pattern)
        || pattern
            .iter()
            .any(|&(r, c)| r as usize >= n_rows || c as usize >= n_p)
    {
        return Err("parameter Jacobian pattern is not sorted, unique and in range".into());
    }
    let mut values = vec![0.0; pattern.len()];
    m.param_jacobian(v, p, &mut values)
        .map_err(|e| e.to_string())?;
    let jac = dense(pattern, &values, n_rows, n_p);
    let mut r0 = vec![0.0; n_rows];
    m.residual(v, p, &mut r0).map_err(|e| e.to_string())?;
    let scale = r0.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    let (mut plus, mut minus) = (vec![0.0; n_rows], vec![0.0; n_rows]);
    for j in 0..n_p {
        let h = step(p[j]);
        let mut q = p.to_vec();
        q[j] = p[j] + h;
        m.residual(v, &q, &mut plus).map_err(|e| e.to_string())?;
        q[j] = p[j] - h;
        m.residual(v, &q, &mut minus).map_err(|e| e.to_string())?;
        for i in 0..n_rows {
            let fd = (plus[i] - minus[i]) / (2.0 * h);
            let present = pattern.contains(&(i as u32, j as u32));
            if !present && !close(0.0, fd, 1e-12 * scale / h) {
                return Err(format!("d row {i} / d p{j}: FD {fd} outside the pattern"));
            }
            if !close(jac[i][j], fd, 1e-12 * scale / h) {
                return Err(format!(
                    "d row {i} / d p{j}: exact {} vs FD {fd}",
                    jac[i][j]
                ));
            }
        }
    }
    Ok(values.len())
}

/// Checks every mixed Hessian entry `d^2 (sum lambda_i row_i) / (d v_k d p_j)`
/// against central differences in `p` of the exact Lagrangian gradient
/// `J^T lambda` (and absent entries against zero). Returns the number of entries
/// checked.
pub fn check_mixed_hessian(
    m: &dyn Model,
    v: &[f64],
    p: &[f64],
    lambda: &[f64],
) -> Result<usize, String> {
    let info = m.info();
    let (n_v, n_p) = (info.n_v(), info.n_p());
    let jp = m.jacobian_pattern();
    let mp = m.mixed_hessian_pattern();
    if !sorted(mp)
        || mp
            .iter()
            .any(|&(k, j)| k as usize >= n_v || j as usize >= n_p)
    {
        return Err("mixed Hessian pattern is not sorted, unique and in range".into());
    }
    let mut mv = vec![0.0; mp.len()];
    m.mixed_hessian(v, p, lambda, &mut mv)
        .map_err(|e| e.to_string())?;
    let mixed = dense(mp, &mv, n_v, n_p);
    let grad = |q: &[f64]| -> Result<Vec<f64>, String> {
        let mut jv = vec![0.0; jp.len()];
        m.jacobian(v, q, &mut jv).map_err(|e| e.to_string())?;
        let mut g = vec![0.0; n_v];
        for (&(r, c), &x) in jp.iter().zip(&jv) {
            g[c as usize] += lambda[r as usize] * x;
        }
        Ok(g)
    };
    let g0 = grad(p)?;
    let scale = g0.iter().fold(1.0f64, |a, x| a.max(x.abs()));
    for j in 0..n_p {
        let h = step(p[j]);
        let mut q = p.to_vec();
        q[j] = p[j] + h;
        let gp = grad(&q)?;
        q[j] = p[j] - h;
        let gm = grad(&q)?;
        for k in 0..n_v {
            let fd = (gp[k] - gm[k]) / (2.0 * h);
            if !close(mixed[k][j], fd, 1e-12 * scale / h) {
                return Err(format!("Hvp[{k}][{j}]: exact {} vs FD {fd}", mixed[k][j]));
            }
        }
    }
    Ok(mv.len())
}
