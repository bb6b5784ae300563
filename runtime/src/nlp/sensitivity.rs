//! The KKT system of the barrier problem at a solution, for the first-order
//! change of that solution with a parameter of the problem (sIPOPT's
//! approach: Pirnay, Lopez-Negrete and Biegler 2012).
//!
//! At a solution of the barrier problem, the KKT conditions `F(u, p) = 0`
//! define `u = (x, s, lambda)` as a function of a parameter `p`; with the
//! bound multipliers eliminated as in every interior-point step,
//! `K du/dp = -r_p`, where `K` is the step's matrix
//!
//! ```text
//! [ W + Sigma_x    0        J^T ]
//! [ 0              Sigma_s  -I  ]
//! [ J              -I       0   ]
//! ```
//!
//! (`W` the Hessian of the Lagrangian, `Sigma` the bound terms, `s` the
//! slacks of the inequality rows) and `r_p` the parameter derivative of the
//! residual (see [`KktAt`]). [`KktAt`] rebuilds that matrix from a
//! [`Solution`] in the solver's internal form (the same scaling rule, slacks,
//! relaxed bounds, pattern, ordering, factorisation, inertia correction and
//! refined solve as the iterations), so that any number of right-hand sides
//! can be solved with one factorisation; vectors go in and out in the
//! problem's units.

use super::formulation::{Formulation, Nlp};
use super::kkt::KktSystem;
use super::problem::Problem;
use super::reuse::{KktKey, KktReuse};
use super::settings::Settings;
use super::status::{NlpError, Solution};

/// A vector of the KKT system in the problem's units: one entry per
/// variable, per row's slack (zero and unused for an equality row) and per
/// row's multiplier.
#[derive(Clone, Debug, PartialEq)]
pub struct KktVector {
    /// The variables' part (length n; a variable fixed by equal bounds is
    /// a constant of the system: ignored in, zero out).
    pub x: Vec<f64>,
    /// The slacks' part (length m; equality rows have no slack).
    pub slack: Vec<f64>,
    /// The rows' part (length m).
    pub lambda: Vec<f64>,
}

impl KktVector {
    /// All zeros for `n` variables and `m` rows.
    pub fn zeros(n: usize, m: usize) -> KktVector {
        KktVector {
            x: vec![0.0; n],
            slack: vec![0.0; m],
            lambda: vec![0.0; m],
        }
    }

    /// The dot product with `o`.
    pub fn dot(&self, o: &KktVector) -> f64 {
        let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        d(&self.x, &o.x) + d(&self.slack, &o.slack) + d(&self.lambda, &o.lambda)
    }
}

/// Why [`KktAt::new`] could not factorise the KKT system at a solution.
#[derive(Clone, Debug, PartialEq)]
pub enum KktAtError {
    /// The problem or the solution is not valid input.
    Input(NlpError),
    /// The problem could not be evaluated at the solution.
    Evaluation,
    /// The pattern could not be analysed, or no inertia correction gave
    /// the inertia of a minimum.
    Factorization,
}

impl std::fmt::Display for KktAtError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KktAtError::Input(e) => write!(f, "{e}"),
            KktAtError::Evaluation => write!(f, "the problem cannot be evaluated at the solution"),
            KktAtError::Factorization => {
                write!(f, "the KKT matrix at the solution cannot be factorised")
            }
        }
    }
}

impl std::error::Error for KktAtError {}

/// The factorised KKT matrix `K` of the barrier problem at a solution (see
/// the module docs), in the problem's units.
///
/// For a parameter `p`, with `r_p` the derivative of the residual
/// `(grad_x L - Sigma_x.L x_L - Sigma_x.U x_U, -Sigma_s.L g_L - Sigma_s.U
/// g_U, c)`, i.e. `d(grad_x L)/dp - Sigma_L dx_L/dp - Sigma_U dx_U/dp` for
/// the variables, `-Sigma_L dg_L/dp - Sigma_U dg_U/dp` for an inequality
/// row's slack and `dg/dp` (minus `dg_L/dp` for an equality row) for the
/// rows, the first-order change of the solution is `du/dp = -K^{-1} r_p`,
/// and that of one linear function `e^T u` is `-w^T r_p` with `K w = e`
/// (one solve for every parameter).
pub struct KktAt {
    kkt: KktSystem,
    key: Option<KktKey>,
    settings: Settings,
    n: usize,
    m: usize,
    /// Internal index of each variable (`None`: fixed, a constant).
    internal: Vec<Option<usize>>,
    /// Internal index of each row's slack (`None`: an equality row).
    slack_of_row: Vec<Option<usize>>,
    dx: Vec<f64>,
    dg: Vec<f64>,
    df: f64,
    /// `Sigma` of the variables' lower and upper bounds (problem units).
    pub sigma_x: (Vec<f64>, Vec<f64>),
    /// `Sigma` of the inequality rows' lower and upper bounds (zero for
    /// equality rows; problem units).
    pub sigma_g: (Vec<f64>, Vec<f64>),
    rhs: Vec<f64>,
    sol: Vec<f64>,
}

/// `Sigma` of one bound: the multiplier over the distance, or (where the
/// point is on or past the relaxed bound in floating point) `z^2 / mu`,
/// the value complementarity gives.
fn bound_sigma(z: f64, distance: f64, mu: f64) -> f64 {
    if !(z > 0.0) {
        0.0
    } else if distance > 0.0 {
        z / distance
    } else {
        z * z / mu.max(1e-300)
    }
}

impl KktAt {
    /// Assembles and factorises `K` for `problem` at `at` (a solution of
    /// it: primal values and multipliers), as the solver with `settings`
    /// would at that point with barrier parameter `at.mu`. The pattern's
    /// symbolic analysis is taken from `reuse` when it holds this
    /// problem's (give it back with [`KktAt::give_back`]).
    pub fn new<P: Problem + ?Sized>(
        problem: &mut P,
        settings: &Settings,
        at: &Solution,
        reuse: Option<&mut KktReuse>,
    ) -> Result<KktAt, KktAtError> {
        let (n, m) = (problem.num_variables(), problem.num_constraints());
        for (what, found, expected) in [
            ("solution x", at.x.len(), n),
            ("solution lambda", at.lambda.len(), m),
            ("solution z_lower", at.z_lower.len(), n),
            ("solution z_upper", at.z_upper.len(), n),
        ] {
            if found != expected {
                return Err(KktAtError::Input(NlpError::DimensionMismatch {
                    what,
                    expected,
                    found,
                }));
            }
        }
        let mut form = Formulation::new(problem, settings, &at.x).map_err(KktAtError::Input)?;
        let y = form.internal_point(&at.x).ok_or(KktAtError::Evaluation)?;
        let s = form.scaling.clone();
        let ny = form.n();
        let mu = at.mu;
        let lam: Vec<f64> = (0..m).map(|i| at.lambda[i] * s.df / s.dg[i]).collect();
        let slack_of_row: Vec<Option<usize>> = (0..m).map(|i| form.slack_index_of_row(i)).collect();
        let internal: Vec<Option<usize>> = (0..n).map(|j| form.internal_of(j)).collect();
        // Internal bound multipliers: the free variables' scaled, the
        // slacks' from their rows' multipliers (lambda = z_U - z_L at a
        // solution). A fixed variable is a constant of the system.
        let (mut zl, mut zu) = (vec![0.0; ny], vec![0.0; ny]);
        for (j, i) in internal.iter().enumerate() {
            if let Some(i) = *i {
                zl[i] = at.z_lower[j] * s.df / s.dx[j];
                zu[i] = at.z_upper[j] * s.df / s.dx[j];
            }
        }
        for (i, k) in slack_of_row.iter().enumerate() {
            if let Some(k) = *k {
                zl[k] = (-lam[i]).max(0.0);
                zu[k] = lam[i].max(0.0);
            }
        }
        let (lo, up) = (form.lower().to_vec(), form.upper().to_vec());
        let mut sigma = vec![0.0; ny];
        let (mut sl, mut su) = (vec![0.0; ny], vec![0.0; ny]);
        for j in 0..ny {
            if lo[j].is_finite() {
                sl[j] = bound_sigma(zl[j], y[j] - lo[j], mu);
            }
            if up[j].is_finite() {
                su[j] = bound_sigma(zu[j], up[j] - y[j], mu);
            }
            sigma[j] = sl[j] + su[j];
        }
        let (hr, hc) = form.hess_pattern();
        let (hr, hc) = (hr.to_vec(), hc.to_vec());
        let (jr, jc) = form.jac_pattern();
        let (jr, jc) = (jr.to_vec(), jc.to_vec());
        let mut hess = vec![0.0; hr.len()];
        let mut jac = vec![0.0; jr.len()];
        if !form.hess(&y, 1.0, &lam, &mut hess) || !form.jac(&y, &mut jac) {
            return Err(KktAtError::Evaluation);
        }
        let key = KktKey::of(&form);
        let kept = match (reuse, &key) {
            (Some(r), Some(k)) => r.lend(k),
            _ => None,
        };
        let mut kkt = match kept {
            Some(k) => k,
            None => {
                let bounded: Vec<bool> = lo
                    .iter()
                    .zip(&up)
                    .map(|(l, u)| l.is_finite() || u.is_finite())
                    .collect();
                KktSystem::new(ny, m, &hr, &hc, &jr, &jc, &bounded, form.stages())
                    .map_err(|_| KktAtError::Factorization)?
            }
        };
        kkt.assemble(&hess, &sigma, &jac);
        kkt.factorize_corrected(settings, mu)
            .map_err(|_| KktAtError::Factorization)?;
        // Sigma in the problem's units: x = y / dx, f = f~ / df.
        let mut sigma_x = (vec![0.0; n], vec![0.0; n]);
        for (j, i) in internal.iter().enumerate() {
            if let Some(i) = *i {
                let c = s.dx[j] * s.dx[j] / s.df;
                sigma_x.0[j] = sl[i] * c;
                sigma_x.1[j] = su[i] * c;
            }
        }
        let mut sigma_g = (vec![0.0; m], vec![0.0; m]);
        for (i, k) in slack_of_row.iter().enumerate() {
            if let Some(k) = *k {
                let c = s.dg[i] * s.dg[i] / s.df;
                sigma_g.0[i] = sl[k] * c;
                sigma_g.1[i] = su[k] * c;
            }
        }
        Ok(KktAt {
            kkt,
            key,
            settings: settings.clone(),
            n,
            m,
            internal,
            slack_of_row,
            dx: s.dx,
            dg: s.dg,
            df: s.df,
            sigma_x,
            sigma_g,
            rhs: vec![0.0; ny + m],
            sol: vec![0.0; ny + m],
        })
    }

    /// The Hessian regularisation `delta_w` the factorisation needed (0:
    /// none; the system is then the barrier problem's own).
    pub fn delta_w(&self) -> f64 {
        self.kkt.delta_w
    }

    /// Solves `K u = rhs` (refined as the solver's steps are); `None` if the
    /// solution is not finite or `rhs` has the wrong lengths.
    pub fn solve(&mut self, rhs: &KktVector) -> Option<KktVector> {
        self.solve_as(rhs, true)
    }

    /// As [`KktAt::solve`] with the factor alone, without the refinement
    /// (about half the time; the factorised matrix, with its `delta_c`):
    /// for tests that need a direction, not digits.
    pub fn solve_unrefined(&mut self, rhs: &KktVector) -> Option<KktVector> {
        self.solve_as(rhs, false)
    }

    /// [`KktAt::solve_unrefined`] for several right-hand sides at once (L
    /// is read once per block of them: cheaper than one by one); `None` as
    /// that.
    pub fn solve_many_unrefined(&mut self, rhs: &[&KktVector]) -> Option<Vec<KktVector>> {
        let (n, m, k) = (self.n, self.m, rhs.len());
        if rhs
            .iter()
            .any(|r| r.x.len() != n || r.slack.len() != m || r.lambda.len() != m)
        {
            return None;
        }
        let ny = self.rhs.len() - m;
        let dim = ny + m;
        let mut b = vec![0.0; dim * k];
        for (c, r) in rhs.iter().enumerate() {
            for j in 0..n {
                if let Some(q) = self.internal[j] {
                    b[q * k + c] = r.x[j] * self.df / self.dx[j];
                }
            }
            for i in 0..m {
                if let Some(q) = self.slack_of_row[i] {
                    b[q * k + c] = r.slack[i] * self.df / self.dg[i];
                }
                b[(ny + i) * k + c] = r.lambda[i] * self.dg[i];
            }
        }
        let mut u = vec![0.0; dim * k];
        if !self.kkt.solve_block_unrefined(&b, &mut u, k) {
            return None;
        }
        Some(
            (0..k)
                .map(|c| {
                    let mut out = KktVector::zeros(n, m);
                    for j in 0..n {
                        if let Some(q) = self.internal[j] {
                            out.x[j] = u[q * k + c] / self.dx[j];
                        }
                    }
                    for i in 0..m {
                        if let Some(q) = self.slack_of_row[i] {
                            out.slack[i] = u[q * k + c] / self.dg[i];
                        }
                        out.lambda[i] = u[(ny + i) * k + c] * self.dg[i] / self.df;
                    }
                    out
                })
                .collect(),
        )
    }

    /// The solve, refined or not.
    fn solve_as(&mut self, rhs: &KktVector, refined: bool) -> Option<KktVector> {
        let (n, m) = (self.n, self.m);
        if rhs.x.len() != n || rhs.slack.len() != m || rhs.lambda.len() != m {
            return None;
        }
        let ny = self.rhs.len() - m;
        // K~ = L K R with L = diag(df / dx, df / dg, dg), u = R u~ with
        // R = diag(1 / dx, 1 / dg, dg / df) (see the module docs).
        self.rhs.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..n {
            if let Some(q) = self.internal[j] {
                self.rhs[q] = rhs.x[j] * self.df / self.dx[j];
            }
        }
        for i in 0..m {
            if let Some(k) = self.slack_of_row[i] {
                self.rhs[k] = rhs.slack[i] * self.df / self.dg[i];
            }
            self.rhs[ny + i] = rhs.lambda[i] * self.dg[i];
        }
        let ok = if refined {
            self.kkt.solve(&self.rhs, &mut self.sol, &self.settings)
        } else {
            self.kkt.solve_unrefined(&self.rhs, &mut self.sol)
        };
        if !ok {
            return None;
        }
        let mut out = KktVector::zeros(n, m);
        for j in 0..n {
            if let Some(q) = self.internal[j] {
                out.x[j] = self.sol[q] / self.dx[j];
            }
        }
        for i in 0..m {
            if let Some(k) = self.slack_of_row[i] {
                out.slack[i] = self.sol[k] / self.dg[i];
            }
            out.lambda[i] = self.sol[ny + i] * self.dg[i] / self.df;
        }
        Some(out)
    }

    /// Hands the system (its symbolic analysis) back to `reuse`, for the
    /// next solve of the same pattern.
    pub fn give_back(self, reuse: &mut KktReuse) {
        if let Some(key) = self.key {
            reuse.keep(key, self.kkt);
        }
    }
}
