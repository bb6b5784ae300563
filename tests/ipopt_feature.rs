//! The `ipopt` feature: IPOPT solves vdm's own NLPs (through the `Problem`
//! trait) to their known optima, and agrees with vdm's solver on a
//! collocation problem and on a car problem solved by `vdm solve`.
//! Compiled only with `--features ipopt` (needs the system IPOPT library).
#![cfg(feature = "ipopt")]

#[path = "../runtime/tests/collocation_util.rs"]
mod collocation_util;

use std::path::PathBuf;
use std::process::Command;

use vdm_runtime::collocation::{Condition, ObjectiveTerm, OcpSpec, Scheme, Transcription};
use vdm_runtime::nlp::{self, ipopt, ClosureProblem, Settings, Status};

/// HS071: min x1 x4 (x1 + x2 + x3) + x3, x1 x2 x3 x4 >= 25,
/// sum x_i^2 = 40, 1 <= x <= 5, from (1, 5, 5, 1).
fn hs071<'a>() -> ClosureProblem<'a> {
    let jac_pattern = (0..2)
        .flat_map(|r| (0..4).map(move |c| (r, c)))
        .collect::<Vec<_>>();
    let hess_pattern = (0..4)
        .flat_map(|r| (0..=r).map(move |c| (r, c)))
        .collect::<Vec<_>>();
    ClosureProblem::new(4, 2)
        .with_bounds(vec![1.0; 4], vec![5.0; 4])
        .with_constraint_bounds(vec![25.0, 40.0], vec![f64::INFINITY, 40.0])
        .with_start(vec![1.0, 5.0, 5.0, 1.0])
        .with_objective(
            |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
            |x, g| {
                g[0] = x[3] * (2.0 * x[0] + x[1] + x[2]);
                g[1] = x[0] * x[3];
                g[2] = x[0] * x[3] + 1.0;
                g[3] = x[0] * (x[0] + x[1] + x[2]);
            },
        )
        .with_constraints(
            |x, g| {
                g[0] = x[0] * x[1] * x[2] * x[3];
                g[1] = x.iter().map(|v| v * v).sum();
            },
            jac_pattern,
            |x, v| {
                v[0] = x[1] * x[2] * x[3];
                v[1] = x[0] * x[2] * x[3];
                v[2] = x[0] * x[1] * x[3];
                v[3] = x[0] * x[1] * x[2];
                for i in 0..4 {
                    v[4 + i] = 2.0 * x[i];
                }
            },
        )
        .with_hessian(hess_pattern, |x, s, l, h| {
            // Lower triangle row by row: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) ... (3,3).
            h[0] = s * 2.0 * x[3] + l[1] * 2.0;
            h[1] = s * x[3] + l[0] * x[2] * x[3];
            h[2] = l[1] * 2.0;
            h[3] = s * x[3] + l[0] * x[1] * x[3];
            h[4] = l[0] * x[0] * x[3];
            h[5] = l[1] * 2.0;
            h[6] = s * (2.0 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
            h[7] = s * x[0] + l[0] * x[0] * x[2];
            h[8] = s * x[0] + l[0] * x[0] * x[1];
            h[9] = l[1] * 2.0;
        })
}

#[test]
fn ipopt_solves_hs071_to_its_known_optimum() {
    let mut p = hs071();
    let sol = ipopt::solve_with(&mut p, &Settings::default(), None, &mut std::io::sink()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!(
        (sol.objective - 17.014_017_29).abs() < 1e-6,
        "{}",
        sol.objective
    );
    let x_star = [1.0, 4.742_999_64, 3.821_149_98, 1.379_408_29];
    for (x, e) in sol.x.iter().zip(x_star) {
        assert!((x - e).abs() < 1e-6, "{:?}", sol.x);
    }
    // Multipliers in vdm's convention (grad f + J^T lambda - z_L + z_U = 0),
    // the same as vdm's own solver returns.
    let mut q = hs071();
    let own = nlp::solve_with(&mut q, &Settings::default(), None, &mut std::io::sink()).unwrap();
    for (a, b) in sol.lambda.iter().zip(&own.lambda) {
        assert!((a - b).abs() < 1e-5, "{:?} vs {:?}", sol.lambda, own.lambda);
    }
    assert!(
        sol.dual_infeasibility < 1e-6 && sol.constraint_violation < 1e-6,
        "dual {} viol {}",
        sol.dual_infeasibility,
        sol.constraint_violation
    );
    assert!(
        sol.iterations > 3 && sol.iterations < 30,
        "{}",
        sol.iterations
    );
    assert!(sol.objective_evaluations > 0 && sol.constraint_evaluations > 0);
    assert!(sol.timings.function_evaluations <= sol.timings.total);
}

#[test]
fn ipopt_reports_the_iteration_limit() {
    let mut p = hs071();
    let settings = Settings {
        max_iter: 2,
        ..Settings::default()
    };
    let sol = ipopt::solve_with(&mut p, &settings, None, &mut std::io::sink()).unwrap();
    assert_eq!(sol.status, Status::MaxIterations);
    assert_eq!(sol.iterations, 2);
}

#[test]
fn ipopt_and_vdm_agree_on_the_minimum_time_double_integrator() {
    let model = collocation_util::double_integrator();
    let spec = OcpSpec::new("min_time", 20, Scheme::Trapezoidal)
        .initial("pos", Condition::Fixed(0.0))
        .initial("vel", Condition::Fixed(0.0))
        .terminal("pos", Condition::Fixed(1.0))
        .terminal("vel", Condition::Fixed(0.0))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 });
    let mut tr = Transcription::new(&model, &spec).unwrap();
    let raw = ipopt::solve_with(&mut tr, &Settings::default(), None, &mut std::io::sink()).unwrap();
    assert_eq!(raw.status, Status::Solved);
    let sol = tr.solution(&raw).unwrap();
    assert_eq!(sol.status, vdm::SolveStatus::Solved);
    assert!(
        (sol.final_time - 2.0).abs() < 1e-6,
        "T = {}",
        sol.final_time
    );
    let u = sol.trajectory("u").unwrap();
    assert!(u[..10].iter().all(|&v| (v - 1.0).abs() < 1e-4), "{u:?}");
    assert!(u[10..].iter().all(|&v| (v + 1.0).abs() < 1e-4), "{u:?}");
    let mut tr2 = Transcription::new(&model, &spec).unwrap();
    let (own, _) = tr2
        .solve(&Settings::default(), &mut std::io::sink())
        .unwrap();
    assert!((own.final_time - sol.final_time).abs() < 1e-6);
}

fn vdm_solve(problem: &str, solver: &str) -> serde_json::Value {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!(
        "vdm-ipopt-{}-{problem}-{solver}.json",
        std::process::id()
    ));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            root.join("models/halfcircle.vdm").to_str().unwrap(),
            "--problem",
            problem,
            "--quiet",
            "--solver",
            solver,
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{solver}: {}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

#[test]
fn ipopt_and_vdm_agree_on_the_half_circle() {
    let own = vdm_solve("halfcircle_linear_40", "vdm");
    let ip = vdm_solve("halfcircle_linear_40", "ipopt");
    assert_eq!(ip["status"], "solved");
    let (a, b) = (
        own["final_time"].as_f64().unwrap(),
        ip["final_time"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-6 * a, "vdm T = {a}, IPOPT T = {b}");
    let (fa, fb) = (
        own["objective"].as_f64().unwrap(),
        ip["objective"].as_f64().unwrap(),
    );
    assert!((fa - fb).abs() < 1e-6 * fa.abs(), "{fa} vs {fb}");
}
