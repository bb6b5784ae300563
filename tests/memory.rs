//! A grid too large for the machine is refused before it allocates (issue
//! 20): the NLP's size is known from two tiny transcriptions
//! (`collocation::nlp_size`, checked here against built ones), `vdm solve`
//! refuses a chain one of whose steps would need more memory than
//! `--max-memory` (default: what the machine has available) before its
//! first step, and `--nodes` stops at the language's limit.

use std::path::PathBuf;
use std::process::Command;

use vdm::runtime::collocation::{nlp_size, Scheme, Transcription};
use vdm::runtime::nlp::Problem;

fn models() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models")
}

#[test]
fn the_size_from_two_tiny_grids_is_the_size_of_the_built_transcription() {
    let cases = [
        ("corner90.vdm", "corner90_lsd", Some(37), None),
        ("corner90.vdm", "corner90_kinematic", Some(1), None),
        (
            "corner90.vdm",
            "corner90_lsd",
            Some(13),
            Some(Scheme::Radau3),
        ),
        (
            "corner90.vdm",
            "corner90_lsd",
            Some(9),
            Some(Scheme::HermiteSimpson),
        ),
        ("corner90.vdm", "corner90_lsd_s", None, None),
        ("laps.vdm", "catalunya_st", None, None),
    ];
    for (file, problem, n, scheme) in cases {
        let (model, spec) = vdm::load::problem(
            &models().join(file),
            problem,
            &vdm_models::Models,
            n,
            scheme,
        )
        .unwrap();
        let t = Transcription::new(model.as_ref(), &spec).unwrap();
        let built = (t.num_variables(), t.num_constraints());
        assert_eq!(
            nlp_size(model.as_ref(), &spec).unwrap(),
            built,
            "{problem} {n:?}"
        );
    }
}

fn solve(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(models().join("corner90.vdm"))
        .args(["--problem", "corner90_lsd", "--quiet"])
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn a_chain_too_large_for_its_memory_is_refused_before_its_first_step() {
    let dir = std::env::temp_dir().join(format!("vdm-memory-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r.json");
    let o = solve(&[
        "--nodes",
        "3200",
        "--max-memory",
        "100M",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("on 800 intervals needs about") && e.contains("more than the 100 MB allowed"),
        "{e}"
    );
    // Where the problem is declared.
    assert!(
        e.contains("corner90.vdm:") && e.contains(": problem `corner90_lsd` on 800 intervals"),
        "{e}"
    );
    // Refused before the first step: nothing solved, nothing written.
    assert!(String::from_utf8_lossy(&o.stdout).is_empty(), "{o:?}");
    assert!(!out.exists());
    let o = solve(&["--nodes", "2000000", "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(64), "{o:?}");
    let _ = std::fs::remove_dir_all(&dir);
}
