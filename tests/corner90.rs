//! The 90-degree corner with the limited-slip differential, solved from no
//! user guess through the chain its problem block declares (kinematic model
//! first): the solution stays inside the track, brakes before the corner,
//! respects the pedal complementarity and ends at full throttle; the open
//! differential splits the drive torque equally and is slower.

use std::path::PathBuf;
use std::process::Command;

/// Solves `problem` of models/corner90.vdm from no guess; the result file.
fn solve(problem: &str) -> serde_json::Value {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = std::env::temp_dir().join(format!("vdm-{problem}-{}.json", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args([
            "solve",
            root.join("models/corner90.vdm").to_str().unwrap(),
            "--problem",
            problem,
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stdout));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(j["status"], "solved", "{problem}");
    j
}

/// A trajectory of a result file.
fn series(j: &serde_json::Value, n: &str) -> Vec<f64> {
    j["trajectories"][n]
        .as_array()
        .unwrap_or_else(|| panic!("no trajectory {n}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn corner90_lsd_solves_and_drives_like_a_racing_car() {
    let j = solve("corner90_lsd");
    let s = |n: &str| series(&j, n);
    let (arc, w, a, b) = (s("s"), s("w"), s("a"), s("b"));
    let length = 100.0 + 10.0 * std::f64::consts::PI;
    assert!((arc[arc.len() - 1] - length).abs() < 1e-6);
    assert!(
        w.iter().all(|x| x.abs() <= 4.25 + 1e-6),
        "outside the track"
    );
    // Braking happens on the first straight, before the arc starts at s = 50 m.
    let braking_before = arc
        .iter()
        .zip(&b)
        .filter(|(s, _)| **s < 50.0)
        .map(|(_, b)| *b)
        .fold(0.0, f64::max);
    assert!(
        braking_before > 0.1,
        "no braking before the corner ({braking_before})"
    );
    assert!(
        a[a.len() - 1] > 0.9,
        "does not end at full throttle ({})",
        a[a.len() - 1]
    );
    assert!(
        a.iter().zip(&b).all(|(a, b)| a * b <= 1e-4 + 1e-7),
        "pedal complementarity violated"
    );
    // Minimum time: slower than the straight-line bound at the entry speed, well under a lap at 20 m/s.
    let t = j["final_time"].as_f64().unwrap();
    assert!(t > length / 40.0 && t < length / 20.0, "T = {t}");
}

#[test]
fn open_differential_splits_torque_equally_and_is_slower() {
    let open = solve("corner90_open");
    let lsd = solve("corner90_lsd");
    let (t21, t22) = (series(&open, "T21"), series(&open, "T22"));
    let worst = t21
        .iter()
        .zip(&t22)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-6, "open differential: |T21 - T22| up to {worst}");
    let (to, tl) = (
        open["final_time"].as_f64().unwrap(),
        lsd["final_time"].as_f64().unwrap(),
    );
    assert!(
        to > tl,
        "open {to} s should be slower than limited-slip {tl} s"
    );
    // The limited-slip differential sends more torque to one wheel.
    let (l21, l22) = (series(&lsd, "T21"), series(&lsd, "T22"));
    let split = l21
        .iter()
        .zip(&l22)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(split > 10.0, "limited-slip torque split only {split} N m");
}
