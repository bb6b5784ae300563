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

/// A sparse vector of the KKT system, in the problem's units: its nonzero
/// entries as `(index, value)` in each part (an index may repeat: its
/// values add). A parameter's right-hand side touches a few rows at each
/// collocation point, so a study of dozens of parameters keeps these
/// instead of as many dense [`KktVector`]s.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KktEntries {
    /// The variables' entries.
    pub x: Vec<(usize, f64)>,
    /// The slacks' entries.
    pub slack: Vec<(usize, f64)>,
    /// The rows' entries.
    pub lambda: Vec<(usize, f64)>,
}

impl KktEntries {
    /// The nonzero entries of `v`.
    pub fn of_dense(v: &KktVector) -> KktEntries {
        let nz = |a: &[f64]| -> Vec<(usize, f64)> {
            a.iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, &v)| (i, v))
                .collect()
        };
        KktEntries {
            x: nz(&v.x),
            slack: nz(&v.slack),
            lambda: nz(&v.lambda),
        }
    }

    /// Whether every entry is zero.
    pub fn is_zero(&self) -> bool {
        self.x
            .iter()
            .chain(&self.slack)
            .chain(&self.lambda)
            .all(|e| e.1 == 0.0)
    }

    /// The dot product with the dense `o`.
    pub fn dot(&self, o: &KktVector) -> f64 {
        let d = |a: &[(usize, f64)], b: &[f64]| a.iter().map(|&(i, v)| v * b[i]).sum::<f64>();
        d(&self.x, &o.x) + d(&self.slack, &o.slack) + d(&self.lambda, &o.lambda)
    }

    /// Whether every index fits a system of `n` variables and `m` rows.
    fn fits(&self, n: usize, m: usize) -> bool {
        self.x.iter().all(|e| e.0 < n) && self.slack.iter().chain(&self.lambda).all(|e| e.0 < m)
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
    /// Every bound with its internal unknown (see [`KktAt::bound_crossings`]).
    gaps: Vec<BoundGap>,
    /// Workspace of the block solves (interleaved, in the factor's order),
    /// and every unknown's position in that order (filled on first use).
    block: Vec<f64>,
    positions: Vec<usize>,
    seconds: f64,
}

/// Right-hand sides solved together by [`KktAt::bound_crossings`].
const BLOCK: usize = 8;

/// One bound as [`KktAt::bound_crossings`] tests it: the internal unknown
/// it bounds (a free variable or a row's slack), the factor from internal
/// to problem units, and the distance a change must reach to cross it.
struct BoundGap {
    at: usize,
    scale: f64,
    distance: f64,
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
        let key = KktKey::of(&form);
        let kept = match (reuse, &key) {
            (Some(r), Some(k)) => r.lend(k),
            _ => None,
        };
        KktAt::of_formulation(&mut form, settings, at, kept, key)
    }

    /// [`KktAt::new`] on the internal form `form` of the problem (the
    /// solver's own at the end of a solve: no second set-up), with the
    /// analysed system `kept` (reset) when there is one; `key` is the
    /// pattern's, for [`KktAt::give_back`].
    pub(crate) fn of_formulation<P: Problem + ?Sized>(
        form: &mut Formulation<'_, P>,
        settings: &Settings,
        at: &Solution,
        kept: Option<KktSystem>,
        key: Option<KktKey>,
    ) -> Result<KktAt, KktAtError> {
        let t0 = std::time::Instant::now();
        let (n, m) = (form.nx, form.m);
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
        let mut hess = vec![0.0; form.hess_pattern().0.len()];
        let mut jac = vec![0.0; form.jac_pattern().0.len()];
        if !form.hess(&y, 1.0, &lam, &mut hess) || !form.jac(&y, &mut jac) {
            return Err(KktAtError::Evaluation);
        }
        let mut kkt = match kept {
            Some(k) => k,
            None => {
                let bounded: Vec<bool> = lo
                    .iter()
                    .zip(&up)
                    .map(|(l, u)| l.is_finite() || u.is_finite())
                    .collect();
                let ((hr, hc), (jr, jc)) = (form.hess_pattern(), form.jac_pattern());
                KktSystem::new(ny, m, hr, hc, jr, jc, &bounded, form.stages())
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
        // The distances of the active-set test, in the problem's units:
        // z / Sigma where the bound has a multiplier, else the distance.
        let mut gaps = Vec::new();
        let mut gap = |at: usize, scale: f64, bound: f64, z: f64, sigma: f64, plain: f64| {
            if bound.is_finite() {
                let distance = if z > 0.0 && sigma > 0.0 {
                    z / sigma
                } else {
                    plain
                };
                gaps.push(BoundGap {
                    at,
                    scale,
                    distance,
                });
            }
        };
        for (j, q) in internal.iter().enumerate() {
            let Some(q) = *q else { continue };
            let (x, lo, up, c) = (at.x[j], form.x_lower[j], form.x_upper[j], 1.0 / s.dx[j]);
            gap(q, c, lo, at.z_lower[j], sigma_x.0[j], x - lo);
            gap(q, c, up, at.z_upper[j], sigma_x.1[j], up - x);
        }
        for (i, q) in slack_of_row.iter().enumerate() {
            let Some(q) = *q else { continue };
            let g = at.g.get(i).copied().unwrap_or(f64::NAN);
            let (lam, lo, up, c) = (
                at.lambda[i],
                form.g_lower[i],
                form.g_upper[i],
                1.0 / s.dg[i],
            );
            gap(q, c, lo, (-lam).max(0.0), sigma_g.0[i], g - lo);
            gap(q, c, up, lam.max(0.0), sigma_g.1[i], up - g);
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
            gaps,
            block: Vec::new(),
            positions: Vec::new(),
            seconds: t0.elapsed().as_secs_f64(),
        })
    }

    /// Wall time of the assembly and factorisation (s).
    pub fn seconds(&self) -> f64 {
        self.seconds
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
        let (n, m) = (self.n, self.m);
        if !rhs
            .iter()
            .all(|r| r.x.len() == n && r.slack.len() == m && r.lambda.len() == m)
        {
            return None;
        }
        let sparse: Vec<KktEntries> = rhs.iter().map(|r| KktEntries::of_dense(r)).collect();
        let mut out = Vec::with_capacity(rhs.len());
        for r in sparse.chunks(BLOCK) {
            let r: Vec<&KktEntries> = r.iter().collect();
            let kp = self.solve_block(&r)?;
            let (x, pos) = (&self.block, &self.positions);
            for c in 0..r.len() {
                out.push(self.to_problem(|q| x[pos[q] * kp + c]));
            }
        }
        Some(out)
    }

    /// For each right-hand side `rhs[c]` (a parameter's `r_p`) and step
    /// `steps[c]`, how many bounds of the problem the first-order change
    /// `steps[c] * K^{-1} rhs[c]` (unrefined) takes through
    /// complementarity: a bound with a multiplier `z` is crossed when the
    /// change of its distance reaches `z / Sigma` (on the barrier's
    /// linearisation `dz = -Sigma dx`, the multiplier's change reaches
    /// `z`), a bound without one when it reaches the distance itself.
    /// Fixed variables and equality rows have none. Solved in blocks of
    /// 8; `None` if the lengths are wrong or a solution is not finite.
    pub fn bound_crossings(&mut self, rhs: &[&KktEntries], steps: &[f64]) -> Option<Vec<usize>> {
        if rhs.len() != steps.len() {
            return None;
        }
        let mut count = vec![0; rhs.len()];
        for (block, (r, st)) in count
            .chunks_mut(BLOCK)
            .zip(rhs.chunks(BLOCK).zip(steps.chunks(BLOCK)))
        {
            let kp = self.solve_block(r)?;
            let (x, pos) = (&self.block, &self.positions);
            for g in &self.gaps {
                let at = pos[g.at] * kp;
                for (c, (n, &step)) in block.iter_mut().zip(st).enumerate() {
                    *n += usize::from(step * (x[at + c] * g.scale).abs() >= g.distance);
                }
            }
        }
        Some(count)
    }

    /// Solves `K u = rhs[c]` for every `c` at once (unrefined) into
    /// `self.block` (kept from one call to the next), interleaved in the
    /// factor's order and padded to the width returned (4 or 8 up to 8
    /// right-hand sides); `None` if the lengths are wrong or a solution is
    /// not finite.
    fn solve_block(&mut self, rhs: &[&KktEntries]) -> Option<usize> {
        let (n, m, k) = (self.n, self.m, rhs.len());
        if !rhs.iter().all(|r| r.fits(n, m)) {
            return None;
        }
        // A block of up to 7 is padded with zero right-hand sides to the
        // next width the factor solves as vectors.
        let kp = match k {
            1..=4 => 4,
            5..=8 => 8,
            _ => k,
        };
        let ny = self.rhs.len() - m;
        if self.positions.is_empty() {
            self.positions = self.kkt.positions();
        }
        let pos = &self.positions;
        let mut x = std::mem::take(&mut self.block);
        x.clear();
        x.resize((ny + m) * kp, 0.0);
        // Column c of the block holds right-hand side c, in the factor's
        // order and the internal scaling (see `solve_as`).
        for (c, r) in rhs.iter().enumerate() {
            for &(j, v) in &r.x {
                if let Some(q) = self.internal[j] {
                    x[pos[q] * kp + c] += v * self.df / self.dx[j];
                }
            }
            for &(i, v) in &r.slack {
                if let Some(q) = self.slack_of_row[i] {
                    x[pos[q] * kp + c] += v * self.df / self.dg[i];
                }
            }
            for &(i, v) in &r.lambda {
                x[pos[ny + i] * kp + c] += v * self.dg[i];
            }
        }
        let ok = self.kkt.solve_block_permuted_unrefined(&mut x, kp);
        self.block = x;
        ok.then_some(kp)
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
        Some(self.to_problem(|q| self.sol[q]))
    }

    /// A vector of the system in the problem's units from its internal
    /// entries, `get(q)` for internal index `q` (`u = R u~`, see
    /// [`KktAt::solve`]'s scaling).
    fn to_problem(&self, get: impl Fn(usize) -> f64) -> KktVector {
        let (n, m) = (self.n, self.m);
        let ny = self.rhs.len() - m;
        let mut out = KktVector::zeros(n, m);
        for j in 0..n {
            if let Some(q) = self.internal[j] {
                out.x[j] = get(q) / self.dx[j];
            }
        }
        for i in 0..m {
            if let Some(k) = self.slack_of_row[i] {
                out.slack[i] = get(k) / self.dg[i];
            }
            out.lambda[i] = get(ny + i) * self.dg[i] / self.df;
        }
        out
    }

    /// Hands the system (its symbolic analysis) back to `reuse`, for the
    /// next solve of the same pattern.
    pub fn give_back(self, reuse: &mut KktReuse) {
        if let Some(key) = self.key {
            reuse.keep(key, self.kkt);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nlp::{solve_with_kkt, ClosureProblem};

    /// min sum (x_i - c_i)^2 + x0 x1 s.t. x0 + x1 + x2 = 1, x2 - x3 >= -0.5,
    /// 0 <= x <= 0.6 and x3 <= 0.2: some bounds active, some not.
    fn problem() -> ClosureProblem<'static> {
        const C: [f64; 4] = [0.9, 0.8, -0.3, 0.7];
        ClosureProblem::new(4, 2)
            .with_bounds(vec![0.0; 4], vec![0.6, 0.6, 0.6, 0.2])
            .with_constraint_bounds(vec![1.0, -0.5], vec![1.0, f64::INFINITY])
            .with_start(vec![0.3; 4])
            .with_objective(
                |x| (0..4).map(|i| (x[i] - C[i]).powi(2)).sum::<f64>() + x[0] * x[1],
                |x, g| {
                    for i in 0..4 {
                        g[i] = 2.0 * (x[i] - C[i]);
                    }
                    g[0] += x[1];
                    g[1] += x[0];
                },
            )
            .with_constraints(
                |x, g| {
                    g[0] = x[0] + x[1] + x[2];
                    g[1] = x[2] - x[3];
                },
                vec![(0, 0), (0, 1), (0, 2), (1, 2), (1, 3)],
                |_, v| v.copy_from_slice(&[1.0, 1.0, 1.0, 1.0, -1.0]),
            )
            .with_hessian(
                vec![(0, 0), (1, 0), (1, 1), (2, 2), (3, 3)],
                |_, s, _, h| h.copy_from_slice(&[2.0 * s, s, 2.0 * s, 2.0 * s, 2.0 * s]),
            )
    }

    fn rhs(k: usize) -> KktVector {
        let f = |i: usize| ((i + 3 * k) as f64 * 0.77).sin();
        KktVector {
            x: (0..4).map(f).collect(),
            slack: vec![0.0, f(9)],
            lambda: vec![f(5), f(6)],
        }
    }

    #[test]
    fn the_solvers_own_factor_equals_a_new_one_and_blocks_equal_single_solves() {
        let settings = Settings {
            print_level: crate::nlp::PrintLevel::None,
            ..Settings::default()
        };
        let mut reuse = KktReuse::new();
        let mut p = problem();
        let (sol, kkt) =
            solve_with_kkt(&mut p, &settings, None, &mut std::io::sink(), &mut reuse).unwrap();
        assert!(sol.status.is_success());
        let mut own = kkt.expect("a solved problem has its KKT matrix").unwrap();
        let mut p = problem();
        let mut fresh = KktAt::new(&mut p, &settings, &sol, None).unwrap();
        let e = rhs(0);
        let (a, b) = (own.solve(&e).unwrap(), fresh.solve(&e).unwrap());
        let scale = 1.0 + a.dot(&a).sqrt();
        for (u, v) in a.x.iter().chain(&a.lambda).zip(b.x.iter().chain(&b.lambda)) {
            assert!((u - v).abs() < 1e-8 * scale, "{u} against {v}");
        }
        // Blocks of 1 to 11 right-hand sides (padded to 4 and 8, and split).
        for k in [1, 3, 5, 8, 11] {
            let r: Vec<KktVector> = (0..k).map(rhs).collect();
            let refs: Vec<&KktVector> = r.iter().collect();
            let many = own.solve_many_unrefined(&refs).unwrap();
            let sparse: Vec<KktEntries> = r.iter().map(KktEntries::of_dense).collect();
            let sparse: Vec<&KktEntries> = sparse.iter().collect();
            for (ri, mi) in r.iter().zip(&many) {
                let one = own.solve_unrefined(ri).unwrap();
                assert!(
                    one == *mi || {
                        let d = |u: &[f64], v: &[f64]| {
                            u.iter()
                                .zip(v)
                                .all(|(a, b)| (a - b).abs() < 1e-12 * (1.0 + a.abs()))
                        };
                        d(&one.x, &mi.x) && d(&one.slack, &mi.slack) && d(&one.lambda, &mi.lambda)
                    }
                );
            }
            // No step crosses nothing; the count grows with the step, and a
            // huge one crosses every bound that the direction moves.
            let mut counts = |st: f64| own.bound_crossings(&sparse, &vec![st; k]).unwrap();
            assert!(counts(0.0).iter().all(|&c| c == 0));
            let (small, large) = (counts(1e-3), counts(1e12));
            for ((s, l), mi) in small.iter().zip(&large).zip(&many) {
                assert!(s <= l);
                let moved =
                    mi.x.iter().filter(|v| **v != 0.0).count() + usize::from(mi.slack[1] != 0.0);
                assert!(*l >= moved, "{l} of {moved}");
            }
        }
        own.give_back(&mut reuse);
    }
}
