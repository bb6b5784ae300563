//! `vdm bench`: runs the variants side by side and prints one row each; an
//! unknown problem is a clear error.

use std::path::PathBuf;
use std::process::Command;

fn vdm(args: &[&str]) -> std::process::Output {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .arg("--root")
        .arg(&root)
        .output()
        .unwrap()
}

#[test]
fn bench_prints_a_row_per_variant() {
    let o = vdm(&[
        "bench",
        "--runs",
        "1",
        "--problems",
        "halfcircle_mf_40",
        "--no-casadi",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: Vec<&str> = out
        .lines()
        .filter(|l| l.starts_with("halfcircle_mf_40"))
        .collect();
    assert_eq!(rows.len(), 2, "{out}");
    assert!(rows[0].contains("vdm compiled") && rows[1].contains("vdm interpreted"));
    // Both variants end at the same final time.
    let t = |r: &str| r.split_whitespace().nth(6).unwrap().parse::<f64>().unwrap();
    assert!((t(rows[0]) - 12.743331).abs() < 1e-5, "{}", rows[0]);
    assert!((t(rows[0]) - t(rows[1])).abs() < 1e-9);
}

#[test]
fn bench_rejects_an_unknown_problem() {
    let o = vdm(&["bench", "--problems", "nonesuch", "--no-casadi"]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("`nonesuch` is not a benchmark problem"),
        "{err}"
    );
}
