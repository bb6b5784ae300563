//! The result files of `vdm solve`: where they go, checked before any solve,
//! and how they are written.
//!
//! Before the solve ([`plan`]): `--out RESULT.json` names the JSON, the CSV
//! is `RESULT.csv` beside it. Refused, naming both paths: an `--out` whose
//! CSV would be the JSON itself (`--out res.csv`); an `--out` or its CSV
//! that is one of the inputs (the `.vdm` file, a file it imports, a track's
//! CSV, the `--params` file, the guess file), compared after resolving
//! symbolic links and `.`/`..` (and, on unix, hard links); a folder that
//! does not exist; an `--out` that is a folder; an `--out` or a CSV that
//! exists and is not a regular file (a device such as `/dev/null`, a FIFO,
//! a socket, or a symbolic link to one): the result is a new file renamed
//! over the target, which would replace the device node or the pipe
//! itself. The folder is then shown to be writable by creating and
//! removing a file in it.
//!
//! After the solve ([`write_pair`]): the CSV and the JSON are written to
//! hidden temporary files in the same folder (synced to disk); the JSON
//! records the CSV's name, the FNV-1a hash of its bytes and a run id (key
//! `csv`, [`vdm_runtime::solution::CsvLink`]). Then, holding an exclusive
//! `flock` on the folder (unix), the CSV is renamed over `RESULT.csv` and
//! the JSON over `RESULT.json`, and the folder is synced. Each file is
//! replaced whole (a reader sees the old file or the new one), and two runs
//! writing the same `--out` rename their pairs one after the other, so the
//! two files left are always one run's pair. Each target is checked again
//! under the lock, just before its rename, for a file that is not regular.
//! Only a reader that looks between the two renames (or after a crash
//! between them) can see a new CSV with the old JSON, and
//! [`vdm_runtime::solution::check_pair`] tells it so. On an error the
//! temporary files are removed.
//!
//! `vdm compile --emit` writes its one file the same way ([`plan_file`],
//! [`write_file`]): refused when it is an input or not a regular file,
//! written to a temporary file beside it and renamed over it.

use std::path::{Path, PathBuf};

use vdm_runtime::solution::{write_temp, CsvLink, OcpSolution};

/// The two result files of a run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResultPaths {
    /// The JSON, as given by `--out`.
    pub json: PathBuf,
    /// The CSV beside it.
    pub csv: PathBuf,
}

/// `path` made absolute with its symbolic links and `.`/`..` resolved: the
/// file itself when it exists, else its folder joined with its name.
fn resolve(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let name = path.file_name();
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match (std::fs::canonicalize(parent), name) {
        (Ok(p), Some(n)) => p.join(n),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// Whether `a` and `b` name the same file: the same path once symbolic
/// links and `.`/`..` are resolved, or (on unix) the same device and inode.
pub fn same_file(a: &Path, b: &Path) -> bool {
    if resolve(a) == resolve(b) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// The folder `path` is in (`.` for a bare name).
fn folder(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// What `path` is when it exists and is not a regular file (a symbolic
/// link is followed): "a folder", "a character device", "a FIFO (named
/// pipe)", "a special file", ...; `None` for a regular file or a path
/// with nothing at it.
fn not_regular(path: &Path) -> Option<&'static str> {
    let Ok(meta) = std::fs::metadata(path) else {
        // Nothing there, or a dangling link: the rename makes a new file.
        return None;
    };
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_char_device() {
            return Some("a character device");
        }
        if t.is_block_device() {
            return Some("a block device");
        }
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
    }
    Some("a special file")
}

/// Refuses a `target` that exists and is not a regular file (`what` says
/// how the message names it: `--out r.json`, `--out r.json: its CSV r.csv`).
fn regular_or_absent(target: &Path, what: &str) -> Result<(), String> {
    let Some(kind) = not_regular(target) else {
        return Ok(());
    };
    let is_link = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
    let is = if is_link {
        match std::fs::canonicalize(target) {
            Ok(t) => format!("a symbolic link to {}, {kind}", t.display()),
            Err(_) => format!("a symbolic link to {kind}"),
        }
    } else {
        kind.to_string()
    };
    Err(format!(
        "{what} is {is}, not a regular file: the result is written to a new file \
         renamed over it, which would replace it; give the path of a regular file, \
         or of one that does not exist"
    ))
}

/// Refuses an `out` that is one of `inputs` (what each is, its path);
/// `what` names `out` in the message.
fn not_an_input(out: &Path, what: &str, inputs: &[(String, PathBuf)]) -> Result<(), String> {
    for (kind, input) in inputs {
        if same_file(out, input) {
            return Err(format!(
                "{what} is the {kind} {}: writing it would overwrite an input; choose another path",
                input.display()
            ));
        }
    }
    Ok(())
}

/// Whether `out` names a folder: an existing one, a path ending in a
/// separator, or one without a file name (`..`, `/`).
fn names_a_folder(out: &Path) -> bool {
    let ends_in_separator = out
        .as_os_str()
        .to_string_lossy()
        .ends_with(std::path::is_separator);
    out.file_name().is_none() || ends_in_separator || out.is_dir()
}

/// The one output file `out` of a command (`flag` names it in messages,
/// e.g. `--emit`), checked before any work: not a folder, not one of
/// `inputs` (what each is, its path; compared as [`same_file`] does), not
/// an existing file other than a regular one, in a folder that exists.
pub fn plan_file(flag: &str, out: &Path, inputs: &[(String, PathBuf)]) -> Result<(), String> {
    let shown = format!("{flag} {}", out.display());
    if names_a_folder(out) {
        return Err(format!(
            "{shown} is a folder; give the path of the file to write"
        ));
    }
    not_an_input(out, &shown, inputs)?;
    regular_or_absent(out, &shown)?;
    let dir = folder(out);
    if !dir.is_dir() {
        return Err(format!(
            "{shown}: the folder {} does not exist",
            dir.display()
        ));
    }
    Ok(())
}

/// Writes `bytes` to `path` atomically: a temporary file in the same
/// folder, synced, renamed over `path` (a reader sees the old file or the
/// new one); refused, and the temporary file removed, when `path` has
/// become a file that is not regular since [`plan_file`].
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp =
        write_temp(path, bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    let renamed = regular_or_absent(path, &path.display().to_string()).and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
    });
    if renamed.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    renamed
}

/// The result files of `--out out`, checked against `inputs` (what each is,
/// its path) and the folder shown to be writable; or why not.
pub fn plan(out: &Path, inputs: &[(String, PathBuf)]) -> Result<ResultPaths, String> {
    let shown = out.display();
    if names_a_folder(out) {
        return Err(format!(
            "--out {shown} is a folder; give the result JSON's path (e.g. {}/result.json)",
            out.display().to_string().trim_end_matches('/')
        ));
    }
    let csv = out.with_extension("csv");
    let is_csv = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    if is_csv || same_file(out, &csv) {
        return Err(format!(
            "--out {shown}: the CSV is written beside the JSON as {}, the same file, so it would overwrite the JSON; give the JSON's path (e.g. {})",
            csv.display(),
            out.with_extension("json").display()
        ));
    }
    if csv.is_dir() {
        return Err(format!(
            "--out {shown}: its CSV {} is a folder",
            csv.display()
        ));
    }
    regular_or_absent(out, &format!("--out {shown}"))?;
    regular_or_absent(&csv, &format!("--out {shown}: its CSV {}", csv.display()))?;
    not_an_input(out, &format!("--out {shown}"), inputs)?;
    not_an_input(
        &csv,
        &format!("--out {shown}: its CSV {}", csv.display()),
        inputs,
    )?;
    let dir = folder(out);
    if !dir.is_dir() {
        return Err(format!(
            "--out {shown}: the folder {} does not exist",
            dir.display()
        ));
    }
    // Writable: a file is created and removed in the folder (what the
    // temporary files and the renames will need).
    let probe = write_temp(out, b"").map_err(|e| {
        format!(
            "--out {shown}: cannot write into the folder {}: {e}",
            dir.display()
        )
    })?;
    std::fs::remove_file(&probe).map_err(|e| {
        format!(
            "--out {shown}: cannot remove a file from the folder {}: {e}",
            dir.display()
        )
    })?;
    Ok(ResultPaths {
        json: out.to_path_buf(),
        csv,
    })
}

/// An exclusive lock on a folder, held while a run renames its pair into it.
struct FolderLock {
    #[cfg(unix)]
    dir: std::fs::File,
}

impl FolderLock {
    fn acquire(dir: &Path) -> std::io::Result<FolderLock> {
        #[cfg(unix)]
        {
            use std::os::fd::AsRawFd;
            let f = std::fs::File::open(dir)?;
            loop {
                // SAFETY: flock on an open descriptor.
                if unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX) } == 0 {
                    break;
                }
                let e = std::io::Error::last_os_error();
                if e.kind() != std::io::ErrorKind::Interrupted {
                    return Err(e);
                }
            }
            Ok(FolderLock { dir: f })
        }
        #[cfg(not(unix))]
        {
            let _ = dir;
            Ok(FolderLock {})
        }
    }

    /// Syncs the folder (the renames to disk); the lock goes on drop.
    fn sync(&self) {
        #[cfg(unix)]
        {
            let _ = self.dir.sync_all();
        }
    }
}

/// A unique id of this run: process id, wall-clock nanoseconds.
fn run_id() -> String {
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    format!("{}-{nanos}", std::process::id())
}

/// Writes `sol` to `paths` as a pair (see the module's documentation).
pub fn write_pair(sol: &OcpSolution, paths: &ResultPaths) -> Result<(), String> {
    let csv_text = sol.to_csv();
    let csv_name = paths
        .csv
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let link = CsvLink::new(&csv_name, &csv_text, &run_id());
    let json_text = sol.to_json_string_linked(&link);
    let tmp_csv = write_temp(&paths.csv, csv_text.as_bytes())
        .map_err(|e| format!("cannot write {}: {e}", paths.csv.display()))?;
    let tmp_json = match write_temp(&paths.json, json_text.as_bytes()) {
        Ok(t) => t,
        Err(e) => {
            let _ = std::fs::remove_file(&tmp_csv);
            return Err(format!("cannot write {}: {e}", paths.json.display()));
        }
    };
    let cleanup = || {
        let _ = std::fs::remove_file(&tmp_csv);
        let _ = std::fs::remove_file(&tmp_json);
    };
    let lock = match FolderLock::acquire(&folder(&paths.json)) {
        Ok(l) => l,
        Err(e) => {
            cleanup();
            return Err(format!(
                "cannot lock the folder of {}: {e}",
                paths.json.display()
            ));
        }
    };
    // Checked again under the lock: a target made a device or a pipe since
    // the plan is refused, not replaced.
    let special = regular_or_absent(&paths.csv, &paths.csv.display().to_string())
        .and_then(|()| regular_or_absent(&paths.json, &paths.json.display().to_string()));
    if let Err(e) = special {
        cleanup();
        return Err(e);
    }
    if let Err(e) = std::fs::rename(&tmp_csv, &paths.csv) {
        cleanup();
        return Err(format!("cannot write {}: {e}", paths.csv.display()));
    }
    if let Err(e) = std::fs::rename(&tmp_json, &paths.json) {
        cleanup();
        return Err(format!("cannot write {}: {e}", paths.json.display()));
    }
    lock.sync();
    drop(lock);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vdm-output-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn inputs_are_recognised_through_dots_and_symbolic_links() {
        let d = dir("links");
        let input = d.join("model.vdm");
        std::fs::write(&input, "x").unwrap();
        let inputs = [("model file".to_string(), input.clone())];
        let dotted = d.join(".").join("sub").join("..").join("model.vdm");
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let e = plan(&dotted, &inputs).unwrap_err();
        assert!(e.contains("is the model file"), "{e}");
        #[cfg(unix)]
        {
            let link = d.join("link.json");
            std::os::unix::fs::symlink(&input, &link).unwrap();
            let e = plan(&link, &inputs).unwrap_err();
            assert!(e.contains("is the model file"), "{e}");
        }
        // The CSV beside an --out that is an input's name with another extension.
        let e = plan(
            &d.join("model.json"),
            &[("track".into(), d.join("model.csv"))],
        )
        .unwrap_err();
        assert!(e.contains("its CSV"), "{e}");
        let ok = plan(&d.join("r.json"), &inputs).unwrap();
        assert_eq!(ok.csv, d.join("r.csv"));
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_csv_out_a_folder_and_a_missing_folder_are_refused() {
        let d = dir("refused");
        for (out, says) in [
            (d.join("r.csv"), "would overwrite the JSON"),
            (d.join("r.CSV"), "would overwrite the JSON"),
            (d.clone(), "is a folder"),
            (d.join("none").join("r.json"), "does not exist"),
        ] {
            let e = plan(&out, &[]).unwrap_err();
            assert!(e.contains(says), "{}: {e}", out.display());
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
