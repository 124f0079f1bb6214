//! The one loader every command uses, and its validation.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use serde_json::Value;

use super::{synthetic, Dataset, Instruction, Trajectory};
use crate::read::{json_error, read_text};
use crate::{Error, Result};

/// The version of the manifest format this build reads and writes.
pub const FORMAT_VERSION: u64 = 1;

/// The folders bundled names are looked up in, the first that has a name first: the folders
/// of `$MIXRANK_TRAJECTORIES` (separated like `PATH`), then `trajectories/` of this checkout,
/// whose shipped sets the experiments, the defaults and sessions name.
pub fn bundled_dirs() -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::env::var_os("MIXRANK_TRAJECTORIES")
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default();
    dirs.push(Path::new(env!("CARGO_MANIFEST_DIR")).join("trajectories"));
    dirs
}

/// Where `generate` writes a set by default: the first of [`bundled_dirs`].
pub fn bundled_dir() -> PathBuf {
    bundled_dirs().swap_remove(0)
}

/// The folders of [`bundled_dirs`] as an error message lists them.
fn searched() -> String {
    bundled_dirs()
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

/// Names of the bundled sets (folders with a manifest) in every folder of [`bundled_dirs`],
/// sorted; a name in two folders once (the first folder's set is the one it loads).
pub fn bundled_names() -> Vec<String> {
    let mut names: Vec<String> = bundled_dirs()
        .iter()
        .flat_map(|dir| {
            std::fs::read_dir(dir)
                .into_iter()
                .flatten()
                .flatten()
                .filter(|e| e.path().join("manifest.json").is_file())
                .filter_map(|e| e.file_name().into_string().ok())
        })
        .collect();
    names.sort();
    names.dedup();
    names
}

/// Loads a set by bundled name or path (see the module docs of [`crate::dataset`]).
///
/// ```
/// let set = mixrank::dataset::load("synthetic").unwrap();
/// assert_eq!(set.len(), 1110);
/// let features = set.features(&set.standardizer());
/// assert_eq!((features.n(), features.d()), (1110, 3));
///
/// let err = mixrank::dataset::load("no-such-set").unwrap_err();
/// assert!(err.to_string().contains("no-such-set"));
/// ```
pub fn load(spec: &str) -> Result<Dataset> {
    if let Some(bundled) = bundled_folder(spec)? {
        return load_dir(&bundled);
    }
    let path = Path::new(spec);
    if path.exists() {
        return load_path(path);
    }
    if spec == "synthetic" {
        return Ok(synthetic::generate(synthetic::DEFAULT_SEED));
    }
    if spec.ends_with(".json") || spec.ends_with(".csv") || spec.contains(['/', '\\']) {
        return Err(Error::data(path, "no such file"));
    }
    Err(Error::UnknownDataset {
        name: spec.to_string(),
        searched: searched(),
    })
}

/// Loads the bundled set `name` whatever is in the working directory: for the names mixrank
/// itself chooses (defaults, the listing, the experiments' sets, a session's stored bundled
/// name), which never mean a user's file of that name.
pub fn load_bundled(name: &str) -> Result<Dataset> {
    match bundled_set_named(name) {
        Some(dir) => load_dir(&dir),
        None if name == "synthetic" => Ok(synthetic::generate(synthetic::DEFAULT_SEED)),
        None => Err(Error::UnknownDataset {
            name: name.to_string(),
            searched: searched(),
        }),
    }
}

/// The folder of the bundled set that `spec` names (a bare name, no path separator), if any.
/// A name that is also a file or folder here, other than that bundled folder, is refused:
/// a user's own `reach/` must never silently give way to the bundled `reach`.
pub fn bundled_folder(spec: &str) -> Result<Option<PathBuf>> {
    let Some(bundled) = bundled_set_named(spec) else {
        return Ok(None);
    };
    let local = Path::new(spec);
    let same = std::fs::canonicalize(local).ok() == std::fs::canonicalize(&bundled).ok();
    if local.exists() && !same {
        return Err(Error::data(
            local,
            format!(
                "`{spec}` names both ./{spec} here and the bundled set {}; write ./{spec} \
                 for the one here, or the bundled set's path for that one",
                bundled.display()
            ),
        ));
    }
    Ok(Some(bundled))
}

/// The bundled set's folder that the bare name `spec` (no path separator) names, if one does,
/// whatever is in the working directory.
pub fn bundled_set_named(spec: &str) -> Option<PathBuf> {
    if spec.is_empty() || spec.contains(['/', '\\']) {
        return None;
    }
    bundled_dirs()
        .into_iter()
        .map(|dir| dir.join(spec))
        .find(|set| set.join("manifest.json").is_file())
}

/// Loads the set at `path` exactly: a set folder, or a single-file JSON or CSV set (no bundled
/// name is looked up).
pub fn load_path(path: &Path) -> Result<Dataset> {
    // `features` and `merge` replace a set folder whole, in two renames: a read that began in
    // the old folder and went on in the new one may find its files disagree, and one between
    // the renames finds no folder. Either reads again after a moment.
    let mut tries = 0;
    loop {
        let before = folder_identity(path);
        match load_path_once(path) {
            Err(_)
                if tries < 5
                    && (folder_identity(path) != before
                        || crate::fsutil::replacement_under_way(path)) =>
            {
                tries += 1;
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            result => return result,
        }
    }
}

fn load_path_once(path: &Path) -> Result<Dataset> {
    if path.is_dir() {
        load_dir(path)
    } else if path.exists() {
        load_file(path)
    } else {
        Err(Error::data(path, "no such file or folder"))
    }
}

/// Which folder `path` names now (device and inode), to tell that it was replaced meanwhile.
fn folder_identity(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// The manifest of a bundled set (documented in docs/own-data.md).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Manifest {
    format_version: u64,
    name: String,
    #[serde(default)]
    description: String,
    feature_names: Vec<String>,
    #[serde(default)]
    instructions: Vec<Instruction>,
    #[serde(default)]
    generator: Option<Value>,
    /// The feature table: a single-file JSON or CSV set, relative to the manifest.
    features: String,
    /// The motion data, relative to the manifest (optional).
    #[serde(default)]
    motion: Option<String>,
}

fn load_dir(dir: &Path) -> Result<Dataset> {
    let manifest_path = dir.join("manifest.json");
    let text = read_text(&manifest_path)?;
    let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
        Error::data(
            &manifest_path,
            format!("invalid manifest: {}", json_error(&text, &e)),
        )
    })?;
    if manifest.format_version > FORMAT_VERSION {
        return Err(Error::data(
            &manifest_path,
            format!(
                "format_version {} is newer than this mixrank reads ({FORMAT_VERSION})",
                manifest.format_version
            ),
        ));
    }
    if manifest.name.trim().is_empty() {
        // Sessions and recordings name their set by it.
        return Err(Error::data(
            &manifest_path,
            "`name` is empty: give the set a name (sessions and recordings refer to it)",
        ));
    }
    let table_path = dir.join(&manifest.features);
    let table = load_file(&table_path)?;
    if table.feature_names != manifest.feature_names {
        return Err(Error::data(
            &table_path,
            format!(
                "feature names {:?} differ from the manifest's {:?}",
                table.feature_names, manifest.feature_names
            ),
        ));
    }
    let motion_path = match &manifest.motion {
        Some(m) => {
            let p = dir.join(m);
            if !p.is_file() {
                return Err(Error::data(
                    &manifest_path,
                    format!("motion file {m} is missing"),
                ));
            }
            Some(p)
        }
        None => None,
    };
    let dataset = Dataset {
        name: manifest.name,
        description: manifest.description,
        feature_names: manifest.feature_names,
        trajectories: table.trajectories,
        instructions: manifest.instructions,
        generator: manifest.generator,
        motion_path,
        source: dir.to_path_buf(),
        ids: Default::default(),
    };
    validate(&dataset, &manifest_path)?;
    Ok(dataset)
}

/// The single-file JSON import format.
#[derive(Debug, Deserialize)]
struct JsonSet {
    #[serde(default)]
    name: Option<String>,
    #[serde(default)]
    description: Option<String>,
    feature_names: Vec<String>,
    #[serde(default)]
    instructions: Vec<Instruction>,
    trajectories: Vec<Trajectory>,
}

/// Loads a single JSON or CSV file (by extension; anything but `.csv` is read as JSON).
pub fn load_file(path: &Path) -> Result<Dataset> {
    let text = read_text(path)?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let is_csv = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
    let dataset = if is_csv {
        parse_csv(path, &text, stem)?
    } else {
        let set: JsonSet = serde_json::from_str(&text)
            .map_err(|e| Error::data(path, json_set_error(&text, &e)))?;
        Dataset {
            name: set.name.unwrap_or(stem),
            description: set.description.unwrap_or_default(),
            feature_names: set.feature_names,
            trajectories: set.trajectories,
            instructions: set.instructions,
            generator: None,
            motion_path: None,
            source: path.to_path_buf(),
            ids: Default::default(),
        }
    };
    // The text is parsed: free it before validating, whose id set would otherwise sit on top of
    // both (a million-row CSV is 76 MB of text).
    drop(text);
    validate(&dataset, path)?;
    Ok(dataset)
}

/// What is wrong with a file read as a JSON set, with the format where the file is not one at
/// all (empty, an array, CSV under another extension).
fn json_set_error(text: &str, e: &serde_json::Error) -> String {
    const FORMAT: &str = "a JSON set is an object {\"feature_names\": [...], \"trajectories\": \
                          [{\"id\": \"...\", \"features\": [...]}, ...]}";
    let start = text.trim_start();
    if start.is_empty() {
        return format!("the file is empty: {FORMAT}");
    }
    if start.starts_with('[') {
        return format!("the file holds a JSON array, not an object: {FORMAT}");
    }
    if !start.starts_with('{') {
        if let Ok(value) = serde_json::from_str::<serde_json::Value>(text) {
            let kind = match value {
                serde_json::Value::Null => "null",
                serde_json::Value::Bool(_) => "a boolean",
                serde_json::Value::Number(_) => "a number",
                _ => "a string",
            };
            return format!("the file holds {kind}, not an object: {FORMAT}");
        }
        let first = start.lines().next().unwrap_or_default();
        let first: String = first.chars().take(60).collect();
        let first = crate::text::escape_control(&first).into_owned();
        if first.contains(',') {
            return format!(
                "not JSON: its first line `{first}` reads like CSV, and a file is read as CSV \
                 only when it ends in .csv"
            );
        }
        return format!("not JSON (its first line is `{first}`): {FORMAT}");
    }
    let message = json_error(text, e);
    if e.is_data() && message.starts_with("missing field") {
        return format!("invalid JSON set: {message}: {FORMAT}");
    }
    format!("invalid JSON set: {message}")
}

fn parse_csv(path: &Path, text: &str, name: String) -> Result<Dataset> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| Error::data(path, format!("line 1: unreadable header: {e}")))?
        .clone();
    if header.get(0) != Some("id") {
        return Err(Error::data(path, bad_header(text, &header)));
    }
    let feature_names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
    // Named here, before any row can be blamed for it (a trailing comma leaves the last one
    // empty).
    if let Some(f) = feature_names.iter().position(|n| n.trim().is_empty()) {
        let trailing = if f + 1 == feature_names.len() {
            " (a trailing comma?)"
        } else {
            ""
        };
        return Err(Error::data(
            path,
            format!(
                "line 1: header column {} has no name{trailing}; every feature column needs one",
                f + 2
            ),
        ));
    }
    // One row per line: reserving once keeps a million-row set from being copied as it grows.
    let lines = text.bytes().filter(|&b| b == b'\n').count();
    let mut trajectories = Vec::with_capacity(lines);
    for record in reader.records() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            Error::data(path, format!("line {line}: unreadable CSV: {e}"))
        })?;
        let line = record.position().map_or(0, |p| p.line());
        let id = record.get(0).unwrap_or_default().to_string();
        if record.len() != feature_names.len() + 1 {
            return Err(Error::data(
                path,
                format!(
                    "line {line} (id `{id}`): {} values, expected {} (id and {} features)",
                    record.len(),
                    feature_names.len() + 1,
                    feature_names.len()
                ),
            ));
        }
        let mut features = Vec::with_capacity(feature_names.len());
        for (value, column) in record.iter().skip(1).zip(&feature_names) {
            let x: f64 = value.parse().map_err(|_| {
                let what = if value.is_empty() {
                    "is empty (a missing value? pandas writes NaN as an empty field); every \
                     feature needs a finite number"
                        .to_string()
                } else {
                    format!("`{value}` is not a number")
                };
                Error::data(
                    path,
                    format!("line {line} (id `{id}`), column `{column}`: {what}"),
                )
            })?;
            if !x.is_finite() {
                return Err(Error::data(
                    path,
                    format!("line {line} (id `{id}`), column `{column}`: {value} is not finite"),
                ));
            }
            features.push(x);
        }
        trajectories.push(Trajectory {
            id,
            features,
            metadata: Default::default(),
        });
    }
    Ok(Dataset {
        name,
        description: String::new(),
        feature_names,
        trajectories,
        instructions: Vec::new(),
        generator: None,
        motion_path: None,
        source: path.to_path_buf(),
        ids: Default::default(),
    })
}

/// What is wrong with a CSV header that does not start with `id`, in the words of the likely
/// cause.
pub(super) fn bad_header(text: &str, header: &csv::StringRecord) -> String {
    const FORMAT: &str = "a CSV set is a header `id,<feature>,...` and one row per trajectory";
    if text.trim().is_empty() {
        return format!("the file is empty: {FORMAT}");
    }
    let whole = header.get(0).unwrap_or_default();
    let first: String = whole.chars().take(40).collect();
    let first = if first.len() < whole.len() {
        format!("{first}…")
    } else {
        first
    };
    if first.is_empty() && header.get(1) == Some("id") {
        return "line 1: the first column has no name and `id` comes second: pandas writes its \
                index there unless told `to_csv(..., index=False)`"
            .to_string();
    }
    if header.len() == 1 && [';', '\t'].iter().any(|&c| first.contains(c)) {
        return format!(
            "line 1: the header is one column, `{first}`: mixrank reads comma-separated values, \
             with decimal points (pandas: `to_csv(..., sep=\",\")`)"
        );
    }
    format!("line 1: the header starts with `{first}`, not `id`: {FORMAT}")
}

/// The checks every set passes, whatever its source.
pub(crate) fn validate(dataset: &Dataset, path: &Path) -> Result<()> {
    let d = dataset.feature_names.len();
    if d == 0 {
        return Err(Error::data(path, "no feature names"));
    }
    let mut names = HashSet::new();
    for (f, name) in dataset.feature_names.iter().enumerate() {
        if name.trim().is_empty() {
            return Err(Error::data(path, format!("feature {f}: empty name")));
        }
        if !names.insert(name) {
            return Err(Error::data(
                path,
                format!("feature name `{name}` appears twice"),
            ));
        }
    }
    if dataset.trajectories.len() < 2 {
        return Err(Error::data(
            path,
            format!(
                "{} trajectories: a set needs at least 2",
                dataset.trajectories.len()
            ),
        ));
    }
    let mut ids = HashSet::new();
    // A CSV's reader counts lines (the header is line 1), a JSON's the array from 0.
    let csv = path.extension().is_some_and(|e| e == "csv");
    let at = |row: usize| {
        if csv {
            format!("line {}", row + 2)
        } else {
            format!("trajectory {row}")
        }
    };
    for (row, t) in dataset.trajectories.iter().enumerate() {
        if t.id.trim().is_empty() {
            return Err(Error::data(path, format!("{}: empty id", at(row))));
        }
        if !ids.insert(t.id.as_str()) {
            return Err(Error::data(
                path,
                format!("{}: duplicate id `{}`", at(row), t.id),
            ));
        }
        if t.features.len() != d {
            return Err(Error::data(
                path,
                format!(
                    "{} (id `{}`): {} features, expected {d} (one per feature name)",
                    at(row),
                    t.id,
                    t.features.len()
                ),
            ));
        }
        if let Some(f) = t.features.iter().position(|x| !x.is_finite()) {
            return Err(Error::data(
                path,
                format!(
                    "{} (id `{}`): feature `{}` is not finite",
                    at(row),
                    t.id,
                    dataset.feature_names[f]
                ),
            ));
        }
    }
    for (i, ins) in dataset.instructions.iter().enumerate() {
        if !(ins.probability.is_finite() && ins.probability >= 0.0) {
            return Err(Error::data(
                path,
                format!("instruction {i}: probability must be a non-negative number"),
            ));
        }
    }
    if !dataset.instructions.is_empty() {
        let total: f64 = dataset.instructions.iter().map(|i| i.probability).sum();
        if (total - 1.0).abs() > 1e-6 {
            return Err(Error::data(
                path,
                format!("instruction probabilities sum to {total}, expected 1"),
            ));
        }
    }
    Ok(())
}
