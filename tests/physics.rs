//! Physics checks of the compiled four-wheel models at chosen points
//! (PROBLEMS.md section 1): static loads, free rolling, the open and the
//! limited-slip differential. Each check evaluates the residual rows of the
//! model at a point where the thesis says they vanish.

use vdm_runtime::model::Model;

struct At {
    m: Box<dyn Model>,
    v: Vec<f64>,
    p: Vec<f64>,
}

impl At {
    fn new(name: &str) -> At {
        let m = vdm_models::model(name).unwrap();
        let v = vec![0.0; m.info().n_v()];
        let p = m.info().default_params();
        At { m, v, p }
    }
    fn set(&mut self, var: &str, x: f64) {
        let i = self
            .m
            .info()
            .var_index(var)
            .unwrap_or_else(|| panic!("no variable {var}"));
        self.v[i] = x;
    }
    fn p(&self, key: &str) -> f64 {
        self.p[self.m.info().param_index(key).unwrap()]
    }
    fn row(&self, name: &str) -> f64 {
        let info = self.m.info();
        let mut r = vec![0.0; info.n_rows()];
        self.m.residual(&self.v, &self.p, &mut r).unwrap();
        let i = info
            .rows
            .iter()
            .position(|x| x.name == name)
            .unwrap_or_else(|| panic!("no row {name}"));
        r[i]
    }
}

/// Straight running at speed u with zero slip everywhere and no acceleration.
fn straight(name: &str, u: f64) -> At {
    let mut a = At::new(name);
    let r_w = a.p("wheel.R");
    a.set("u", u);
    for w in ["omega11", "omega12", "omega21", "omega22"] {
        a.set(w, u / r_w);
    }
    let (m, g, a1, a2) = (
        a.p("chassis.m"),
        a.p("chassis.g"),
        a.p("chassis.a1"),
        a.p("chassis.a2"),
    );
    let q = 0.5 * a.p("aero.rho") * a.p("aero.Sa") * u * u;
    let (z1a, z2a) = (q * a.p("aero.Cz1"), q * a.p("aero.Cz2"));
    let l = a1 + a2;
    a.set("Z11", (m * g * a2 / l - z1a) / 2.0);
    a.set("Z12", (m * g * a2 / l - z1a) / 2.0);
    a.set("Z21", (m * g * a1 / l - z2a) / 2.0);
    a.set("Z22", (m * g * a1 / l - z2a) / 2.0);
    a
}

#[test]
fn static_loads_sum_to_weight_and_split_by_the_axle_distances() {
    for name in ["four_wheel_open", "four_wheel_lsd"] {
        let a = straight(name, 1e-6);
        for row in ["load11", "load12", "load21", "load22"] {
            assert!(a.row(row).abs() < 1e-9, "{name}: {row} = {}", a.row(row));
        }
        let z = |n: &str| a.v[a.m.info().var_index(n).unwrap()];
        let (front, rear) = (z("Z11") + z("Z12"), z("Z21") + z("Z22"));
        let mg = a.p("chassis.m") * a.p("chassis.g");
        assert!(((front + rear) - mg).abs() < 1e-6 * mg);
        let ratio = front / rear;
        assert!((ratio - a.p("chassis.a2") / a.p("chassis.a1")).abs() < 1e-9);
    }
}

#[test]
fn free_rolling_gives_no_slip_force() {
    let a = straight("four_wheel_open", 20.0);
    // No lateral force, no yaw moment, loads balanced with the aero loads.
    assert!(a.row("lateral").abs() < 1e-9, "{}", a.row("lateral"));
    assert!(a.row("yaw").abs() < 1e-9, "{}", a.row("yaw"));
    for row in ["load11", "load12", "load21", "load22"] {
        assert!(a.row(row).abs() < 1e-9, "{row} = {}", a.row(row));
    }
    // Zero slip: the wheel-spin residuals are the rolling resistance alone.
    let rr = a.p("wheel.fr")
        * a.v[a.m.info().var_index("Z11").unwrap()]
        * a.p("wheel.R")
        * (10.0f64 * 20.0 / a.p("wheel.R")).tanh();
    assert!(
        (a.row("spin11") - rr).abs() < 1e-9 * rr.abs().max(1.0),
        "{} vs {rr}",
        a.row("spin11")
    );
}

#[test]
fn open_differential_gives_equal_torques() {
    let mut a = straight("four_wheel_open", 20.0);
    a.set("omega21", 80.0);
    a.set("omega22", 95.0);
    a.set("T21", 40.0);
    a.set("T22", 40.0);
    assert!(a.row("differential").abs() < 1e-12);
    a.set("T21", 45.0);
    assert!((a.row("differential") - 5.0).abs() < 1e-12);
}

#[test]
fn limited_slip_ratio_holds() {
    let mut a = straight("four_wheel_lsd", 20.0);
    let mu = a.p("differential.mu_lsd");
    for dw in [-2.0f64, -0.05, 0.0, 0.05, 2.0] {
        a.set("omega21", 87.0 + dw / 2.0);
        a.set("omega22", 87.0 - dw / 2.0);
        a.set("T22", 60.0);
        a.set("T21", 60.0 * mu.powf((10.0 * dw).tanh()));
        assert!(
            a.row("differential").abs() < 1e-10 * 60.0,
            "dw {dw}: {}",
            a.row("differential")
        );
    }
    // Locked-ish: the faster wheel gets less torque.
    a.set("omega21", 90.0);
    a.set("omega22", 84.0);
    a.set("T21", 60.0);
    a.set("T22", 60.0);
    assert!(a.row("differential") > 0.0);
}

/// Trapezoidal integral of samples over time.
fn integral(t: &[f64], y: &[f64]) -> f64 {
    t.windows(2)
        .zip(y.windows(2))
        .map(|(t, y)| (t[1] - t[0]) * (y[0] + y[1]) / 2.0)
        .sum()
}

#[test]
fn coast_down_energy_goes_into_drag_and_rolling_resistance() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("vdm-coast-{}.json", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            root.join("tests/fixtures/coast.vdm").to_str().unwrap(),
            "--problem",
            "coast_down",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let s = |n: &str| -> Vec<f64> {
        j["trajectories"][n]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let a = At::new("four_wheel_open");
    let (m, jt, je, jh, gear) = (
        a.p("chassis.m"),
        a.p("wheel.Jt"),
        a.p("engine.Je"),
        a.p("differential.Jh"),
        a.p("engine.gear"),
    );
    let (rw, fr) = (a.p("wheel.R"), a.p("wheel.fr"));
    let drag_k = 0.5 * a.p("aero.rho") * a.p("aero.Sa") * a.p("aero.Cx");
    let (t, u) = (s("time"), s("u"));
    let w: Vec<Vec<f64>> = ["omega11", "omega12", "omega21", "omega22"]
        .iter()
        .map(|n| s(n))
        .collect();
    let z: Vec<Vec<f64>> = ["Z11", "Z12", "Z21", "Z22"].iter().map(|n| s(n)).collect();
    let energy = |k: usize| {
        let wh = (w[2][k] + w[3][k]) / 2.0;
        0.5 * m * u[k] * u[k]
            + w.iter().map(|wi| 0.5 * jt * wi[k] * wi[k]).sum::<f64>()
            + 0.5 * (jh + je * gear * gear) * wh * wh
    };
    let n = t.len() - 1;
    let lost = energy(0) - energy(n);
    let drag: Vec<f64> = u.iter().map(|u| drag_k * u * u * u).collect();
    let rolling: Vec<f64> = (0..=n)
        .map(|k| {
            (0..4)
                .map(|i| fr * z[i][k] * rw * (10.0 * w[i][k]).tanh() * w[i][k])
                .sum()
        })
        .collect();
    let dissipated = integral(&t, &drag) + integral(&t, &rolling);
    // The car slows down, and what it loses went into drag and rolling
    // resistance; the rest (tyre slip, the scheme's error) stays small.
    assert!(u[n] < u[0] - 0.5, "u from {} to {}", u[0], u[n]);
    assert!(
        (lost - dissipated).abs() < 1e-3 * lost,
        "lost {lost} J, drag + rolling {dissipated} J"
    );
}
