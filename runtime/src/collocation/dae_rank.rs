//! Whether a model's DAE determines its derivatives and algebraic unknowns
//! at a point: the Jacobian of its equations with respect to `(der(x), z)`
//! must be nonsingular (index 1). The checker's structural test (a perfect
//! matching of equations and unknowns) passes two equations that are
//! multiples of each other; this numeric test at the model's start values
//! does not. It reads the model and returns a finding; it changes nothing.

use faer::Mat;

use crate::model::Model;

use super::error::OcpError;

/// Singular values below this fraction of the largest (of the scaled
/// block) count as zero.
pub const RANK_TOLERANCE: f64 = 1e-10;

/// The DAE's block for `(der(x), z)` is singular at the start point.
#[derive(Clone, Debug, PartialEq)]
pub struct RankDeficiency {
    /// The number of equations (and of unknowns they determine).
    pub size: usize,
    /// The block's numerical rank.
    pub rank: usize,
    /// The equations that take part in the dependence (the largest entries
    /// of the left singular vectors of the zero singular values).
    pub equations: Vec<String>,
}

impl std::fmt::Display for RankDeficiency {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the DAE's {} equations determine only {} of its derivatives and algebraic unknowns at the start values \
             (their Jacobian with respect to them is singular): equations {} are dependent",
            self.size,
            self.rank,
            self.equations.join(", ")
        )
    }
}

/// The rank of `model`'s DAE block at its start values with parameters `params`.
pub fn dae_rank(model: &dyn Model, params: &[f64]) -> Result<Option<RankDeficiency>, OcpError> {
    let info = model.info();
    let (n_x, n_z) = (info.n_x, info.n_z);
    let n = n_x + n_z;
    if n == 0 {
        return Ok(None);
    }
    let v: Vec<f64> = info.vars.iter().map(|x| x.start).collect();
    let pat = model.jacobian_pattern();
    let mut vals = vec![0.0; pat.len()];
    model
        .jacobian(&v, params, &mut vals)
        .map_err(OcpError::Eval)?;
    if vals.iter().any(|x| !x.is_finite()) {
        // Not a point to judge the rank at; the solve reports the evaluation.
        return Ok(None);
    }
    // Columns of (der(x), z): v's first n_x entries, then its z after x.
    let col = |c: usize| {
        if c < n_x {
            Some(c)
        } else if (2 * n_x..2 * n_x + n_z).contains(&c) {
            Some(c - n_x)
        } else {
            None
        }
    };
    let mut a = Mat::<f64>::zeros(n, n);
    for (&(r, c), &d) in pat.iter().zip(&vals) {
        let (r, c) = (r as usize, c as usize);
        if let (true, Some(j)) = (r < n, col(c)) {
            let row_scale = info.rows[r].nominal.max(f64::MIN_POSITIVE);
            let col_scale = info.vars[c].nominal;
            a[(r, j)] += d * col_scale / row_scale;
        }
    }
    // A block that overflows once scaled (a parameter of 1e300), or whose
    // SVD does not converge, is no point to judge the rank at either: the
    // check only warns, and the solve reports what the values do.
    if (0..n).any(|j| a.col(j).iter().any(|x| !x.is_finite())) {
        return Ok(None);
    }
    let Ok(svd) = a.svd() else {
        return Ok(None);
    };
    let s = svd.S().column_vector();
    let largest = s.iter().copied().fold(0.0, f64::max);
    let rank = s.iter().filter(|&&x| x > RANK_TOLERANCE * largest).count();
    if rank == n {
        return Ok(None);
    }
    let u = svd.U();
    let mut equations = Vec::new();
    for k in rank..n {
        for i in 0..n {
            let name = info.rows[i].name.to_string();
            if u[(i, k)].abs() > 0.1 && !equations.contains(&name) {
                equations.push(name);
            }
        }
    }
    Ok(Some(RankDeficiency {
        size: n,
        rank,
        equations,
    }))
}
