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
///
/// A symbolic link is written through (the file it names is replaced, the link stays a link),
/// and what is not a regular file (`/dev/null`, `/dev/stdout`, a named pipe) is written into
/// directly: renaming over it would replace the device or the pipe with a file.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let target = through_links(path);
    let path = target.as_path();
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() && !meta.is_dir() {
            return std::fs::OpenOptions::new()
                .write(true)
                .open(path)
                .and_then(|mut f| f.write_all(bytes))
                .map_err(|e| Error::io(path, "cannot write", e));
        }
    }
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

/// The file a symbolic link at `path` names, its last part followed through every link (to a
/// file that may not exist yet); `path` itself when it is no link, or names no regular file.
pub(crate) fn through_links(path: &Path) -> PathBuf {
    // What is not a regular file is opened where it is: the kernel follows links such as
    // `/dev/stdout` to a pipe, which name no path.
    if std::fs::metadata(path).is_ok_and(|m| !m.is_file()) {
        return path.to_path_buf();
    }
    let mut path = path.to_path_buf();
    // A loop of links ends after as many steps as the kernel allows (40).
    for _ in 0..40 {
        let Ok(next) = std::fs::read_link(&path) else {
            break;
        };
        path = match path.parent() {
            Some(dir) if next.is_relative() => dir.join(next),
            _ => next,
        };
    }
    path
}

/// The start of the names of [`write_atomic`]'s temporary files for `path`: `.NAME.tmp-`. A
/// name too long to take the suffix (file names end at 255 bytes) is cut, with a hash of the
/// whole name so that two long names keep apart.
fn temporary_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    const KEEP: usize = 160;
    if name.len() <= KEEP {
        return format!(".{name}.tmp-");
    }
    let mut cut = KEEP;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    format!(".{}~{hash:016x}.tmp-", &name[..cut])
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
    let target = through_links(path);
    // An annotator's session is never an output: writing over it would lose its answers
    // (and an annotate that has it open would then save over the output in turn).
    if is_session_file(&target) {
        return Err(Error::data(
            path,
            "is a mixrank session file, which an output would replace (its answers lost); give \
             another name to write",
        ));
    }
    if std::fs::metadata(&target).is_ok_and(|m| !m.is_file()) {
        // A device or a pipe is written into, not replaced, so its folder need not take
        // files (opening a pipe here would wait for its reader).
        return Ok(());
    }
    let folder = folder_of(&target);
    if !folder.exists() {
        return Err(Error::data(
            path,
            format!(
                "its folder {} does not exist; create it first, or give another path",
                folder.display()
            ),
        ));
    }
    probe_folder(folder).map_err(|e| Error::io(path, "cannot write into its folder", e))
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
/// `write` leaves it as it was. What a killed earlier run left beside `out` is tidied first
/// ([`tidy_after_killed_runs`]).
pub fn replace_folder(out: &Path, write: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    check_names_a_folder(out)?;
    let parent = folder_of(out);
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| Error::data(out, "must name a folder"))?;
    std::fs::create_dir_all(parent).map_err(|e| Error::io(parent, "cannot create", e))?;
    tidy_after_killed_runs(out);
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
        write(&tmp).map_err(|e| e.relocated(&tmp, out))?;
        if let Ok(old) = std::fs::metadata(out) {
            // The folder that replaces `out` keeps its mode (a group-shared set stays shared)
            // and, where allowed, its owner and group.
            let _ = std::fs::set_permissions(&tmp, old.permissions());
            #[cfg(unix)]
            {
                use std::os::unix::fs::MetadataExt;
                let _ = std::os::unix::fs::chown(&tmp, Some(old.uid()), Some(old.gid()));
            }
        }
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

/// Changes some files of the existing folder `dir` all at once: `update` gets a copy of it
/// (hard links, so no file is copied, and [`write_atomic`] replaces a link without touching
/// the file it shares), which then replaces `dir` as [`replace_folder`] does. Whatever happens in
/// between, `dir` holds the old files or the new ones, never a mix (a reader that opens one file
/// before the swap and the next after it does see both: the set loader reads again then).
pub fn update_folder(dir: &Path, update: impl FnOnce(&Path) -> Result<()>) -> Result<()> {
    // Resolved, so that `.` or a link names the folder itself.
    let dir = std::fs::canonicalize(dir).map_err(|e| Error::io(dir, "cannot read", e))?;
    if !dir.is_dir() {
        return Err(Error::data(&dir, "is not a folder"));
    }
    replace_folder(&dir, |copy| {
        link_tree(&dir, copy)?;
        update(copy)
    })
}

/// Fills the empty folder `to` with hard links to every file below `from` (a copy where a link
/// cannot be made, as across file systems), its folders made anew and its symbolic links copied.
fn link_tree(from: &Path, to: &Path) -> Result<()> {
    let entries = std::fs::read_dir(from).map_err(|e| Error::io(from, "cannot read", e))?;
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(from, "cannot read", e))?;
        let (source, target) = (entry.path(), to.join(entry.file_name()));
        let kind = entry
            .file_type()
            .map_err(|e| Error::io(&source, "cannot read", e))?;
        let made = if kind.is_dir() {
            std::fs::create_dir(&target).and_then(|()| {
                link_tree(&source, &target).map_err(|e| std::io::Error::other(e.to_string()))
            })
        } else if kind.is_symlink() {
            std::fs::read_link(&source).and_then(|link| symlink(&link, &target))
        } else {
            std::fs::hard_link(&source, &target)
                .or_else(|_| std::fs::copy(&source, &target).map(drop))
        };
        made.map_err(|e| Error::io(&source, "cannot stage a copy", e))?;
    }
    Ok(())
}

#[cfg(unix)]
fn symlink(link: &Path, at: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(link, at)
}

#[cfg(not(unix))]
fn symlink(_link: &Path, _at: &Path) -> std::io::Result<()> {
    Err(std::io::Error::other("symbolic links are not copied here"))
}

/// The folders that a run of [`replace_folder`] (or `merge`'s staging) killed mid-way left
/// beside `out`, named `.NAME.new-PID`, `.NAME.replaced-PID` and `.NAME.merging-PID`: removed
/// once their process is gone, except a `.replaced` one while `out` itself is missing (killed
/// between its two renames), which is moved back to `out`, since it holds the old contents.
/// Returns what was removed or restored.
pub fn tidy_after_killed_runs(out: &Path) -> Vec<PathBuf> {
    let mut tidied = Vec::new();
    for (path, kind, pid) in staging_beside(out) {
        if !["new", "replaced", "merging"].contains(&kind.as_str()) || process_lives(pid) {
            continue;
        }
        let restored = kind == "replaced" && !out.exists() && std::fs::rename(&path, out).is_ok();
        if restored || std::fs::remove_dir_all(&path).is_ok() {
            tidied.push(path);
        }
    }
    tidied
}

/// The folders named `.NAME.KIND-PID` beside `out` (NAME its name): each with its kind
/// (`new`, `replaced`, `merging`) and the id of the process that made it.
fn staging_beside(out: &Path) -> Vec<(PathBuf, String, u32)> {
    let (Some(name), parent) = (out.file_name(), folder_of(out)) else {
        return Vec::new();
    };
    let prefix = format!(".{}.", name.to_string_lossy());
    let Ok(entries) = std::fs::read_dir(parent) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter_map(|entry| {
            let file_name = entry.file_name().to_string_lossy().into_owned();
            let (kind, pid) = file_name.strip_prefix(&prefix)?.split_once('-')?;
            Some((entry.path(), kind.to_string(), pid.parse().ok()?))
        })
        .collect()
}

/// Whether `path` is a regular file that starts as a session file does (its `format` field
/// within the first few kilobytes).
fn is_session_file(path: &Path) -> bool {
    use std::io::Read;
    if !std::fs::metadata(path).is_ok_and(|m| m.is_file()) {
        return false;
    }
    let mut head = Vec::new();
    let read = std::fs::File::open(path).and_then(|f| f.take(4096).read_to_end(&mut head));
    read.is_ok()
        && String::from_utf8_lossy(&head)
            .contains(&format!("\"format\": \"{}\"", crate::session::FORMAT))
}

/// Whether `a` and `b` are one file: the same device and inode (so hard links count), or on
/// other systems the same resolved path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(a), Ok(b)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return (a.dev(), a.ino()) == (b.dev(), b.ino());
        }
    }
    matches!((std::fs::canonicalize(a), std::fs::canonicalize(b)), (Ok(a), Ok(b)) if a == b)
}

/// Whether a live process is replacing the folder `out` now (its `.NAME.new-PID` or
/// `.NAME.replaced-PID` beside it).
pub fn replacement_under_way(out: &Path) -> bool {
    staging_beside(out).into_iter().any(|(_, kind, pid)| {
        ["new", "replaced"].contains(&kind.as_str())
            && pid != std::process::id()
            && process_lives(pid)
    })
}

/// Whether process `pid` still runs (and so may still be writing its staging folder); `true`
/// where that cannot be told.
fn process_lives(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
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

    /// An update of a folder's files happens whole or not at all, and shares the files it does
    /// not change; what a killed run left beside the folder is tidied, a moved-aside old
    /// folder put back when the folder itself is missing.
    #[cfg(unix)]
    #[test]
    fn a_folder_is_updated_whole_and_killed_runs_are_tidied() {
        use std::os::unix::fs::MetadataExt;
        let root = std::env::temp_dir().join(format!("mixrank-fsutil-u-{}", std::process::id()));
        let set = root.join("set");
        std::fs::create_dir_all(set.join("videos")).unwrap();
        for (name, text) in [
            ("table.json", "old"),
            ("manifest.json", "old"),
            ("videos/a", "v"),
        ] {
            std::fs::write(set.join(name), text).unwrap();
        }
        let listing = || {
            let mut names: Vec<_> = std::fs::read_dir(&root)
                .unwrap()
                .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect();
            names.sort();
            names
        };
        let failed = update_folder(&set, |copy| {
            write_atomic(&copy.join("table.json"), b"new")?;
            let table = copy.join("table.json");
            Err(Error::data(&table, format!("{} is bad", table.display())))
        });
        // The error names the file where it would have been, not in the copy, now gone.
        let message = failed.expect_err("the update fails").to_string();
        let table = set.canonicalize().unwrap().join("table.json");
        assert_eq!(
            message,
            format!("{0}: {0} is bad", table.display()),
            "{message}"
        );
        assert_eq!(std::fs::read(set.join("table.json")).unwrap(), b"old");
        assert_eq!(listing(), ["set"]);

        let video = std::fs::metadata(set.join("videos/a")).unwrap().ino();
        update_folder(&set, |copy| {
            write_atomic(&copy.join("table.json"), b"new")?;
            write_atomic(&copy.join("manifest.json"), b"new")
        })
        .unwrap();
        assert_eq!(std::fs::read(set.join("table.json")).unwrap(), b"new");
        assert_eq!(std::fs::read(set.join("manifest.json")).unwrap(), b"new");
        assert_eq!(
            std::fs::metadata(set.join("videos/a")).unwrap().ino(),
            video
        );
        assert_eq!(listing(), ["set"]);

        // A process gone: its staging folder is removed, and its moved-aside old folder put
        // back where the folder is missing (killed between the two renames).
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let dead = child.id();
        child.wait().unwrap();
        std::fs::create_dir(root.join(format!(".set.new-{dead}"))).unwrap();
        std::fs::rename(&set, root.join(format!(".set.replaced-{dead}"))).unwrap();
        std::fs::create_dir(root.join(format!(".other.new-{dead}"))).unwrap();
        assert_eq!(tidy_after_killed_runs(&set).len(), 2);
        assert_eq!(std::fs::read(set.join("table.json")).unwrap(), b"new");
        assert_eq!(listing(), [format!(".other.new-{dead}"), "set".to_string()]);
        std::fs::remove_dir_all(&root).unwrap();
    }

    /// A link is written through and stays a link; a named pipe is written into and stays a
    /// pipe (as `/dev/null` stays a device); a name near the 255-byte limit still gets its
    /// temporary.
    #[cfg(unix)]
    #[test]
    fn links_pipes_and_long_names_are_written_where_they_point() {
        let dir = std::env::temp_dir().join(format!("mixrank-fsutil-w-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let real = dir.join("real.json");
        std::fs::write(&real, b"old").unwrap();
        let link = dir.join("link.json");
        let chained = dir.join("chained.json");
        std::os::unix::fs::symlink("real.json", &link).unwrap();
        std::os::unix::fs::symlink(&link, &chained).unwrap();
        write_atomic(&chained, b"new").unwrap();
        assert!(link.is_symlink() && chained.is_symlink());
        assert_eq!(std::fs::read(&real).unwrap(), b"new");

        let pipe = dir.join("pipe.json");
        let made = std::process::Command::new("mkfifo").arg(&pipe).status();
        if made.is_ok_and(|s| s.success()) {
            let reader = {
                let pipe = pipe.clone();
                std::thread::spawn(move || std::fs::read(pipe).unwrap())
            };
            write_atomic(&pipe, b"through the pipe").unwrap();
            assert_eq!(reader.join().unwrap(), b"through the pipe");
            use std::os::unix::fs::FileTypeExt;
            assert!(std::fs::symlink_metadata(&pipe)
                .unwrap()
                .file_type()
                .is_fifo());
        }

        let long = dir.join(format!("{}.json", "n".repeat(245)));
        write_atomic(&long, b"long").unwrap();
        assert_eq!(std::fs::read(&long).unwrap(), b"long");
        let left: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".tmp-"))
            .collect();
        assert!(left.is_empty(), "{left:?}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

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
            err.contains("out.json") && err.contains("no/such does not exist; create it first"),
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
