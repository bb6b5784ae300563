//! The reference models and problems of `models/` pass `vdm check` with no
//! error and no warning; snapshots of their parsed form (printed back as
//! canonical text) and of their checked form (`vdm dump`).

use std::path::PathBuf;

const FILES: &[&str] = &[
    "fsae",
    "single_track",
    "four_wheel",
    "corner90",
    "halfcircle",
    "stepsteer",
];

/// The repository's `models/` (beside this crate).
fn models_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the dsl crate is in the repository")
        .join("models")
}

fn path(name: &str) -> PathBuf {
    models_dir().join(format!("{name}.vdm"))
}

#[test]
fn every_model_file_checks_clean() {
    for f in FILES {
        let c = vdm_dsl::check_files(&[path(f)]);
        assert!(c.diagnostics.is_empty(), "{f}.vdm:\n{}", c.render());
        assert!(c.program.is_some());
    }
}

#[test]
fn all_six_models_and_every_problem_exist() {
    let c = vdm_dsl::check_files(&[
        path("corner90"),
        path("halfcircle"),
        path("stepsteer"),
        path("single_track"),
    ]);
    let p = c.program.expect("checks");
    for m in [
        "single_track_linear",
        "single_track_mf",
        "single_track_transient",
        "four_wheel_kinematic",
        "four_wheel_open",
        "four_wheel_lsd",
    ] {
        assert!(p.model(m).is_some(), "model {m} missing");
    }
    for q in [
        "corner90_open",
        "corner90_lsd",
        "halfcircle_linear_40",
        "halfcircle_mf_40",
        "halfcircle_linear_82",
        "halfcircle_mf_82",
        "stepsteer_mf",
        "stepsteer_transient",
    ] {
        assert!(p.problem(q).is_some(), "problem {q} missing");
    }
}

#[test]
fn four_wheel_models_balance() {
    let c = vdm_dsl::check_files(&[path("four_wheel")]);
    let p = c.program.expect("checks");
    for name in ["four_wheel_open", "four_wheel_lsd"] {
        let m = p.model(name).unwrap();
        assert_eq!(m.states.len(), 10);
        assert_eq!(m.algebraics.len(), 7);
        assert_eq!(m.equations.len(), m.states.len() + m.algebraics.len());
        assert_eq!(m.constraints.len(), 1);
        // a * b <= pedal_eps, normalised to a * b - pedal_eps <= 0.
        assert_eq!(
            (m.constraints[0].lower, m.constraints[0].upper),
            (f64::NEG_INFINITY, 0.0)
        );
        let eps = m
            .params
            .iter()
            .find(|q| q.key == "pedal_eps")
            .expect("pedal_eps");
        assert_eq!(eps.default, 1e-4, "PROBLEMS.md states a b <= 1e-4");
    }
    // The lsd model differs from the open one only by its differential ratio.
    let open = p.model("four_wheel_open").unwrap();
    let lsd = p.model("four_wheel_lsd").unwrap();
    assert!(open.params.iter().any(|q| q.key == "differential.mu_open"));
    assert!(lsd.params.iter().any(|q| q.key == "differential.mu_lsd"));
    assert!(!lsd.params.iter().any(|q| q.key == "differential.mu_open"));
}

#[test]
fn parameter_keys_match_the_shipped_toml() {
    // models/fsae.toml is a copy of the reference (tests/params.rs checks
    // that they are equal where the reference exists).
    let text = std::fs::read_to_string(models_dir().join("fsae.toml"))
        .expect("models/fsae.toml is shipped");
    let table: toml::Table = text.parse().expect("fsae.toml parses");
    let c = vdm_dsl::check_files(&[path("fsae"), path("corner90")]);
    let p = c.program.expect("checks");
    let mut keys = 0;
    for (group, v) in &table {
        for (k, val) in v.as_table().expect("a group") {
            let key = format!("{group}.{k}");
            let param = p
                .params
                .iter()
                .find(|q| q.key == key)
                .unwrap_or_else(|| panic!("no parameter for {key}"));
            assert_eq!(
                param.default,
                val.as_float()
                    .unwrap_or_else(|| val.as_integer().unwrap() as f64),
                "{key}"
            );
            keys += 1;
        }
    }
    // Vehicle parameters live in groups (dotted keys); the one problem
    // parameter outside a group is the pedal relaxation of the homotopy.
    let grouped: Vec<_> = p.params.iter().filter(|q| q.key.contains('.')).collect();
    assert_eq!(
        keys,
        grouped.len(),
        "every vehicle parameter has a key in fsae.toml"
    );
    let ungrouped: Vec<_> = p
        .params
        .iter()
        .filter(|q| !q.key.contains('.'))
        .map(|q| q.key.as_str())
        .collect();
    assert_eq!(ungrouped, ["pedal_eps"]);
}

#[test]
fn parsed_forms() {
    for f in FILES {
        let text = std::fs::read_to_string(path(f)).unwrap();
        let m = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), &text).expect("parses");
        let printed = vdm_dsl::pretty::module(&m);
        // Printing is a fixed point: parse(print(m)) prints the same.
        let again = vdm_dsl::parse::parse(vdm_dsl::source::FileId(0), &printed)
            .expect("printed form parses");
        assert_eq!(vdm_dsl::pretty::module(&again), printed, "{f}");
        insta::assert_snapshot!(format!("parsed_{f}"), printed);
    }
}

#[test]
fn checked_forms() {
    for f in [
        "single_track",
        "four_wheel",
        "corner90",
        "halfcircle",
        "stepsteer",
    ] {
        let c = vdm_dsl::check_files(&[path(f)]);
        let p = c.program.expect("checks");
        let root = p
            .sources
            .files()
            .iter()
            .position(|s| s.path.as_deref() == Some(path(f).as_path()))
            .unwrap();
        let mut out = String::new();
        for m in p.models.iter().filter(|m| m.span.file.0 as usize == root) {
            out.push_str(&vdm_dsl::dump::model(m, &p));
        }
        for q in &p.problems {
            out.push_str(&vdm_dsl::dump::problem(q, &p));
        }
        insta::assert_snapshot!(format!("checked_{f}"), out);
    }
}
