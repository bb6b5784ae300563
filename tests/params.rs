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

/// `vdm solve` of corner90_lsd (a chain of four steps) with `--params
/// FILE`; the final time.
fn corner_final_time(params: &std::path::Path) -> f64 {
    let out = std::env::temp_dir().join(format!(
        "vdm-params-{}-{}.json",
        std::process::id(),
        params.file_name().unwrap().to_string_lossy()
    ));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/corner90.vdm"))
        .args(["--problem", "corner90_lsd", "--quiet", "--params"])
        .arg(params)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    j["final_time"].as_f64().unwrap()
}

#[cfg(target_os = "linux")]
#[test]
fn a_parameter_file_is_read_once_so_a_pipe_reaches_every_step() {
    // `--params <(...)` is a pipe: it can be read once. Every step of the
    // chain must see its values (a read per step gave the later steps the
    // defaults, silently).
    let dir = std::env::temp_dir().join(format!("vdm-params-pipe-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = "chassis.m = \"250 kg\"\n";
    let file = dir.join("file.toml");
    std::fs::write(&file, text).unwrap();
    let pipe = dir.join("pipe.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&pipe)
        .status()
        .unwrap();
    assert!(made.success());
    let writer = {
        let pipe = pipe.clone();
        std::thread::spawn(move || std::fs::write(pipe, text).unwrap())
    };
    let from_pipe = corner_final_time(&pipe);
    {
        // A writer still waiting for a reader (the file never opened) is
        // let go by a non-blocking reader instead of hanging the test.
        use std::os::unix::fs::OpenOptionsExt;
        const O_NONBLOCK: i32 = 0o4000;
        let _ = std::fs::OpenOptions::new()
            .read(true)
            .custom_flags(O_NONBLOCK)
            .open(&pipe);
    }
    let _ = writer.join();
    let from_file = corner_final_time(&file);
    assert_eq!(from_pipe, from_file);
    let _ = std::fs::remove_dir_all(&dir);
}
