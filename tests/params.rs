//! Parameter files: dotted keys override defaults; a missing or misspelt
//! key, a wrong unit, a NaN or a value of the wrong type is an error naming
//! the key.

use std::path::PathBuf;

use vdm::params::{apply_text, ParamError};

fn model_params() -> Vec<vdm_dsl::checked::Param> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/single_track.vdm");
    let c = vdm_dsl::check_files(&[path]);
    c.program
        .unwrap()
        .model("single_track_mf")
        .unwrap()
        .params
        .clone()
}

fn run(text: &str) -> (Result<(), ParamError>, Vec<f64>) {
    let params = model_params();
    let mut values: Vec<f64> = params.iter().map(|p| p.default).collect();
    let r = apply_text(
        "car.toml",
        text,
        &params,
        &["engine.Tn".to_string()],
        &mut values,
    );
    (r, values)
}

fn index(key: &str) -> usize {
    model_params().iter().position(|p| p.key == key).unwrap()
}

/// The parameter file shipped in `models/` (the one a user copies and edits
/// for `--params`), and the reference beside the project when it is there.
fn parameter_files() -> Vec<(PathBuf, String)> {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let shipped = root.join("models/fsae.toml");
    let text = std::fs::read_to_string(&shipped).expect("models/fsae.toml is shipped");
    let mut out = vec![(shipped, text)];
    let reference = root.join("../shared/reference/fsae.toml");
    if let Ok(r) = std::fs::read_to_string(&reference) {
        assert_eq!(r, out[0].1, "models/fsae.toml differs from the reference");
        out.push((reference, r));
    }
    out
}

#[test]
fn the_shipped_parameter_file_applies_cleanly() {
    for (_, text) in parameter_files() {
        the_file_applies_cleanly(&text);
    }
}

fn the_file_applies_cleanly(text: &str) {
    let params = model_params();
    let mut values: Vec<f64> = params.iter().map(|p| p.default).collect();
    let c =
        vdm_dsl::check_files(&[PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/fsae.vdm")]);
    let all: Vec<String> = c
        .program
        .unwrap()
        .params
        .iter()
        .map(|p| p.key.clone())
        .collect();
    apply_text("fsae.toml", text, &params, &all, &mut values).unwrap();
    for (p, v) in params.iter().zip(&values) {
        assert_eq!(p.default, *v, "{}", p.key);
    }
}

#[test]
fn numbers_and_quantities_override_defaults() {
    let (r, v) = run("[chassis]\nm = 300\n[wheel]\nR = \"250 mm\"\n");
    r.unwrap();
    assert_eq!(v[index("chassis.m")], 300.0);
    assert!((v[index("wheel.R")] - 0.25).abs() < 1e-15);
}

#[test]
fn a_misspelt_key_is_named_with_a_suggestion() {
    let (r, _) = run("[chassis]\nmm = 300\n");
    let e = r.unwrap_err();
    assert!(
        matches!(&e, ParamError::UnknownKey { key, suggestion: Some(s), .. } if key == "chassis.mm" && s == "chassis.m"),
        "{e}"
    );
    assert!(e.to_string().contains("chassis.mm"));
}

#[test]
fn keys_of_other_models_are_allowed() {
    let (r, _) = run("[engine]\nTn = 80\n");
    r.unwrap();
}

#[test]
fn a_wrong_unit_is_named() {
    let (r, _) = run("[wheel]\nR = \"0.23 s\"\n");
    let e = r.unwrap_err();
    assert!(
        e.to_string().contains("wheel.R") && e.to_string().contains("`s`"),
        "{e}"
    );
}

#[test]
fn nan_and_wrong_types_are_errors() {
    for text in [
        "[chassis]\nm = nan\n",
        "[chassis]\nm = true\n",
        "[chassis]\nm = \"heavy\"\n",
    ] {
        let (r, _) = run(text);
        let e = r.unwrap_err();
        assert!(e.to_string().contains("chassis.m"), "{e}");
    }
    let (r, _) = run("not toml [");
    assert!(matches!(r, Err(ParamError::Toml(..))));
}

#[test]
fn a_value_outside_the_declared_range_is_named_with_the_range() {
    // `models/fsae.vdm` declares `chassis.m` with `min = 1 kg`.
    let (r, _) = run("[chassis]\nm = 0\n");
    let e = r.unwrap_err().to_string();
    assert!(
        e.contains("`chassis.m`") && e.contains("0 kg is outside [1 kg, inf]"),
        "{e}"
    );
    let (r, _) = run("[chassis]\nm = 280\n");
    r.unwrap();
}
