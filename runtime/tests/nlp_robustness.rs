//! Problems that must be reported, not crashed on: infeasible, unbounded,
//! NaN at the start point, NaN at trial points, dependent equalities, bad
//! input, iteration and time limits.

#[path = "nlp_util.rs"]
mod nlp_util;

use nlp_util::{TestProblem, INF};
use vdm_runtime::nlp::{solve_with, ClosureProblem, NlpError, Settings, Solution, Status};

fn run(p: &mut ClosureProblem<'_>, settings: &Settings) -> Result<Solution, NlpError> {
    if std::env::var("NLP_LOG").is_ok() {
        let s = Settings {
            print_level: vdm_runtime::nlp::PrintLevel::Iterations,
            ..settings.clone()
        };
        return solve_with(p, &s, None, &mut std::io::stdout());
    }
    solve_with(p, settings, None, &mut std::io::sink())
}

#[test]
fn infeasible_problem_is_reported() {
    // x1^2 + x2^2 <= 1 and x1 + x2 >= 3 have no common point.
    let p = TestProblem {
        name: "infeasible",
        x0: vec![0.5, 0.5],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![-INF, 3.0],
        gu: vec![1.0, INF],
        obj: |x| x[0] * x[0] + x[1],
        con: |x, g| {
            g[0] = x[0] * x[0] + x[1] * x[1];
            g[1] = x[0] + x[1];
        },
        f_star: f64::NAN,
    };
    let sol = run(&mut p.problem(), &Settings::default()).unwrap();
    assert_eq!(
        sol.status,
        Status::Infeasible,
        "after {} iterations",
        sol.iterations
    );
    // The last iterate is returned: close to the least-violation point (1/sqrt2, 1/sqrt2).
    assert_eq!(sol.x.len(), 2);
    assert!(sol.constraint_violation > 0.1);
    assert!((sol.x[0] - sol.x[1]).abs() < 1e-2, "{:?}", sol.x);
}

#[test]
fn infeasible_bounds_and_equalities_are_reported() {
    // x >= 0 and x = -1 via an equality constraint.
    let mut p = ClosureProblem::new(1, 1)
        .with_start(vec![1.0])
        .with_bounds(vec![0.0], vec![INF])
        .with_constraint_bounds(vec![-1.0], vec![-1.0])
        .with_objective(|x| x[0], |_, g| g[0] = 1.0)
        .with_constraints(|x, g| g[0] = x[0], vec![(0, 0)], |_, v| v[0] = 1.0);
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert_eq!(
        sol.status,
        Status::Infeasible,
        "after {} iterations",
        sol.iterations
    );
}

#[test]
fn unbounded_problem_is_reported() {
    // min -x1 - x2 s.t. x1 - x2 = 0, x >= 0.
    let mut p = ClosureProblem::new(2, 1)
        .with_start(vec![1.0, 1.0])
        .with_bounds(vec![0.0, 0.0], vec![INF, INF])
        .with_constraint_bounds(vec![0.0], vec![0.0])
        .with_objective(|x| -x[0] - x[1], |_, g| g.copy_from_slice(&[-1.0, -1.0]))
        .with_constraints(
            |x, g| g[0] = x[0] - x[1],
            vec![(0, 0), (0, 1)],
            |_, v| v.copy_from_slice(&[1.0, -1.0]),
        );
    let sol = run(&mut p, &Settings::default()).unwrap();
    // The objective falls below -1e20 at feasible points.
    assert_eq!(sol.status, Status::Unbounded);
    assert!(sol.x[0] > 1e10);
}

#[test]
fn nan_objective_at_start_is_an_evaluation_error() {
    // f = sqrt(x - 2) - x is NaN at the start x = 1 (which is feasible for x >= 0).
    let mut p = ClosureProblem::new(1, 0)
        .with_start(vec![1.0])
        .with_bounds(vec![0.0], vec![10.0])
        .with_objective(
            |x| (x[0] - 2.0).sqrt() - x[0],
            |x, g| g[0] = 0.5 / (x[0] - 2.0).sqrt() - 1.0,
        )
        .with_hessian(vec![(0, 0)], |x, s, _, h| {
            h[0] = -0.25 * s * (x[0] - 2.0).powf(-1.5)
        });
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::EvaluationError);
    assert_eq!(sol.x, vec![1.0]);
    assert_eq!(sol.iterations, 0);
}

#[test]
fn nan_at_trial_points_cuts_the_step() {
    // min (x - 3)^2 - 4 ln(x) has its minimum at x = 1 + sqrt(5)/... : f' = 2(x-3) - 4/x = 0
    // -> x^2 - 3x - 2 = 0 -> x = (3 + sqrt 17)/2. No bounds, so full Newton steps from
    // x = 0.5 overshoot into x < 0 where ln is NaN; the solver must back off.
    let mut p = ClosureProblem::new(1, 0)
        .with_start(vec![0.05])
        .with_objective(
            |x| (x[0] - 3.0).powi(2) - 4.0 * x[0].ln(),
            |x, g| g[0] = 2.0 * (x[0] - 3.0) - 4.0 / x[0],
        )
        .with_hessian(vec![(0, 0)], |x, s, _, h| {
            h[0] = s * (2.0 + 4.0 / (x[0] * x[0]))
        });
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!(
        (sol.x[0] - (3.0 + 17f64.sqrt()) / 2.0).abs() < 1e-7,
        "{:?}",
        sol.x
    );
}

#[test]
fn dependent_equality_constraints_are_solved() {
    // min x1^2 + x2^2 + x3^2 s.t. x1 + x2 + x3 = 3 stated three times with
    // different scalings: Jacobian rank 1 of 3.
    let mut p = ClosureProblem::new(3, 3)
        .with_start(vec![0.0, 1.0, 5.0])
        .with_constraint_bounds(vec![3.0, 6.0, -3.0], vec![3.0, 6.0, -3.0])
        .with_objective(
            |x| x.iter().map(|v| v * v).sum(),
            |x, g| {
                for j in 0..3 {
                    g[j] = 2.0 * x[j];
                }
            },
        )
        .with_constraints(
            |x, g| {
                let s = x[0] + x[1] + x[2];
                g[0] = s;
                g[1] = 2.0 * s;
                g[2] = -s;
            },
            (0..3).flat_map(|i| (0..3).map(move |j| (i, j))).collect(),
            |_, v| {
                for j in 0..3 {
                    v[j] = 1.0;
                    v[3 + j] = 2.0;
                    v[6 + j] = -1.0;
                }
            },
        )
        .with_hessian(vec![(0, 0), (1, 1), (2, 2)], |_, s, _, h| {
            h.iter_mut().for_each(|v| *v = 2.0 * s)
        });
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    for j in 0..3 {
        assert!((sol.x[j] - 1.0).abs() < 1e-7);
    }
    assert!((sol.objective - 3.0).abs() < 1e-7);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let base = || {
        ClosureProblem::new(2, 1)
            .with_start(vec![0.0, 0.0])
            .with_constraint_bounds(vec![0.0], vec![1.0])
            .with_objective(|x| x[0] + x[1], |_, g| g.copy_from_slice(&[1.0, 1.0]))
    };
    let s = Settings::default();
    // Jacobian pattern entry out of range.
    let mut p = base().with_constraints(|x, g| g[0] = x[0], vec![(0, 2)], |_, v| v[0] = 1.0);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::PatternOutOfRange {
            which: "jacobian",
            ..
        })
    ));
    // Hessian pattern entry out of range.
    let mut p = base().with_hessian(vec![(5, 0)], |_, _, _, _| {});
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::PatternOutOfRange {
            which: "hessian",
            ..
        })
    ));
    // Lower bound above upper bound.
    let mut p = base().with_bounds(vec![1.0, 0.0], vec![0.0, 1.0]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidBounds {
            which: "variable",
            index: 0,
            ..
        })
    ));
    let mut p = base().with_constraint_bounds(vec![2.0], vec![1.0]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidBounds {
            which: "constraint",
            ..
        })
    ));
    // Wrong-length vectors given to the closure problem.
    let mut p = base().with_bounds(vec![0.0], vec![1.0]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidBounds { .. })
    ));
    let mut p = base().with_start(vec![0.0; 3]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidStart { .. })
    ));
    // Non-finite start, bad scaling, bad setting, no variables.
    let mut p = base().with_start(vec![f64::NAN, 0.0]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidStart { index: 0, .. })
    ));
    let mut p = base().with_scaling(Some(vec![1.0, -1.0]), None, 1.0);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::InvalidScaling {
            which: "variable scaling",
            index: 1
        })
    ));
    let bad = Settings {
        tol: -1.0,
        ..Settings::default()
    };
    assert!(matches!(
        run(&mut base(), &bad),
        Err(NlpError::InvalidSetting("tol"))
    ));
    let mut p = ClosureProblem::new(0, 0);
    assert!(matches!(run(&mut p, &s), Err(NlpError::NoVariables)));
    // A wrong warm start.
    let warm = vdm_runtime::nlp::WarmStart {
        x: vec![0.0; 2],
        lambda: vec![],
        z_lower: vec![0.0; 2],
        z_upper: vec![0.0; 2],
    };
    let r = solve_with(&mut base(), &s, Some(&warm), &mut std::io::sink());
    assert!(matches!(
        r,
        Err(NlpError::DimensionMismatch {
            what: "warm lambda",
            ..
        })
    ));
    // Stages for another number of variables.
    let mut p = base().with_stages(vec![Some(0)]);
    assert!(matches!(
        run(&mut p, &s),
        Err(NlpError::DimensionMismatch {
            what: "variable stages",
            expected: 2,
            found: 1
        })
    ));
}

#[test]
fn iteration_and_time_limits_return_the_last_iterate() {
    let rosen = || {
        ClosureProblem::new(2, 0)
            .with_start(vec![-1.2, 1.0])
            .with_objective(
                |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2),
                |x, g| {
                    g[0] = -400.0 * x[0] * (x[1] - x[0] * x[0]) - 2.0 * (1.0 - x[0]);
                    g[1] = 200.0 * (x[1] - x[0] * x[0]);
                },
            )
            .with_hessian(vec![(0, 0), (1, 0), (1, 1)], |x, s, _, h| {
                h[0] = s * (1200.0 * x[0] * x[0] - 400.0 * x[1] + 2.0);
                h[1] = s * (-400.0 * x[0]);
                h[2] = s * 200.0;
            })
    };
    let sol = run(
        &mut rosen(),
        &Settings {
            max_iter: 3,
            ..Settings::default()
        },
    )
    .unwrap();
    assert_eq!(sol.status, Status::MaxIterations);
    assert_eq!(sol.iterations, 3);
    assert!(sol.x.iter().all(|v| v.is_finite()) && sol.x != vec![-1.2, 1.0]);
    let sol = run(
        &mut rosen(),
        &Settings {
            max_wall_time: 1e-12,
            ..Settings::default()
        },
    )
    .unwrap();
    assert_eq!(sol.status, Status::MaxTime);
    let sol = run(&mut rosen(), &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!((sol.x[0] - 1.0).abs() < 1e-6 && (sol.x[1] - 1.0).abs() < 1e-6);
}

#[test]
fn user_scaling_gives_the_same_solution() {
    // HS071 with nominal-value scaling of variables and constraints.
    let mut base = nlp_util_hs071().problem();
    let plain = run(&mut base, &Settings::default()).unwrap();
    let mut scaled = nlp_util_hs071().problem().with_scaling(
        Some(vec![1.0, 0.2, 0.25, 0.7]),
        Some(vec![0.04, 0.025]),
        0.05,
    );
    let sol = run(&mut scaled, &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!((sol.objective - 17.0140173).abs() < 1e-5);
    for j in 0..4 {
        assert!((sol.x[j] - plain.x[j]).abs() < 1e-6);
        assert!((sol.z_lower[j] - plain.z_lower[j]).abs() < 1e-5);
    }
    for i in 0..2 {
        assert!(
            (sol.lambda[i] - plain.lambda[i]).abs() < 1e-5,
            "{:?} vs {:?}",
            sol.lambda,
            plain.lambda
        );
    }
}

fn nlp_util_hs071() -> TestProblem {
    TestProblem {
        name: "HS071",
        x0: vec![1.0, 5.0, 5.0, 1.0],
        xl: vec![1.0; 4],
        xu: vec![5.0; 4],
        gl: vec![25.0, 40.0],
        gu: vec![INF, 40.0],
        obj: |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        con: |x, g| {
            g[0] = x[0] * x[1] * x[2] * x[3];
            g[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
        },
        f_star: 17.0140173,
    }
}

#[test]
fn complementarity_constraint_is_handled() {
    // min (a - 1)^2 + (b - 1)^2 s.t. a * b <= 1e-4, a, b >= 0: the solution has
    // one of a, b near 0 (the kind of constraint collocation problems use).
    let mut p = ClosureProblem::new(2, 1)
        .with_start(vec![1.0, 0.9])
        .with_bounds(vec![0.0, 0.0], vec![INF, INF])
        .with_constraint_bounds(vec![-INF], vec![1e-4])
        .with_objective(
            |x| (x[0] - 1.0).powi(2) + (x[1] - 1.0).powi(2),
            |x, g| {
                g[0] = 2.0 * (x[0] - 1.0);
                g[1] = 2.0 * (x[1] - 1.0);
            },
        )
        .with_constraints(
            |x, g| g[0] = x[0] * x[1],
            vec![(0, 0), (0, 1)],
            |x, v| {
                v[0] = x[1];
                v[1] = x[0];
            },
        )
        .with_hessian(vec![(0, 0), (1, 0), (1, 1)], |_, s, l, h| {
            h[0] = 2.0 * s;
            h[1] = l[0];
            h[2] = 2.0 * s;
        });
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!(sol.x[0] * sol.x[1] <= 1e-4 + 1e-8);
    let (big, small) = if sol.x[0] > sol.x[1] {
        (sol.x[0], sol.x[1])
    } else {
        (sol.x[1], sol.x[0])
    };
    assert!((big - 1.0).abs() < 1e-3 && small < 1e-3, "{:?}", sol.x);
}

#[test]
fn fixed_variables_are_handled() {
    // min (x0 - 1)^2 + (x1 - 3)^2 with x1 fixed at 2 by its bounds, x0 + x1 <= 2.5.
    for relax in [1e-8, 0.0] {
        let mut p = ClosureProblem::new(2, 1)
            .with_start(vec![0.0, 0.0])
            .with_bounds(vec![-INF, 2.0], vec![INF, 2.0])
            .with_constraint_bounds(vec![-INF], vec![2.5])
            .with_objective(
                |x| (x[0] - 1.0).powi(2) + (x[1] - 3.0).powi(2),
                |x, g| {
                    g[0] = 2.0 * (x[0] - 1.0);
                    g[1] = 2.0 * (x[1] - 3.0);
                },
            )
            .with_constraints(
                |x, g| g[0] = x[0] + x[1],
                vec![(0, 0), (0, 1)],
                |_, v| v.copy_from_slice(&[1.0, 1.0]),
            )
            .with_hessian(vec![(0, 0), (1, 1)], |_, s, _, h| {
                h.copy_from_slice(&[2.0 * s, 2.0 * s])
            });
        let sol = run(
            &mut p,
            &Settings {
                bound_relax_factor: relax,
                ..Settings::default()
            },
        )
        .unwrap();
        assert_eq!(sol.status, Status::Solved, "relax {relax}");
        // The fixed variable is a constant of the iteration: exactly its
        // value, whatever the start, and its multipliers are the
        // Lagrangian's gradient (grad f + J^T lambda = z_L - z_U).
        assert_eq!(sol.x[1], 2.0);
        assert!((sol.x[0] - 0.5).abs() < 1e-6, "{:?}", sol.x);
        let lagrangian_gradient = 2.0 * (sol.x[1] - 3.0) + sol.lambda[0];
        assert!(
            (sol.z_lower[1] - sol.z_upper[1] - lagrangian_gradient).abs() < 1e-9
                && sol.z_lower[1].min(sol.z_upper[1]) == 0.0
                && (lagrangian_gradient + 1.0).abs() < 1e-6,
            "z_L {} z_U {} lambda {}",
            sol.z_lower[1],
            sol.z_upper[1],
            sol.lambda[0]
        );
        assert!(sol.iterations < 15, "{} iterations", sol.iterations);
    }
}

#[test]
fn all_variables_fixed_is_a_feasibility_question() {
    // With every variable fixed there is nothing to iterate on: solved
    // when the constraints hold at the fixed point, infeasible otherwise.
    for (bound, expected) in [(3.0, Status::Solved), (2.0, Status::Infeasible)] {
        let mut p = ClosureProblem::new(2, 1)
            .with_start(vec![0.0, 0.0])
            .with_bounds(vec![1.0, 2.0], vec![1.0, 2.0])
            .with_constraint_bounds(vec![-INF], vec![bound])
            .with_objective(|x| x[0] * x[1], |x, g| g.copy_from_slice(&[x[1], x[0]]))
            .with_constraints(
                |x, g| g[0] = x[0] + x[1],
                vec![(0, 0), (0, 1)],
                |_, v| v.copy_from_slice(&[1.0, 1.0]),
            )
            .with_hessian(vec![(1, 0)], |_, s, _, h| h[0] = s);
        let sol = run(&mut p, &Settings::default()).unwrap();
        assert_eq!(sol.status, expected, "g <= {bound}");
        assert_eq!((sol.x[0], sol.x[1], sol.iterations), (1.0, 2.0, 0));
        assert!((sol.objective - 2.0).abs() < 1e-15);
    }
}

#[test]
fn gradient_based_scaling_handles_a_badly_scaled_objective() {
    // HS071 with the objective multiplied by 1e6: the gradient-based scaling
    // brings the gradient back to 100 and the solve matches the original. The
    // scaled tolerance is met, but the unscaled complementarity (1e6 times
    // larger) stays just above compl_inf_tol = 1e-4 with mu at its floor, so
    // the solve ends Acceptable, as IPOPT's would.
    let mut p = TestProblem {
        obj: |x| 1e6 * (x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]),
        ..nlp_util_hs071()
    }
    .problem();
    let sol = run(&mut p, &Settings::default()).unwrap();
    assert!(sol.status.is_success(), "{:?}", sol.status);
    assert!(
        (sol.objective / 1e6 - 17.0140173).abs() < 1e-5,
        "{}",
        sol.objective
    );
    let xs = [1.0, 4.7429994, 3.8211503, 1.3794082];
    for (j, want) in xs.iter().enumerate() {
        assert!((sol.x[j] - want).abs() < 1e-6, "{:?}", sol.x);
    }
}
