//! Solver settings, with IPOPT's documented defaults.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// How the barrier parameter mu is updated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MuStrategy {
    /// Fiacco-McCormick: mu is decreased once the barrier problem is solved
    /// to `barrier_tol_factor * mu` (IPOPT's default).
    Monotone,
    /// Mehrotra probing (IPOPT's `mu_oracle = probing`) with a KKT-error
    /// globalisation that falls back to the monotone rule when progress stalls.
    Adaptive,
}

/// The step length of the constraint multipliers `lambda` (IPOPT's
/// `alpha_for_y`); the bound multipliers always take their own fraction to
/// the boundary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlphaForY {
    /// The primal step length (IPOPT's default, `primal`).
    Primal,
    /// The smaller of the primal and the bound multipliers' step lengths
    /// (IPOPT's `min`): where a bound multiplier blocks its own step, the
    /// constraint multipliers do not run ahead of it.
    Min,
}

/// How much the solver writes to its log sink.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum PrintLevel {
    /// Nothing.
    None,
    /// Only the final summary.
    Summary,
    /// One line per iteration in IPOPT's columns, then the summary.
    Iterations,
}

/// How the problem is scaled automatically.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScalingMethod {
    /// Only the user's scale factors.
    None,
    /// IPOPT's gradient-based scaling at the starting point (on top of the
    /// user's factors).
    GradientBased,
}

/// Settings of the interior-point solver. `Settings::default()` gives IPOPT's
/// defaults; names follow IPOPT's options.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Desired (scaled) optimality error (IPOPT `tol`).
    pub tol: f64,
    /// Maximum number of iterations.
    pub max_iter: usize,
    /// Wall-time limit in seconds.
    pub max_wall_time: f64,
    /// Absolute tolerance on the unscaled dual infeasibility.
    pub dual_inf_tol: f64,
    /// Absolute tolerance on the unscaled constraint violation.
    pub constr_viol_tol: f64,
    /// Absolute tolerance on the unscaled complementarity.
    pub compl_inf_tol: f64,
    /// "Acceptable" optimality error.
    pub acceptable_tol: f64,
    /// Number of consecutive acceptable iterates before stopping.
    pub acceptable_iter: usize,
    /// Acceptable unscaled constraint violation.
    pub acceptable_constr_viol_tol: f64,
    /// Acceptable unscaled dual infeasibility.
    pub acceptable_dual_inf_tol: f64,
    /// Acceptable unscaled complementarity.
    pub acceptable_compl_inf_tol: f64,
    /// Iterates with a (scaled) component beyond this mean divergence.
    pub diverging_iterates_tol: f64,
    /// Barrier parameter update strategy.
    pub mu_strategy: MuStrategy,
    /// Step length of the constraint multipliers.
    pub alpha_for_y: AlphaForY,
    /// Initial barrier parameter.
    pub mu_init: f64,
    /// Smallest barrier parameter (adaptive strategy).
    pub mu_min: f64,
    /// Largest barrier parameter (adaptive strategy).
    pub mu_max: f64,
    /// kappa_epsilon: barrier problem solved when its error is below this times mu.
    pub barrier_tol_factor: f64,
    /// kappa_mu: linear decrease factor of mu.
    pub mu_linear_decrease_factor: f64,
    /// theta_mu: superlinear decrease power of mu.
    pub mu_superlinear_decrease_power: f64,
    /// tau_min of the fraction-to-the-boundary rule.
    pub tau_min: f64,
    /// kappa_1: absolute push of the starting point into the bounds.
    pub bound_push: f64,
    /// kappa_2: relative push of the starting point into the bounds.
    pub bound_frac: f64,
    /// Relative relaxation of the bounds.
    pub bound_relax_factor: f64,
    /// Initial value of the bound multipliers.
    pub bound_mult_init_val: f64,
    /// Least-squares constraint multipliers larger than this are discarded.
    pub constr_mult_init_max: f64,
    /// Bound multipliers larger than this are reset to 1 after restoration.
    pub bound_mult_reset_threshold: f64,
    /// kappa_d: damping of the barrier for single-bounded variables.
    pub kappa_d: f64,
    /// kappa_Sigma: bound multipliers are kept within this factor of mu/slack.
    pub kappa_sigma: f64,
    /// s_max of the scaled optimality error.
    pub s_max: f64,
    /// Automatic scaling method.
    pub nlp_scaling_method: ScalingMethod,
    /// Gradients are scaled down to at most this size (infinity norm).
    pub nlp_scaling_max_gradient: f64,
    /// Smallest automatic scale factor.
    pub nlp_scaling_min_value: f64,
    /// Maximum number of second-order corrections per iteration.
    pub max_soc: usize,
    /// kappa_soc: required infeasibility reduction of a second-order correction.
    pub kappa_soc: f64,
    /// A second-order correction is taken only if the fraction-to-the-boundary
    /// rule lets it go at least this fraction of the step length it corrects
    /// (not an IPOPT option: IPOPT takes any; 0 is IPOPT's rule).
    pub soc_min_step_ratio: f64,
    /// Backtracking factor of the line search.
    pub alpha_red_factor: f64,
    /// The stall test's window: the solve ends `Stalled` when the line
    /// search cut the step `CUT_STEP_TRIALS` times or more in at least half
    /// of the last `stall_window` iterations, or when their primal step
    /// lengths add up to less than one half (at most 128; 0 = off,
    /// IPOPT's behaviour: it has no such test).
    pub stall_window: usize,
    /// Number of consecutive shortened steps that triggers the watchdog (0 = off).
    pub watchdog_shortened_iter_trigger: usize,
    /// Number of watchdog trial iterations.
    pub watchdog_trial_iter_max: usize,
    /// The most a primal step may shrink the problem's horizon variable
    /// ([`super::Problem::horizon_variable`], the free final time), as a
    /// fraction of its value (1: the fraction-to-the-boundary rule alone).
    /// Not an IPOPT option: its fraction-to-the-boundary rule lets a free
    /// final time fall to 1 % of itself in one step, which a linearisation
    /// that barely couples it (a guess far from consistent) asks for; 0.25
    /// solved all 53 free-time cases of `cargo test --test free_time`
    /// (1: 4 ended `infeasible` or `restoration_failed` at T = 1e-6 s).
    pub horizon_step_fraction: f64,
    /// Filter: theta_max = theta_max_fact * max(1, theta_0).
    pub theta_max_fact: f64,
    /// Filter: theta_min = theta_min_fact * max(1, theta_0).
    pub theta_min_fact: f64,
    /// Filter margin gamma_theta.
    pub gamma_theta: f64,
    /// Filter margin gamma_phi.
    pub gamma_phi: f64,
    /// Switching condition constant delta.
    pub delta: f64,
    /// Switching condition exponent s_theta.
    pub s_theta: f64,
    /// Switching condition exponent s_phi.
    pub s_phi: f64,
    /// Armijo constant eta_phi.
    pub eta_phi: f64,
    /// Safety factor gamma_alpha of the minimum step.
    pub alpha_min_frac: f64,
    /// First trial delta_w of the inertia correction.
    pub first_hessian_perturbation: f64,
    /// Smallest delta_w.
    pub min_hessian_perturbation: f64,
    /// Largest delta_w before giving up.
    pub max_hessian_perturbation: f64,
    /// Increase factor of delta_w when there was none in the last iteration.
    pub perturb_inc_fact_first: f64,
    /// Increase factor of delta_w.
    pub perturb_inc_fact: f64,
    /// Decrease factor of delta_w from one iteration to the next.
    pub perturb_dec_fact: f64,
    /// After a factorisation that needed delta_w > 0, the next one starts at
    /// `perturb_dec_fact * delta_w_last` instead of trying delta_w = 0 first
    /// while that value is at least this (infinity: always try 0, as IPOPT).
    pub perturb_skip_zero_above: f64,
    /// After a delta_w = 0 trial whose factor had `d` >= 3 more negative
    /// eigenvalues than there are constraints, the next `min(d - 2, this)`
    /// factorisations skip that trial and start at `perturb_dec_fact *
    /// delta_w_last` (0: never; IPOPT tries 0 every time). The surplus of
    /// negative eigenvalues at delta_w = 0 moves slowly from one iteration
    /// to the next, so a trial after a large one is a factorisation spent to
    /// learn that the Hessian is still indefinite. A skipped trial that
    /// would have failed leaves the iterates as they were.
    pub perturb_zero_skips_max: usize,
    /// delta_c = jacobian_regularization_value * mu^jacobian_regularization_exponent.
    pub jacobian_regularization_value: f64,
    /// Exponent of mu in delta_c.
    pub jacobian_regularization_exponent: f64,
    /// Smallest delta_c once one is needed (0: IPOPT's 1e-8 mu^0.25 alone).
    /// The LDL^T factorisation does not pivot, so on collocation KKT systems,
    /// where AMD orders constraint rows before their variables, a tiny
    /// delta_c makes huge multipliers in the factor; `vdm solve` uses 1e-6.
    /// GMRES refinement removes this regularisation from the steps, except
    /// where the Jacobian is rank deficient (HS013 then ends 1e-3 off).
    pub static_delta_c: f64,
    /// Above this delta_w, a factorisation's delta_c shrinks in proportion,
    /// `delta_c * this / delta_w`, so that `delta_w * delta_c` stays at its
    /// value at `delta_w = this` (infinity: never, IPOPT's rule). GMRES
    /// refines each solve towards the system without delta_c; how fast it
    /// converges depends on delta_c against the constraint block's Schur
    /// complement `J (W + Sigma + delta_w)^-1 J^T`, which shrinks as
    /// `1 / delta_w` once delta_w dominates the Hessian, and the
    /// factorisation's stability without pivoting on `delta_w * delta_c`.
    /// `vdm solve` uses 1.
    pub delta_c_shrink_above: f64,
    /// Pivots of the LDL^T factorisation smaller than this in magnitude are
    /// replaced by `pivot_delta` with their sign (zero counts as positive;
    /// 0: only exact zeros). `vdm solve` uses 1e-12 on collocation problems.
    pub pivot_tol: f64,
    /// Magnitude of a replaced pivot (see `pivot_tol`; 0: none is replaced,
    /// a zero pivot fails the factorisation). `vdm solve` uses 1e-7.
    pub pivot_delta: f64,
    /// Maximum number of GMRES iterations refining each solve.
    pub max_refinement_steps: usize,
    /// Refinement stops once the residual is below this times the
    /// right-hand side (infinity norms).
    pub residual_ratio_max: f64,
    /// rho: penalty of the restoration phase.
    pub resto_penalty_parameter: f64,
    /// kappa_resto: restoration ends once the infeasibility is reduced by this factor.
    pub required_infeasibility_reduction: f64,
    /// Whether the feasibility restoration phase may be used.
    pub restoration: bool,
    /// Iterations of IPOPT's soft restoration phase before the feasibility
    /// restoration (0 = none): when the line search fails, the step of the
    /// largest length the bounds allow is taken if it reduces the
    /// primal-dual error of the barrier problem enough.
    pub max_soft_resto_iters: usize,
    /// Required reduction of the primal-dual error by a soft restoration step.
    pub soft_resto_pderror_reduction_factor: f64,
    /// Absolute push of a warm-started point into the bounds.
    pub warm_start_bound_push: f64,
    /// Relative push of a warm-started point into the bounds.
    pub warm_start_bound_frac: f64,
    /// Smallest warm-started bound multiplier.
    pub warm_start_mult_bound_push: f64,
    /// Log verbosity.
    pub print_level: PrintLevel,
    /// A flag set from outside the solve (a signal handler, another
    /// thread): once it is true, the solve stops at the start of its next
    /// iteration (restoration iterations included) with
    /// [`Status::Interrupted`](super::Status::Interrupted) and the iterate it
    /// has. `None`: never.
    pub stop: Option<Arc<AtomicBool>>,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            tol: 1e-8,
            max_iter: 3000,
            max_wall_time: 1e20,
            dual_inf_tol: 1.0,
            constr_viol_tol: 1e-4,
            compl_inf_tol: 1e-4,
            acceptable_tol: 1e-6,
            acceptable_iter: 15,
            acceptable_constr_viol_tol: 1e-2,
            acceptable_dual_inf_tol: 1e10,
            acceptable_compl_inf_tol: 1e-2,
            diverging_iterates_tol: 1e20,
            mu_strategy: MuStrategy::Monotone,
            alpha_for_y: AlphaForY::Primal,
            mu_init: 0.1,
            mu_min: 1e-11,
            mu_max: 1e5,
            barrier_tol_factor: 10.0,
            mu_linear_decrease_factor: 0.2,
            mu_superlinear_decrease_power: 1.5,
            tau_min: 0.99,
            bound_push: 1e-2,
            bound_frac: 1e-2,
            bound_relax_factor: 1e-8,
            bound_mult_init_val: 1.0,
            constr_mult_init_max: 1e3,
            bound_mult_reset_threshold: 1e3,
            kappa_d: 1e-5,
            kappa_sigma: 1e10,
            s_max: 100.0,
            nlp_scaling_method: ScalingMethod::GradientBased,
            nlp_scaling_max_gradient: 100.0,
            nlp_scaling_min_value: 1e-8,
            max_soc: 4,
            kappa_soc: 0.99,
            soc_min_step_ratio: 0.1,
            alpha_red_factor: 0.5,
            stall_window: 0,
            watchdog_shortened_iter_trigger: 10,
            watchdog_trial_iter_max: 3,
            horizon_step_fraction: 0.25,
            theta_max_fact: 1e4,
            theta_min_fact: 1e-4,
            gamma_theta: 1e-5,
            gamma_phi: 1e-8,
            delta: 1.0,
            s_theta: 1.1,
            s_phi: 2.3,
            eta_phi: 1e-8,
            alpha_min_frac: 0.05,
            first_hessian_perturbation: 1e-4,
            min_hessian_perturbation: 1e-20,
            max_hessian_perturbation: 1e20,
            perturb_inc_fact_first: 100.0,
            perturb_inc_fact: 8.0,
            perturb_dec_fact: 1.0 / 3.0,
            perturb_skip_zero_above: f64::INFINITY,
            perturb_zero_skips_max: 0,
            jacobian_regularization_value: 1e-8,
            jacobian_regularization_exponent: 0.25,
            static_delta_c: 0.0,
            delta_c_shrink_above: f64::INFINITY,
            pivot_tol: 0.0,
            pivot_delta: 0.0,
            max_refinement_steps: 10,
            residual_ratio_max: 1e-10,
            resto_penalty_parameter: 1000.0,
            required_infeasibility_reduction: 0.9,
            restoration: true,
            max_soft_resto_iters: 10,
            soft_resto_pderror_reduction_factor: 0.9999,
            warm_start_bound_push: 1e-3,
            warm_start_bound_frac: 1e-3,
            warm_start_mult_bound_push: 1e-3,
            print_level: PrintLevel::None,
            stop: None,
        }
    }
}

/// Smallest delta_c of the KKT factorisation on collocation problems: 1e-6
/// took corner90_kinematic + corner90_open from 1962 (failed) + 3000
/// (failed) iterations to 210 + 163 (see [`Settings::static_delta_c`]).
pub const COLLOCATION_STATIC_DELTA_C: f64 = 1e-6;

/// The delta_w above which delta_c shrinks in proportion on collocation
/// problems (see [`Settings::delta_c_shrink_above`]). From a primal solution
/// the first iterations of a lap's step need delta_w of 10-60, where a fixed
/// delta_c of 1e-6 left the factor a poor preconditioner: Catalunya's
/// 930-interval step from the 465-interval solution took 494 GMRES products
/// in 141 solves, 371 of them in the first 50, and 128 iterations; with the
/// shrink 245 products and 109 iterations (IPOPT: 113), Monza's step from
/// its 579-interval solution 3,226 products (127 solves inaccurate) and 245
/// iterations -> 505 (none) and 202. The lap and corner chains, whose steps
/// rarely need delta_w above 1, take about the same iterations (2,185 ->
/// 2,221; docs/solver.md).
pub const COLLOCATION_DELTA_C_SHRINK_ABOVE: f64 = 1.0;

/// After an iteration that needed delta_w > 0, the next factorisation of a
/// collocation problem starts at delta_w_last / 3 while that is at least
/// this, skipping IPOPT's delta_w = 0 trial, which fails there most of the
/// time. Over the robustness sweep (corner90_kinematic at N = 40 ... 400 and
/// the corner90 and half-circle chains): corner90_lsd's chain 126 + 99 + 37
/// -> 126 + 74 + 33 iterations and 540 -> 375 factorisations; 1e-6 and 1e-5
/// each failed or slowed one kinematic grid, 1e-3 did as well as 1e-4.
pub const COLLOCATION_PERTURB_SKIP_ZERO_ABOVE: f64 = 1e-4;

/// The most delta_w = 0 trials skipped after one with a surplus of negative
/// eigenvalues, on collocation problems (see
/// [`Settings::perturb_zero_skips_max`]). Over the 13 steps of the lap and
/// corner90 chains that try delta_w = 0 every iteration (those from a
/// solution of another model or grid) and the Catalunya lap's 930-interval
/// step from the 465-interval solution, 362 of 591 such trials failed, with
/// surpluses of 1 to 319; every one that succeeded followed a trial with a
/// surplus of at most 2. Skipping `min(d - 2, 8)` trials would have saved 234
/// of those steps' 1,132 factorisations and changed no iterate (`min(d - 1,
/// 8)`: 259, but 4 trials that would have succeeded).
pub const COLLOCATION_PERTURB_ZERO_SKIPS_MAX: usize = 8;

/// The stall test's window in the collocation preset (`Settings::stall_window`).
/// A lap's refinement step that had been sent elsewhere by a change of
/// rounding (Catalunya, 465 intervals from 233) crawled after a restoration
/// phase, the line search cutting the step in 2,075 of its 3,000 iterations
/// (88 s; ten cut steps, then watchdog trials that are not cut: about 77 of
/// every 100), where a retry from a larger barrier parameter solved it in
/// 152. Half of 100 would have stopped it at iteration 392 or so; the eight
/// reference laps and corner90's chains cut the step in at most 2 of any 100
/// consecutive iterations.
pub const COLLOCATION_STALL_WINDOW: usize = 100;

/// GMRES products allowed per KKT solve on collocation problems (the
/// general default is 10). With flexible GMRES the products are effective
/// to the last: corner90_lsd's stated step from one relaxed solution took 63
/// instead of 138 iterations at N = 1600 and 81 instead of 207 at N = 3200
/// (inaccurate solves 29 -> 1 of 234 -> 85).
pub const COLLOCATION_MAX_REFINEMENT_STEPS: usize = 20;

/// Pivots replaced in the KKT factorisation of collocation problems (see
/// [`Settings::pivot_tol`]); with 0 corner90_kinematic fails.
pub const COLLOCATION_PIVOT_TOL: f64 = 1e-12;

/// Value of a replaced pivot on collocation problems.
pub const COLLOCATION_PIVOT_DELTA: f64 = 1e-7;

impl Settings {
    /// The settings for transcribed optimal-control problems: IPOPT's
    /// defaults plus what the LDL^T of their KKT systems needs to give the
    /// right inertia (a floor on delta_c, replaced tiny pivots) and to solve
    /// accurately (more GMRES products), and the perturbation policy that
    /// saves factorisations there. `vdm solve` and the library's solve chain
    /// use exactly these; the general defaults ([`Settings::default`]) are
    /// IPOPT's and give wrong inertia on some collocation problems.
    pub fn collocation() -> Settings {
        Settings {
            static_delta_c: COLLOCATION_STATIC_DELTA_C,
            delta_c_shrink_above: COLLOCATION_DELTA_C_SHRINK_ABOVE,
            max_refinement_steps: COLLOCATION_MAX_REFINEMENT_STEPS,
            pivot_tol: COLLOCATION_PIVOT_TOL,
            pivot_delta: COLLOCATION_PIVOT_DELTA,
            perturb_skip_zero_above: COLLOCATION_PERTURB_SKIP_ZERO_ABOVE,
            perturb_zero_skips_max: COLLOCATION_PERTURB_ZERO_SKIPS_MAX,
            stall_window: COLLOCATION_STALL_WINDOW,
            ..Settings::default()
        }
    }

    /// Checks that the settings make sense; returns the name of the first bad one.
    /// (Comparisons are written so that NaN fails them.)
    #[allow(clippy::nonminimal_bool)]
    pub fn validate(&self) -> Result<(), &'static str> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.tol) {
            return Err("tol");
        }
        if !pos(self.acceptable_tol) {
            return Err("acceptable_tol");
        }
        if !(self.max_wall_time > 0.0) {
            return Err("max_wall_time");
        }
        if !(self.horizon_step_fraction > 0.0 && self.horizon_step_fraction <= 1.0) {
            return Err("horizon_step_fraction");
        }
        if !pos(self.mu_init) {
            return Err("mu_init");
        }
        if self.stall_window > 128 {
            return Err("stall_window");
        }
        if !(self.mu_linear_decrease_factor > 0.0 && self.mu_linear_decrease_factor < 1.0) {
            return Err("mu_linear_decrease_factor");
        }
        if !(self.mu_superlinear_decrease_power > 1.0 && self.mu_superlinear_decrease_power < 2.0) {
            return Err("mu_superlinear_decrease_power");
        }
        if !(self.tau_min > 0.0 && self.tau_min < 1.0) {
            return Err("tau_min");
        }
        if !(self.alpha_red_factor > 0.0 && self.alpha_red_factor < 1.0) {
            return Err("alpha_red_factor");
        }
        if !(self.bound_push > 0.0 && self.bound_frac > 0.0 && self.bound_frac <= 0.5) {
            return Err("bound_push/bound_frac");
        }
        if !(self.bound_relax_factor >= 0.0) {
            return Err("bound_relax_factor");
        }
        if !pos(self.bound_mult_init_val) {
            return Err("bound_mult_init_val");
        }
        if !pos(self.nlp_scaling_max_gradient) || !pos(self.nlp_scaling_min_value) {
            return Err("nlp_scaling_max_gradient/nlp_scaling_min_value");
        }
        if !pos(self.first_hessian_perturbation)
            || !pos(self.min_hessian_perturbation)
            || !(self.max_hessian_perturbation > self.min_hessian_perturbation)
            || !(self.perturb_inc_fact > 1.0 && self.perturb_inc_fact_first > 1.0)
            || !(self.perturb_dec_fact > 0.0 && self.perturb_dec_fact < 1.0)
        {
            return Err("hessian perturbation settings");
        }
        if !pos(self.jacobian_regularization_value) {
            return Err("jacobian_regularization_value");
        }
        if !(self.delta_c_shrink_above > 0.0) {
            return Err("delta_c_shrink_above");
        }
        if !pos(self.resto_penalty_parameter) {
            return Err("resto_penalty_parameter");
        }
        if !(self.required_infeasibility_reduction > 0.0
            && self.required_infeasibility_reduction < 1.0)
        {
            return Err("required_infeasibility_reduction");
        }
        if !(self.soc_min_step_ratio >= 0.0 && self.soc_min_step_ratio <= 1.0) {
            return Err("soc_min_step_ratio");
        }
        if !pos(self.mu_min) || !(self.mu_max > self.mu_min) {
            return Err("mu_min/mu_max");
        }
        Ok(())
    }
}
