//! File writes that never leave a half-written file behind, and the checks that keep an output
//! from replacing what a command reads.

use std::io::Write;
use std::path::{Path, PathBuf};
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
        // The file replaced keeps its permissions (the temporary has the default ones).
        if let Ok(meta) = std::fs::metadata(path) {
            std::fs::set_permissions(&tmp, meta.permissions())?;
        }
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
pub fn folder_of(path: &Path) -> &Path {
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
    // `.NAME.lock` beside NAME is the lock of an open session: a file written over it would
    // let a second mixrank open that session while the first still writes it.
    let locked = path
        .file_name()
        .and_then(|n| n.to_str())
        .and_then(|n| n.strip_prefix('.')?.strip_suffix(".lock"))
        .map(|session| path.with_file_name(session))
        .filter(|session| session.is_file());
    if let Some(session) = locked {
        return Err(Error::data(
            path,
            format!(
                "is the lock file of session {}; give another name to write",
                session.display()
            ),
        ));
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

/// `path` absolute, with symbolic links and `..` resolved as far as it exists (a file not yet
/// written resolves through its nearest existing folder), so that two names of one file compare
/// equal.
pub fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = std::fs::canonicalize(path) {
        return p;
    }
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut existing = absolute.as_path();
    while let (Some(parent), Some(name)) = (existing.parent(), existing.file_name()) {
        rest.push(name.to_os_string());
        existing = parent;
        if let Ok(mut p) = std::fs::canonicalize(existing) {
            p.extend(rest.iter().rev());
            return p;
        }
    }
    absolute
}

/// Refuses an output file `out` (the flag `flag`) that is one of the command's own `inputs`:
/// writing it would replace what was read.
pub fn check_not_an_input<P: AsRef<Path>>(
    flag: &str,
    out: &Path,
    inputs: impl IntoIterator<Item = P>,
) -> Result<()> {
    let target = resolved(out);
    match inputs
        .into_iter()
        .find(|input| resolved(input.as_ref()) == target)
    {
        Some(input) => Err(Error::data(
            out,
            format!(
                "{flag} names the input {} itself, which writing would replace: choose another {flag}",
                input.as_ref().display()
            ),
        )),
        None => Ok(()),
    }
}

/// Checks that the set folder `out` may be written: absent or empty, or, with `force`, an
/// earlier set (a folder with a `manifest.json`) that it replaces; never a plain file or a
/// folder of anything else.
pub fn check_replaceable_set(out: &Path, force: bool) -> Result<()> {
    let empty = std::fs::read_dir(out).is_ok_and(|mut d| d.next().is_none());
    if !out.exists() || empty {
        return Ok(());
    }
    if !force {
        return Err(Error::data(
            out,
            "already exists: choose another --out, or pass --force to replace it",
        ));
    }
    if !out.is_dir() {
        return Err(Error::data(
            out,
            "is a file: --force replaces only a set folder; choose another --out",
        ));
    }
    if !out.join("manifest.json").is_file() {
        return Err(Error::data(
            out,
            "holds no manifest.json, so it is not a set folder: --force replaces only a set \
             that mixrank wrote; choose another --out",
        ));
    }
    Ok(())
}

/// Writes the folder `out` whole: `write` fills a new folder beside it, which then replaces
/// `out` (moved aside, then removed), so `out` never mixes old and new files and a failed
/// `write` leaves it as it was.
pub fn replace_folder(out: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    check_names_a_folder(out)?;
    let parent = folder_of(out);
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| Error::data(out, "must name a folder"))?;
    std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "cannot create", e))?;
    let tmp = parent.join(format!(".{name}.new-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let result = (|| {
        // The folder is written beside `out` first, so a failure there is about `out`.
        std::fs::create_dir_all(&tmp).map_err(|e| {
            Error::io(
                out,
                "cannot be written (its new contents are made beside it first)",
                e,
            )
        })?;
        write(&tmp)?;
        if out.exists() {
            let old = parent.join(format!(".{name}.replaced-{}", std::process::id()));
            std::fs::rename(out, &old).map_err(|e| Error::io(out, "cannot move aside", e))?;
            std::fs::rename(&tmp, out).map_err(|e| Error::io(out, "cannot write", e))?;
            let _ = std::fs::remove_dir_all(&old);
        } else {
            std::fs::rename(&tmp, out).map_err(|e| Error::io(out, "cannot write", e))?;
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_dir_all(&tmp);
    }
    result
}

/// Refuses a folder path that ends in `.` or `..`: it names a folder only by where it is
/// reached from, and replacing it would move the folder the path walks through.
pub fn check_names_a_folder(out: &Path) -> Result<()> {
    let text = out.to_string_lossy();
    let last = text
        .trim_end_matches(['/', '\\'])
        .rsplit(['/', '\\'])
        .next()
        .unwrap_or("");
    if last == "." || last == ".." || text.is_empty() {
        return Err(Error::data(
            out,
            "names a folder only as `.` or `..`: give the folder's own name",
        ));
    }
    Ok(())
}

/// The files a set is read from: the file itself, or every file in its folder.
pub fn set_files(source: &Path) -> Vec<PathBuf> {
    if !source.is_dir() {
        return vec![source.to_path_buf()];
    }
    std::fs::read_dir(source)
        .map(|entries| {
            entries
                .flatten()
                .map(|e| e.path())
                .filter(|p| p.is_file())
                .collect()
        })
        .unwrap_or_default()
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
    fn an_output_that_is_an_input_is_refused_by_any_name() {
        let dir = std::env::temp_dir().join(format!("mixrank-fsutil-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("sub")).unwrap();
        let input = dir.join("in.json");
        std::fs::write(&input, b"{}").unwrap();
        // The same file through `..`, and through a symbolic link to its folder.
        let mut names = vec![input.clone(), dir.join("sub").join("..").join("in.json")];
        #[cfg(unix)]
        {
            let link = dir.join("link");
            std::os::unix::fs::symlink(&dir, &link).unwrap();
            names.push(link.join("in.json"));
        }
        for out in names {
            let err = check_not_an_input("--out", &out, [&input]).unwrap_err();
            assert!(err.to_string().contains("names the input"), "{err}");
        }
        // A new file beside it, even in a folder not yet made, is fine.
        check_not_an_input("--out", &dir.join("out.json"), [&input]).unwrap();
        check_not_an_input("--out", &dir.join("new").join("in.json"), [&input]).unwrap();
        assert_eq!(set_files(&input), vec![input.clone()]);
        assert_eq!(set_files(&dir), vec![input.clone()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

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
