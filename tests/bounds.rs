//! A problem's `bound` narrows the range of a variable's declaration and
//! never replaces it, a boundary value from parameters is judged against
//! the bounds when the problem is solved (the checker judges a constant
//! one), and a condition on an algebraic unknown needs a collocation point
//! at its end: `tests/fixtures/bounds.vdm`, whose minimum times are known
//! in closed form.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn solve(dir: &Path, problem: &str, params: Option<&str>) -> (Output, Option<f64>) {
    solve_with(dir, problem, params, &[])
}

fn solve_with(
    dir: &Path,
    problem: &str,
    params: Option<&str>,
    args: &[&str],
) -> (Output, Option<f64>) {
    let out = dir.join(format!("{problem}.json"));
    let _ = std::fs::remove_file(&out);
    let mut c = Command::new(env!("CARGO_BIN_EXE_vdm"));
    c.arg("solve")
        .arg(root().join("tests/fixtures/bounds.vdm"))
        .args(["--problem", problem, "--quiet"])
        .args(args)
        .arg("--out")
        .arg(&out);
    if let Some(text) = params {
        let p = dir.join(format!("{problem}.toml"));
        std::fs::write(&p, text).unwrap();
        c.arg("--params").arg(&p);
    }
    let o = c.output().unwrap();
    let t = std::fs::read_to_string(&out)
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|j| j["final_time"].as_f64());
    (o, t)
}

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-bounds-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn a_bound_narrows_the_declared_range_and_never_widens_it() {
    let d = dir("narrow");
    // A bound that replaced the declaration gave T = 6.32 s (v up to
    // 3.16 m/s) for `wider` and 7.07 s (u down to -14) for `one_sided`.
    for (problem, want) in [("declared", 7.0), ("wider", 7.0), ("one_sided", 8.0)] {
        let (o, t) = solve(&d, problem, None);
        assert!(o.status.success(), "{problem}: {o:?}");
        let t = t.unwrap();
        assert!((t - want).abs() < 5e-3, "{problem}: T = {t}, not {want}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_value_from_parameters_outside_the_bounds_is_refused_before_solving() {
    let d = dir("params");
    // v(0) = 3 m/s above the declared 2 m/s: solved at T = 2N before (the
    // first interval stretched to let v jump).
    let (o, t) = solve(&d, "declared", Some("v0 = 3.0\n"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("initial value of `v`, 3, is outside its bounds [-inf, 2]"),
        "{err}"
    );
    assert_eq!(t, None, "a result was written");
    // A bound from a parameter that leaves nothing of the declaration.
    let (o, _) = solve(&d, "floor", None);
    assert!(o.status.success(), "{o:?}");
    let (o, t) = solve(&d, "floor", Some("v_low = 3.0\n"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "`bound v in [3, inf]` leaves no value within [-inf, 2], the range of its declaration"
        ),
        "{err}"
    );
    assert_eq!(t, None, "a result was written");
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_condition_on_an_algebraic_unknown_needs_a_point_at_its_end() {
    let d = dir("alg");
    // Exact where the scheme has a point at the end.
    for scheme in [None, Some("hermite_simpson"), Some("radau3")] {
        let args: Vec<&str> = scheme.map_or(vec![], |s| vec!["--scheme", s]);
        let (o, t) = solve_with(&d, "rest_on_z", None, &args);
        assert!(o.status.success(), "{scheme:?}: {o:?}");
        let t = t.unwrap();
        assert!((t - 2.0).abs() < 1e-6, "{scheme:?}: T = {t}");
    }
    // The midpoint scheme has none: the condition held at the last
    // midpoint before, T = 2.12 s at 10 intervals and z(T) = -0.106 m/s.
    let (o, t) = solve_with(&d, "rest_on_z", None, &["--scheme", "midpoint"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("final `z`: `z` is known only at the collocation points, and the midpoint scheme has none at the end"),
        "{err}"
    );
    assert_eq!(t, None, "a result was written");
    let _ = std::fs::remove_dir_all(&d);
}
