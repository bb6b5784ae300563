//! A given guess (`--guess`, a problem's `guess "file.json"`) is never
//! replaced by the default guess in silence (issue 20): `vdm solve` says how
//! many of the problem's variables it takes from the file, which it lacks,
//! which it cannot use (a trajectory of another length than the file's time,
//! or without a finite value) and which of the file's trajectories are
//! nothing of the problem; a file of which nothing can be used is refused.
//! The default values of what a guess lacks follow its speed: a wheel speed
//! scales with the guess's speed, or with a previous solution's.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
}

fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-guess-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn solve(problem: &str, out: &Path, guess: Option<&Path>) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_vdm"));
    c.arg("solve")
        .arg(fixture("sweep.vdm"))
        .args(["--problem", problem, "--quiet", "--out"])
        .arg(out);
    if let Some(g) = guess {
        c.arg("--guess").arg(g);
    }
    c.output().unwrap()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A solution of the cart, edited by `edit` (its keys: `trajectories`,
/// `points`, ...) into `name` beside it.
fn edited(d: &Path, name: &str, edit: impl Fn(&mut serde_json::Map<String, Value>)) -> PathBuf {
    let base = d.join("base.json");
    if !base.exists() {
        assert!(solve("cart_coarse", &base, None).status.success());
    }
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&base).unwrap()).unwrap();
    edit(v.as_object_mut().unwrap());
    let path = d.join(name);
    std::fs::write(&path, v.to_string()).unwrap();
    path
}

#[test]
fn a_partial_guess_says_what_it_takes_and_what_it_does_not() {
    let d = fresh("partial");
    let g = edited(&d, "partial.json", |s| {
        s["points"].as_object_mut().unwrap().remove("u");
        let t = s["trajectories"].as_object_mut().unwrap();
        t.remove("u");
        let n = t["v"].as_array().unwrap().len();
        t.insert("v".into(), Value::Array(vec![Value::Null; n]));
        t.insert("p".into(), serde_json::json!([0.0, 1.0]));
        t.insert("speed".into(), serde_json::json!([]));
    });
    let o = solve("cart_time", &d.join("r.json"), Some(&g));
    let text = stdout(&o);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("guess: 2 of 5 variables from the given solution"),
        "{text}"
    );
    assert!(
        text.contains("guess: not in it, from the default guess: u"),
        "{text}"
    );
    assert!(text.contains("`v` not used (no finite value)"), "{text}");
    assert!(
        text.contains("`p` not used (2 values, its `time` has 11)"),
        "{text}"
    );
    assert!(
        text.contains("guess: ignored, not of this problem: speed"),
        "{text}"
    );
}

#[test]
fn a_guess_of_which_nothing_can_be_used_is_refused() {
    let d = fresh("nothing");
    let no_time = edited(&d, "no_time.json", |s| {
        s["trajectories"].as_object_mut().unwrap().remove("time");
    });
    let o = solve("cart_time", &d.join("r.json"), Some(&no_time));
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("the guess cannot be used: it has no `time` trajectory"),
        "{e}"
    );
    assert!(!d.join("r.json").exists());
    let foreign = edited(&d, "foreign.json", |s| {
        for table in ["trajectories", "points"] {
            let t = s[table].as_object_mut().unwrap();
            for k in ["p", "v", "u", "der(p)", "der(v)"] {
                if let Some(x) = t.remove(k) {
                    t.insert(format!("other_{k}"), x);
                }
            }
        }
    });
    let o = solve("cart_time", &d.join("r.json"), Some(&foreign));
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("none of the problem's variables can be taken from it"),
        "{e}"
    );
}

/// The start point of `problem` of tests/fixtures/wheel_guess.vdm (a solve
/// of no iteration writes it): trajectory `name`.
fn guessed(problem: &str, name: &str) -> Vec<f64> {
    let d = fresh(&format!("wheel-{problem}"));
    let out = d.join("g.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(fixture("wheel_guess.vdm"))
        .args(["--problem", problem, "--max-iter", "0", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let v = j["trajectories"][name]
        .as_array()
        .unwrap_or_else(|| panic!("no {name}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let _ = std::fs::remove_dir_all(&d);
    v
}

#[test]
fn wheel_speeds_of_a_guess_follow_its_speed() {
    // Start values 20 m/s and 80 rad/s: at a guess speed of 10 m/s the
    // wheel turns at 40 rad/s; from a solution of a model without a wheel,
    // driving at 16 m/s, at 64 rad/s.
    let at_10 = guessed("wheeled_at_10", "omega");
    assert!(at_10.iter().all(|w| (w - 40.0).abs() < 1e-12), "{at_10:?}");
    let from_point = guessed("wheeled_from_point", "omega");
    assert!(
        from_point.iter().all(|w| (w - 64.0).abs() < 1e-12),
        "{from_point:?}"
    );
}
