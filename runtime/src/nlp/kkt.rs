//! The KKT system of the interior-point method:
//!
//! ```text
//! [ W + Sigma + delta_w I      J^T      ] [dx]   [r_x]
//! [        J               -delta_c I   ] [dl] = [r_c]
//! ```
//!
//! The matrix is stored once per problem already in faer's AMD order
//! (`kkt_pattern.rs`), with an index map from every Hessian, Jacobian and
//! diagonal entry to its nonzero slot, so that assembly is a scatter and the
//! factorisation and solves run with the identity ordering (right-hand sides
//! and solutions are permuted here). Each iteration does a numeric LDL^T
//! factorisation without pivoting on the stored structure of L (`ldlt.rs`;
//! D has 2x2 blocks where the ordering paired an unknown of structurally
//! zero diagonal with a neighbour) and reads the inertia from the signs of
//! D's eigenvalues (those below `pivot_tol` replaced by `pivot_delta`).
//! [`KktSystem::factorize_corrected`] does IPOPT's inertia correction,
//! delta_c (at least `static_delta_c`) once a factorisation is singular or
//! has too few negative pivots, increasing delta_w until the inertia is
//! (n, m, 0); above `delta_c_shrink_above`, delta_c shrinks as 1 / delta_w.
//! Solves are refined by GMRES preconditioned with the factor towards the
//! system without delta_c (`krylov.rs`).

use std::time::{Duration, Instant};

use super::kkt_pattern::KktPattern;
use super::krylov::{Krylov, Preconditioned};
use super::ldlt::Ldlt;
use super::settings::Settings;

/// Inner iterations of GMRES before a restart.
const KRYLOV_RESTART: usize = 20;

/// Inertia of a symmetric matrix: numbers of positive, negative and zero eigenvalues.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Inertia {
    /// Positive eigenvalues.
    pub positive: usize,
    /// Negative eigenvalues.
    pub negative: usize,
    /// Zero (or numerically zero) eigenvalues.
    pub zero: usize,
}

/// Why the KKT system could not be set up or factorised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum KktError {
    /// A pattern entry is out of range.
    Pattern,
    /// The symbolic analysis or workspace allocation failed.
    Symbolic,
    /// No perturbation gave the right inertia.
    Inertia,
}

/// Sparse KKT matrix with a fixed pattern, its LDL^T factor and workspace.
pub(crate) struct KktSystem {
    n: usize,
    m: usize,
    dim: usize,
    pattern: KktPattern,
    /// The unperturbed matrix (upper triangle, permuted).
    base: Vec<f64>,
    /// Whether each permuted position is a constraint row.
    dual: Vec<bool>,
    /// The diagonal perturbation of the factorised matrix by permuted
    /// position (delta_w on the primal, -delta_c on the dual ones), and
    /// that of the system the refinement aims at (delta_w, and 0).
    shift: Vec<f64>,
    target_shift: Vec<f64>,
    ldlt: Ldlt,
    krylov: Krylov,
    /// Right-hand side and solution in the permuted order.
    prhs: Vec<f64>,
    psol: Vec<f64>,
    factored: bool,
    pivot_tol: f64,
    pivot_delta: f64,
    /// delta_w of the current factorisation.
    pub delta_w: f64,
    /// delta_c of the current factorisation.
    pub delta_c: f64,
    /// Last nonzero delta_w used (IPOPT's delta_w^last).
    pub delta_w_last: f64,
    /// Whether the last factorisation needed delta_c.
    pub delta_c_last: bool,
    /// Negative eigenvalues beyond m at the last delta_w = 0 trial (0 when
    /// it succeeded or failed otherwise).
    zero_surplus: usize,
    /// delta_w = 0 trials skipped since then.
    zero_skips: usize,
    /// Inertia of the last numeric factorisation.
    pub inertia: Inertia,
    /// Time spent assembling.
    pub t_assembly: Duration,
    /// Time of the symbolic analysis (`new`; zero once `reset` for a
    /// solve that reuses it).
    pub t_analysis: Duration,
    /// Time spent in numeric factorisations.
    pub t_factor: Duration,
    /// Time spent in solves.
    pub t_solve: Duration,
    /// Number of numeric factorisations.
    pub n_factorizations: usize,
    /// Number of refined solves.
    pub n_solves: usize,
}

/// What one or more KKT systems spent: times of assembly, symbolic
/// analysis, numeric factorisations and solves; factorisations, solves,
/// refinement products and solves left above the refinement tolerance.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct KktWork {
    pub assembly: Duration,
    pub analysis: Duration,
    pub factorization: Duration,
    pub solves: Duration,
    pub factorizations: usize,
    pub kkt_solves: usize,
    pub products: usize,
    pub inaccurate: usize,
}

impl std::ops::Add for KktWork {
    type Output = KktWork;
    fn add(self, o: KktWork) -> KktWork {
        KktWork {
            assembly: self.assembly + o.assembly,
            analysis: self.analysis + o.analysis,
            factorization: self.factorization + o.factorization,
            solves: self.solves + o.solves,
            factorizations: self.factorizations + o.factorizations,
            kkt_solves: self.kkt_solves + o.kkt_solves,
            products: self.products + o.products,
            inaccurate: self.inaccurate + o.inaccurate,
        }
    }
}

impl KktSystem {
    /// Builds the pattern, the index maps, the symbolic factorisation and all
    /// workspace for `n` primal and `m` dual unknowns. Hessian entries are
    /// `(hess_rows[k], hess_cols[k])` (either triangle), Jacobian entries
    /// `(jac_rows[k], jac_cols[k])` with row < m, col < n; `bounded[i]`:
    /// primal unknown i has a barrier term (missing entries: it has not);
    /// `stages`: the stage of every primal unknown, for the stage-wise
    /// ordering (`stage_order.rs`; `None`: AMD).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        n: usize,
        m: usize,
        hess_rows: &[usize],
        hess_cols: &[usize],
        jac_rows: &[usize],
        jac_cols: &[usize],
        bounded: &[bool],
        stages: Option<&[Option<u32>]>,
    ) -> Result<Self, KktError> {
        let t0 = Instant::now();
        let dim = n + m;
        let pattern = KktPattern::new(
            n,
            m,
            (hess_rows, hess_cols),
            (jac_rows, jac_cols),
            bounded,
            stages,
        )?;
        let nnz = pattern.upper.row_idx().len();
        let upper = &pattern.upper;
        let ldlt = Ldlt::new(
            upper.col_ptr(),
            upper.row_idx(),
            &pattern.l_ptr,
            &pattern.l_row,
            &pattern.pair_first,
            pattern.split.map(|c| (c.first, c.separator)),
        )
        .map_err(|_| KktError::Symbolic)?;
        let mut dual = vec![false; dim];
        for &p in &pattern.dual_positions {
            dual[p] = true;
        }
        Ok(Self {
            n,
            m,
            dim,
            pattern,
            base: vec![0.0; nnz],
            dual,
            shift: vec![0.0; dim],
            target_shift: vec![0.0; dim],
            ldlt,
            krylov: Krylov::new(dim, KRYLOV_RESTART),
            prhs: vec![0.0; dim],
            psol: vec![0.0; dim],
            factored: false,
            pivot_tol: 0.0,
            pivot_delta: 0.0,
            delta_w: 0.0,
            delta_c: 0.0,
            delta_w_last: 0.0,
            delta_c_last: false,
            zero_surplus: 0,
            zero_skips: 0,
            inertia: Inertia::default(),
            t_assembly: Duration::ZERO,
            t_analysis: t0.elapsed(),
            t_factor: Duration::ZERO,
            t_solve: Duration::ZERO,
            n_factorizations: 0,
            n_solves: 0,
        })
    }

    /// Back to the state of a new system of the same pattern: no
    /// factorisation, no perturbation history, counters and timers at zero
    /// (the symbolic analysis and the workspace are kept; the new solve
    /// spends no time on analysis).
    pub fn reset(&mut self) {
        self.factored = false;
        self.pivot_tol = 0.0;
        self.pivot_delta = 0.0;
        self.delta_w = 0.0;
        self.delta_c = 0.0;
        self.delta_w_last = 0.0;
        self.delta_c_last = false;
        self.zero_surplus = 0;
        self.zero_skips = 0;
        self.inertia = Inertia::default();
        self.t_assembly = Duration::ZERO;
        self.t_analysis = Duration::ZERO;
        self.t_factor = Duration::ZERO;
        self.t_solve = Duration::ZERO;
        self.n_factorizations = 0;
        self.n_solves = 0;
        self.krylov.products = 0;
        self.krylov.unconverged = 0;
    }

    /// Preconditioned products spent refining all solves so far.
    pub fn n_products(&self) -> usize {
        self.krylov.products
    }

    /// Solves whose refinement ended above the tolerance.
    pub fn n_inaccurate(&self) -> usize {
        self.krylov.unconverged
    }

    /// The time and the counts of this system's work so far.
    pub fn work(&self) -> KktWork {
        KktWork {
            assembly: self.t_assembly,
            analysis: self.t_analysis,
            factorization: self.t_factor,
            solves: self.t_solve,
            factorizations: self.n_factorizations,
            kkt_solves: self.n_solves,
            products: self.n_products(),
            inaccurate: self.n_inaccurate(),
        }
    }

    /// Dimension n + m of the system.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of nonzeros of the stored triangle.
    pub fn nnz(&self) -> usize {
        self.base.len()
    }

    /// Assembles the unperturbed matrix: Hessian values (in pattern order),
    /// the primal diagonal `diag_x` (Sigma) and the Jacobian values.
    pub fn assemble(&mut self, hess: &[f64], diag_x: &[f64], jac: &[f64]) {
        let t0 = Instant::now();
        self.base.iter_mut().for_each(|v| *v = 0.0);
        let p = &self.pattern;
        for (slot, v) in p.hess_slot.iter().zip(hess) {
            self.base[*slot as usize] += *v;
        }
        for (slot, v) in p.diag_slot.iter().zip(diag_x) {
            self.base[*slot as usize] += *v;
        }
        for (slot, v) in p.jac_slot.iter().zip(jac) {
            self.base[*slot as usize] += *v;
        }
        self.factored = false;
        self.t_assembly += t0.elapsed();
    }

    /// Numeric LDL^T factorisation of the assembled matrix with the given
    /// perturbations. Returns the inertia, counting pivots that are zero or
    /// not finite as zero eigenvalues.
    pub fn factorize(&mut self, delta_w: f64, delta_c: f64) -> Inertia {
        let t0 = Instant::now();
        for ((s, t), &d) in self
            .shift
            .iter_mut()
            .zip(&mut self.target_shift)
            .zip(&self.dual)
        {
            (*s, *t) = if d {
                (-delta_c, 0.0)
            } else {
                (delta_w, delta_w)
            };
        }
        self.delta_w = delta_w;
        self.delta_c = delta_c;
        self.n_factorizations += 1;
        let mut inertia = Inertia {
            positive: 0,
            negative: 0,
            zero: self.dim,
        };
        let ok = self
            .ldlt
            .factorize(&self.base, &self.shift, self.pivot_tol, self.pivot_delta)
            .is_ok();
        if ok {
            inertia = count_inertia(self.ldlt.eigenvalues());
        }
        self.factored = ok && inertia.zero == 0;
        self.inertia = inertia;
        self.t_factor += t0.elapsed();
        inertia
    }

    /// IPOPT's inertia correction. Returns `Ok(())` once a factorisation with
    /// inertia (n, m, 0) is available (perturbations in `delta_w`, `delta_c`).
    pub fn factorize_corrected(&mut self, settings: &Settings, mu: f64) -> Result<(), KktError> {
        let want = Inertia {
            positive: self.n,
            negative: self.m,
            zero: 0,
        };
        self.pivot_tol = settings.pivot_tol;
        self.pivot_delta = settings.pivot_delta;
        let dc_value = (settings.jacobian_regularization_value
            * mu.powf(settings.jacobian_regularization_exponent))
        .max(settings.static_delta_c);
        // Once a factorisation has needed delta_c, later ones start with it;
        // with a floor (`static_delta_c`), every one does.
        let mut dc = if (self.delta_c_last || settings.static_delta_c > 0.0) && self.m > 0 {
            dc_value
        } else {
            0.0
        };
        let mut dw = 0.0;
        let next =
            (settings.perturb_dec_fact * self.delta_w_last).max(settings.min_hessian_perturbation);
        if self.delta_w > 0.0 {
            let skips = self
                .zero_surplus
                .saturating_sub(2)
                .min(settings.perturb_zero_skips_max);
            if next >= settings.perturb_skip_zero_above || self.zero_skips < skips {
                dw = next;
                self.zero_skips += 1;
            }
        }
        loop {
            let inertia = self.factorize(dw, shrunk_delta_c(dc, dw, settings));
            if dw == 0.0 {
                self.zero_skips = 0;
                self.zero_surplus = if inertia.zero == 0 {
                    inertia.negative.saturating_sub(self.m)
                } else {
                    0
                };
            }
            if inertia == want && self.factored {
                if dw > 0.0 {
                    self.delta_w_last = dw;
                }
                self.delta_c_last = dc > 0.0;
                return Ok(());
            }
            // The factorisation does not pivot: a constraint row ordered
            // before its variables gives a zero (replaced) pivot and the wrong
            // count of negative eigenvalues, as does a rank-deficient Jacobian.
            // Either way, regularise the constraint block first.
            let singular = inertia.zero > 0 || inertia.negative < self.m;
            if singular && dc == 0.0 && self.m > 0 {
                dc = dc_value;
                continue;
            }
            if dw == 0.0 {
                dw = if self.delta_w_last == 0.0 {
                    settings.first_hessian_perturbation
                } else {
                    (settings.perturb_dec_fact * self.delta_w_last)
                        .max(settings.min_hessian_perturbation)
                };
            } else {
                dw *= if self.delta_w_last == 0.0 {
                    settings.perturb_inc_fact_first
                } else {
                    settings.perturb_inc_fact
                };
            }
            if dw > settings.max_hessian_perturbation {
                self.factored = false;
                return Err(KktError::Inertia);
            }
        }
    }

    /// y = A x with the current factorised matrix, except that delta_c is
    /// left out (the unregularised system that refinement aims at); x and y
    /// in the permuted order.
    fn matvec_unregularised(&self, x: &[f64], y: &mut [f64]) {
        self.ldlt.sym_matvec(&self.base, &self.target_shift, x, y);
    }

    fn raw_solve(&mut self, x: &mut [f64]) {
        self.ldlt.solve_in_place(x);
    }

    /// Solves the system for `rhs` into `sol`, refined by GMRES preconditioned
    /// with the factor towards the system without delta_c. Returns false if
    /// no factorisation is available or the solution is not finite.
    pub fn solve(&mut self, rhs: &[f64], sol: &mut [f64], settings: &Settings) -> bool {
        if !self.factored || rhs.len() != self.dim || sol.len() != self.dim {
            return false;
        }
        let t0 = Instant::now();
        self.n_solves += 1;
        let (mut prhs, mut psol) = (
            std::mem::take(&mut self.prhs),
            std::mem::take(&mut self.psol),
        );
        for (p, &i) in self.pattern.fwd.iter().enumerate() {
            prhs[p] = rhs[i];
        }
        psol.copy_from_slice(&prhs);
        self.raw_solve(&mut psol);
        let tol = settings.residual_ratio_max * inf_norm(rhs);
        let mut krylov = std::mem::take(&mut self.krylov);
        krylov.solve(self, &prhs, &mut psol, tol, settings.max_refinement_steps);
        self.krylov = krylov;
        for (p, &i) in self.pattern.fwd.iter().enumerate() {
            sol[i] = psol[p];
        }
        (self.prhs, self.psol) = (prhs, psol);
        self.t_solve += t0.elapsed();
        sol.iter().all(|v| v.is_finite())
    }
}

impl KktSystem {
    /// Solves the system for `rhs` into `sol` with the factor alone (no
    /// refinement: the factorised matrix, delta_c included). Returns false
    /// if no factorisation is available or the solution is not finite.
    pub fn solve_unrefined(&mut self, rhs: &[f64], sol: &mut [f64]) -> bool {
        if !self.factored || rhs.len() != self.dim || sol.len() != self.dim {
            return false;
        }
        let t0 = Instant::now();
        self.n_solves += 1;
        let mut psol = std::mem::take(&mut self.psol);
        for (p, &i) in self.pattern.fwd.iter().enumerate() {
            psol[p] = rhs[i];
        }
        self.raw_solve(&mut psol);
        for (p, &i) in self.pattern.fwd.iter().enumerate() {
            sol[i] = psol[p];
        }
        self.psol = psol;
        self.t_solve += t0.elapsed();
        sol.iter().all(|v| v.is_finite())
    }
}

impl KktSystem {
    /// The position in the factor's order of every unknown (primal, then
    /// dual): the layout [`KktSystem::solve_block_permuted_unrefined`]
    /// works in.
    pub fn positions(&self) -> Vec<usize> {
        let mut pos = vec![0; self.dim];
        for (q, &i) in self.pattern.fwd.iter().enumerate() {
            pos[i] = q;
        }
        pos
    }

    /// [`KktSystem::solve_unrefined`] for `k` right-hand sides at once, in
    /// place, in the factor's order and interleaved: entry `i` of
    /// right-hand side `c` at `x[positions()[i] * k + c]` (the caller
    /// gathers into that layout directly, with no copy here). Widths 4 and
    /// 8 are solved as vectors (pad a block with zero right-hand sides to
    /// them). Returns false as that does.
    pub fn solve_block_permuted_unrefined(&mut self, x: &mut [f64], k: usize) -> bool {
        if !self.factored || x.len() != self.dim * k {
            return false;
        }
        let t0 = Instant::now();
        self.n_solves += k;
        self.ldlt.solve_block_in_place(x, k);
        self.t_solve += t0.elapsed();
        x.iter().all(|v| v.is_finite())
    }
}

impl Preconditioned for KktSystem {
    fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.matvec_unregularised(x, y);
    }
    fn precondition(&mut self, x: &mut [f64]) {
        self.raw_solve(x);
    }
}

/// The delta_c of a factorisation at `delta_w`: `delta_c`, shrunk in
/// proportion above `settings.delta_c_shrink_above`.
fn shrunk_delta_c(delta_c: f64, delta_w: f64, settings: &Settings) -> f64 {
    let above = settings.delta_c_shrink_above;
    if delta_w > above {
        delta_c * (above / delta_w)
    } else {
        delta_c
    }
}

/// Infinity norm of a slice.
pub(crate) fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |a, x| a.max(x.abs()))
}

/// Counts the signs of the pivots D; zero or non-finite pivots count as
/// zero eigenvalues.
fn count_inertia(d: &[f64]) -> Inertia {
    let mut inertia = Inertia::default();
    for &v in d {
        if !v.is_finite() || v == 0.0 {
            inertia.zero += 1;
        } else if v > 0.0 {
            inertia.positive += 1;
        } else {
            inertia.negative += 1;
        }
    }
    inertia
}

/// The solver's KKT matrix, for benchmarks and tools outside the solver: the
/// same pattern, ordering (stage-wise or AMD), symbolic analysis, numeric LDL^T without
/// pivoting and refined solve as in every interior-point iteration, on a
/// matrix the caller assembles.
///
/// ```
/// use vdm_runtime::nlp::{KktMatrix, Settings};
/// // min x0^2 + x1^2 subject to x0 + x1 = 1: the KKT matrix [2 0 1; 0 2 1; 1 1 0].
/// let mut k = KktMatrix::new(2, 1, &[(0, 0), (1, 1)], &[(0, 0), (0, 1)], &[], None).unwrap();
/// k.assemble(&[2.0, 2.0], &[0.0, 0.0], &[1.0, 1.0]);
/// assert_eq!(k.factorize(0.0, 0.0), (2, 1, 0));
/// let mut x = vec![0.0, 0.0, 1.0];
/// assert!(k.solve_in_place(&mut x));
/// assert!((x[0] - 0.5).abs() < 1e-12 && (x[2] + 1.0).abs() < 1e-12);
/// ```
pub struct KktMatrix(KktSystem);

impl KktMatrix {
    /// The pattern and symbolic factorisation for `n` primal and `m` dual
    /// unknowns: Hessian entries `(row, col)` (either triangle, `< n`) and
    /// Jacobian entries `(row < m, col < n)`; `bounded[i]`: primal unknown
    /// i has a barrier term on the diagonal (missing entries: it has not);
    /// `stages`: the stage of every primal unknown, as the solver takes
    /// them from [`Problem::variable_stages`](super::Problem::variable_stages)
    /// plus a slack's from its row (`None`: AMD ordering).
    /// `None` if an entry is out of range or the analysis fails.
    pub fn new(
        n: usize,
        m: usize,
        hessian: &[(usize, usize)],
        jacobian: &[(usize, usize)],
        bounded: &[bool],
        stages: Option<&[Option<u32>]>,
    ) -> Option<Self> {
        let (hr, hc): (Vec<usize>, Vec<usize>) = hessian.iter().copied().unzip();
        let (jr, jc): (Vec<usize>, Vec<usize>) = jacobian.iter().copied().unzip();
        KktSystem::new(n, m, &hr, &hc, &jr, &jc, bounded, stages)
            .ok()
            .map(Self)
    }

    /// Dimension n + m.
    pub fn dim(&self) -> usize {
        self.0.dim
    }

    /// Whether the stage order is split in two halves (systems of 20,000
    /// unknowns or more), which the factorisation and the solves treat on
    /// two threads where the machine has them.
    pub fn is_split(&self) -> bool {
        self.0.ldlt.is_split()
    }

    /// Nonzeros of one triangle of the matrix (diagonal included).
    pub fn nnz(&self) -> usize {
        self.0.nnz()
    }

    /// Stored entries of the factor (L's nonzeros and D).
    pub fn factor_len(&self) -> usize {
        self.0.ldlt.len()
    }

    /// Writes the unperturbed matrix: Hessian values in the order of the
    /// pattern given to [`KktMatrix::new`], the primal diagonal `diag_x`
    /// (length n) and the Jacobian values.
    pub fn assemble(&mut self, hessian: &[f64], diag_x: &[f64], jacobian: &[f64]) {
        self.0.assemble(hessian, diag_x, jacobian);
    }

    /// Pivots below `tol` in magnitude are replaced by `delta` with their
    /// sign (the solver's `Settings::pivot_tol` and `Settings::pivot_delta`);
    /// 0 and 0 (the default) replace none.
    pub fn set_pivot_regularization(&mut self, tol: f64, delta: f64) {
        self.0.pivot_tol = tol;
        self.0.pivot_delta = delta;
    }

    /// Numeric LDL^T factorisation of the assembled matrix plus `delta_w` on
    /// the primal and `-delta_c` on the dual diagonal. Returns the inertia
    /// (positive, negative, zero pivots).
    pub fn factorize(&mut self, delta_w: f64, delta_c: f64) -> (usize, usize, usize) {
        let i = self.0.factorize(delta_w, delta_c);
        (i.positive, i.negative, i.zero)
    }

    /// Solves with the factor alone (one forward, diagonal and backward
    /// substitution), `x` holding the right-hand side on entry. False if
    /// there is no factor or it has a zero pivot.
    pub fn solve_in_place(&mut self, x: &mut [f64]) -> bool {
        if !self.0.factored || x.len() != self.0.dim {
            return false;
        }
        self.0.raw_solve(x);
        true
    }

    /// The solver's solve: the factor's solution refined by GMRES towards
    /// the system without delta_c, to `settings.residual_ratio_max`. False
    /// if there is no factor or the solution is not finite.
    pub fn solve_refined(&mut self, rhs: &[f64], sol: &mut [f64], settings: &Settings) -> bool {
        self.0.solve(rhs, sol, settings)
    }
}

#[cfg(test)]
#[path = "kkt_tests.rs"]
mod tests;
