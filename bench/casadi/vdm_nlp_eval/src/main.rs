//! vdm_nlp_eval: vdm's transcribed NLP of a problem (the compiled model when it
//! matches the file, else the interpreter, as `vdm solve` chooses),
//! evaluated at given points: bounds, scaling, start point, f, grad, g, J, H.
//! Usage: vdm_nlp_eval FILE.vdm PROBLEM POINTS.json [GUESS.json] > out.json
//! (the start point is guess_from(GUESS.json), else the default guess;
//! the problem is built as `vdm solve` builds its last step, default parameters).
//! POINTS.json: {"points": [[x...], ...], "lambda": [...]}  (lambda optional)
use serde_json::{json, Value};
use vdm_runtime::collocation::Transcription;
use vdm_runtime::nlp::Problem;
use vdm_runtime::solution::OcpSolution;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let checked = vdm_dsl::check_files(&[std::path::PathBuf::from(&a[1])]);
    let p = checked.program.expect("program");
    let pi = p.problems.iter().position(|q| q.name == a[2]).expect("problem");
    let pr = &p.problems[pi];
    let params = vdm::problem::parameter_values(&p, pr, None).unwrap();
    let spec = vdm::problem::ocp_spec(&p, pr, &params, None, None).unwrap();
    let (model, how) = vdm::load::model_for(&p, pi, false).unwrap();
    let mut tr = Transcription::new(model.as_ref(), &spec).unwrap();
    if a.len() > 4 {
        let g = OcpSolution::read_json(std::path::Path::new(&a[4])).unwrap();
        let x = tr.guess_from(&g);
        tr.set_initial_point(x).unwrap();
    }
    let (n, mm) = (tr.num_variables(), tr.num_constraints());
    let (mut xl, mut xu) = (vec![0.0; n], vec![0.0; n]);
    tr.variable_bounds(&mut xl, &mut xu);
    let (mut gl, mut gu) = (vec![0.0; mm], vec![0.0; mm]);
    tr.constraint_bounds(&mut gl, &mut gu);
    let mut x0 = vec![0.0; n];
    tr.initial_point(&mut x0);
    let jp = tr.jacobian_pattern();
    let hp = tr.hessian_pattern();
    let pts: Value = serde_json::from_str(&std::fs::read_to_string(&a[3]).unwrap()).unwrap();
    let lam: Vec<f64> = match pts.get("lambda") {
        Some(l) => l.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect(),
        None => (0..mm).map(|i| 1.0 + 1e-3 * i as f64).collect(),
    };
    let num = |v: f64| if v.is_finite() { json!(v) } else { json!(v.to_string()) };
    let arr = |v: &[f64]| Value::Array(v.iter().map(|&x| num(x)).collect());
    let mut evals = Vec::new();
    for pt in pts["points"].as_array().unwrap() {
        let x: Vec<f64> = pt.as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
        let f = tr.objective(&x).unwrap();
        let mut gr = vec![0.0; n];
        tr.gradient(&x, &mut gr).unwrap();
        let mut g = vec![0.0; mm];
        tr.constraints(&x, &mut g).unwrap();
        let mut jv = vec![0.0; jp.len()];
        tr.jacobian_values(&x, &mut jv).unwrap();
        let mut hv = vec![0.0; hp.len()];
        tr.hessian_values(&x, 1.0, &lam, &mut hv).unwrap();
        evals.push(json!({"f": f, "grad": arr(&gr), "g": arr(&g), "jac": arr(&jv), "hess": arr(&hv)}));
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
