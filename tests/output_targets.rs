//! Where `vdm solve --out` and `vdm compile --emit` may write: never over
//! a file that is not regular (a FIFO, a device, a symbolic link to one:
//! the temporary-file-and-rename write would replace the node itself), and
//! `--emit` never over one of its inputs or their imports; what is written
//! is written whole (a temporary file renamed over the target).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn vdm(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vdm"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh folder of the test's own.
fn folder(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("vdm-targets-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests")
        .join("fixtures")
        .join(name)
}

#[cfg(unix)]
fn mkfifo(path: &Path) {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

#[cfg(unix)]
fn is_fifo(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(path).is_ok_and(|m| m.file_type().is_fifo())
}

/// Hidden temporary files (`.NAME.PID-K.tmp`) left in `dir`.
fn leftovers(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.') && n.ends_with(".tmp"))
        .collect()
}

fn solve_to(out: &Path) -> Output {
    let model = fixture("sweep.vdm");
    vdm(&[
        "solve".as_ref(),
        model.as_os_str(),
        "--problem".as_ref(),
        "cart_time".as_ref(),
        "--quiet".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

#[cfg(unix)]
#[test]
fn solve_refuses_an_out_or_a_csv_that_is_a_fifo_or_a_link_to_one() {
    let d = folder("solve");
    let fifo = d.join("pipe.json");
    mkfifo(&fifo);
    let o = solve_to(&fifo);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("is a FIFO (named pipe), not a regular file") && e.contains("pipe.json"),
        "{e}"
    );
    assert!(is_fifo(&fifo), "the FIFO is still a FIFO");
    assert!(!d.join("pipe.csv").exists(), "nothing written beside it");
    // A symbolic link to the FIFO, as --out and as the CSV beside it.
    let link = d.join("link.json");
    std::os::unix::fs::symlink(&fifo, &link).unwrap();
    let o = solve_to(&link);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("is a symbolic link to"),
        "{}",
        stderr(&o)
    );
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    std::os::unix::fs::symlink(&fifo, d.join("r.csv")).unwrap();
    let o = solve_to(&d.join("r.json"));
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("its CSV") && e.contains("r.csv"), "{e}");
    assert!(!d.join("r.json").exists());
    assert!(is_fifo(&fifo));
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    // A regular target is still written.
    let o = solve_to(&d.join("ok.json"));
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("ok.json").is_file() && d.join("ok.csv").is_file());
    let _ = std::fs::remove_dir_all(&d);
}

/// A model file that imports another: `main.vdm` holds the problems,
/// `cart.vdm` the parameters and the model.
fn two_files(d: &Path) -> (PathBuf, PathBuf) {
    let text = std::fs::read_to_string(fixture("sweep.vdm")).unwrap();
    let at = text.find("/// A coarse first solve").unwrap();
    let cart = d.join("cart.vdm");
    let main = d.join("main.vdm");
    std::fs::write(&cart, &text[..at]).unwrap();
    std::fs::write(&main, format!("import \"cart.vdm\";\n\n{}", &text[at..])).unwrap();
    (main, cart)
}

fn compile_to(file: &Path, emit: &Path) -> Output {
    vdm(&[
        "compile".as_ref(),
        file.as_os_str(),
        "--emit".as_ref(),
        emit.as_os_str(),
    ])
}

#[test]
fn compile_emit_refuses_its_inputs_and_their_imports() {
    let d = folder("inputs");
    let (main, cart) = two_files(&d);
    let before = (std::fs::read(&main).unwrap(), std::fs::read(&cart).unwrap());
    for (target, says) in [
        (main.clone(), "is the input file"),
        (d.join(".").join("main.vdm"), "is the input file"),
        (cart.clone(), "is the imported file"),
        (
            d.join("sub").join("..").join("cart.vdm"),
            "is the imported file",
        ),
    ] {
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let o = compile_to(&main, &target);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--emit") && e.contains(says), "{e}");
    }
    #[cfg(unix)]
    {
        let link = d.join("link.rs");
        std::os::unix::fs::symlink(&cart, &link).unwrap();
        let o = compile_to(&main, &link);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("is the imported file"),
            "{}",
            stderr(&o)
        );
    }
    assert_eq!(
        (std::fs::read(&main).unwrap(), std::fs::read(&cart).unwrap()),
        before,
        "the inputs are as they were"
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn compile_emit_writes_whole_and_refuses_a_file_that_is_not_regular() {
    let d = folder("emit");
    let (main, _) = two_files(&d);
    let out = d.join("models.rs");
    let o = compile_to(&main, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("cart"), "{text}");
    // Written again over the old file, through a temporary file renamed
    // over it: none left behind.
    let o = compile_to(&main, &out);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), text);
    assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    // A folder, and a folder that does not exist.
    let o = compile_to(&main, &d);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is a folder"), "{}", stderr(&o));
    let o = compile_to(&main, &d.join("none").join("m.rs"));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("does not exist"), "{}", stderr(&o));
    #[cfg(unix)]
    {
        let fifo = d.join("pipe.rs");
        mkfifo(&fifo);
        let o = compile_to(&main, &fifo);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(
            stderr(&o).contains("is a FIFO (named pipe), not a regular file"),
            "{}",
            stderr(&o)
        );
        assert!(is_fifo(&fifo));
        assert!(leftovers(&d).is_empty(), "{:?}", leftovers(&d));
    }
    let _ = std::fs::remove_dir_all(&d);
}
