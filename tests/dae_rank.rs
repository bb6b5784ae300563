//! A DAE that the structural test accepts but whose equations do not
//! determine its derivatives and algebraic unknowns (two equations that are
//! multiples of each other) is solved with a warning that names the
//! dependent equations, on the log and in the result's chain records
//! (issue 20); none of the reference models gets it. The same for a
//! transcription whose equality rows outnumber the unknowns left to them
//! (variables fixed by equal bounds): none of the reference problems has
//! such rows.

use std::path::PathBuf;
use std::process::Command;

use vdm::runtime::collocation::dae_rank;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn dependent_equations_are_named_in_a_warning() {
    let dir = std::env::temp_dir().join(format!("vdm-dae-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r.json");
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(root().join("tests/fixtures/singular.vdm"))
        .args(["--problem", "split_time", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("warning: model `split`: the DAE's 4 equations determine only 3")
            && text.contains("equations eq3, eq4 are dependent"),
        "{text}"
    );
    let sol = vdm::OcpSolution::read_json(&out).unwrap();
    assert_eq!(sol.chain[0].warnings.len(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_reference_model_is_rank_deficient() {
    for file in [
        "corner90.vdm",
        "laps.vdm",
        "stepsteer.vdm",
        "halfcircle.vdm",
    ] {
        let path = root().join("models").join(file);
        let loaded = vdm::load::check(&[path]).unwrap();
        for (k, pr) in loaded.program.problems.iter().enumerate() {
            let (model, _) =
                vdm::load::model_for(&loaded.program, k, &vdm_models::Models, false).unwrap();
            let info = model.info();
            let mut p = info.default_params();
            let values = vdm::problem::parameter_values(&loaded.program, pr, None).unwrap();
            for (q, v) in loaded.program.models[pr.model].params.iter().zip(values) {
                if let Some(i) = info.param_index(&q.key) {
                    p[i] = v;
                }
            }
            let found = dae_rank(model.as_ref(), &p).unwrap();
            assert!(found.is_none(), "{file} {}: {}", pr.name, found.unwrap());
        }
    }
}

#[test]
fn a_block_that_overflows_once_scaled_is_not_judged() {
    // A mass of 1e300 kg overflowed the scaled block and the SVD's failure
    // ended the run as "invalid problem: the DAE's rank check:
    // NoConvergence"; the check only warns, and the solve reports the rows.
    let path = root().join("models/corner90.vdm");
    let loaded = vdm::load::check(&[path]).unwrap();
    let k = loaded
        .program
        .problems
        .iter()
        .position(|p| p.name == "corner90_lsd")
        .unwrap();
    let (model, _) = vdm::load::model_for(&loaded.program, k, &vdm_models::Models, false).unwrap();
    let info = model.info();
    let mut p = info.default_params();
    p[info.param_index("chassis.m").expect("the mass")] = 1e300;
    assert_eq!(dae_rank(model.as_ref(), &p).unwrap(), None);
}

#[test]
fn a_path_fixed_by_equal_bounds_under_radau_names_its_dependent_rows() {
    // The point held on the centre line (`bound w in [0 m, 0 m]`): each
    // Radau interval has three collocation points where the fixed offset
    // forces the relative heading to 0 and one held curvature control, so
    // one relation of `xi` an interval has no unknown left. The periodic
    // condition on the fixed `w` holds by its bounds and makes no row.
    let dir = std::env::temp_dir().join(format!("vdm-dep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("r.json");
    let run = |scheme: &str| {
        let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
            .arg("solve")
            .arg(root().join("tests/fixtures/stadium.vdm"))
            .args([
                "--problem",
                "centre_line",
                "--nodes",
                "30",
                "--max-iter",
                "3",
            ])
            .args(["--scheme", scheme, "--quiet", "--out"])
            .arg(&out)
            .output()
            .unwrap();
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let text = run("radau3");
    assert!(
        text.contains("warning: the equality rows are dependent at every point: 30 of 1083")
            && text.contains("collocation relation of `xi`")
            && !text.contains("periodic condition on `w`"),
        "{text}"
    );
    let sol = vdm::OcpSolution::read_json(&out).unwrap();
    assert!(sol.chain[0].warnings[0].contains("30 of 1083"));
    // One collocation point an interval: every row has its unknown.
    let text = run("midpoint");
    assert!(!text.contains("dependent"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn no_reference_problem_has_dependent_equality_rows() {
    for file in [
        "corner90.vdm",
        "laps.vdm",
        "stepsteer.vdm",
        "halfcircle.vdm",
    ] {
        let path = root().join("models").join(file);
        let loaded = vdm::load::check(&[path]).unwrap();
        for (k, pr) in loaded.program.problems.iter().enumerate() {
            let (model, _) =
                vdm::load::model_for(&loaded.program, k, &vdm_models::Models, false).unwrap();
            let values = vdm::problem::parameter_values(&loaded.program, pr, None).unwrap();
            let params = vdm::problem::set_values(&loaded.program, pr, values).unwrap();
            let spec = vdm::problem::ocp_spec(&loaded.program, pr, &params, None, None).unwrap();
            let tr = vdm::runtime::collocation::Transcription::new(model.as_ref(), &spec).unwrap();
            let found = tr.dependent_rows();
            assert!(found.is_none(), "{file} {}: {}", pr.name, found.unwrap());
        }
    }
}
