//! Hock-Schittkowski test problems with published optima (Hock & Schittkowski,
//! "Test Examples for Nonlinear Programming Codes", 1981), solved from the
//! published starting points. `cargo test -p vdm-runtime --test nlp_hs --
//! --ignored --nocapture hs_table` prints the iteration table of docs/solver.md.

#[path = "nlp_hs_problems.rs"]
mod nlp_hs_problems;

use nlp_hs_problems::nlp_util::TestProblem;
use nlp_hs_problems::*;
use vdm_runtime::nlp::{solve_with, MuStrategy, Settings, Solution, Status};

/// All problems of the table, in order.
fn all() -> Vec<TestProblem> {
    vec![
        hs001(),
        hs006(),
        hs007(),
        hs010(),
        hs011(),
        hs013(),
        hs014(),
        hs015(),
        hs021(),
        hs028(),
        hs028_dup(),
        hs032(),
        hs035(),
        hs038(),
        hs039(),
        hs040(),
        hs043(),
        hs046(),
        hs048(),
        hs048_dep(),
        hs065(),
        hs071(),
        hs076(),
        hs078(),
        hs079(),
    ]
}

fn run(p: &TestProblem, settings: &Settings) -> Solution {
    let mut prob = p.problem();
    // NLP_LOG=HS015 prints the iteration log of that problem (debugging aid).
    if std::env::var("NLP_LOG").is_ok_and(|v| v == p.name) {
        let s = Settings {
            print_level: vdm_runtime::nlp::PrintLevel::Iterations,
            ..settings.clone()
        };
        return solve_with(&mut prob, &s, None, &mut std::io::stdout()).expect("valid input");
    }
    solve_with(&mut prob, settings, None, &mut std::io::sink()).expect("valid input")
}

/// Settings for a problem: the defaults, except for HS013, whose cusp makes
/// the solution move with IPOPT's default bound relaxation of 1e-8: with
/// relaxed bounds the feasible set contains x1 = 1 + (2e-8)^(1/3) and the
/// optimum drops to 0.99458 (still within constr_viol_tol), so HS013 is
/// solved with `bound_relax_factor = 0`.
fn settings_for(p: &TestProblem, base: Settings) -> Settings {
    if p.name == "HS013" {
        Settings {
            bound_relax_factor: 0.0,
            ..base
        }
    } else {
        base
    }
}

fn check(p: TestProblem) {
    let sol = run(&p, &settings_for(&p, Settings::default()));
    assert_eq!(
        sol.status,
        Status::Solved,
        "{}: {:?} after {} iterations",
        p.name,
        sol.status,
        sol.iterations
    );
    let err = (sol.objective - p.f_star).abs() / p.f_star.abs().max(1.0);
    assert!(
        err <= 1e-6,
        "{}: objective {} vs published {} (rel. err {err:e})",
        p.name,
        sol.objective,
        p.f_star
    );
    assert!(
        sol.constraint_violation <= 1e-6,
        "{}: violation {}",
        p.name,
        sol.constraint_violation
    );
}

macro_rules! hs_tests {
    ($($name:ident),*) => {$(
        #[test]
        fn $name() {
            check(super::$name());
        }
    )*};
}

mod monotone {
    hs_tests!(
        hs001, hs006, hs007, hs010, hs011, hs013, hs014, hs015, hs021, hs028, hs028_dup, hs032,
        hs035, hs038, hs039, hs040, hs043, hs046, hs048, hs048_dep, hs065, hs071, hs076, hs078,
        hs079
    );
    use super::check;
}

#[test]
fn adaptive_mu_solves_the_set() {
    let settings = Settings {
        mu_strategy: MuStrategy::Adaptive,
        ..Settings::default()
    };
    for p in all() {
        let sol = run(&p, &settings_for(&p, settings.clone()));
        assert!(
            sol.status.is_success(),
            "{}: {:?} after {} iterations",
            p.name,
            sol.status,
            sol.iterations
        );
        let err = (sol.objective - p.f_star).abs() / p.f_star.abs().max(1.0);
        assert!(
            err <= 1e-6,
            "{}: objective {} vs {}",
            p.name,
            sol.objective,
            p.f_star
        );
    }
}

#[test]
fn hs071_multipliers_satisfy_kkt() {
    let sol = run(&hs071(), &Settings::default());
    assert_eq!(sol.status, Status::Solved);
    // Published solution x* = (1, 4.7429994, 3.8211503, 1.3794082).
    let xs = [1.0, 4.7429994, 3.8211503, 1.3794082];
    for (j, want) in xs.iter().enumerate() {
        assert!((sol.x[j] - want).abs() < 1e-6, "x[{j}] = {}", sol.x[j]);
    }
    // grad f + J^T lambda - z_L + z_U = 0 in user units.
    let x = &sol.x;
    let grad = [
        x[3] * (2.0 * x[0] + x[1] + x[2]),
        x[0] * x[3],
        x[0] * x[3] + 1.0,
        x[0] * (x[0] + x[1] + x[2]),
    ];
    let j0 = [
        x[1] * x[2] * x[3],
        x[0] * x[2] * x[3],
        x[0] * x[1] * x[3],
        x[0] * x[1] * x[2],
    ];
    for j in 0..4 {
        let r = grad[j] + sol.lambda[0] * j0[j] + sol.lambda[1] * 2.0 * x[j] - sol.z_lower[j]
            + sol.z_upper[j];
        assert!(r.abs() < 1e-6, "dual residual {j}: {r}");
    }
    // The inequality g0 >= 25 is active with a negative multiplier (IPOPT's sign).
    assert!(sol.lambda[0] < 0.0);
}

#[test]
fn warm_start_from_solution_converges_fast() {
    let p = hs071();
    let sol = run(&p, &Settings::default());
    let warm = sol.warm_start();
    let settings = Settings {
        mu_init: 1e-6,
        ..Settings::default()
    };
    let mut prob = p.problem();
    let again = solve_with(&mut prob, &settings, Some(&warm), &mut std::io::sink()).unwrap();
    assert_eq!(again.status, Status::Solved);
    assert!((again.objective - p.f_star).abs() < 1e-6);
    assert!(
        again.iterations < sol.iterations,
        "{} vs {}",
        again.iterations,
        sol.iterations
    );
}

#[test]
fn log_has_ipopt_columns_and_summary() {
    let mut prob = hs071().problem();
    let settings = Settings {
        print_level: vdm_runtime::nlp::PrintLevel::Iterations,
        ..Settings::default()
    };
    let mut buf: Vec<u8> = Vec::new();
    let sol = solve_with(&mut prob, &settings, None, &mut buf).unwrap();
    let text = String::from_utf8(buf).unwrap();
    assert!(text.contains(
        "iter    objective    inf_pr   inf_du lg(mu)  ||d||  lg(rg) alpha_du alpha_pr  ls"
    ));
    // One line per iteration (0..=iterations), then the summary.
    let lines = text
        .lines()
        .filter(|l| l.len() > 5 && l[..4].trim().parse::<usize>().is_ok())
        .count();
    assert_eq!(lines, sol.iterations + 1, "{text}");
    assert!(text.contains("EXIT: Solved"));
    assert!(text.contains("factorization"));
}

#[test]
#[ignore]
fn hs_table() {
    println!("| problem | n | m | iterations (monotone) | iterations (adaptive) | objective | published |");
    println!("|---|---|---|---|---|---|---|");
    for p in all() {
        let a = run(&p, &settings_for(&p, Settings::default()));
        let b = run(
            &p,
            &settings_for(
                &p,
                Settings {
                    mu_strategy: MuStrategy::Adaptive,
                    ..Settings::default()
                },
            ),
        );
        println!(
            "| {} | {} | {} | {} ({:?}) | {} ({:?}) | {:.10} | {} |",
            p.name,
            p.n(),
            p.m(),
            a.iterations,
            a.status,
            b.iterations,
            b.status,
            a.objective,
            p.f_star
        );
    }
}

#[test]
fn unreachable_tolerance_ends_with_step_too_small() {
    // tol = 1e-30 cannot be met in floating point: mu stops at mu_min and the
    // steps fall below rounding level. With the acceptable level met the
    // solve ends Acceptable; with an unreachable acceptable level too, it
    // reports StepTooSmall (IPOPT's "search direction becomes too small").
    let p = hs071();
    let sol = run(
        &p,
        &Settings {
            tol: 1e-30,
            ..Settings::default()
        },
    );
    assert_eq!(sol.status, Status::Acceptable);
    let s = Settings {
        tol: 1e-30,
        acceptable_tol: 1e-30,
        ..Settings::default()
    };
    let sol = run(&p, &s);
    assert_eq!(sol.status, Status::StepTooSmall);
    assert!((sol.objective - p.f_star).abs() < 1e-6 * p.f_star);
}

#[test]
fn acceptable_level_ends_a_slow_solve() {
    // With tol = 1e-30 and no tiny-step exit possible in 15 iterations of a
    // degenerate problem, the acceptable test (1e-6 for acceptable_iter
    // consecutive iterations) ends the solve: HS013 converges slowly.
    let p = hs013();
    let s = settings_for(
        &p,
        Settings {
            tol: 1e-30,
            acceptable_iter: 3,
            acceptable_tol: 1e-3,
            ..Settings::default()
        },
    );
    let sol = run(&p, &s);
    assert_eq!(
        sol.status,
        Status::Acceptable,
        "after {} iterations",
        sol.iterations
    );
    assert!((sol.objective - 1.0).abs() < 1e-2);
}
