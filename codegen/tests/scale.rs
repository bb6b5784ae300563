//! A four-wheel model of realistic size and coupling (Magic Formula tyres whose
//! loads depend on all tyre forces, so the DAE is implicit): it compiles, its
//! derivatives pass the finite-difference checks through the tape, and the
//! emitted code parses, with both locals and the temporaries array.

mod common;

use common::{fd, Rng, Spec, TYRE_PARAMS};
use vdm_codegen::emit::{emit, EmitOptions};
use vdm_codegen::tape::Tape;
use vdm_model::Model;

/// (x position, y position, steered) of the four wheels.
const WHEELS: [(f64, f64, bool); 4] = [
    (0.8, 0.6, true),
    (0.8, -0.6, true),
    (-0.7, 0.6, false),
    (-0.7, -0.6, false),
];

fn four_wheel() -> vdm_codegen::ir::ModelIr {
    let (mut eqs, mut xs, mut ys, mut yaw) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    let sum_fx = "(Fx1 + Fx2 + Fx3 + Fx4)";
    let sum_fy = "(Fy1 + Fy2 + Fy3 + Fy4)";
    for (k, (a, b, steered)) in WHEELS.iter().enumerate() {
        let i = k + 1;
        let (c, s) = if *steered {
            ("cos(delta)", "sin(delta)")
        } else {
            ("1", "0")
        };
        let vx = format!("(u - r * {b})");
        let vy = format!("(v + r * {a})");
        let vax = format!("({vx} * {c} + {vy} * {s})");
        let vay = format!("({vy} * {c} - {vx} * {s})");
        let sx = format!("(({vax} - w{i} * 0.25) / (w{i} * 0.25))");
        let sy = format!("({vay} / (w{i} * 0.25))");
        let side = if *b > 0.0 { "-" } else { "+" };
        let fz = format!("(700 - 0.05 * {sum_fx} * {a} {side} 0.08 * {sum_fy})");
        let slip = format!("sqrt({sx}^2 + {sy}^2 + eps^2)");
        let bs = format!("(B * {slip})");
        let ft = format!(
            "(mu0 + mu_slope * {fz}) * {fz} * sin(C * atan({bs} - E * ({bs} - atan({bs}))))"
        );
        eqs.push((format!("fx{i}"), format!("Fx{i} + {sx} / {slip} * {ft}")));
        eqs.push((
            format!("fy{i}"),
            format!("Fy{i} + ks * ({sy} / {slip}) * {ft}"),
        ));
        xs.push(format!("(Fx{i} * {c} - Fy{i} * {s})"));
        ys.push(format!("(Fx{i} * {s} + Fy{i} * {c})"));
        yaw.push(format!("{a} * {} - {b} * {}", ys[k], xs[k]));
    }
    let mut all = vec![
        (
            "du".to_string(),
            format!("250 * (der_u - v * r) - ({}) + 0.6 * u^2", xs.join(" + ")),
        ),
        (
            "dv".to_string(),
            format!("250 * (der_v + u * r) - ({})", ys.join(" + ")),
        ),
        (
            "dr".to_string(),
            format!("100 * der_r - ({})", yaw.join(" + ")),
        ),
    ];
    for i in 1..=4 {
        let torque = if i > 2 { "T" } else { "0" };
        all.push((
            format!("dw{i}"),
            format!("1.2 * der_w{i} - ({torque} - Fx{i} * 0.25)"),
        ));
    }
    all.extend(eqs);
    let equations: Vec<(&str, &str)> = all.iter().map(|(n, e)| (n.as_str(), e.as_str())).collect();
    common::build(&Spec {
        name: "four_wheel",
        states: &["u", "v", "r", "w1", "w2", "w3", "w4"],
        algebraic: &["Fx1", "Fy1", "Fx2", "Fy2", "Fx3", "Fy3", "Fx4", "Fy4"],
        controls: &["delta", "T"],
        params: TYRE_PARAMS,
        equations: &equations,
        constraints: &[("grip", "Fx3^2 + Fy3^2", 0.0, 1e7)],
        objectives: &[("steer", "delta^2"), ("torque", "1e-4 * T^2")],
        outputs: &[("speed", "sqrt(u^2 + v^2)")],
    })
}

fn point(rng: &mut Rng) -> Vec<f64> {
    let mut v: Vec<f64> = (0..7).map(|_| rng.range(-1.0, 1.0)).collect();
    v.extend([
        rng.range(10.0, 20.0),
        rng.range(-1.0, 1.0),
        rng.range(-0.5, 0.5),
    ]);
    v.extend((0..4).map(|_| rng.range(45.0, 75.0)));
    v.extend((0..8).map(|_| rng.range(-1500.0, 1500.0)));
    v.extend([rng.range(-0.2, 0.2), rng.range(-100.0, 200.0)]);
    v
}

#[test]
fn four_wheel_model_compiles_and_its_derivatives_are_right() {
    let ir = four_wheel();
    let c = ir.compile().expect("valid model");
    assert_eq!(c.info.n_v(), 24);
    let tape = Tape::new(&c);
    let p = tape.info().default_params();
    let mut rng = Rng::new(2024);
    for _ in 0..10 {
        let v = point(&mut rng);
        let lambda = common::lambdas(&mut rng, tape.info().n_rows());
        fd::check_jacobian(&tape, &v, &p).unwrap_or_else(|e| panic!("{e} at {v:?}"));
        fd::check_hessian(&tape, &v, &p, &lambda).unwrap_or_else(|e| panic!("{e} at {v:?}"));
        fd::check_evaluate(&tape, &v, &p, &lambda).unwrap();
        fd::check_param_jacobian(&tape, &v, &p).unwrap_or_else(|e| panic!("{e} at {v:?}"));
        fd::check_mixed_hessian(&tape, &v, &p, &lambda).unwrap_or_else(|e| panic!("{e} at {v:?}"));
    }
    for limit in [0, 1_000_000] {
        let code = emit(
            &c,
            &EmitOptions {
                locals_limit: limit,
                ..EmitOptions::default()
            },
        )
        .unwrap();
        syn::parse_file(&code).unwrap();
    }
    assert!(c.schedules.eval_all.n_slots < c.schedules.eval_all.len() as u32 / 2);
}
