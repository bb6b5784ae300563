//! A large sparse problem: a discretised 1-D optimal control problem with a
//! banded KKT matrix. The ignored test `time_per_iteration_scales_linearly`
//! prints the time per iteration for several sizes (docs/solver.md):
//!
//! ```text
//! cargo test -p vdm-runtime --test nlp_large -- --ignored --nocapture
//! ```
//!
//! Problem (N intervals, h = T / N, r(t) = 2 sin(2 pi t)):
//!
//! ```text
//! min  sum_i h ((x_i - r(t_i))^2 + 0.1 u_i^2)
//! s.t. x_{i+1} = x_i + h (u_i - x_i^3 / 2),  x_0 = 0,  -1.5 <= u_i <= 1.5,  |x_i| <= 3
//! ```

use std::time::Instant;

#[path = "nlp_tracking.rs"]
mod nlp_tracking;

use nlp_tracking::Tracking;
use vdm_runtime::nlp::{solve_with, Settings, Solution, Status};

fn solve(n_int: usize) -> (Solution, f64) {
    let mut p = Tracking::new(n_int);
    let t0 = Instant::now();
    let sol =
        solve_with(&mut p, &Settings::default(), None, &mut std::io::sink()).expect("valid input");
    (sol, t0.elapsed().as_secs_f64())
}

#[test]
fn the_stage_wise_ordering_solves_to_the_same_point() {
    let solve = |p: &mut Tracking| {
        solve_with(p, &Settings::default(), None, &mut std::io::sink()).expect("valid input")
    };
    let amd = solve(&mut Tracking::new(200));
    let staged = solve(&mut Tracking::new(200).with_stages());
    assert_eq!(
        (amd.status, staged.status),
        (Status::Solved, Status::Solved)
    );
    assert!((amd.objective - staged.objective).abs() <= 1e-9 * amd.objective.abs());
    let diff = amd
        .x
        .iter()
        .zip(&staged.x)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(diff < 1e-6, "solutions differ by {diff:e}");
}

#[test]
fn tracking_problem_is_solved() {
    let (sol, _) = solve(2000);
    assert_eq!(
        sol.status,
        Status::Solved,
        "after {} iterations",
        sol.iterations
    );
    assert!(sol.constraint_violation < 1e-8);
    // The control saturates where the reference is steep: bounds are active.
    let u_max = sol.x[2001..].iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(u_max > 1.49, "max |u| = {u_max}");
    // The objective converges with the mesh: compare with a coarser grid.
    let (coarse, _) = solve(1000);
    assert_eq!(coarse.status, Status::Solved);
    assert!((coarse.objective - sol.objective).abs() < 1e-2 * sol.objective.abs());
    // The adaptive barrier strategy reaches the same optimum, up to the
    // duality gap (number of bounds x final mu, about 1e-5 here).
    let mut p = Tracking::new(2000);
    let settings = Settings {
        mu_strategy: vdm_runtime::nlp::MuStrategy::Adaptive,
        ..Settings::default()
    };
    let adaptive = solve_with(&mut p, &settings, None, &mut std::io::sink()).unwrap();
    assert_eq!(adaptive.status, Status::Solved);
    assert!(
        (adaptive.objective - sol.objective).abs() < 1e-5 * sol.objective.abs().max(1.0),
        "{} vs {} ({} vs {} iterations)",
        adaptive.objective,
        sol.objective,
        adaptive.iterations,
        sol.iterations
    );
}

#[test]
#[ignore]
fn time_per_iteration_scales_linearly() {
    println!("| N | variables | constraints | iterations | total (s) | per iteration (ms) | of which eval / assembly / factorization / solves / other (ms) |");
    println!("|---|---|---|---|---|---|---|");
    for n_int in [12_500, 25_000, 50_000, 100_000, 200_000] {
        let (sol, total) = solve(n_int);
        assert_eq!(sol.status, Status::Solved);
        let it = sol.iterations.max(1) as f64;
        let t = &sol.timings;
        let ms = |d: std::time::Duration| 1e3 * d.as_secs_f64() / it;
        println!(
            "| {} | {} | {} | {} | {:.2} | {:.1} | {:.1} / {:.1} / {:.1} / {:.1} / {:.1} |",
            n_int,
            2 * n_int + 1,
            n_int + 1,
            sol.iterations,
            total,
            1e3 * total / it,
            ms(t.function_evaluations),
            ms(t.kkt_assembly),
            ms(t.factorization),
            ms(t.solves),
            ms(t.other)
        );
    }
}

#[test]
fn many_complementarity_constraints_are_solved() {
    // 1000 pairs: min sum (a_i - 1)^2 + (b_i - t_i)^2 s.t. a_i b_i <= 1e-4,
    // a, b >= 0, with targets t_i in [0.5, 1.5]: each pair ends with one
    // member near 0 (the relaxed complementarity of collocation models).
    let k = 1000;
    let t = |i: usize| 0.5 + (i as f64) / (k as f64);
    let mut p = vdm_runtime::nlp::ClosureProblem::new(2 * k, k)
        .with_start(vec![0.5; 2 * k])
        .with_bounds(vec![0.0; 2 * k], vec![f64::INFINITY; 2 * k])
        .with_constraint_bounds(vec![f64::NEG_INFINITY; k], vec![1e-4; k])
        .with_objective(
            move |x| {
                (0..k)
                    .map(|i| (x[2 * i] - 1.0).powi(2) + (x[2 * i + 1] - t(i)).powi(2))
                    .sum()
            },
            move |x, g| {
                for i in 0..k {
                    g[2 * i] = 2.0 * (x[2 * i] - 1.0);
                    g[2 * i + 1] = 2.0 * (x[2 * i + 1] - t(i));
                }
            },
        )
        .with_constraints(
            move |x, g| {
                for i in 0..k {
                    g[i] = x[2 * i] * x[2 * i + 1];
                }
            },
            (0..k).flat_map(|i| [(i, 2 * i), (i, 2 * i + 1)]).collect(),
            move |x, v| {
                for i in 0..k {
                    v[2 * i] = x[2 * i + 1];
                    v[2 * i + 1] = x[2 * i];
                }
            },
        )
        .with_hessian(
            (0..k)
                .flat_map(|i| [(2 * i, 2 * i), (2 * i + 1, 2 * i), (2 * i + 1, 2 * i + 1)])
                .collect(),
            move |_, s, l, h| {
                for i in 0..k {
                    h[3 * i] = 2.0 * s;
                    h[3 * i + 1] = l[i];
                    h[3 * i + 2] = 2.0 * s;
                }
            },
        );
    let sol = solve_with(&mut p, &Settings::default(), None, &mut std::io::sink()).unwrap();
    assert_eq!(
        sol.status,
        Status::Solved,
        "after {} iterations",
        sol.iterations
    );
    assert!(sol.constraint_violation < 1e-8);
    for i in 0..k {
        let (a, b) = (sol.x[2 * i], sol.x[2 * i + 1]);
        assert!(a.min(b) < 1e-3 && a.max(b) > 0.49, "pair {i}: {a}, {b}");
    }
}
