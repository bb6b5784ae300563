//! The README's two solves, run as it shows them: the main job's chain
//! (`corner90_lsd`: its iterations and lap time in the text) and the
//! Catalunya lap (every line of its transcript). Times are the machine's and
//! are compared with their digits masked; iterations, lap times and
//! objectives are the solver's and must be the page's to the digit.

use std::path::PathBuf;
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// `vdm solve FILE --problem P --out DIR/NAME` from the repository's root:
/// the printed summary lines (each step's, and the last one).
fn solve(file: &str, problem: &str, name: &str) -> Vec<String> {
    let dir = std::env::temp_dir().join(format!("vdm-readme-{}-{problem}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .current_dir(root())
        .args(["solve", file, "--problem", problem, "--out"])
        .arg(dir.join(name))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
    let dir = dir.display().to_string() + "/";
    text.lines()
        .filter(|l| {
            (l.starts_with('[') && l.contains(": solved after "))
                || l.starts_with(&format!("{problem}: "))
        })
        .map(|l| l.replace(&dir, ""))
        .collect()
}

/// The line with each run of digits after `, ` or `(` and before ` s`
/// (a wall time) masked.
fn mask_times(line: &str) -> String {
    let mut out = line.to_string();
    for (open, close) in [(", ", " s"), ("(", " s in all)")] {
        if let Some(end) = out.rfind(close) {
            if let Some(start) = out[..end].rfind(open) {
                let number = &out[start + open.len()..end];
                if number.chars().all(|c| c.is_ascii_digit() || c == '.') {
                    out.replace_range(start + open.len()..end, "#");
                }
            }
        }
    }
    out
}

#[test]
fn the_main_jobs_chain_is_the_one_the_readme_describes() {
    let text = readme();
    let lines = solve("models/corner90.vdm", "corner90_lsd", "corner90_lsd.json");
    let iterations: Vec<String> = lines[..lines.len() - 1]
        .iter()
        .map(|l| {
            let rest = l.split(": solved after ").nth(1).unwrap();
            rest.split(' ').next().unwrap().to_string()
        })
        .collect();
    let t = lines
        .last()
        .and_then(|l| l.split("T = ").nth(1))
        .and_then(|r| r.split(' ').next())
        .unwrap();
    // The README's sentence, with its line breaks.
    let said = format!("{} iterations, T = {t} s", iterations.join(" + "));
    let flat = text.split_whitespace().collect::<Vec<_>>().join(" ");
    assert!(flat.contains(&said), "the README does not say `{said}`");
}

#[test]
fn the_catalunya_lap_prints_what_the_readme_shows() {
    let text = readme();
    let command =
        "cargo run --release -- solve models/laps.vdm --problem catalunya_lsd --out catalunya.json";
    let at = text.find(command).expect("the README's lap command");
    let block = &text[at..];
    let start = block.find("```text\n").expect("its transcript") + "```text\n".len();
    let end = start + block[start..].find("```").unwrap();
    let shown: Vec<String> = block[start..end].lines().map(mask_times).collect();
    let printed: Vec<String> = solve("models/laps.vdm", "catalunya_lsd", "catalunya.json")
        .iter()
        .map(|l| mask_times(l))
        .collect();
    assert_eq!(printed, shown);
}
