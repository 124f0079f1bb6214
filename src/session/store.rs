//! Reading, creating and durably updating session files.

use std::path::{Path, PathBuf};

use crate::dataset::{self, Dataset};
use crate::fsutil::{through_links, write_atomic};
use crate::{Error, Result};

use super::format::{DatasetRef, QueryRecord, SessionConfig, SessionFile, FORMAT, VERSION};
use super::protocol::StudyResult;

/// A session file on disk and its content. Every change is written atomically before the call
/// returns, so what a caller has been told is saved survives `kill -9`.
#[derive(Debug, Clone)]
pub struct SessionStore {
    path: PathBuf,
    file: SessionFile,
    /// The session's lock, when the store keeps it ([`SessionStore::keep_lock`]); shared by
    /// clones.
    lock: Option<std::sync::Arc<std::sync::Mutex<SessionLock>>>,
}

/// `dir/<date>_<time>.json`, with a counter appended if that name is taken.
pub fn default_session_path(dir: &Path) -> PathBuf {
    let stamp = chrono::Local::now().format("%Y-%m-%d_%H-%M-%S").to_string();
    let mut path = dir.join(format!("{stamp}.json"));
    let mut n = 2;
    while path.exists() {
        path = dir.join(format!("{stamp}-{n}.json"));
        n += 1;
    }
    path
}

/// How a session stores the set it was loaded from: a bundled set by name (so the session
/// resumes from any checkout), anything else as an absolute path.
pub fn stored_source(spec: &str) -> String {
    if dataset::bundled_names().iter().any(|n| n == spec) {
        spec.to_string()
    } else {
        std::fs::canonicalize(spec)
            .map(|p| p.to_string_lossy().into_owned())
            .unwrap_or_else(|_| spec.to_string())
    }
}

/// What [`SessionStore::rebase`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Rebased {
    /// Moved onto new features; the file before is kept at this path.
    Moved(PathBuf),
    /// On these features already, but found at another place: only the stored source changed.
    Relocated,
    /// On these features already, and stored with this source: nothing written.
    Unchanged,
}

/// The set of the session stored at `path`: `spec` when given, else the stored source. An error
/// names the session as well as the set.
pub fn load_dataset_for(path: &Path, file: &SessionFile, spec: Option<&str>) -> Result<Dataset> {
    load_set(file, spec).map_err(|e| {
        let whence = match spec {
            Some(spec) => format!("set `{spec}` given for it"),
            None => format!(
                "its set `{}` (where the session says it is)",
                file.dataset.source
            ),
        };
        Error::data(path, format!("cannot load {whence}: {e}"))
    })
}

fn load_set(file: &SessionFile, spec: Option<&str>) -> Result<Dataset> {
    match spec {
        Some(spec) => dataset::load(spec),
        // A bare stored name is a bundled set (others are stored as absolute paths), never a
        // file of that name where the session is resumed.
        None if dataset::bundled_set_named(&file.dataset.source).is_some() => {
            dataset::load_bundled(&file.dataset.source)
        }
        None => dataset::load(&file.dataset.source),
    }
}

impl SessionStore {
    /// Creates a new session file at `path`; refuses to replace an existing file.
    pub fn create(
        path: &Path,
        dataset: &Dataset,
        source: &str,
        config: SessionConfig,
    ) -> Result<SessionStore> {
        if path.exists() {
            return Err(Error::data(
                path,
                "a file already exists here; pass it with --session to resume it",
            ));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            if let Some(file) = dir.ancestors().find(|a| a.is_file()) {
                return Err(Error::data(
                    path,
                    format!(
                        "{} is a file, so it cannot hold the session: give a path in a folder",
                        file.display()
                    ),
                ));
            }
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create folder", e))?;
        }
        let file = SessionFile {
            format: FORMAT.to_string(),
            version: VERSION,
            created: chrono::Local::now().to_rfc3339(),
            dataset: DatasetRef {
                name: dataset.name.clone(),
                content_hash: dataset.content_hash(),
                source: source.to_string(),
            },
            standardizer: dataset.standardizer(),
            config,
            queries: Vec::new(),
            study_result: None,
        };
        let store = SessionStore {
            path: path.to_path_buf(),
            file,
            lock: None,
        };
        store.write()?;
        Ok(store)
    }

    /// Reads and parses a session file without checking it against a set.
    pub fn read(path: &Path) -> Result<SessionFile> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read session", e))?;
        SessionFile::parse(path, &bytes)
    }

    /// Opens an existing session for resuming: parsed and checked against `dataset`. Nothing is
    /// written, so a bad file is never overwritten.
    pub fn open(path: &Path, dataset: &Dataset) -> Result<SessionStore> {
        let path = &through_links(path);
        let file = Self::read(path)?;
        file.check_against(path, dataset)?;
        Ok(SessionStore {
            path: path.to_path_buf(),
            file,
            lock: None,
        })
    }

    /// Moves the session at `path` onto `dataset`, the same set with other features (after
    /// `mixrank features` recomputed them): its answers are over trajectory ids, so they carry
    /// over, and a resumed learner refits them on the new features. `source` (see
    /// [`stored_source`]) is where the set is found from now on. Refused for another set (a
    /// different name) or when an answered id is gone. The file before is kept beside it
    /// (`NAME.features-<old hash>.json.bak`) and the session is locked meanwhile. A stored study
    /// result was computed on the old features, so it is dropped (`report` recomputes it).
    pub fn rebase(path: &Path, dataset: &Dataset, source: &str) -> Result<Rebased> {
        let path = &through_links(path);
        let before = std::fs::read(path).map_err(|e| Error::io(path, "cannot read session", e))?;
        let file = SessionFile::parse(path, &before)?;
        let hash = dataset.content_hash();
        if file.dataset.content_hash == hash {
            if file.dataset.source == source {
                return Ok(Rebased::Unchanged);
            }
            // The same features found elsewhere (the set's folder moved): only the source.
            let mut relocated = file;
            relocated.dataset.source = source.to_string();
            relocated.check_against(path, dataset)?;
            let store = SessionStore::from_parts(path.to_path_buf(), relocated);
            let _lock = store.lock()?;
            store.write()?;
            return Ok(Rebased::Relocated);
        }
        if file.dataset.name != dataset.name {
            return Err(Error::data(
                path,
                format!(
                    "the session is of set `{}`, not `{}`: a session moves only onto new \
                     features of its own set",
                    file.dataset.name, dataset.name
                ),
            ));
        }
        let old_hash = file.dataset.content_hash.clone();
        let mut moved = file;
        moved.dataset.content_hash = hash;
        moved.dataset.source = source.to_string();
        moved.standardizer = dataset.standardizer();
        moved.study_result = None;
        moved.check_against(path, dataset)?;
        let store = SessionStore::from_parts(path.to_path_buf(), moved);
        let _lock = store.lock()?;
        let stem = path
            .file_stem()
            .map_or_else(|| "session".into(), |s| s.to_string_lossy().into_owned());
        // A session moved back and forth between two versions keeps every file before.
        let short = Dataset::short_hash(&old_hash);
        let backup = (1..)
            .map(|n| {
                let again = if n == 1 {
                    String::new()
                } else {
                    format!("-{n}")
                };
                path.with_file_name(format!("{stem}.features-{short}{again}.json.bak"))
            })
            .find(|p| !p.exists())
            .expect("some name is free");
        write_atomic(&backup, &before)?;
        store.write()?;
        Ok(Rebased::Moved(backup))
    }

    /// Wraps an already checked file (for tests and tools).
    pub fn from_parts(path: PathBuf, file: SessionFile) -> SessionStore {
        SessionStore {
            path,
            file,
            lock: None,
        }
    }

    /// Takes the exclusive lock of this session (an advisory lock on `.NAME.lock` beside it,
    /// holding the owner's process id), so a second mixrank cannot open the same session and
    /// overwrite its answers. The kernel drops the lock when its process ends, so a killed
    /// process never leaves a stale lock; a clean release also removes the file. Held until the
    /// returned value is dropped.
    pub fn lock(&self) -> Result<SessionLock> {
        let name = self
            .path
            .file_name()
            .map_or_else(|| "session".into(), |n| n.to_string_lossy().into_owned());
        let lock_path = self.path.with_file_name(format!(".{name}.lock"));
        Ok(SessionLock {
            file: acquire(&lock_path, &self.path)?,
            path: lock_path,
            session: self.path.clone(),
            last_saved: None,
        })
    }

    /// Whether another process holds the lock of the session at `path` now (it is open in a
    /// running `mixrank annotate`): that process, as the lock file names it. Takes no lock and
    /// makes no file.
    pub fn held_elsewhere(path: &Path) -> Option<String> {
        use std::io::Read;
        let path = through_links(path);
        let name = path.file_name()?.to_string_lossy().into_owned();
        let lock_path = path.with_file_name(format!(".{name}.lock"));
        let mut file = std::fs::File::open(&lock_path).ok()?;
        match file.try_lock_shared() {
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                Some(match holder.trim() {
                    "" => "another process".to_string(),
                    pid => format!("process {pid}"),
                })
            }
            _ => None,
        }
    }

    /// Keeps `lock` (this session's, from [`Self::lock`]) with the store, so that every save
    /// first checks that it still holds (if the lock file was removed or replaced meanwhile,
    /// the lock is taken anew; if another mixrank took it first, the save is refused) and that
    /// the file is still what this store last saved (else another program wrote it, and the
    /// save is refused rather than losing what that one wrote).
    pub fn keep_lock(&mut self, mut lock: SessionLock) {
        // What the file holds now is what this store last saw: a save first checks that no
        // other program has written it since.
        lock.last_saved = std::fs::read(&self.path).ok();
        self.lock = Some(std::sync::Arc::new(std::sync::Mutex::new(lock)));
    }

    /// Lets go of a lock kept by [`Self::keep_lock`] now (its file removed), as before an exit
    /// that runs no destructors.
    pub fn release_lock(&mut self) {
        self.lock = None;
    }

    /// Removes the temporary files that a save killed mid-way left beside the session (see
    /// [`crate::fsutil::remove_stray_temporaries`]). Returns what was removed.
    pub fn remove_stray_temporaries(&self) -> Vec<PathBuf> {
        crate::fsutil::remove_stray_temporaries(&self.path)
    }

    /// Where the file is.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The content.
    pub fn file(&self) -> &SessionFile {
        &self.file
    }

    /// Appends an answered query and makes it durable; on failure the record is not kept.
    pub fn record(&mut self, record: QueryRecord) -> Result<()> {
        self.file.queries.push(record);
        if let Err(e) = self.write() {
            self.file.queries.pop();
            return Err(e);
        }
        Ok(())
    }

    /// Stores the study's result and makes it durable.
    pub fn set_study_result(&mut self, result: StudyResult) -> Result<()> {
        let previous = self.file.study_result.replace(result);
        if let Err(e) = self.write() {
            self.file.study_result = previous;
            return Err(e);
        }
        Ok(())
    }

    fn write(&self) -> Result<()> {
        let json = serde_json::to_vec_pretty(&self.file)
            .map_err(|e| Error::data(&self.path, format!("cannot encode session: {e}")))?;
        let Some(lock) = &self.lock else {
            return write_atomic(&self.path, &json);
        };
        let mut lock = lock
            .lock()
            .map_err(|_| Error::invariant("a save panicked while checking the lock"))?;
        lock.still_held()?;
        if lock.changed_since_saved() {
            // Neither is lost: what the file holds now stays, this session's goes beside it.
            let kept = self.keep_aside_bytes(&json)?;
            return Err(Error::data(
                &self.path,
                format!(
                    "not saved: the file changed since this session last saved it (another \
                     program wrote it), so saving would lose what it holds now; this session's \
                     answers, the new one too, are kept in {} (rename it to .json to resume it)",
                    kept.display()
                ),
            ));
        }
        write_atomic(&self.path, &json)?;
        lock.last_saved = Some(json);
        Ok(())
    }

    /// Whether another program wrote the file since this store, holding its lock
    /// ([`Self::keep_lock`]), last saved it; then what this store holds is not in the file.
    pub fn changed_on_disk(&self) -> bool {
        self.lock
            .as_ref()
            .and_then(|l| l.lock().ok().map(|l| l.changed_since_saved()))
            .unwrap_or(false)
    }

    /// Writes what this store holds beside the session, as `NAME.unsaved-PID.json.bak`, for
    /// when the file itself may not take it (see [`Self::changed_on_disk`]). Returns where.
    pub fn keep_aside(&self) -> Result<PathBuf> {
        let json = serde_json::to_vec_pretty(&self.file)
            .map_err(|e| Error::data(&self.path, format!("cannot encode session: {e}")))?;
        self.keep_aside_bytes(&json)
    }

    /// Where [`Self::keep_aside`] writes.
    pub fn kept_aside_path(&self) -> PathBuf {
        let stem = self
            .path
            .file_stem()
            .map_or_else(|| "session".into(), |s| s.to_string_lossy().into_owned());
        self.path
            .with_file_name(format!("{stem}.unsaved-{}.json.bak", std::process::id()))
    }

    fn keep_aside_bytes(&self, json: &[u8]) -> Result<PathBuf> {
        let kept = self.kept_aside_path();
        write_atomic(&kept, json)?;
        Ok(kept)
    }
}

/// How often [`SessionStore::lock`] opens the lock file again when a releasing holder removed
/// the one it had locked.
const LOCK_TRIES: usize = 8;

/// Whether `path` still names the open `file` (a lock on a removed file guards nothing).
fn still_at(file: &std::fs::File, path: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (file.metadata(), std::fs::metadata(path)) {
            (Ok(open), Ok(named)) => open.dev() == named.dev() && open.ino() == named.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = (file, path);
        true
    }
}

/// Opens and locks `lock_path`, the lock file of `session`, and writes this process's id into
/// it. A holder removes the file as it lets go, so the file locked may have been removed
/// between opening and locking it: then it locks nothing, and it is opened anew.
fn acquire(lock_path: &Path, session: &Path) -> Result<std::fs::File> {
    use std::io::{Read, Seek, Write};
    let mut tries = 0;
    let mut file = loop {
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(lock_path)
            .map_err(|e| Error::io(lock_path, "cannot open the session's lock file", e))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = String::new();
                let _ = file.read_to_string(&mut holder);
                let holder = holder.trim();
                let who = if holder.is_empty() {
                    "another process".to_string()
                } else {
                    format!("process {holder}")
                };
                return Err(Error::data(
                    session,
                    format!(
                        "this session is open in another mixrank ({who}); close that one first \
                         (two writers would overwrite each other's answers)"
                    ),
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(Error::io(lock_path, "cannot lock", e))
            }
        }
        if still_at(&file, lock_path) {
            break file;
        }
        tries += 1;
        if tries == LOCK_TRIES {
            return Err(Error::data(
                lock_path,
                "cannot lock: the lock file was removed each time it was locked",
            ));
        }
    };
    let _ = file.set_len(0);
    let _ = file.rewind();
    let _ = write!(file, "{}", std::process::id());
    let _ = file.sync_all();
    Ok(file)
}

/// The exclusive lock of an open session ([`SessionStore::lock`]); released when dropped.
#[derive(Debug)]
pub struct SessionLock {
    file: std::fs::File,
    path: PathBuf,
    session: PathBuf,
    /// The session file's bytes as the store holding this lock last read or wrote them.
    last_saved: Option<Vec<u8>>,
}

impl SessionLock {
    /// Makes sure the lock still guards the session: when its file was removed or replaced
    /// (by hand, say), the lock is taken anew; an error when another mixrank holds it now.
    fn still_held(&mut self) -> Result<()> {
        if still_at(&self.file, &self.path) {
            return Ok(());
        }
        let file = acquire(&self.path, &self.session).map_err(|e| {
            Error::data(
                &self.session,
                format!(
                    "not saved: the session's lock file was removed while it was open, and \
                     {e}",
                ),
            )
        })?;
        self.file = file;
        Ok(())
    }

    /// Whether the session file is no longer what the store last saved: another program wrote
    /// it meanwhile (a second mixrank while the lock file was missing, an output written over
    /// it, a copy put in its place), and a save would lose what it holds now.
    fn changed_since_saved(&self) -> bool {
        self.last_saved
            .as_ref()
            .is_some_and(|last| std::fs::read(&self.session).ok().as_ref() != Some(last))
    }
}

impl Drop for SessionLock {
    fn drop(&mut self) {
        // Removed while still held, so that the next `lock` never takes a file that is gone;
        // the lock itself ends when the file closes just after. A file that another process
        // put in its place (after ours was removed by hand) is that one's.
        if still_at(&self.file, &self.path) {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}
