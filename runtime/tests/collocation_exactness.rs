//! The transcribed NLP's gradient, Jacobian and Hessian agree with central
//! finite differences of its own objective, constraints and Lagrangian
//! gradient at random points, for every scheme and both control
//! interpolations, with a track, an algebraic unknown, a path constraint,
//! free final time, an integral, control-rate and Mayer terms.

mod collocation_util;

use collocation_util::{car, car_track, Lcg};
use vdm_runtime::collocation::{
    Condition, ControlInterpolation, FinalTime, HeldControl, ObjectiveTerm, OcpSpec, Scheme,
    Transcription,
};
use vdm_runtime::nlp::Problem;

fn spec(scheme: Scheme, ci: ControlInterpolation) -> OcpSpec {
    let mut s = OcpSpec::new("fd", 4, scheme)
        .initial("X", Condition::Fixed(4.25))
        .initial("s", Condition::Fixed(0.0))
        .terminal(
            "psi",
            Condition::Bounded {
                lower: 3.0,
                upper: 3.3,
            },
        )
        .hold("gain", HeldControl::Constant(1.5))
        .minimize(ObjectiveTerm::FinalTime { weight: 1.0 })
        .minimize(ObjectiveTerm::Integral {
            row: "effort".into(),
            weight: 0.7,
        })
        .minimize(ObjectiveTerm::ControlRate {
            control: "kap".into(),
            weight: 0.3,
        })
        .minimize(ObjectiveTerm::ControlRate {
            control: "acc".into(),
            weight: 0.2,
        })
        .minimize(ObjectiveTerm::Final {
            state: "v".into(),
            weight: -0.5,
        });
    s.controls = ci;
    s.track = Some(car_track());
    s
}

fn lagrangian_gradient(
    p: &mut Transcription,
    pat: &[(usize, usize)],
    x: &[f64],
    sigma: f64,
    lam: &[f64],
) -> Vec<f64> {
    let mut g = vec![0.0; x.len()];
    p.gradient(x, &mut g).unwrap();
    g.iter_mut().for_each(|v| *v *= sigma);
    let mut jv = vec![0.0; pat.len()];
    p.jacobian_values(x, &mut jv).unwrap();
    for (k, &(r, c)) in pat.iter().enumerate() {
        g[c] += lam[r] * jv[k];
    }
    g
}

#[test]
fn derivatives_match_finite_differences() {
    let model = car();
    let mut rng = Lcg(42);
    for scheme in Scheme::ALL {
        for (ci, fixed_t) in [
            (ControlInterpolation::PiecewiseConstant, false),
            (ControlInterpolation::PiecewiseLinear, false),
            (ControlInterpolation::PiecewiseConstant, true),
            (ControlInterpolation::PiecewiseLinear, true),
        ] {
            let mut sp = spec(scheme, ci);
            if fixed_t {
                // Fixed T, no track, a time-varying held control.
                sp.final_time = FinalTime::Fixed(3.0);
                sp.track = None;
                sp.initial.remove("s");
                sp.held.insert(
                    "gain".into(),
                    HeldControl::Table {
                        times: vec![0.0, 3.0],
                        values: vec![1.0, 2.0],
                    },
                );
            }
            let mut p = Transcription::new(&model, &sp).unwrap();
            let (n, m) = (p.num_variables(), p.num_constraints());
            let x0 = p.default_guess();
            let x: Vec<f64> = x0
                .iter()
                .map(|v| v + 0.2 * (rng.uniform() - 0.5) * v.abs().max(1.0))
                .collect();
            let lam: Vec<f64> = (0..m).map(|_| rng.uniform() - 0.5).collect();
            let sigma = 0.8;
            let jpat = p.jacobian_pattern();
            let hpat = p.hessian_pattern();
            let mut jv = vec![0.0; jpat.len()];
            p.jacobian_values(&x, &mut jv).unwrap();
            let mut jd = vec![0.0; n * m];
            for (k, &(r, c)) in jpat.iter().enumerate() {
                jd[r * n + c] += jv[k];
            }
            let mut hv = vec![0.0; hpat.len()];
            p.hessian_values(&x, sigma, &lam, &mut hv).unwrap();
            let mut hd = vec![0.0; n * n];
            for (k, &(r, c)) in hpat.iter().enumerate() {
                assert!(r >= c);
                hd[r * n + c] += hv[k];
                if r != c {
                    hd[c * n + r] += hv[k];
                }
            }
            let mut grad = vec![0.0; n];
            p.gradient(&x, &mut grad).unwrap();
            let (mut gp, mut gm) = (vec![0.0; m], vec![0.0; m]);
            let mut worst = (0.0f64, 0.0f64, 0.0f64);
            for j in 0..n {
                let e = 1e-6 * x[j].abs().max(1.0);
                let mut xp = x.clone();
                let mut xm = x.clone();
                xp[j] += e;
                xm[j] -= e;
                let fd_f = (p.objective(&xp).unwrap() - p.objective(&xm).unwrap()) / (2.0 * e);
                worst.0 = worst.0.max((fd_f - grad[j]).abs() / grad[j].abs().max(1.0));
                p.constraints(&xp, &mut gp).unwrap();
                p.constraints(&xm, &mut gm).unwrap();
                for i in 0..m {
                    let fd = (gp[i] - gm[i]) / (2.0 * e);
                    worst.1 = worst
                        .1
                        .max((fd - jd[i * n + j]).abs() / jd[i * n + j].abs().max(1.0));
                }
                let lp = lagrangian_gradient(&mut p, &jpat, &xp, sigma, &lam);
                let lm = lagrangian_gradient(&mut p, &jpat, &xm, sigma, &lam);
                for i in 0..n {
                    let fd = (lp[i] - lm[i]) / (2.0 * e);
                    worst.2 = worst
                        .2
                        .max((fd - hd[i * n + j]).abs() / hd[i * n + j].abs().max(1.0));
                }
            }
            assert!(
                worst.0 < 1e-7 && worst.1 < 1e-7 && worst.2 < 1e-6,
                "{scheme:?} {ci:?} fixed T {fixed_t}: {worst:?}"
            );
        }
    }
}
