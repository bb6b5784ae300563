//! Writing result files atomically (a hidden temporary file in the same
//! folder, then a rename over the target), and the check that a result
//! JSON and the CSV beside it were written together.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::CsvLink;

/// FNV-1a, 64 bits, of `bytes` as 16 hexadecimal digits (a check that two
/// files were written together, not a cryptographic hash).
pub fn fnv1a64_hex(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Whether the CSV beside the result JSON `json` is the one written with it:
/// `Ok(Some(link))` when the JSON records a link and the CSV's bytes match
/// it, `Ok(None)` when the JSON records none, an error naming the mismatch
/// otherwise.
pub fn check_pair(json: &Path) -> Result<Option<CsvLink>, String> {
    let text = std::fs::read_to_string(json).map_err(|e| format!("{}: {e}", json.display()))?;
    let Some(link) =
        CsvLink::from_json_str(&text).map_err(|e| format!("{}: {e}", json.display()))?
    else {
        return Ok(None);
    };
    let csv = json.parent().unwrap_or(Path::new(".")).join(&link.file);
    let bytes = std::fs::read(&csv).map_err(|e| format!("{}: {e}", csv.display()))?;
    let found = fnv1a64_hex(&bytes);
    if found != link.fnv1a64 {
        return Err(format!(
            "{} is not the CSV written with {} (run {}): FNV-1a {found}, the JSON records {}",
            csv.display(),
            json.display(),
            link.run,
            link.fnv1a64
        ));
    }
    Ok(Some(link))
}

/// Temporary files made by this process (for unique names).
static TEMPS: AtomicUsize = AtomicUsize::new(0);

/// The hidden temporary file names beside `path` start with this.
pub fn temp_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!(".{name}.")
}

/// Writes `bytes` to a new hidden temporary file in `path`'s folder
/// (`.NAME.PID-K.tmp`; the same folder, so that renaming it over `path` is
/// atomic), synced to disk, and returns its path. Removed again on error.
pub fn write_temp(path: &Path, bytes: &[u8]) -> std::io::Result<PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let prefix = temp_prefix(path);
    loop {
        let k = TEMPS.fetch_add(1, Ordering::Relaxed);
        let tmp = dir.join(format!("{prefix}{}-{k}.tmp", std::process::id()));
        let mut f = match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        };
        let written = f.write_all(bytes).and_then(|()| f.sync_all());
        drop(f);
        return match written {
            Ok(()) => Ok(tmp),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        };
    }
}

/// Writes `bytes` to `path` atomically: [`write_temp`], then a rename over
/// `path` (a reader sees the old file or the new one, never part of one).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = write_temp(path, bytes)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
