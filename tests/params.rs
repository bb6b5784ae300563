//! Parameter files: dotted keys override defaults; a missing or misspelt
//! key, a wrong unit, a NaN or a value of the wrong type is an error naming
//! the key, and so is a value for a parameter the problem `set`s; extreme
//! numbers in the messages are in scientific notation.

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

#[test]
fn huge_and_tiny_numbers_in_messages_are_in_scientific_notation() {
    use vdm::params::format_number;
    for (x, shown) in [
        (1e300, "1e300"),
        (-1e300, "-1e300"),
        (2.5e-9, "2.5e-9"),
        (1e6, "1e6"),
        (999_999.5, "999999.5"),
        (0.1, "0.1"),
        (1e-4, "0.0001"),
        (280.0, "280"),
        (0.0, "0"),
        (f64::INFINITY, "inf"),
    ] {
        assert_eq!(format_number(x), shown);
        if x.is_finite() {
            assert_eq!(format_number(x).parse::<f64>().unwrap(), x, "round trip");
        }
    }
    assert_eq!(format_number(f64::NAN), "NaN");
    let (r, _) = run("[chassis]\nm = -1e300\n");
    let e = r.unwrap_err().to_string();
    assert!(e.contains("-1e300 kg is outside [1 kg, inf]"), "{e}");
}

/// `vdm solve FILE --problem P --params PARAMS --quiet --out DIR/r.json`:
/// exit code, standard output, standard error, and the final time written.
fn solve_with(
    file: &std::path::Path,
    problem: &str,
    params: &std::path::Path,
    dir: &std::path::Path,
) -> (Option<i32>, String, String, Option<f64>) {
    let out = dir.join(format!("{problem}.json"));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_vdm"))
        .arg("solve")
        .arg(file)
        .args(["--problem", problem, "--quiet", "--params"])
        .arg(params)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let t = std::fs::read_to_string(&out)
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|j| j["final_time"].as_f64());
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        t,
    )
}

#[test]
fn a_value_for_a_parameter_the_problem_sets_is_refused() {
    let dir = std::env::temp_dir().join(format!("vdm-params-set-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let params = dir.join("a3.toml");
    std::fs::write(&params, "amax = 3.0\n").unwrap();
    let sweep = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sweep.vdm");
    // `cart_set` has `set amax = 2 m/s^2`: the file's 3 would be lost in
    // silence (T = 2 sqrt(dist / amax) of amax = 2). Refused before any
    // solve, as `vdm sweep` refuses to sweep `amax` of `cart_set`.
    let (code, stdout, stderr, t) = solve_with(&sweep, "cart_set", &params, &dir);
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    assert!(
        stderr.contains(&format!(
            "{}: `amax`: problem `cart_set` sets `amax` (`set`): the file's value would be overridden",
            params.display()
        )),
        "{stderr}"
    );
    assert!(!stdout.contains("[1/"), "a step was solved: {stdout}");
    assert_eq!(t, None, "a result was written");
    // A problem without the `set` takes the file's value.
    let (code, stdout, stderr, t) = solve_with(&sweep, "cart_time", &params, &dir);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    let want = 2.0 * (1.0f64 / 3.0).sqrt();
    assert!((t.unwrap() - want).abs() < 1e-6, "T = {t:?}, not {want}");
    // A step of a chain (a problem another starts from) keeps its `set`s:
    // the file's value holds in the stated problem.
    let chain = dir.join("chain.vdm");
    std::fs::write(
        &chain,
        r#"
parameter amax: m/s^2 = 1 (min = 0.01, max = 100);

model cart {
    state p: m;
    state v: m/s;
    control u: 1 (min = -1, max = 1);
    equation der(p) = v;
    equation der(v) = amax * u;
}

problem relaxed {
    model cart;
    set amax = 2 m/s^2;
    initial p = 0 m;
    initial v = 0 m/s;
    final p = 1 m;
    final v = 0 m/s;
    minimize final_time;
    time in [0.1 s, 100 s];
    intervals 10;
}

problem stated {
    model cart;
    initial p = 0 m;
    initial v = 0 m/s;
    final p = 1 m;
    final v = 0 m/s;
    minimize final_time;
    time in [0.1 s, 100 s];
    intervals 40;
    guess from relaxed;
}
"#,
    )
    .unwrap();
    let (code, stdout, stderr, t) = solve_with(&chain, "stated", &params, &dir);
    assert_eq!(code, Some(0), "{stdout}{stderr}");
    assert!(stdout.contains("[1/2] relaxed"), "{stdout}");
    assert!((t.unwrap() - want).abs() < 1e-6, "T = {t:?}, not {want}");
    // Asked for on its own, that step is the problem solved: its `set`
    // would override the file's value, and it is refused.
    let (code, stdout, stderr, t) = solve_with(&chain, "relaxed", &params, &dir);
    assert_eq!(code, Some(1), "{stdout}{stderr}");
    assert!(stderr.contains("problem `relaxed` sets `amax`"), "{stderr}");
    assert_eq!(t, None, "a result was written");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_compound_unit_in_a_parameter_file_needs_no_brackets() {
    // "3 m/s^2" was refused as "expected a number with an optional unit";
    // the language's brackets (`3 [m/s^2]`) are not needed where the whole
    // string is one quantity.
    let dir = std::env::temp_dir().join(format!("vdm-params-units-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sweep = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/sweep.vdm");
    let want = 2.0 * (1.0f64 / 3.0).sqrt();
    for text in [
        "amax = \"3 m/s^2\"\n",
        "amax = \"3 [m/s^2]\"\n",
        "amax = \"10.8 km/h/s\"\n",
    ] {
        let params = dir.join("a.toml");
        std::fs::write(&params, text).unwrap();
        let (code, stdout, stderr, t) = solve_with(&sweep, "cart_time", &params, &dir);
        assert_eq!(code, Some(0), "{text}: {stdout}{stderr}");
        assert!(
            (t.unwrap() - want).abs() < 1e-6,
            "{text}: T = {t:?}, not {want}"
        );
    }
    let params = dir.join("b.toml");
    std::fs::write(&params, "amax = \"3 kg/s^2\"\n").unwrap();
    let (code, _, stderr, _) = solve_with(&sweep, "cart_time", &params, &dir);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("`3 kg/s^2` is in `N/m`, but the parameter is in `m/s^2`"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
