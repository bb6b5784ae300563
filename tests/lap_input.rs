//! Lap problems that are not laps: a periodic condition on part of a lap
//! (in the file, and from a parameter when solved), a horizon that ends
//! before it starts, a grid too coarse for a CSV circuit's points, and a
//! guess solved in the other independent variable.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn vdm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("vdm-lap-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn check_refuses_part_of_a_lap_as_periodic_and_an_empty_horizon_and_warns_of_a_coarse_grid() {
    let o = vdm(&["check", "tests/fixtures/lap_input.vdm"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    insta::assert_snapshot!("lap_input_check", text(&o));
}

/// A grid from `--nodes` gets the warning the checker gives the file's own
/// grids (`coarse-mesh`), before the solve; a fine enough one does not.
#[test]
fn a_coarse_grid_from_the_command_line_warns_when_solved() {
    let out = temp("coarse.json");
    let solve = |nodes: &str| {
        let o = vdm(&[
            "solve",
            "models/laps.vdm",
            "--problem",
            "catalunya_st_relaxed",
            "--nodes",
            nodes,
            "--max-iter",
            "0",
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ]);
        text(&o)
    };
    let t = solve("40");
    assert!(
        t.contains("warning: the grid's 40 intervals are 116.2 m long on average, and the track file's points 5.0 m apart"),
        "{t}"
    );
    assert!(!solve("300").contains("the track file's points"));
}

#[test]
fn a_periodic_horizon_from_a_parameter_is_refused_when_solved_and_nothing_is_written() {
    let out = temp("quarter.json");
    let o = vdm(&[
        "solve",
        "tests/fixtures/lap_param.vdm",
        "--problem",
        "quarter_param",
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(1), "{t}");
    assert!(
        t.contains("`periodic` on a horizon of 78.54 m, 0.2500 laps of the track (314.159 m)"),
        "{t}"
    );
    assert!(!t.contains("problem `quarter_param`: problem"), "{t}");
    assert!(!Path::new(&out).exists());
}

#[test]
fn a_guess_solved_in_time_cannot_start_a_problem_in_s() {
    let in_time = temp("in_time.json");
    let o = vdm(&[
        "solve",
        "tests/fixtures/bounds.vdm",
        "--problem",
        "wider",
        "--quiet",
        "--out",
        in_time.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let out = temp("ring.json");
    let o = vdm(&[
        "solve",
        "tests/fixtures/ring.vdm",
        "--problem",
        "ring_lap",
        "--guess",
        in_time.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let t = text(&o);
    assert!(!o.status.success(), "{t}");
    assert!(
        t.contains("it was solved in time and the problem is solved in s"),
        "{t}"
    );
    assert!(!out.exists());
}
