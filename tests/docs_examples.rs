//! The examples of docs/language.md, run: every ```vdm block is checked, and
//! every transcript (a ```text block whose first line is `$ vdm check ...` or
//! `$ vdm dump ...`) is run and its output compared with what the page shows.
//!
//! How the page names its files:
//! - a transcript's `.vdm` file is the nearest ```vdm block above it that no
//!   transcript has taken yet, unless an earlier block already wrote it;
//! - a block whose first line is a comment `// NAME.vdm: ...` (or
//!   `/// NAME.vdm: ...`), or a ```csv block whose first line is
//!   `# NAME.csv: ...`, is the file NAME (so an `import` or `csv` of another
//!   example finds it);
//! - a block that no transcript takes must check without error;
//! - ```vdm fragment is a corrected line of the file of the transcript above:
//!   it replaces the line of that transcript's first error, and the file so
//!   corrected must check without error;
//! - a path of the repository (`models/...`) is the repository's file, and
//!   the block above its transcript must be that file as it is.
//!
//! A `check` transcript is the whole output; a `dump` transcript, or one with
//! `...` lines, is an excerpt: its lines appear in the output in that order.
//! The time that `--bench` prints is compared with its digits masked.

use std::path::{Path, PathBuf};
use std::process::Command;

/// One fenced block of the page.
struct Block {
    /// The info string after the opening fence (`vdm`, `text`, ...).
    info: String,
    /// The line of the page where the block's first line is (1-based).
    line: usize,
    /// The block's lines.
    body: Vec<String>,
}

fn blocks(page: &str) -> Vec<Block> {
    let lines: Vec<&str> = page.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if let Some(info) = lines[i].strip_prefix("```") {
            let start = i + 1;
            let end = (start..lines.len())
                .find(|&j| lines[j].starts_with("```"))
                .unwrap_or_else(|| panic!("docs/language.md:{}: unclosed fence", i + 1));
            out.push(Block {
                info: info.trim().to_string(),
                line: start + 1,
                body: lines[start..end].iter().map(|l| l.to_string()).collect(),
            });
            i = end + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// The file a block names on its first line: `// NAME.vdm: ...`, `# NAME.csv: ...`.
fn named(block: &Block) -> Option<String> {
    let first = block.body.first()?;
    let rest = first.trim_start_matches(['/', '#']).trim_start();
    let (name, _) = rest.split_once(": ")?;
    let ext = if block.info == "csv" { ".csv" } else { ".vdm" };
    (first.starts_with(['/', '#']) && name.ends_with(ext) && !name.contains(' '))
        .then(|| name.to_string())
}

/// Files the page shows only through their transcript, because what they
/// contain does not print.
fn unprintable(name: &str) -> Option<&'static str> {
    match name {
        "bom.vdm" => Some("\u{FEFF}constant c = 1;\n"),
        _ => None,
    }
}

fn write(dir: &Path, name: &str, body: &[String]) {
    let path = dir.join(name);
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, body.join("\n") + "\n").unwrap();
}

fn run(dir: &Path, args: &[&str]) -> (Option<i32>, Vec<String>) {
    let o = Command::new(env!("CARGO_BIN_EXE_vdm"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap();
    // A byte-order mark quoted in a source line is invisible, and the page
    // cannot show it.
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
    .replace('\u{FEFF}', "");
    (
        o.status.code(),
        text.trim_end_matches('\n')
            .lines()
            .map(str::to_string)
            .collect(),
    )
}

/// The line with every number (a run of digits and points) replaced by `#`.
fn mask_digits(line: &str) -> String {
    let mut out = String::new();
    for c in line.chars() {
        if c.is_ascii_digit() || (c == '.' && out.ends_with('#')) {
            if !out.ends_with('#') {
                out.push('#');
            }
        } else {
            out.push(c);
        }
    }
    out
}

/// Whether `shown` is `actual` (or, as an excerpt, its lines in order in it).
fn matches(shown: &[String], actual: &[String], excerpt: bool) -> bool {
    if !excerpt {
        return shown == actual;
    }
    let mut rest = actual.iter();
    shown
        .iter()
        .filter(|l| l.trim() != "...")
        .all(|l| rest.any(|a| a == l))
}

/// What went wrong with the examples, one entry per example.
#[derive(Default)]
struct Report {
    failures: Vec<String>,
    blocks: usize,
    transcripts: usize,
}

impl Report {
    fn check_alone(&mut self, dir: &Path, line: usize, body: &[String]) {
        let name = format!("block_at_line_{line}.vdm");
        write(dir, &name, body);
        let (code, out) = run(dir, &["check", &name]);
        self.blocks += 1;
        if code != Some(0) {
            self.failures.push(format!(
                "docs/language.md:{line}: the block that no transcript shows does not check:\n{}",
                out.join("\n")
            ));
        }
    }
}

/// The file and line of the first error in a check's output (`FILE:L:C: error: ...`).
fn first_error(output: &[String]) -> Option<(String, usize)> {
    output.iter().find_map(|l| {
        let (place, _) = l.split_once(": error: ")?;
        let mut parts = place.rsplitn(3, ':');
        let (_, line, file) = (parts.next()?, parts.next()?, parts.next()?);
        Some((file.to_string(), line.parse().ok()?))
    })
}

impl Report {
    fn check_corrected(&mut self, dir: &Path, file: &str, line: usize, fragment: &Block) {
        let text = std::fs::read_to_string(dir.join(file)).unwrap();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        lines[line - 1] = fragment.body.join("\n");
        let name = format!("corrected_at_line_{}.vdm", fragment.line);
        write(dir, &name, &lines);
        let (code, out) = run(dir, &["check", &name]);
        if code != Some(0) {
            self.failures.push(format!(
                "docs/language.md:{}: `{file}` with line {line} corrected does not check:\n{}",
                fragment.line,
                out.join("\n")
            ));
        }
    }
}

#[test]
fn every_example_of_the_language_reference_checks_and_prints_what_the_page_shows() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let page = std::fs::read_to_string(root.join("docs/language.md")).unwrap();
    let dir = std::env::temp_dir().join(format!("vdm-docs-examples-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // The repository's models, at the paths the page uses (`models/...`).
    copy_tree(&root.join("models"), &dir.join("models"));

    let mut report = Report::default();
    let mut pending: Option<(usize, Vec<String>)> = None;
    // The file and the first error line of the last transcript.
    let mut last_error: Option<(String, usize)> = None;
    for block in blocks(&page) {
        match block.info.as_str() {
            "vdm" | "csv" => {
                if let Some(name) = named(&block) {
                    write(&dir, &name, &block.body);
                    report.blocks += 1;
                } else if block.info == "vdm" {
                    if let Some((line, body)) = pending.take() {
                        report.check_alone(&dir, line, &body);
                    }
                    pending = Some((block.line, block.body));
                }
            }
            "vdm fragment" => {
                report.blocks += 1;
                match &last_error {
                    Some((file, line)) => report.check_corrected(&dir, file, *line, &block),
                    None => report.failures.push(format!(
                        "docs/language.md:{}: a corrected line without an error above it",
                        block.line
                    )),
                }
            }
            "text" if block.body.first().is_some_and(|l| l.starts_with("$ vdm ")) => {
                let command = block.body[0].trim_start_matches("$ vdm ").to_string();
                let args: Vec<&str> = command.split_whitespace().collect();
                for file in args.iter().filter(|a| a.ends_with(".vdm")) {
                    let path = dir.join(file);
                    if file.starts_with("models/") {
                        let shown = pending.take().map(|(_, b)| b.join("\n") + "\n");
                        let real = std::fs::read_to_string(root.join(file)).unwrap();
                        if shown.as_deref() != Some(real.as_str()) {
                            report.failures.push(format!(
                                "docs/language.md:{}: the block above `{file}` is not that file",
                                block.line
                            ));
                        }
                    } else if !path.exists() {
                        if let Some(text) = unprintable(file) {
                            std::fs::write(&path, text).unwrap();
                        } else if let Some((_, body)) = pending.take() {
                            write(&dir, file, &body);
                            report.blocks += 1;
                        } else {
                            report.failures.push(format!(
                                "docs/language.md:{}: no block above shows `{file}`",
                                block.line
                            ));
                        }
                    }
                }
                let (_, mut actual) = run(&dir, &args);
                let mut shown = block.body[1..].to_vec();
                if args.contains(&"--bench") {
                    actual = actual.iter().map(|l| mask_digits(l)).collect();
                    shown = shown.iter().map(|l| mask_digits(l)).collect();
                }
                last_error = first_error(&actual);
                let excerpt = args[0] == "dump" || shown.iter().any(|l| l.trim() == "...");
                report.transcripts += 1;
                if !matches(&shown, &actual, excerpt) {
                    report.failures.push(format!(
                        "docs/language.md:{}: `vdm {command}` prints\n{}\n\nand the page shows\n{}",
                        block.line,
                        actual.join("\n"),
                        shown.join("\n")
                    ));
                }
            }
            _ => {}
        }
    }
    if let Some((line, body)) = pending.take() {
        report.check_alone(&dir, line, &body);
    }
    assert!(
        report.failures.is_empty(),
        "{} example(s) of docs/language.md differ from what vdm does:\n\n{}",
        report.failures.len(),
        report.failures.join("\n\n")
    );
    // The page's examples, counted, so that a page the parser misreads fails.
    assert!(report.blocks >= 30, "only {} blocks read", report.blocks);
    assert!(
        report.transcripts >= 25,
        "only {} transcripts run",
        report.transcripts
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

fn copy_tree(from: &Path, to: &Path) {
    if from.is_dir() {
        std::fs::create_dir_all(to).unwrap();
        for entry in std::fs::read_dir(from).unwrap() {
            let entry = entry.unwrap();
            copy_tree(&entry.path(), &to.join(entry.file_name()));
        }
    } else {
        std::fs::copy(from, to).unwrap();
    }
}
