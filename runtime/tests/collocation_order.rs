//! Order of accuracy: a smooth simulation ("fake optimisation": every control
//! held, fixed T, no objective) of a damped nonlinear oscillator written as an
//! implicit DAE with an algebraic unknown, against an accurate RK4
//! integration. The error at the mesh nodes falls with N at each scheme's
//! order: 2 (midpoint, trapezoidal), 4 (Hermite-Simpson), 5 (Radau3).

mod collocation_util;

use std::sync::Arc;

use collocation_util::{eq, vars, Hd, TestModel};
use vdm_runtime::collocation::{solve, Condition, ControlFn, HeldControl, OcpSpec, Scheme};
use vdm_runtime::nlp::Settings;

const T: f64 = 6.0;

/// q' = p, p' = a, a (1 + 0.1 q^2) + 0.3 p + sin q = f(t).
fn oscillator() -> TestModel {
    fn rows(v: &[Hd], _p: &[Hd]) -> Vec<Hd> {
        let (q, p, a, f) = (v[2], v[3], v[4], v[5]);
        vec![
            v[0] - p,
            v[1] - a,
            a * (q.sq() * 0.1 + 1.0) + p * 0.3 + q.sin() - f,
        ]
    }
    TestModel::new(
        "oscillator",
        (2, 1, 1),
        vars(&["q", "p"], &["a"], &["f"]),
        vec![eq("kin"), eq("dyn"), eq("acc")],
        vec![],
        rows,
    )
}

fn forcing(t: f64) -> f64 {
    0.5 * (1.3 * t).cos()
}

fn rhs(t: f64, y: [f64; 2]) -> [f64; 2] {
    let (q, p) = (y[0], y[1]);
    [p, (forcing(t) - 0.3 * p - q.sin()) / (1.0 + 0.1 * q * q)]
}

/// RK4 with `steps` steps, sampled every `steps / n` steps.
fn rk4(n: usize, steps: usize) -> Vec<[f64; 2]> {
    let h = T / steps as f64;
    let mut y = [1.0, 0.0];
    let mut out = vec![y];
    for k in 0..steps {
        let t = k as f64 * h;
        let k1 = rhs(t, y);
        let k2 = rhs(
            t + h / 2.0,
            [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
        );
        let k3 = rhs(
            t + h / 2.0,
            [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
        );
        let k4 = rhs(t + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
        for i in 0..2 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        if (k + 1) % (steps / n) == 0 {
            out.push(y);
        }
    }
    out
}

fn error(scheme: Scheme, n: usize) -> f64 {
    let model = oscillator();
    let spec = OcpSpec::simulation("oscillator", n, scheme, T)
        .initial("q", Condition::Fixed(1.0))
        .initial("p", Condition::Fixed(0.0))
        .hold("f", HeldControl::Function(ControlFn(Arc::new(forcing))));
    let settings = Settings {
        tol: 1e-10,
        ..Settings::default()
    };
    let sol = solve(&model, &spec, &settings, None, &mut std::io::sink()).unwrap();
    assert_eq!(
        sol.status,
        vdm_runtime::solution::SolveStatus::Solved,
        "{scheme:?} N = {n}"
    );
    let reference = rk4(n, 64_000);
    let (q, p) = (sol.trajectory("q").unwrap(), sol.trajectory("p").unwrap());
    assert_eq!(q.len(), reference.len());
    let f = sol.trajectory("f").unwrap();
    let t = sol.trajectory("time").unwrap();
    assert!((f[n / 2] - forcing(t[n / 2])).abs() < 1e-15);
    (0..=n)
        .map(|k| {
            (q[k] - reference[k][0])
                .abs()
                .max((p[k] - reference[k][1]).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn error_falls_at_the_expected_order() {
    for (scheme, order) in [
        (Scheme::Midpoint, 2.0),
        (Scheme::Trapezoidal, 2.0),
        (Scheme::HermiteSimpson, 4.0),
        (Scheme::Radau3, 5.0),
    ] {
        let ns = [25usize, 50, 100, 200];
        let errs: Vec<f64> = ns.iter().map(|&n| error(scheme, n)).collect();
        // Least-squares slope of log(error) against log(N).
        let xs: Vec<f64> = ns.iter().map(|&n| (n as f64).ln()).collect();
        let ys: Vec<f64> = errs.iter().map(|e| e.ln()).collect();
        let (mx, my) = (xs.iter().sum::<f64>() / 4.0, ys.iter().sum::<f64>() / 4.0);
        let slope = -xs
            .iter()
            .zip(&ys)
            .map(|(x, y)| (x - mx) * (y - my))
            .sum::<f64>()
            / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
        eprintln!("{scheme:?}: errors {errs:?}, order {slope:.3}");
        assert!(errs.windows(2).all(|e| e[1] < e[0]), "{scheme:?}: {errs:?}");
        assert!(
            slope > order - 0.3 && slope < order + 0.5,
            "{scheme:?}: order {slope} (errors {errs:?})"
        );
    }
}
