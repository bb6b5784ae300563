//! The barrier policy: the initial barrier parameter of each step by where
//! it starts, the perturbation rule and the multipliers' step length of a
//! step from a solution, and the barrier parameter of a failed step's
//! second attempt.

use vdm_runtime::nlp::{AlphaForY, Settings};
use vdm_runtime::solution::{SolveStatus, Start};

/// The initial barrier parameter of each step, by where it starts, and the
/// retry of a failed step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BarrierPolicy {
    /// The user's value for every step, replacing the rest (no retry).
    pub fixed: Option<f64>,
    /// From the problem's own guess: `Settings::mu_init` (IPOPT's 0.1).
    pub from_guess: Option<f64>,
    /// From a solution of another model (a chain step or a file): the guess
    /// is near a solution, and a large mu would first push it away from its
    /// active bounds. The stated steps of corner90_lsd and corner90_open from
    /// the same relaxed solutions at N = 200 ... 1200 (22 solves) took 1227
    /// iterations with 1e-4, 869 with 1e-5, 712 with 3e-6; but with 3e-6
    /// corner90_open from the kinematic solution hit the iteration limit
    /// (1e-4: 87, 1e-5: 48).
    pub from_solution: f64,
    /// From the previous step's solution and its multipliers (the same
    /// model: a homotopy step on the same grid, or a refinement): near a
    /// solution in primal and dual. The corner90_kinematic refinements from
    /// the default guess on 31 grids took 690 / 627 / 499 / 466 / 445
    /// iterations with 1e-4 / 1e-5 / 1e-6 / 1e-7 / 1e-8; the corner90_lsd and
    /// corner90_open chains at N = 200 ... 1600 1,779 / 1,522 / 1,362 / 1,365
    /// / 1,659.
    pub from_multipliers: f64,
    /// A step from a previous solution that failed is solved once more from
    /// this (when it differs from the first attempt's): a larger barrier
    /// parameter first moves the guess away from its active bounds, a
    /// slower but surer start. With the linear algebra's rounding perturbed
    /// (GMRES stopped at 0.01 or 1 times its tolerance), corner90_lsd's
    /// cross-model step failed from 2 of 13 initial values while 1e-4 solved
    /// it in 41-61 iterations in each variant.
    pub retry: Option<f64>,
    /// The last step of a chain (a problem solved in one step among them)
    /// that started from the problem's own guess and failed is solved once
    /// more from the same guess with this initial barrier parameter (when it
    /// differs from the first attempt's). From a guess far from a solution
    /// the iterates cross regions of negative curvature where the outcome
    /// hangs on rounding: the own-model hairpin
    /// (`examples/own-model/models/hairpin.vdm`) failed from 4 of 9 starts
    /// (four schemes, five other guessed speeds) with 0.1, 2 with 1e-2, 3
    /// with 1e-3 and 3 with 1, each time from other starts, and the retry
    /// at 1e-2 solved all 4 failures of 0.1. An earlier step hands its last iterate
    /// to the next one instead: `corner90_lsd_s`'s kinematic step fails
    /// from 4 of 6 other speed profiles and its chain still ends solved,
    /// while a retry made those chains 1.2-2.6 times longer.
    pub retry_from_guess: Option<f64>,
    /// Steps from a solution of another model or a file try the exact
    /// Newton step (`delta_w = 0`) at every iteration, as IPOPT does
    /// (`Settings::perturb_skip_zero_above` infinite for them; only the
    /// trials after one with a large surplus of negative eigenvalues are
    /// skipped, `Settings::perturb_zero_skips_max`), instead of
    /// the collocation preset's skip of that trial after a large
    /// perturbation, which is for starts far from a minimum (the kinematic
    /// step from the centre line). Measured in docs/performance.md ("What
    /// was tried"): corner90_lsd's cross-model step 56 -> 40 iterations;
    /// from a lap's coarser solution, as many iterations or fewer.
    pub exact_newton_from_solution: bool,
    /// Steps from a solution (of any model, with or without its
    /// multipliers) move the constraint multipliers by the smaller of the
    /// primal and the bound multipliers' step lengths (IPOPT's `alpha_for_y
    /// = min`), not by the primal one. Near a solution the pedal
    /// complementarity `a b <= eps` has a slack at its bound whose
    /// multiplier must grow to follow its row's; with the primal step
    /// length the row's multiplier jumped by 1e3 in one iteration where
    /// the bound multiplier's step was cut to 1e-6, and Catalunya's
    /// 930-interval step crawled for 130 iterations under a Hessian
    /// regularisation of 10 to 20. Measured in docs/performance.md ("What
    /// was tried"): the eight lap chains 2,608 -> 1,683 iterations, the
    /// three corner chains 513 -> 498. From the default guess the primal
    /// step length stays: with `min` corner90's kinematic step from the
    /// centre line fails.
    pub min_multiplier_step_from_solution: bool,
}

impl Default for BarrierPolicy {
    fn default() -> Self {
        BarrierPolicy {
            fixed: None,
            from_guess: None,
            from_solution: 1e-5,
            from_multipliers: 1e-7,
            retry: Some(1e-4),
            retry_from_guess: Some(1e-2),
            exact_newton_from_solution: true,
            min_multiplier_step_from_solution: true,
        }
    }
}

impl BarrierPolicy {
    /// The first attempt's initial barrier parameter from `start`
    /// (`default` is the settings' `mu_init`).
    pub fn first(&self, start: Start, default: f64) -> f64 {
        self.fixed.unwrap_or(match start {
            Start::DefaultGuess => self.from_guess.unwrap_or(default),
            Start::Solution => self.from_solution,
            Start::SolutionAndMultipliers => self.from_multipliers,
        })
    }

    /// The settings of a step that starts from `start`: `base` with the
    /// exact Newton step tried first from a solution (see
    /// `exact_newton_from_solution`) and the multipliers' step length of a
    /// start from a solution (`min_multiplier_step_from_solution`).
    pub fn settings_for(&self, start: Start, base: &Settings) -> Settings {
        let mut s = base.clone();
        if self.exact_newton_from_solution && start == Start::Solution {
            s.perturb_skip_zero_above = f64::INFINITY;
        }
        if self.min_multiplier_step_from_solution && start != Start::DefaultGuess {
            s.alpha_for_y = AlphaForY::Min;
        }
        s
    }

    /// The barrier parameter of a second attempt at a step that started
    /// from `start` with `first` and ended with `status` (`last`: the
    /// chain's last step): from a previous solution (`retry`) or, for the
    /// last step, from the problem's own guess (`retry_from_guess`);
    /// without a fixed value, with a value that changes something, and
    /// after a failure that a different start can change (not solved or
    /// acceptable, the wall-time limit, a step too small to make progress,
    /// which ends next to a solution, nor an interruption; from the guess,
    /// nor local infeasibility or an unbounded objective).
    pub fn retry(&self, status: SolveStatus, start: Start, first: f64, last: bool) -> Option<f64> {
        let failed = !matches!(
            status,
            SolveStatus::Solved
                | SolveStatus::Acceptable
                | SolveStatus::MaxTime
                | SolveStatus::StepTooSmall
                | SolveStatus::Interrupted
        );
        // From the problem's own guess, local infeasibility and an objective
        // without bound are findings about the problem, not about the start.
        let finding = matches!(status, SolveStatus::Infeasible | SolveStatus::Unbounded);
        let mu = match start {
            Start::DefaultGuess if last && !finding => self.retry_from_guess?,
            Start::DefaultGuess => return None,
            _ => self.retry?,
        };
        (failed && self.fixed.is_none() && mu != first).then_some(mu)
    }
}

#[cfg(test)]
mod tests {
    use super::{AlphaForY, BarrierPolicy, Settings, SolveStatus as S, Start};

    #[test]
    fn steps_from_a_solution_move_the_multipliers_by_the_smaller_step() {
        let p = BarrierPolicy::default();
        let base = Settings::collocation();
        assert_eq!(base.alpha_for_y, AlphaForY::Primal);
        let from = |p: &BarrierPolicy, start| p.settings_for(start, &base).alpha_for_y;
        assert_eq!(from(&p, Start::DefaultGuess), AlphaForY::Primal);
        assert_eq!(from(&p, Start::Solution), AlphaForY::Min);
        assert_eq!(from(&p, Start::SolutionAndMultipliers), AlphaForY::Min);
        let off = BarrierPolicy {
            min_multiplier_step_from_solution: false,
            ..p
        };
        assert_eq!(from(&off, Start::Solution), AlphaForY::Primal);
    }

    #[test]
    fn only_steps_from_a_solution_try_the_exact_newton_step_every_iteration() {
        let p = BarrierPolicy::default();
        let base = Settings::collocation();
        assert!(base.perturb_skip_zero_above.is_finite());
        let from = |start| p.settings_for(start, &base).perturb_skip_zero_above;
        assert_eq!(from(Start::Solution), f64::INFINITY);
        assert_eq!(from(Start::DefaultGuess), base.perturb_skip_zero_above);
        assert_eq!(
            from(Start::SolutionAndMultipliers),
            base.perturb_skip_zero_above
        );
        let off = BarrierPolicy {
            exact_newton_from_solution: false,
            ..p
        };
        let s = off.settings_for(Start::Solution, &base);
        assert_eq!(s.perturb_skip_zero_above, base.perturb_skip_zero_above);
    }

    #[test]
    fn only_failed_steps_without_a_fixed_barrier_are_tried_again() {
        let p = BarrierPolicy::default();
        let retry = p.retry.unwrap();
        let from_guess = p.retry_from_guess.unwrap();
        for status in [
            S::MaxIterations,
            S::Stalled,
            S::RestorationFailed,
            S::Infeasible,
            S::Diverging,
            S::NumericalError,
            S::EvaluationError,
            S::Unbounded,
        ] {
            for start in [Start::Solution, Start::SolutionAndMultipliers] {
                for last in [false, true] {
                    assert_eq!(p.retry(status, start, 1e-5, last), Some(retry), "{status}");
                    // A first attempt that already used the retry's value: no repeat.
                    assert_eq!(p.retry(status, start, retry, last), None, "{status}");
                }
            }
            // From the default guess: the last step only, at its own value,
            // and not after a finding about the problem.
            let guess = Start::DefaultGuess;
            let finding = matches!(status, S::Infeasible | S::Unbounded);
            let expected = (!finding).then_some(from_guess);
            assert_eq!(p.retry(status, guess, 0.1, true), expected, "{status}");
            assert_eq!(p.retry(status, guess, from_guess, true), None);
            assert_eq!(p.retry(status, guess, 0.1, false), None);
            // With the user's mu_init: never.
            let fixed = BarrierPolicy {
                fixed: Some(1e-5),
                ..p
            };
            assert_eq!(fixed.retry(status, Start::Solution, 1e-5, true), None);
            assert_eq!(fixed.retry(status, guess, 1e-5, true), None);
            let none = BarrierPolicy {
                retry: None,
                retry_from_guess: None,
                ..p
            };
            assert_eq!(none.retry(status, Start::Solution, 1e-5, true), None);
            assert_eq!(none.retry(status, guess, 0.1, true), None);
        }
        for status in [S::Solved, S::MaxTime, S::StepTooSmall, S::Interrupted] {
            assert_eq!(
                p.retry(status, Start::Solution, 1e-5, true),
                None,
                "{status}"
            );
            assert_eq!(
                p.retry(status, Start::DefaultGuess, 0.1, true),
                None,
                "{status}"
            );
        }
    }

    #[test]
    fn the_first_barrier_parameter_follows_the_start() {
        let p = BarrierPolicy::default();
        assert_eq!(p.first(Start::DefaultGuess, 0.1), 0.1);
        assert_eq!(p.first(Start::Solution, 0.1), 1e-5);
        assert_eq!(p.first(Start::SolutionAndMultipliers, 0.1), 1e-7);
        let fixed = BarrierPolicy {
            fixed: Some(3e-3),
            ..p
        };
        assert_eq!(fixed.first(Start::SolutionAndMultipliers, 0.1), 3e-3);
    }
}
