//! Warm starts between solves: a solution seeds its own grid exactly (point
//! values kept in the solution, through JSON too), a solve restarts from its
//! own multipliers, a coarse midpoint solution's multipliers, resampled
//! and scaled with h, approximate the fine grid's, and a step of the same
//! pattern reuses the previous step's KKT analysis with the same iterates.

mod collocation_util;

use collocation_util::{car, corner_spec};
use vdm_runtime::collocation::{solve_from, solve_from_reusing, Scheme, Transcription, WarmPoint};
use vdm_runtime::nlp::{KktReuse, Settings};
use vdm_runtime::solution::OcpSolution;

fn cold(n: usize, scheme: Scheme) -> (OcpSolution, WarmPoint) {
    let model = car();
    let r = solve_from(
        &model,
        &corner_spec(n, scheme),
        &Settings::default(),
        None,
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    assert_eq!(r.0.status, vdm_runtime::solution::SolveStatus::Solved);
    r
}

/// ||a - b|| / ||b||.
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let n: f64 = b.iter().map(|y| y * y).sum();
    (d / n).sqrt()
}

#[test]
fn a_solution_seeds_its_own_grid_exactly() {
    let model = car();
    // Midpoint only: Hermite-Simpson's and Radau's inner state nodes are not
    // in the solution (interpolated from the mesh nodes), and the
    // trapezoidal scheme has two points at each inner node (one per
    // interval, with different derivatives where the controls jump).
    {
        let scheme = Scheme::Midpoint;
        let (sol, wp) = cold(16, scheme);
        let back = OcpSolution::from_json_str(&sol.to_json_string()).unwrap();
        assert_eq!(back.points.len(), sol.points.len());
        for c in &sol.points {
            assert_eq!(
                back.at_points(&c.name),
                Some(c.values.as_slice()),
                "{}",
                c.name
            );
        }
        let tr = Transcription::new(&model, &corner_spec(16, scheme)).unwrap();
        let x = tr.guess_from(&back);
        let raw = &wp.solution().x;
        // Equal up to the clamping into the bounds (the solver relaxes them
        // by 1e-8 relative); node interpolation was off by about 1e-3.
        for (i, (a, b)) in x.iter().zip(raw).enumerate() {
            assert!(
                (a - b).abs() <= 2e-8 * b.abs().max(1.0),
                "{scheme:?}: variable {i}: guess {a} against the solution {b}"
            );
        }
    }
}

#[test]
fn a_solve_restarts_from_its_own_multipliers() {
    let model = car();
    let spec = corner_spec(30, Scheme::Midpoint);
    let (sol, wp) = cold(30, Scheme::Midpoint);
    let settings = Settings {
        mu_init: 1e-7,
        ..Settings::default()
    };
    let primal_only = solve_from(
        &model,
        &spec,
        &settings,
        Some(&sol),
        None,
        &mut std::io::sink(),
    )
    .unwrap()
    .0;
    let warm = solve_from(
        &model,
        &spec,
        &settings,
        Some(&sol),
        Some(&wp),
        &mut std::io::sink(),
    )
    .unwrap()
    .0;
    assert_eq!(warm.status, vdm_runtime::solution::SolveStatus::Solved);
    assert!((warm.final_time - sol.final_time).abs() < 1e-7 * sol.final_time);
    // Not zero: the start is pushed 1e-3 into the bounds (an active one
    // included) and mu starts above the solution's.
    assert!(
        warm.iterations < primal_only.iterations && warm.iterations < sol.iterations,
        "with multipliers {} iterations, primal alone {}, cold {}",
        warm.iterations,
        primal_only.iterations,
        sol.iterations
    );
}

#[test]
fn coarse_multipliers_approximate_the_fine_grid() {
    let model = car();
    let (coarse, wp_coarse) = cold(40, Scheme::Midpoint);
    let (_, wp_fine) = cold(80, Scheme::Midpoint);
    let mut tr = Transcription::new(&model, &corner_spec(80, Scheme::Midpoint)).unwrap();
    let x = tr.guess_from(&coarse);
    tr.set_initial_point(x).unwrap();
    let w = tr
        .warm_start(&wp_coarse)
        .expect("same model, midpoint grids");
    let fine = wp_fine.solution();
    // The model rows come first, 6 per point (one point per interval), then
    // the relations, the track and the boundary rows.
    let rows = 80 * 6;
    let (model_rows, rest) = (
        rel_diff(&w.lambda[..rows], &fine.lambda[..rows]),
        rel_diff(&w.lambda[rows..], &fine.lambda[rows..]),
    );
    assert!(
        model_rows < 0.1 && rest < 0.1,
        "multipliers resampled: relative error {model_rows} (model rows), {rest} (others)"
    );
    // Without the h scaling (coarse h = 2 fine h) the model rows' are off by 1.
    let unscaled: Vec<f64> = w.lambda[..rows].iter().map(|v| 2.0 * v).collect();
    assert!(rel_diff(&unscaled, &fine.lambda[..rows]) > 0.5);
    // Another scheme refines from the primal guess alone.
    let tr_hs = Transcription::new(&model, &corner_spec(80, Scheme::HermiteSimpson)).unwrap();
    assert!(tr_hs.warm_start(&wp_coarse).is_none());
    // And the multipliers save iterations on the fine grid.
    let settings = Settings {
        mu_init: 1e-7,
        ..Settings::default()
    };
    let spec = corner_spec(80, Scheme::Midpoint);
    let run = |warm: Option<&WarmPoint>| {
        solve_from(
            &model,
            &spec,
            &settings,
            Some(&coarse),
            warm,
            &mut std::io::sink(),
        )
        .unwrap()
        .0
    };
    let (with, without) = (run(Some(&wp_coarse)), run(None));
    assert_eq!(with.status, vdm_runtime::solution::SolveStatus::Solved);
    assert!(
        with.iterations < without.iterations,
        "with multipliers {} iterations, primal alone {}",
        with.iterations,
        without.iterations
    );
}

#[test]
fn a_kept_kkt_analysis_gives_the_same_iterates() {
    let model = car();
    let spec = corner_spec(16, Scheme::Midpoint);
    let settings = Settings::default();
    let sink = &mut std::io::sink();
    let mut reuse = KktReuse::new();
    let (first, wp) =
        solve_from_reusing(&model, &spec, &settings, None, None, &mut reuse, sink).unwrap();
    assert_eq!(reuse.hits(), 0);
    // The same problem again from the first solution: the kept system is
    // reused, and the solve is the one a new analysis gives.
    let again = |reuse: &mut KktReuse, sink: &mut std::io::Sink| {
        solve_from_reusing(
            &model,
            &spec,
            &settings,
            Some(&first),
            Some(&wp),
            reuse,
            sink,
        )
        .unwrap()
    };
    let (reused, raw_reused) = again(&mut reuse, sink);
    assert_eq!(reuse.hits(), 1);
    let (fresh, raw_fresh) = again(&mut KktReuse::new(), sink);
    assert_eq!(reused.iterations, fresh.iterations);
    assert_eq!(raw_reused.solution().x, raw_fresh.solution().x);
    assert_eq!(reused.final_time, fresh.final_time);
    // Another grid has another pattern: nothing is reused.
    let other = corner_spec(20, Scheme::Midpoint);
    let (sol, _) =
        solve_from_reusing(&model, &other, &settings, None, None, &mut reuse, sink).unwrap();
    assert_eq!(sol.status, vdm_runtime::solution::SolveStatus::Solved);
    assert_eq!(reuse.hits(), 1);
}
