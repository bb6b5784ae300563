//! Globalisation: the restoration phase (Waechter-Biegler example), second-
//! order corrections (Maratos example) and the watchdog.

use vdm_runtime::nlp::{solve_with, ClosureProblem, Settings, Solution, Status};

const INF: f64 = f64::INFINITY;

/// The Waechter-Biegler (2000) example: min x1 s.t. x1^2 - x2 - 1 = 0,
/// x1 - x3 - 0.5 = 0, x2, x3 >= 0 (solution (1, 0, 0.5)).
fn waechter_biegler(x0: Vec<f64>) -> ClosureProblem<'static> {
    ClosureProblem::new(3, 2)
        .with_start(x0)
        .with_bounds(vec![-INF, 0.0, 0.0], vec![INF; 3])
        .with_constraint_bounds(vec![0.0, 0.0], vec![0.0, 0.0])
        .with_objective(|x| x[0], |_, g| g.copy_from_slice(&[1.0, 0.0, 0.0]))
        .with_constraints(
            |x, g| {
                g[0] = x[0] * x[0] - x[1] - 1.0;
                g[1] = x[0] - x[2] - 0.5;
            },
            vec![(0, 0), (0, 1), (1, 0), (1, 2)],
            |x, v| v.copy_from_slice(&[2.0 * x[0], -1.0, 1.0, -1.0]),
        )
        .with_hessian(vec![(0, 0)], |_, _, l, h| h[0] = 2.0 * l[0])
}

fn solve_logged(p: &mut ClosureProblem<'_>) -> (Solution, String) {
    let settings = Settings {
        print_level: vdm_runtime::nlp::PrintLevel::Iterations,
        ..Settings::default()
    };
    let mut log = Vec::new();
    let sol = solve_with(p, &settings, None, &mut log).unwrap();
    (sol, String::from_utf8(log).unwrap())
}

#[test]
fn restoration_phase_recovers_from_a_blocked_line_search() {
    // From (-0.5, 0.5, 0.5) the Newton steps are blocked by x2, x3 >= 0 (the
    // failure mode of Waechter & Biegler 2000); the restoration phase moves
    // to a point the filter accepts and the solve then converges.
    let (sol, text) = solve_logged(&mut waechter_biegler(vec![-0.5, 0.5, 0.5]));
    assert_eq!(sol.status, Status::Solved, "{text}");
    assert!(
        (sol.x[0] - 1.0).abs() < 1e-7 && sol.x[1].abs() < 1e-7 && (sol.x[2] - 0.5).abs() < 1e-7,
        "{:?}",
        sol.x
    );
    assert!(
        text.lines().any(|l| l.get(4..5) == Some("r")),
        "no restoration iterations:\n{text}"
    );
}

#[test]
fn waechter_biegler_from_published_start_reports_local_infeasibility() {
    // From the published start (-2, 1, 1) the iterates are drawn to
    // (-1, 0, 0), a strict local minimiser of the l1 infeasibility over
    // x2, x3 >= 0 (nearby |c1| + |c2| >= 1.5 + |x1 + 1|), which the
    // restoration phase (an l1 problem) converges to: the solver must say so
    // instead of looping or crashing.
    let (sol, text) = solve_logged(&mut waechter_biegler(vec![-2.0, 1.0, 1.0]));
    assert_eq!(sol.status, Status::Infeasible, "{text}");
    assert!((sol.x[0] + 1.0).abs() < 1e-6, "{:?}", sol.x);
    assert!((sol.constraint_violation - 1.5).abs() < 1e-6);
}

#[test]
fn maratos_example_converges_fast_with_second_order_corrections() {
    // Powell's example of the Maratos effect: min 2 (x1^2 + x2^2 - 1) - x1
    // s.t. x1^2 + x2^2 = 1, solution (1, 0). Full Newton steps from points on
    // the circle increase both f and the violation; without a second-order
    // correction (or watchdog) the step would be cut back at every iteration.
    let t = 0.3f64;
    let mut p = ClosureProblem::new(2, 1)
        .with_start(vec![t.cos(), t.sin()])
        .with_constraint_bounds(vec![1.0], vec![1.0])
        .with_objective(
            |x| 2.0 * (x[0] * x[0] + x[1] * x[1] - 1.0) - x[0],
            |x, g| {
                g[0] = 4.0 * x[0] - 1.0;
                g[1] = 4.0 * x[1];
            },
        )
        .with_constraints(
            |x, g| g[0] = x[0] * x[0] + x[1] * x[1],
            vec![(0, 0), (0, 1)],
            |x, v| {
                v[0] = 2.0 * x[0];
                v[1] = 2.0 * x[1];
            },
        )
        .with_hessian(vec![(0, 0), (1, 1)], |_, s, l, h| {
            h[0] = 4.0 * s + 2.0 * l[0];
            h[1] = 4.0 * s + 2.0 * l[0];
        });
    let (sol, text) = solve_logged(&mut p);
    assert_eq!(sol.status, Status::Solved, "{text}");
    assert!((sol.x[0] - 1.0).abs() < 1e-7 && sol.x[1].abs() < 1e-7);
    assert!(sol.iterations <= 10, "{text}");
    // Every accepted step is a full step (possibly corrected): no shortening.
    for l in text
        .lines()
        .skip(2)
        .filter(|l| l.len() > 70 && l[..4].trim().parse::<usize>().is_ok())
    {
        let alpha_pr: f64 = l
            .split_whitespace()
            .nth(8)
            .unwrap()
            .trim_end_matches(char::is_alphabetic)
            .parse()
            .unwrap();
        assert!(
            alpha_pr == 0.0 || alpha_pr == 1.0,
            "shortened step: {l}\n{text}"
        );
    }
}

#[test]
fn watchdog_steps_are_taken_and_the_solve_still_converges() {
    // Rosenbrock from (-1.2, 1) needs backtracking; with the watchdog
    // triggered after every shortened step it takes unconditional trial steps
    // ('w' in the log) and must still converge to (1, 1).
    let mut p = ClosureProblem::new(2, 0)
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
        });
    let settings = Settings {
        print_level: vdm_runtime::nlp::PrintLevel::Iterations,
        watchdog_shortened_iter_trigger: 1,
        ..Settings::default()
    };
    let mut log = Vec::new();
    let sol = solve_with(&mut p, &settings, None, &mut log).unwrap();
    let text = String::from_utf8(log).unwrap();
    assert_eq!(sol.status, Status::Solved, "{text}");
    assert!((sol.x[0] - 1.0).abs() < 1e-7 && (sol.x[1] - 1.0).abs() < 1e-7);
    assert!(
        text.lines().any(|l| l.contains("w ")),
        "watchdog not used:\n{text}"
    );
}

mod collocation_util;

/// The tag of each iteration line of a log (the letter after alpha_pr) and
/// whether the line is a restoration iteration.
fn step_tags(text: &str) -> Vec<(char, bool)> {
    text.lines()
        .filter(|l| l.len() > 70 && l[..4].trim().parse::<usize>().is_ok())
        .filter_map(|l| {
            let alpha_pr = l.split_whitespace().nth(8)?;
            let tag = alpha_pr.chars().last().filter(|c| c.is_alphabetic())?;
            Some((tag, l.get(4..5) == Some("r")))
        })
        .collect()
}

#[test]
fn soft_restoration_steps_come_before_the_restoration_phase() {
    // The corner on 80 intervals from the 20-interval solution, its nodes
    // and point values interpolated as they are (the solution labelled as
    // of another scheme: a midpoint solution is read through its points,
    // a start from which this solve never needs a restoration): the line
    // search fails early; IPOPT's soft restoration takes full steps that
    // reduce the primal-dual error ('s') before any restoration iteration,
    // and the solve ends where the one without them does.
    use collocation_util::{car, corner_spec};
    use vdm_runtime::collocation::{solve, Scheme};
    let model = car();
    let mut coarse = solve(
        &model,
        &corner_spec(20, Scheme::Midpoint),
        &Settings::default(),
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    coarse.scheme = Scheme::Trapezoidal;
    let run = |max_soft_resto_iters: usize| {
        let settings = Settings {
            print_level: vdm_runtime::nlp::PrintLevel::Iterations,
            max_soft_resto_iters,
            ..Settings::default()
        };
        let mut log = Vec::new();
        let sol = solve(
            &model,
            &corner_spec(80, Scheme::Midpoint),
            &settings,
            Some(&coarse),
            &mut log,
        )
        .unwrap();
        (sol, String::from_utf8(log).unwrap())
    };
    let ((soft, soft_log), (plain, plain_log)) = (run(10), run(0));
    assert_eq!(
        (soft.status.name(), plain.status.name()),
        ("solved", "solved")
    );
    assert!((soft.final_time - plain.final_time).abs() < 1e-6 * plain.final_time);
    let tags = step_tags(&soft_log);
    let first_soft = tags.iter().position(|t| t.0 == 's' || t.0 == 'S');
    let first_resto = tags.iter().position(|t| t.1);
    assert!(
        first_soft.is_some(),
        "no soft restoration step:\n{soft_log}"
    );
    assert!(
        first_resto.is_none_or(|r| first_soft < Some(r)),
        "restoration before the soft restoration:\n{soft_log}"
    );
    assert!(
        step_tags(&plain_log)
            .iter()
            .all(|t| t.0 != 's' && t.0 != 'S'),
        "soft steps with max_soft_resto_iters = 0:\n{plain_log}"
    );
}

/// min x + 1/x from x = 3, with x declared positive but not bounded: the
/// Newton step there (to x = -9, where the objective is lower still) leaves
/// the domain, so the step is cut short of zero and the solve reaches the
/// minimum x = 1 without ever evaluating at x <= 0. Without the
/// declaration the same solve steps through zero.
fn reciprocal(positive: bool, evaluated: &std::cell::Cell<f64>) -> (Solution, f64) {
    let mut p = ClosureProblem::new(1, 0)
        .with_start(vec![3.0])
        .with_objective(
            |x| {
                evaluated.set(evaluated.get().min(x[0]));
                x[0] + 1.0 / x[0]
            },
            |x, g| g[0] = 1.0 - 1.0 / (x[0] * x[0]),
        )
        .with_hessian(vec![(0, 0)], |x, s, _, h| h[0] = s * 2.0 / x[0].powi(3));
    if positive {
        p = p.with_positive(vec![0]);
    }
    let sol = solve_with(&mut p, &Settings::default(), None, &mut std::io::sink()).unwrap();
    (sol, evaluated.get())
}

#[test]
fn a_positive_variable_stays_positive_without_a_bound() {
    let lowest = std::cell::Cell::new(f64::INFINITY);
    let (sol, min_x) = reciprocal(true, &lowest);
    assert_eq!(sol.status, Status::Solved);
    assert!((sol.x[0] - 1.0).abs() < 1e-8, "x = {}", sol.x[0]);
    assert!(min_x > 0.0, "evaluated at x = {min_x}");
    let lowest = std::cell::Cell::new(f64::INFINITY);
    let (_, min_x) = reciprocal(false, &lowest);
    assert!(min_x < 0.0, "without the declaration: lowest x {min_x}");
}
