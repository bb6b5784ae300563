//! Initial guesses: the default along a track, a coarse solution seeding a
//! fine grid, a simpler model seeding a richer one (missing names take the
//! default), and solutions written to JSON/CSV and read back.

mod collocation_util;

use collocation_util::{
    car, corner90, corner_spec, double_integrator, eq, obj, vars, Hd, TestModel,
};
use vdm_runtime::collocation::{solve, Condition, ObjectiveTerm, OcpSpec, Scheme, Transcription};
use vdm_runtime::nlp::Settings;
use vdm_runtime::solution::{interpolate, OcpSolution};

#[test]
fn default_guess_runs_along_the_centre_line() {
    let model = car();
    let track = corner90();
    let spec = corner_spec(10, Scheme::Midpoint);
    let tr = Transcription::new(&model, &spec).unwrap();
    let g = tr.trajectories_at(&tr.default_guess()).unwrap();
    assert!((g.final_time - track.length() / 20.0).abs() < 1e-12);
    let (s, w) = (g.trajectory("s").unwrap(), g.trajectory("w").unwrap());
    let (x, y, psi, v) = (
        g.trajectory("X").unwrap(),
        g.trajectory("Y").unwrap(),
        g.trajectory("psi").unwrap(),
        g.trajectory("v").unwrap(),
    );
    for k in 0..=10 {
        assert!((s[k] - track.length() * k as f64 / 10.0).abs() < 1e-9);
        assert_eq!(w[k], -4.25);
        let f = track.frame(s[k]);
        assert!(
            (x[k] - f.p[0] - w[k] * f.n[0]).abs() < 1e-12
                && (y[k] - f.p[1] - w[k] * f.n[1]).abs() < 1e-12
        );
        assert!((psi[k] - f.psi).abs() < 1e-12);
        assert_eq!(v[k], 20.0);
    }
    assert_eq!(g.status, vdm_runtime::solution::SolveStatus::NotSolved);
    // Without a track: linear between fixed end values, start values elsewhere.
    let di = double_integrator();
    let spec = OcpSpec::new("di", 4, Scheme::Trapezoidal)
        .initial("pos", Condition::Fixed(0.0))
        .terminal("pos", Condition::Fixed(1.0))
        .initial("vel", Condition::Fixed(0.5));
    let tr = Transcription::new(&di, &spec).unwrap();
    let g = tr.trajectories_at(&tr.default_guess()).unwrap();
    assert_eq!(
        g.trajectory("pos").unwrap(),
        &[0.0, 0.25, 0.5, 0.75, 1.0][..]
    );
    assert_eq!(g.trajectory("vel").unwrap(), &[0.5; 5][..]);
    assert!(g
        .trajectory("der(pos)")
        .unwrap()
        .iter()
        .all(|&d| (d - 1.0).abs() < 1e-12));
}

/// The car's corner solved on 20 midpoint intervals.
fn coarse_corner() -> OcpSolution {
    let coarse = solve(
        &car(),
        &corner_spec(20, Scheme::Midpoint),
        &Settings::default(),
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    assert_eq!(coarse.status, vdm_runtime::solution::SolveStatus::Solved);
    coarse
}

#[test]
fn coarse_solution_seeds_a_fine_grid() {
    let model = car();
    let settings = Settings::default();
    let coarse = coarse_corner();
    let cold = solve(
        &model,
        &corner_spec(80, Scheme::Midpoint),
        &settings,
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    let warm = solve(
        &model,
        &corner_spec(80, Scheme::Midpoint),
        &settings,
        Some(&coarse),
        &mut std::io::sink(),
    )
    .unwrap();
    assert_eq!(
        (cold.status.name(), warm.status.name()),
        ("solved", "solved")
    );
    assert!((cold.final_time - warm.final_time).abs() < 1e-4 * cold.final_time);
    // The seed is close to the fine solution where the default guess is
    // not: final time and path. (Whether it saves iterations is a matter of
    // the barrier's start: from the primal point alone and mu_init 0.1 the
    // counts are within the noise of rounding, 71 ... 82 against 82 cold;
    // the multipliers are what saves them, collocation_warm.rs.)
    let fine_tr = Transcription::new(&model, &corner_spec(80, Scheme::Midpoint)).unwrap();
    let default = fine_tr.trajectories_at(&fine_tr.default_guess()).unwrap();
    let seeded = fine_tr
        .trajectories_at(&fine_tr.guess_from(&coarse))
        .unwrap();
    let dist = |g: &OcpSolution| {
        let (x, y) = (g.trajectory("X").unwrap(), g.trajectory("Y").unwrap());
        let (xs, ys) = (cold.trajectory("X").unwrap(), cold.trajectory("Y").unwrap());
        let path = (0..=80).fold(0.0f64, |a, k| a.max((x[k] - xs[k]).hypot(y[k] - ys[k])));
        (
            (g.final_time - cold.final_time).abs() / cold.final_time,
            path,
        )
    };
    let ((t_seed, p_seed), (t_default, p_default)) = (dist(&seeded), dist(&default));
    assert!(
        t_seed < 0.1 * t_default && p_seed < 0.1 * p_default,
        "seed: final time off by {t_seed:e}, path by {p_seed} m; default guess: {t_default:e}, {p_default} m"
    );
    // The guess is the coarse solution interpolated in normalised time,
    // its nodes read through its points: the first node, the mean of each
    // two neighbours at their middle, the last node.
    let tr = Transcription::new(&model, &corner_spec(80, Scheme::Midpoint)).unwrap();
    let g = tr.trajectories_at(&tr.guess_from(&coarse)).unwrap();
    assert_eq!(g.final_time, coarse.final_time);
    let tc: Vec<f64> = coarse
        .trajectory("time")
        .unwrap()
        .iter()
        .map(|t| t / coarse.final_time)
        .collect();
    let tf = g.trajectory("time").unwrap();
    for name in ["X", "Y", "psi", "v", "s", "w"] {
        let (c, f) = (
            coarse.trajectory(name).unwrap(),
            g.trajectory(name).unwrap(),
        );
        let mut taus = vec![tc[0]];
        let mut vals = vec![c[0]];
        for k in 0..20 {
            taus.push(0.5 * (tc[k] + tc[k + 1]));
            vals.push(0.5 * (c[k] + c[k + 1]));
        }
        taus.push(tc[20]);
        vals.push(c[20]);
        for k in 0..=80 {
            assert!(
                (f[k] - interpolate(&taus, &vals, tf[k] / g.final_time)).abs() < 1e-9,
                "{name} at {k}"
            );
        }
    }
}

/// The double integrator with an extra state `energy`, der(energy) = u^2, start 3.
fn richer() -> TestModel {
    fn rows(v: &[Hd], _p: &[Hd]) -> Vec<Hd> {
        vec![v[0] - v[4], v[1] - v[6], v[2] - v[6].sq(), v[6].sq() * 0.5]
    }
    let mut vs = vars(&["pos", "vel", "energy"], &[], &["u"]);
    vs[5].start = 3.0;
    vs[6].lower = -1.0;
    vs[6].upper = 1.0;
    TestModel::new(
        "richer",
        (3, 0, 1),
        vs,
        vec![eq("kin"), eq("dyn"), eq("en"), obj("effort")],
        vec![],
        rows,
    )
}

#[test]
fn simpler_model_seeds_a_richer_one_through_json() {
    let spec = OcpSpec::new("rest_to_rest", 20, Scheme::Midpoint)
        .initial("pos", Condition::Fixed(0.0))
        .initial("vel", Condition::Fixed(0.0))
        .terminal("pos", Condition::Fixed(1.0))
        .terminal("vel", Condition::Fixed(0.0))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 });
    let simple = solve(
        &double_integrator(),
        &spec,
        &Settings::default(),
        None,
        &mut std::io::sink(),
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("vdm_collocation_guess_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("simple.json");
    simple.write_json(&path).unwrap();
    let back = OcpSolution::read_json(&path).unwrap();
    assert_eq!(back.trajectory("pos"), simple.trajectory("pos"));
    assert_eq!(
        (back.final_time, back.status.name(), back.nodes),
        (simple.final_time, "solved", 21)
    );
    let text = std::fs::read_to_string(&path).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    for key in [
        "problem",
        "model",
        "status",
        "final_time",
        "objective",
        "iterations",
        "solve_seconds",
        "nodes",
        "scheme",
        "trajectories",
        "units",
        "multipliers",
        "statistics",
    ] {
        assert!(json.get(key).is_some(), "key {key}");
    }
    assert_eq!(json["scheme"], "midpoint");
    assert!(json["trajectories"]["time"].is_array() && json["trajectories"]["out_sum"].is_array());
    assert!(json["multipliers"]["kin"].as_array().map(|a| a.len()) == Some(20));
    simple.write_csv(&dir.join("simple.csv")).unwrap();
    let csv = std::fs::read_to_string(dir.join("simple.csv")).unwrap();
    assert!(
        csv.starts_with("time [s],der(pos),der(vel),pos,vel,u,out_sum\n"),
        "{}",
        csv.lines().next().unwrap_or("")
    );
    assert_eq!(csv.lines().count(), 22);
    std::fs::remove_dir_all(&dir).unwrap();

    let model = richer();
    let tr = Transcription::new(&model, &spec).unwrap();
    let g = tr.trajectories_at(&tr.guess_from(&back)).unwrap();
    assert_eq!(g.trajectory("energy").unwrap(), &[3.0; 21][..]);
    let (gp, bp) = (
        g.trajectory("pos").unwrap(),
        back.trajectory("pos").unwrap(),
    );
    assert!(gp.iter().zip(bp).all(|(a, b)| (a - b).abs() < 1e-12));
    let sol = solve(
        &model,
        &spec,
        &Settings::default(),
        Some(&back),
        &mut std::io::sink(),
    )
    .unwrap();
    assert_eq!(sol.status, vdm_runtime::solution::SolveStatus::Solved);
    assert!((sol.final_time - 2.0).abs() < 1e-6);
    // The energy integrates u^2 = 1 from its free start value.
    let e = sol.trajectory("energy").unwrap();
    assert!((e[20] - e[0] - 2.0).abs() < 1e-6);
}

#[test]
fn a_midpoint_solution_seeds_through_its_points() {
    // The model at a midpoint sees only the mean of two neighbouring nodes:
    // a component alternating from node to node is invisible to it, and
    // the finer grid's guess must not carry it onto its own points.
    let model = car();
    let coarse = coarse_corner();
    let mut zigzag = coarse.clone();
    for c in zigzag.trajectories.iter_mut().filter(|c| c.name == "v") {
        for (k, v) in c.values.iter_mut().enumerate() {
            *v += if k % 2 == 0 { 0.5 } else { -0.5 };
        }
    }
    let tr = Transcription::new(&model, &corner_spec(80, Scheme::Midpoint)).unwrap();
    let (a, b) = (
        tr.trajectories_at(&tr.guess_from(&coarse)).unwrap(),
        tr.trajectories_at(&tr.guess_from(&zigzag)).unwrap(),
    );
    let (va, vb) = (a.trajectory("v").unwrap(), b.trajectory("v").unwrap());
    // Between the first and the last point of the coarse grid (tau 1/40
    // and 39/40: fine nodes 2 to 78) only the means are read.
    for k in 2..=78 {
        assert!(
            (va[k] - vb[k]).abs() < 1e-9,
            "v at node {k}: {} against {}",
            va[k],
            vb[k]
        );
    }
    // The end nodes keep their own values.
    assert!((vb[0] - va[0] - 0.5).abs() < 1e-9);
    // The derivatives at the fine points are the fine nodes' differences:
    // the relations hold exactly.
    let (t, dv) = (
        b.trajectory("time").unwrap(),
        b.at_points("der(v)").unwrap(),
    );
    for k in 0..80 {
        let h = t[k + 1] - t[k];
        assert!(
            (dv[k] * h - (vb[k + 1] - vb[k])).abs() < 1e-9 * (1.0 + vb[k].abs()),
            "interval {k}"
        );
    }
}

#[test]
fn the_rows_violated_most_are_named_with_their_place() {
    let di = double_integrator();
    let spec = OcpSpec::new("di", 4, Scheme::Trapezoidal)
        .initial("pos", Condition::Fixed(0.0))
        .terminal("pos", Condition::Fixed(1.0))
        .initial("vel", Condition::Fixed(0.5));
    let mut tr = Transcription::new(&di, &spec).unwrap();
    let mut x = tr.default_guess();
    let rows = |tr: &mut Transcription, x: &[f64]| tr.largest_violations(x, 3);
    // The default guess of this problem satisfies every row but the
    // dynamics (`der(vel)` = 0 against u = 0: those hold too).
    let before = rows(&mut tr, &x);
    let g = tr.trajectories_at(&x).unwrap();
    let pos = g.trajectory("pos").unwrap().to_vec();
    // Move `pos` at the node at t = T/2 by 1: the relations of `pos` of the
    // two intervals beside it break by 1 each, more than anything else.
    // (State nodes come first, node by node: `pos` of node 2 is entry 4.)
    x[4] = pos[2] + 1.0;
    let found = rows(&mut tr, &x);
    assert!(found.len() >= 2, "{before:?} then {found:?}");
    let t = g.final_time;
    for v in &found[..2] {
        assert_eq!(v.row, "collocation relation of `pos`", "{found:?}");
        assert_eq!(v.axis, "time");
        assert!((v.amount - 1.0).abs() < 1e-12, "{v}");
        assert!(
            (v.at - 0.375 * t).abs() < 1e-12 || (v.at - 0.625 * t).abs() < 1e-12,
            "{v}"
        );
    }
    assert!(found[0]
        .to_string()
        .starts_with("collocation relation of `pos` at time = "));
    // The initial condition, by its state.
    x[0] = 5.0;
    let found = rows(&mut tr, &x);
    assert!(
        found
            .iter()
            .any(|v| v.row == "boundary condition on `pos`" && v.at == 0.0),
        "{found:?}"
    );
}
