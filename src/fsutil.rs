//! File writes that never leave a half-written file behind.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::{Error, Result};

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename, and
/// an fsync of the folder so the rename itself is durable. The temporary name is unique to this
/// process and call, so concurrent writers of one file (two threads, or TUI and CLI) never share
/// a half-written temporary.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let dir = folder_of(path);
    let tmp = dir.join(format!(
        "{}{}-{n}",
        temporary_prefix(path),
        std::process::id()
    ));
    let result = (|| {
        let mut file = std::fs::File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Ok(d) = std::fs::File::open(dir) {
            let _ = d.sync_all();
        }
        Ok(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, "cannot write", e)
    })
}

/// The start of the names of [`write_atomic`]'s temporary files for `path`: `.NAME.tmp-`.
fn temporary_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    format!(".{name}.tmp-")
}

/// Removes the temporary files of [`write_atomic`] for `path` that a process killed mid-write
/// left behind (`path` itself always holds the last complete write). Returns what it removed.
pub fn remove_stray_temporaries(path: &Path) -> Vec<std::path::PathBuf> {
    let prefix = temporary_prefix(path);
    let Ok(entries) = std::fs::read_dir(folder_of(path)) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().starts_with(&prefix))
        .map(|e| e.path())
        .filter(|p| std::fs::remove_file(p).is_ok())
        .collect()
}

/// The folder a file `path` goes into (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Checks, before any work, that a file can later be written at `path`: it is not a folder and
/// its folder exists and takes a new file (probed with a temporary file, removed at once).
pub fn check_writable_file(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::data(path, "is a folder; give a file name to write"));
    }
    probe_folder(folder_of(path)).map_err(|e| Error::io(path, "cannot write into its folder", e))
}

/// Checks, before any work, that files can be written into the folder `dir`, creating it (and
/// its parents) when missing.
pub fn check_writable_folder(dir: &Path) -> Result<()> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::data(dir, "is a file; give a folder to write into"));
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create", e))?;
    probe_folder(dir).map_err(|e| Error::io(dir, "cannot write into", e))
}

fn probe_folder(dir: &Path) -> std::io::Result<()> {
    let probe = dir.join(format!(".mixrank-probe-{}", std::process::id()));
    std::fs::File::create(&probe)?;
    std::fs::remove_file(&probe)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writability_is_checked_up_front() {
        let dir = tempfile::tempdir().unwrap();
        assert!(check_writable_file(&dir.path().join("out.json")).is_ok());
        let err = check_writable_file(dir.path()).unwrap_err().to_string();
        assert!(err.contains("is a folder"), "{err}");
        let missing = dir.path().join("no").join("such").join("out.json");
        let err = check_writable_file(&missing).unwrap_err().to_string();
        assert!(
            err.contains("out.json") && err.contains("cannot write"),
            "{err}"
        );
        let sub = dir.path().join("a").join("b");
        assert!(check_writable_folder(&sub).is_ok() && sub.is_dir());
        let file = dir.path().join("f");
        std::fs::write(&file, b"x").unwrap();
        assert!(check_writable_folder(&file)
            .unwrap_err()
            .to_string()
            .contains("is a file"));
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            2,
            "probe files left"
        );
    }
}
