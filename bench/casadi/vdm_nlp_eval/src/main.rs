//! vdm_nlp_eval: vdm's transcribed NLP of a problem (the compiled model when it
//! matches the file, else the interpreter, as `vdm solve` chooses), built as
//! `vdm solve` builds its last step (default parameters), for the element-wise
//! checks of bench/casadi (nlp_check.py, lap.py).
//!
//! ```text
//! vdm_nlp_eval [--nodes N] FILE.vdm PROBLEM POINTS.json [GUESS.json] > out.json
//! vdm_nlp_eval --export [--nodes N] FILE.vdm PROBLEM [GUESS.json] > consts.json
//! vdm_nlp_eval --solve [--nodes N] [--mu-init MU] [--max-iter K] [--x-out X.json]
//!     [--out SOL.json] [--setting NAME=VALUE ...] FILE.vdm PROBLEM GUESS.json > stats.json
//! ```
//!
//! Evaluate (the default): bounds, scaling, start point and, at every point
//! of POINTS.json (`{"points": [[x...], ...], "lambda": [...]}`, lambda
//! optional), f, grad f, g, J and the Hessian of the Lagrangian. The start
//! point is guess_from(GUESS.json), else the default guess.
//!
//! `--export`: what the spatial formulation holds fixed, for lap.py to build
//! the NLP from: the grid, the centre line's curvature, heading and point at
//! every collocation point (the held inputs), the track's offset bounds and
//! curvature at every state node, the track length; the model's variables and
//! rows with their bounds and nominals, the parameters, and the start point.
//!
//! `--solve`: vdm's solver on that transcription from guess_from(GUESS.json),
//! with `vdm solve`'s settings (`Settings::collocation()` as the chain sets
//! it for a step from a solution, `BarrierPolicy::settings_for`; max_iter
//! 3000, monotone mu, initial mu 1e-5 as `vdm solve --guess` from a solution
//! of another grid). `--setting NAME=VALUE` changes one of the preset's
//! values after that (for experiments; `alpha_for_y_min` and
//! `mu_strategy_adaptive` take 0 or 1). Prints the solve's iterations, status, objective, final
//! time, the wall time of the solver call alone and with the transcription, and the
//! solver's counts and times of factorisations, KKT solves and refinement products;
//! `--x-out` writes the raw last iterate (and multipliers).
use std::time::Instant;

use serde_json::{json, Value};
use vdm_runtime::collocation::{status_name, FinalTime, OcpSpec, Transcription};
use vdm_runtime::model::{Model, RowKind};
use vdm_runtime::nlp::{self, PrintLevel, Problem, Settings};
use vdm_runtime::solution::OcpSolution;

struct Args {
    mode: &'static str,
    nodes: Option<usize>,
    mu_init: f64,
    max_iter: usize,
    x_out: Option<String>,
    out: Option<String>,
    /// `--setting NAME=VALUE`: a collocation-preset setting changed.
    settings: Vec<(String, f64)>,
    pos: Vec<String>,
}

fn args() -> Args {
    let mut a = Args {
        mode: "eval",
        nodes: None,
        mu_init: 1e-5,
        max_iter: 3000,
        x_out: None,
        out: None,
        settings: Vec::new(),
        pos: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(s) = it.next() {
        let mut val = || it.next().expect("a value after an option");
        match s.as_str() {
            "--export" => a.mode = "export",
            "--solve" => a.mode = "solve",
            "--nodes" => a.nodes = Some(val().parse().expect("--nodes N")),
            "--mu-init" => a.mu_init = val().parse().expect("--mu-init MU"),
            "--max-iter" => a.max_iter = val().parse().expect("--max-iter K"),
            "--x-out" => a.x_out = Some(val()),
            "--out" => a.out = Some(val()),
            "--setting" => {
                let v = val();
                let (k, x) = v.split_once('=').expect("--setting NAME=VALUE");
                a.settings
                    .push((k.to_string(), x.parse().expect("a number")));
            }
            _ => a.pos.push(s),
        }
    }
    a
}

fn num(v: f64) -> Value {
    if v.is_finite() {
        json!(v)
    } else {
        json!(v.to_string())
    }
}

fn arr(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|&x| num(x)).collect())
}

fn read_vec(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// The model and spec of `problem` in `file` as `vdm solve` builds its last step.
fn load(file: &str, problem: &str, nodes: Option<usize>) -> (Box<dyn Model>, OcpSpec, String) {
    let checked = vdm_dsl::check_files(&[std::path::PathBuf::from(file)]);
    let p = checked.program.expect("program");
    let pi = p
        .problems
        .iter()
        .position(|q| q.name == problem)
        .expect("problem");
    let pr = &p.problems[pi];
    let params = vdm::problem::parameter_values(&p, pr, None).unwrap();
    let spec = vdm::problem::ocp_spec(&p, pr, &params, nodes, None).unwrap();
    let (model, how) = vdm::load::model_for(&p, pi, &vdm_models::Models, false).unwrap();
    (model, spec, how.to_string())
}

/// The synopsis of the module docs, printed for too few arguments.
const USAGE: &str = "usage:
  vdm_nlp_eval [--nodes N] FILE.vdm PROBLEM POINTS.json [GUESS.json] > out.json
  vdm_nlp_eval --export [--nodes N] FILE.vdm PROBLEM [GUESS.json] > consts.json
  vdm_nlp_eval --solve [--nodes N] [--mu-init MU] [--max-iter K] [--x-out X.json]
      [--out SOL.json] [--setting NAME=VALUE ...] FILE.vdm PROBLEM GUESS.json > stats.json";

fn main() {
    let a = args();
    let needed = if a.mode == "export" { 2 } else { 3 };
    if a.pos.len() < needed {
        eprintln!("{USAGE}");
        std::process::exit(64);
    }
    let (model, spec, how) = load(&a.pos[0], &a.pos[1], a.nodes);
    let t_build = Instant::now();
    let mut tr = Transcription::new(model.as_ref(), &spec).unwrap();
    let guess_file = match a.mode {
        "eval" => a.pos.get(3),
        _ => a.pos.get(2),
    };
    if let Some(f) = guess_file {
        let g = OcpSolution::read_json(std::path::Path::new(f)).unwrap();
        let x = tr.guess_from(&g);
        tr.set_initial_point(x).unwrap();
    }
    let build_s = t_build.elapsed().as_secs_f64();
    match a.mode {
        "export" => export(&tr, model.as_ref(), &spec, &how),
        "solve" => solve(&mut tr, &spec, &a, &how, build_s),
        _ => evaluate(&mut tr, &a.pos[2], &how),
    }
}

fn evaluate(tr: &mut Transcription, points: &str, how: &str) {
    let (n, mm) = (tr.num_variables(), tr.num_constraints());
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    tr.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; mm], vec![0.0; mm]);
    tr.constraint_bounds(&mut gl, &mut gu);
    let mut x0 = vec![0.0; n];
    tr.initial_point(&mut x0);
    let jp = tr.jacobian_pattern();
    let hp = tr.hessian_pattern();
    let pts: Value = serde_json::from_str(&std::fs::read_to_string(points).unwrap()).unwrap();
    let lam: Vec<f64> = match pts.get("lambda") {
        Some(l) => read_vec(l),
        None => (0..mm).map(|i| 1.0 + 1e-3 * i as f64).collect(),
    };
    let mut evals = Vec::new();
    for pt in pts["points"].as_array().unwrap() {
        let x = read_vec(pt);
        let f = tr.objective(&x).unwrap();
        let mut gr = vec![0.0; n];
        tr.gradient(&x, &mut gr).unwrap();
        let mut g = vec![0.0; mm];
        tr.constraints(&x, &mut g).unwrap();
        let mut jv = vec![0.0; jp.len()];
        tr.jacobian_values(&x, &mut jv).unwrap();
        let mut hv = vec![0.0; hp.len()];
        tr.hessian_values(&x, 1.0, &lam, &mut hv).unwrap();
        evals.push(
            json!({"f": f, "grad": arr(&gr), "g": arr(&g), "jac": arr(&jv), "hess": arr(&hv)}),
        );
    }
    let out = json!({
        "model": how, "n": n, "m": mm,
        "x_lower": arr(&xl), "x_upper": arr(&xu), "g_lower": arr(&gl), "g_upper": arr(&gu),
        "x_scale": arr(&tr.variable_scaling().unwrap()), "g_scale": arr(&tr.constraint_scaling().unwrap()),
        "x0": arr(&x0), "lambda": arr(&lam), "points": pts["points"].clone(),
        "jac_pattern": jp.iter().map(|&(r, c)| json!([r, c])).collect::<Vec<_>>(),
        "hess_pattern": hp.iter().map(|&(r, c)| json!([r, c])).collect::<Vec<_>>(),
        "evals": evals,
    });
    println!("{}", out);
}

fn export(tr: &Transcription, model: &dyn Model, spec: &OcpSpec, how: &str) {
    let sp = spec
        .spatial
        .as_ref()
        .expect("--export is for the spatial formulation");
    let info = model.info();
    let nf = spec.intervals as f64;
    // The midpoint grid (runtime/src/collocation/grid.rs): nodes at the
    // mesh's positions (k/N on equal intervals), points half way between,
    // in s = s0 + tau * length.
    let FinalTime::Fixed(len) = spec.final_time else {
        panic!("the spatial formulation has a fixed horizon")
    };
    let sn_tau: Vec<f64> = match &spec.mesh {
        Some(m) => m.clone(),
        None => (0..spec.intervals)
            .map(|k| k as f64 / nf)
            .chain(std::iter::once(1.0))
            .collect(),
    };
    let pt_tau: Vec<f64> = sn_tau.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let at = |tau: &[f64]| -> Vec<f64> { tau.iter().map(|t| sp.s0 + t * len).collect() };
    let (s_sn, s_pt) = (at(&sn_tau), at(&pt_tau));
    let frames: Vec<_> = s_pt.iter().map(|&s| sp.track.frame(s)).collect();
    let node_frames: Vec<_> = s_sn.iter().map(|&s| sp.track.frame(s)).collect();
    let bounds: Vec<(f64, f64)> = s_sn.iter().map(|&s| sp.track.offset_bounds(s)).collect();
    let n = tr.num_variables();
    let mut x0 = vec![0.0; n];
    tr.initial_point(&mut x0);
    let out = json!({
        "model": how, "model_name": info.name.as_ref(), "n": n, "m": tr.num_constraints(),
        "intervals": spec.intervals, "scheme": spec.scheme.name(), "length": len, "s0": sp.s0,
        "track_length": sp.track.length(), "circuit": sp.track.is_circuit(),
        "inputs": sp.inputs.to_vec(), "offset": sp.offset, "time": sp.time,
        "periodic": spec.periodic, "scaling": spec.scaling,
        "initial": spec.initial.iter().map(|(k, c)| json!([k, format!("{c:?}")])).collect::<Vec<_>>(),
        "terminal": spec.terminal.iter().map(|(k, c)| json!([k, format!("{c:?}")])).collect::<Vec<_>>(),
        "objective": spec.objective.iter().map(|o| format!("{o:?}")).collect::<Vec<_>>(),
        "s_nodes": arr(&s_sn), "s_points": arr(&s_pt),
        "track_kappa": arr(&frames.iter().map(|f| f.kappa).collect::<Vec<_>>()),
        "track_psi": arr(&frames.iter().map(|f| f.psi).collect::<Vec<_>>()),
        "track_x": arr(&frames.iter().map(|f| f.p[0]).collect::<Vec<_>>()),
        "track_y": arr(&frames.iter().map(|f| f.p[1]).collect::<Vec<_>>()),
        "node_kappa": arr(&node_frames.iter().map(|f| f.kappa).collect::<Vec<_>>()),
        "node_offset_lower": arr(&bounds.iter().map(|b| b.0).collect::<Vec<_>>()),
        "node_offset_upper": arr(&bounds.iter().map(|b| b.1).collect::<Vec<_>>()),
        "n_x": info.n_x, "n_z": info.n_z, "n_u": info.n_u,
        "vars": info.vars.iter().map(|v| json!({"name": v.name.as_ref(), "unit": v.unit.as_ref(),
            "lower": num(v.lower), "upper": num(v.upper), "nominal": v.nominal, "start": v.start}))
            .collect::<Vec<_>>(),
        "rows": info.rows.iter().map(|r| {
            let (kind, lo, hi) = match r.kind {
                RowKind::Constraint { lower, upper } => ("constraint", lower, upper),
                _ => ("other", f64::NAN, f64::NAN),
            };
            json!({"name": r.name.as_ref(), "nominal": r.nominal, "kind": kind,
                   "debug": format!("{:?}", r.kind), "lower": num(lo), "upper": num(hi)})
        }).collect::<Vec<_>>(),
        "params": info.params.iter().zip(tr.params()).map(|(p, &v)| json!([p.key.as_ref(), p.name.as_ref(), v]))
            .collect::<Vec<_>>(),
        "x0": arr(&x0),
    });
    println!("{}", out);
}

fn solve(tr: &mut Transcription, spec: &OcpSpec, a: &Args, how: &str, build_s: f64) {
    // As `vdm solve --guess`: a step from a solution.
    let mut settings = vdm::chain::BarrierPolicy::default().settings_for(
        vdm_runtime::solution::Start::Solution,
        &Settings {
            max_iter: a.max_iter,
            mu_init: a.mu_init,
            print_level: PrintLevel::None,
            ..Settings::collocation()
        },
    );
    for (k, v) in &a.settings {
        match k.as_str() {
            "static_delta_c" => settings.static_delta_c = *v,
            "delta_c_shrink_above" => settings.delta_c_shrink_above = *v,
            "perturb_skip_zero_above" => settings.perturb_skip_zero_above = *v,
            "perturb_zero_skips_max" => settings.perturb_zero_skips_max = *v as usize,
            "pivot_tol" => settings.pivot_tol = *v,
            "pivot_delta" => settings.pivot_delta = *v,
            "max_refinement_steps" => settings.max_refinement_steps = *v as usize,
            "residual_ratio_max" => settings.residual_ratio_max = *v,
            "stall_window" => settings.stall_window = *v as usize,
            // 0: IPOPT's `primal`, 1: `min`.
            "alpha_for_y_min" => {
                settings.alpha_for_y = if *v != 0.0 {
                    vdm_runtime::nlp::AlphaForY::Min
                } else {
                    vdm_runtime::nlp::AlphaForY::Primal
                }
            }
            // 0: monotone, 1: adaptive.
            "mu_strategy_adaptive" => {
                settings.mu_strategy = if *v != 0.0 {
                    vdm_runtime::nlp::MuStrategy::Adaptive
                } else {
                    vdm_runtime::nlp::MuStrategy::Monotone
                }
            }
            _ => panic!("--setting {k}: one of static_delta_c, delta_c_shrink_above, perturb_skip_zero_above, perturb_zero_skips_max, pivot_tol, pivot_delta, max_refinement_steps, residual_ratio_max, stall_window, alpha_for_y_min, mu_strategy_adaptive"),
        }
    }
    let t0 = Instant::now();
    let raw = nlp::solve_with(tr, &settings, None, &mut std::io::sink()).unwrap();
    let solve_s = t0.elapsed().as_secs_f64();
    let sol = tr.solution(&raw).unwrap();
    let final_time = sol.final_time;
    if let Some(p) = &a.x_out {
        let v = json!({"points": [arr(&raw.x)], "lambda": arr(&raw.lambda)});
        std::fs::write(p, v.to_string()).unwrap();
    }
    if let Some(p) = &a.out {
        sol.write_json(std::path::Path::new(p)).unwrap();
    }
    let out = json!({
        "problem": spec.name, "model": how, "intervals": spec.intervals,
        "mu_init": a.mu_init, "status": status_name(raw.status), "iterations": raw.iterations,
        "objective": raw.objective, "final_time": final_time,
        "constraint_violation": raw.constraint_violation,
        "solve_seconds": solve_s, "transcription_seconds": build_s,
        "factorizations": raw.timings.factorizations, "kkt_solves": raw.timings.kkt_solves,
        "refinement_products": raw.timings.refinement_products,
        "inaccurate_solves": raw.timings.inaccurate_solves,
        "factorization_seconds": raw.timings.factorization.as_secs_f64(),
        "kkt_solve_seconds": raw.timings.solves.as_secs_f64(),
        "function_seconds": raw.timings.function_evaluations.as_secs_f64(),
    });
    println!("{}", out);
}
