//! LeRobot datasets as the `lerobot` library writes them: the v3.0 layout (episodes grouped in
//! `data/chunk-*/file-*.parquet`, `meta/episodes/chunk-*/file-*.parquet`, `meta/tasks.parquet`)
//! and the older v2.1 / v2.0 layout (one parquet per episode, `meta/episodes.jsonl`,
//! `meta/tasks.jsonl`). Paths come from the templates in `meta/info.json`.
//!
//! Every numeric column becomes a series (vectors from Arrow fixed-size or variable lists, with
//! the dimension names of `info.json`), `timestamp` becomes `t`, and each camera video is linked
//! with the time in its file where the episode starts. Images stored in the parquet files, text
//! and language columns are not read.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use arrow_array::cast::AsArray;
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::DataType;
use serde_json::{json, Map, Value};

use super::{check_selection, read_json, selected, Episode, EpisodeRange, Imported};
use crate::dataset::generic::{GenericMotion, Series, VideoLink};
use crate::dataset::Instruction;
use crate::{Error, Result};

/// The `codebase_version`s read.
pub const SUPPORTED: [&str; 3] = ["v3.0", "v2.1", "v2.0"];

/// Columns that index frames rather than describe them.
const INDEX_COLUMNS: [&str; 5] = [
    "index",
    "episode_index",
    "frame_index",
    "task_index",
    "timestamp",
];

/// What `info.json` says about one feature.
struct FeatureInfo {
    dtype: String,
    names: Option<Vec<String>>,
}

/// One episode's entry in the episode metadata.
struct EpisodeMeta {
    index: u64,
    tasks: Vec<String>,
    length: Option<u64>,
    /// v3.0: the data file (chunk, file) holding it.
    data_file: Option<(u64, u64)>,
    /// v3.0: per video key, (chunk, file, from_timestamp).
    videos: BTreeMap<String, (u64, u64, f64)>,
}

/// Reads the LeRobot dataset in `dir`, the episodes `range` selects (all when none).
pub fn read(dir: &Path, range: Option<&EpisodeRange>) -> Result<Imported> {
    let info = Info::read(dir)?;
    let metas = if info.version == "v3.0" {
        episodes_v3(dir, &info.video_keys)?
    } else {
        episodes_v2(dir)?
    };
    check_selection(range, metas.iter().map(|m| m.index), dir)?;
    let metas: Vec<EpisodeMeta> = metas
        .into_iter()
        .filter(|m| selected(range, m.index))
        .collect();
    if metas.is_empty() {
        return Err(Error::data(dir, "no episode matches --episodes"));
    }
    let motions = read_motions(dir, &info, &metas)?;

    // v3.0 keeps many episodes in one video file: one note per missing file.
    let mut missing_videos: BTreeMap<String, Vec<u64>> = BTreeMap::new();
    let mut episodes = Vec::with_capacity(metas.len());
    let mut task_counts: BTreeMap<String, usize> = BTreeMap::new();
    for (m, mut motion) in metas.iter().zip(motions) {
        for key in &info.video_keys {
            let Some((path, start_s)) = info.video_path(m, key) else {
                continue;
            };
            let full = dir.join(&path);
            if full.is_file() {
                motion.videos.push(VideoLink {
                    name: key.clone(),
                    path: full.to_string_lossy().into_owned(),
                    start_s,
                    source: None,
                });
            } else {
                missing_videos.entry(path).or_default().push(m.index);
            }
        }
        for task in &m.tasks {
            *task_counts.entry(task.clone()).or_default() += 1;
        }
        let mut metadata = Map::new();
        metadata.insert("episode_index".into(), json!(m.index));
        metadata.insert("frames".into(), json!(motion.t.len()));
        if !m.tasks.is_empty() {
            metadata.insert("task".into(), json!(m.tasks.join(" / ")));
        }
        episodes.push(Episode {
            id: m.index.to_string(),
            motion,
            metadata,
        });
    }
    let total: usize = task_counts.values().sum();
    let instructions = task_counts
        .into_iter()
        .map(|(text, n)| Instruction {
            text,
            probability: n as f64 / total as f64,
        })
        .collect();
    let dimension_names = info
        .features
        .iter()
        .filter_map(|(k, f)| f.names.clone().map(|n| (k.clone(), n)))
        .collect();
    let (version, fps) = (&info.version, info.fps);
    let robot = info.robot_type.as_str().unwrap_or("unknown robot");
    let description = format!(
        "Imported from the LeRobot dataset {} ({version}, {robot}, {fps} fps): {} episodes.",
        // Where it came from, whatever the directory the import ran in.
        crate::fsutil::resolved(dir).display(),
        episodes.len()
    );
    let rewards = ["next.reward"]
        .iter()
        .filter(|k| info.features.contains_key(**k))
        .map(|k| k.to_string())
        .collect();
    Ok(Imported {
        source: dir.to_path_buf(),
        description,
        notes: missing_video_notes(&missing_videos),
        dimension_names,
        episodes,
        instructions,
        generator: json!({
            "generator": "mixrank import lerobot",
            // Absolute, so the manifest says where the data came from wherever it is read.
            "source": crate::fsutil::resolved(dir).to_string_lossy(),
            "codebase_version": version,
            "fps": fps,
            "robot_type": info.robot_type,
        }),
        rewards,
        lenient: Vec::new(),
    })
}

/// What `meta/info.json` says of a dataset, checked.
struct Info {
    /// The `codebase_version`, one of [`SUPPORTED`].
    version: String,
    fps: f64,
    /// Where an episode's (v2.x) or a file's (v3.0) rows are, with `{…}` to fill.
    data_template: String,
    video_template: Option<String>,
    /// v2.x: episodes per chunk folder.
    chunks_size: u64,
    features: BTreeMap<String, FeatureInfo>,
    /// The features stored as videos.
    video_keys: Vec<String>,
    robot_type: Value,
}

impl Info {
    fn read(dir: &Path) -> Result<Info> {
        if dir.is_file() {
            // Most likely meta/info.json itself, or a data file: name the folder to give.
            let root = dir
                .parent()
                .filter(|meta| meta.file_name().is_some_and(|n| n == "meta"))
                .and_then(Path::parent)
                .map(|r| {
                    if r.as_os_str().is_empty() {
                        Path::new(".")
                    } else {
                        r
                    }
                });
            let hint = match root {
                Some(root) => format!("; give the dataset's folder, {}", root.display()),
                None => String::new(),
            };
            return Err(Error::data(
                dir,
                format!(
                    "is a file: a LeRobot dataset is the folder that holds meta/info.json{hint}"
                ),
            ));
        }
        if !dir.is_dir() {
            return Err(Error::data(dir, "no such folder"));
        }
        let info_path = dir.join("meta").join("info.json");
        if info_path.is_dir() {
            return Err(Error::data(
                &info_path,
                "is a folder; a LeRobot dataset's meta/info.json is a JSON file",
            ));
        }
        if !info_path.is_file() {
            return Err(Error::data(
                dir,
                "not a LeRobot dataset: there is no meta/info.json",
            ));
        }
        let info = read_json(&info_path)?;
        let version = match &info["codebase_version"] {
            Value::String(v) => v.clone(),
            Value::Null => String::new(),
            other => {
                return Err(Error::data(
                    &info_path,
                    format!(
                        "codebase_version is {other}, not a string such as \"v2.1\" (mixrank \
                         reads {})",
                        SUPPORTED.join(", ")
                    ),
                ))
            }
        };
        if !SUPPORTED.contains(&version.as_str()) {
            return Err(Error::data(
                &info_path,
                if version.is_empty() {
                    format!(
                        "has no codebase_version (mixrank reads {})",
                        SUPPORTED.join(", ")
                    )
                } else {
                    format!(
                        "codebase_version `{version}` is not supported (mixrank reads {})",
                        SUPPORTED.join(", ")
                    )
                },
            ));
        }
        let field = |key: &str| -> Result<&Value> {
            info.get(key)
                .filter(|v| !v.is_null())
                .ok_or_else(|| Error::data(&info_path, format!("no `{key}`")))
        };
        let fps = field("fps")?
            .as_f64()
            .filter(|f| *f > 0.0)
            .ok_or_else(|| Error::data(&info_path, "`fps` must be a positive number"))?;
        let data_template = field("data_path")?
            .as_str()
            .ok_or_else(|| Error::data(&info_path, "`data_path` must be a string"))?
            .to_string();
        let features = feature_infos(field("features")?, &info_path)?;
        let video_keys = features
            .iter()
            .filter(|(_, f)| f.dtype == "video")
            .map(|(k, _)| k.clone())
            .collect();
        Ok(Info {
            version,
            fps,
            data_template,
            video_template: info["video_path"].as_str().map(str::to_string),
            chunks_size: info["chunks_size"].as_u64().unwrap_or(1000).max(1),
            features,
            video_keys,
            robot_type: info["robot_type"].clone(),
        })
    }

    /// The data file (relative to the dataset) that holds episode `m`'s rows.
    fn data_path(&self, m: &EpisodeMeta) -> String {
        match m.data_file {
            Some((chunk, file)) => fill(
                &self.data_template,
                &[("chunk_index", chunk), ("file_index", file)],
                &[],
            ),
            None => fill(
                &self.data_template,
                &[
                    ("episode_chunk", m.index / self.chunks_size),
                    ("episode_index", m.index),
                ],
                &[],
            ),
        }
    }

    /// The video file (relative to the dataset) of episode `m`'s camera `key` and where in it
    /// the episode starts (s); `None` where the dataset names none.
    fn video_path(&self, m: &EpisodeMeta, key: &str) -> Option<(String, f64)> {
        let template = self.video_template.as_ref()?;
        match m.videos.get(key) {
            Some(&(chunk, file, from)) => Some((
                fill(
                    template,
                    &[("chunk_index", chunk), ("file_index", file)],
                    &[("video_key", key)],
                ),
                from,
            )),
            None if self.version == "v3.0" => None,
            None => Some((
                fill(
                    template,
                    &[
                        ("episode_chunk", m.index / self.chunks_size),
                        ("episode_index", m.index),
                    ],
                    &[("video_key", key)],
                ),
                0.0,
            )),
        }
    }
}

/// Every episode's rows, in the order of `metas`; each data file is read once (v3.0 groups
/// episodes by file).
fn read_motions(dir: &Path, info: &Info, metas: &[EpisodeMeta]) -> Result<Vec<GenericMotion>> {
    let mut by_file: BTreeMap<PathBuf, Vec<usize>> = BTreeMap::new();
    for (i, m) in metas.iter().enumerate() {
        by_file
            .entry(dir.join(info.data_path(m)))
            .or_default()
            .push(i);
    }
    let mut motions: Vec<GenericMotion> = vec![GenericMotion::default(); metas.len()];
    for (path, wanted) in &by_file {
        let mut frames = read_frames(path, &info.features)?;
        for &i in wanted {
            let m = &metas[i];
            let rows = frames.remove(&m.index).ok_or_else(|| {
                Error::data(
                    path,
                    format!("episode {}: no rows in this data file", m.index),
                )
            })?;
            if let Some(len) = m.length {
                if rows.t.len() as u64 != len {
                    return Err(Error::data(
                        path,
                        format!(
                            "episode {}: the episode metadata says {len} frames, the data file has {}",
                            m.index,
                            rows.t.len()
                        ),
                    ));
                }
            }
            motions[i] = rows;
        }
    }
    Ok(motions)
}

/// One note a missing video file, up to three; a dataset fetched without its videos (v2.x
/// keeps one file an episode) gets one note for all of them.
fn missing_video_notes(missing: &BTreeMap<String, Vec<u64>>) -> Vec<String> {
    let listed = |indices: &[u64]| {
        let shown: Vec<String> = indices.iter().take(5).map(u64::to_string).collect();
        let more = if indices.len() > 5 { ", …" } else { "" };
        let s = if indices.len() == 1 { "" } else { "s" };
        format!("episode{s} {}{more}", shown.join(", "))
    };
    if missing.len() > 3 {
        let mut episodes: Vec<u64> = missing.values().flatten().copied().collect();
        episodes.sort_unstable();
        episodes.dedup();
        let first = missing.keys().next().cloned().unwrap_or_default();
        vec![format!(
            "{} video files are missing ({}), the first {first}: the replay goes on without them",
            missing.len(),
            listed(&episodes)
        )]
    } else {
        missing
            .iter()
            .map(|(path, indices)| format!("video {path} is missing ({})", listed(indices)))
            .collect()
    }
}

/// The features of `info.json`, with dimension names in any of the forms LeRobot writes: a
/// list, a dict of lists (`{"motors": [...]}`, flattened in order), a dict of indices, a
/// nested list, or null.
fn feature_infos(features: &Value, path: &Path) -> Result<BTreeMap<String, FeatureInfo>> {
    let obj = features
        .as_object()
        .ok_or_else(|| Error::data(path, "`features` must be an object"))?;
    let mut out = BTreeMap::new();
    for (key, f) in obj {
        let dtype = f["dtype"]
            .as_str()
            .ok_or_else(|| Error::data(path, format!("feature `{key}` has no dtype")))?
            .to_string();
        let width = f["shape"]
            .as_array()
            .and_then(|s| (s.len() == 1).then(|| s[0].as_u64()).flatten());
        let names = dimension_names(&f["names"]);
        let numeric = !matches!(dtype.as_str(), "video" | "image");
        let names = match (names, width) {
            (Some(n), Some(w)) if numeric && n.len() as u64 != w => {
                // Names that miscount the dimensions would label the wrong ones, or none.
                return Err(Error::data(
                    path,
                    format!(
                        "feature `{key}` names {} dimension{} ({}) but its shape is [{w}]",
                        n.len(),
                        if n.len() == 1 { "" } else { "s" },
                        n.join(", ")
                    ),
                ));
            }
            (Some(n), Some(_)) if numeric => {
                // A blank name is no name: the dimension is called by its index, as when the
                // names are null (else the feature would read `observation.state..final`).
                let blank: Vec<bool> = n.iter().map(|d| d.trim().is_empty()).collect();
                let n: Vec<String> = n
                    .into_iter()
                    .enumerate()
                    .map(|(i, d)| if blank[i] { i.to_string() } else { d })
                    .collect();
                // Two dimensions of one name would make two features of one name.
                let mut seen = std::collections::BTreeSet::new();
                if let Some(i) = (0..n.len()).find(|&i| !seen.insert(n[i].as_str())) {
                    let first = n.iter().position(|d| *d == n[i]).unwrap_or(i);
                    let message = match (blank[first], blank[i]) {
                        (false, false) => {
                            format!("feature `{key}` names dimension `{}` twice", n[i])
                        }
                        _ => format!(
                            "feature `{key}`: dimension {} has no name, and its index `{}` is \
                             the name of another; name it in info.json",
                            if blank[i] { i } else { first },
                            n[i]
                        ),
                    };
                    return Err(Error::data(path, message));
                }
                Some(n)
            }
            (n, Some(_)) => n,
            // An image's names are its axes, not dimensions of a vector.
            (_, None) => None,
        };
        out.insert(key.clone(), FeatureInfo { dtype, names });
    }
    Ok(out)
}

fn dimension_names(v: &Value) -> Option<Vec<String>> {
    let strings = |a: &Vec<Value>| -> Option<Vec<String>> {
        a.iter().map(|x| x.as_str().map(str::to_string)).collect()
    };
    match v {
        Value::Array(a) => strings(a).or_else(|| match a.as_slice() {
            [Value::Array(inner)] => strings(inner),
            _ => None,
        }),
        Value::Object(o) => {
            if o.values().all(Value::is_array) {
                let mut all = Vec::new();
                for list in o.values() {
                    all.extend(strings(list.as_array()?)?);
                }
                Some(all)
            } else if o.values().all(Value::is_u64) {
                let mut pairs: Vec<(u64, String)> = o
                    .iter()
                    .map(|(k, i)| (i.as_u64().unwrap_or_default(), k.clone()))
                    .collect();
                pairs.sort();
                Some(pairs.into_iter().map(|(_, k)| k).collect())
            } else {
                None
            }
        }
        _ => None,
    }
}

/// Fills a Python `str.format` path template: `{name:03d}` or `{name}` with numbers, `{name}`
/// with strings.
fn fill(template: &str, numbers: &[(&str, u64)], strings: &[(&str, &str)]) -> String {
    let mut out = String::new();
    let mut rest = template;
    while let Some(open) = rest.find('{') {
        out.push_str(&rest[..open]);
        let Some(close) = rest[open..].find('}') else {
            break;
        };
        let inner = &rest[open + 1..open + close];
        let (name, format) = inner.split_once(':').unwrap_or((inner, ""));
        if let Some((_, n)) = numbers.iter().find(|(k, _)| *k == name) {
            let width: usize = format
                .trim_end_matches('d')
                .trim_start_matches('0')
                .parse()
                .unwrap_or(0);
            out.push_str(&format!("{n:0width$}"));
        } else if let Some((_, s)) = strings.iter().find(|(k, _)| *k == name) {
            out.push_str(s);
        } else {
            out.push_str(&rest[open..=open + close]);
        }
        rest = &rest[open + close + 1..];
    }
    out.push_str(rest);
    out
}

/// All record batches of a parquet file.
fn read_parquet(path: &Path) -> Result<Vec<RecordBatch>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, "cannot read", e))?;
    let reader = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .and_then(|b| b.with_batch_size(65536).build())
        .map_err(|e| {
            // The crate's words for a file cut short ("Size is 0 but need 8") say nothing of
            // the cause.
            let text = e.to_string();
            let what = if ["EOF", "magic", "footer"].iter().any(|w| text.contains(w)) {
                "cut short, or not a parquet file (no parquet footer at its end)"
            } else {
                "not a readable parquet file"
            };
            Error::data(path, format!("{what}: {e}"))
        })?;
    reader
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| Error::data(path, format!("cannot decode: {e}")))
}

fn column<'a>(batch: &'a RecordBatch, name: &str) -> Option<&'a ArrayRef> {
    batch.column_by_name(name)
}

/// A numeric column as f64 (nulls as NaN).
fn numbers(array: &dyn Array) -> Option<Vec<f64>> {
    let cast = arrow_cast::cast(array, &DataType::Float64).ok()?;
    let f = cast
        .as_any()
        .downcast_ref::<arrow_array::Float64Array>()?
        .clone();
    Some(
        (0..f.len())
            .map(|i| if f.is_null(i) { f64::NAN } else { f.value(i) })
            .collect(),
    )
}

fn is_numeric(t: &DataType) -> bool {
    t.is_numeric() || *t == DataType::Boolean
}

/// A column as a series: scalars, or vectors from fixed-size or variable lists (which must all
/// be one length: a ragged column is an error).
fn series(array: &dyn Array, path: &Path, name: &str) -> Result<Option<Series>> {
    let ragged = |row: usize, len: usize, first: usize| {
        Error::data(
            path,
            format!(
                "column `{name}`: row {row} has {len} values, row 0 has {first} (a ragged episode)"
            ),
        )
    };
    // A null list reads as an empty row: named as null, not as a short row.
    let null_row = (0..array.len()).find(|&i| array.is_null(i));
    let vectors = |values: &dyn Array, offsets: Vec<(usize, usize)>| -> Result<Option<Series>> {
        if !is_numeric(values.data_type()) {
            return Ok(None);
        }
        let Some(flat) = numbers(values) else {
            return Ok(None);
        };
        let first = offsets.first().map_or(0, |(a, b)| b - a);
        let mut rows = Vec::with_capacity(offsets.len());
        if let Some(row) = null_row {
            return Err(Error::data(
                path,
                format!("column `{name}`: row {row} is null (no values)"),
            ));
        }
        for (row, (a, b)) in offsets.into_iter().enumerate() {
            if b - a != first {
                return Err(ragged(row, b - a, first));
            }
            rows.push(flat[a..b].to_vec());
        }
        Ok(Some(Series::Vector(rows)))
    };
    match array.data_type() {
        t if is_numeric(t) => Ok(numbers(array).map(Series::Scalar)),
        DataType::FixedSizeList(_, n) => {
            let list = array.as_fixed_size_list();
            let n = *n as usize;
            let start = list.offset() * n;
            let offsets = (0..list.len())
                .map(|i| (start + i * n, start + (i + 1) * n))
                .collect();
            vectors(list.values().as_ref(), offsets)
        }
        DataType::List(_) => {
            let list = array.as_list::<i32>();
            vectors(list.values().as_ref(), list_offsets(list))
        }
        DataType::LargeList(_) => {
            let list = array.as_list::<i64>();
            vectors(list.values().as_ref(), list_offsets(list))
        }
        _ => Ok(None),
    }
}

/// Each row's (start, end) in a list array's values.
fn list_offsets<O: arrow_array::OffsetSizeTrait>(
    list: &arrow_array::GenericListArray<O>,
) -> Vec<(usize, usize)> {
    list.value_offsets()
        .windows(2)
        .map(|w| (w[0].as_usize(), w[1].as_usize()))
        .collect()
}

/// Reads a data file and splits its rows by `episode_index`, keeping the numeric features of
/// `info.json` (a feature `info.json` declares numeric but the file lacks is an error).
fn read_frames(
    path: &Path,
    features: &BTreeMap<String, FeatureInfo>,
) -> Result<HashMap<u64, GenericMotion>> {
    if !path.is_file() {
        return Err(Error::data(path, "data file is missing"));
    }
    let batches = read_parquet(path)?;
    let mut by_episode: HashMap<u64, GenericMotion> = HashMap::new();
    let numeric = |d: &str| {
        matches!(
            d,
            "float16"
                | "float32"
                | "float64"
                | "int8"
                | "int16"
                | "int32"
                | "int64"
                | "uint8"
                | "uint16"
                | "uint32"
                | "uint64"
                | "bool"
        )
    };
    for batch in &batches {
        let need = |name: &str| {
            column(batch, name).ok_or_else(|| Error::data(path, format!("missing column `{name}`")))
        };
        let episode = numbers(need("episode_index")?.as_ref())
            .ok_or_else(|| Error::data(path, "column `episode_index` is not numeric"))?;
        let t = numbers(need("timestamp")?.as_ref())
            .ok_or_else(|| Error::data(path, "column `timestamp` is not numeric"))?;
        let mut columns: Vec<(&str, Series)> = Vec::new();
        for (name, f) in features {
            if INDEX_COLUMNS.contains(&name.as_str()) || !numeric(&f.dtype) {
                continue;
            }
            let array = need(name)?;
            match series(array.as_ref(), path, name)? {
                Some(s) => columns.push((name, s)),
                None => {
                    return Err(Error::data(
                        path,
                        format!(
                            "column `{name}` ({}) is not numeric as info.json says ({})",
                            array.data_type(),
                            f.dtype
                        ),
                    ))
                }
            }
        }
        for row in 0..batch.num_rows() {
            let e = episode[row];
            if !(e >= 0.0 && e.fract() == 0.0) {
                return Err(Error::data(
                    path,
                    format!("row {row}: episode_index {e} is not an index"),
                ));
            }
            let m = by_episode.entry(e as u64).or_default();
            m.t.push(t[row]);
            for (name, s) in &columns {
                let entry = m.series.entry(name.to_string()).or_insert_with(|| match s {
                    Series::Scalar(_) => Series::Scalar(Vec::new()),
                    Series::Vector(_) => Series::Vector(Vec::new()),
                });
                match (entry, s) {
                    (Series::Scalar(out), Series::Scalar(v)) => out.push(v[row]),
                    (Series::Vector(out), Series::Vector(v)) => out.push(v[row].clone()),
                    _ => {
                        return Err(Error::data(
                            path,
                            format!("column `{name}` changes between scalar and vector"),
                        ))
                    }
                }
            }
        }
    }
    // Shape [1] features may be stored as one-element lists: plain scalars then.
    for m in by_episode.values_mut() {
        for s in m.series.values_mut() {
            if let Series::Vector(v) = s {
                if v.first().is_some_and(|x| x.len() == 1) {
                    *s = Series::Scalar(v.iter().map(|x| x[0]).collect());
                }
            }
        }
    }
    Ok(by_episode)
}

/// v3.0: the episode table, from every `meta/episodes/chunk-*/file-*.parquet`.
fn episodes_v3(dir: &Path, video_keys: &[String]) -> Result<Vec<EpisodeMeta>> {
    let meta_dir = dir.join("meta").join("episodes");
    let mut files = Vec::new();
    for chunk in sorted_entries(&meta_dir)? {
        if chunk.is_dir() {
            files.extend(
                sorted_entries(&chunk)?
                    .into_iter()
                    .filter(|p| p.extension().is_some_and(|e| e == "parquet")),
            );
        }
    }
    if files.is_empty() {
        return Err(Error::data(
            &meta_dir,
            "no episode metadata (meta/episodes/chunk-*/file-*.parquet)",
        ));
    }
    let mut out = Vec::new();
    for path in files {
        for batch in read_parquet(&path)? {
            let int_column = |name: &str| -> Result<Vec<f64>> {
                let c = column(&batch, name)
                    .ok_or_else(|| Error::data(&path, format!("missing column `{name}`")))?;
                numbers(c.as_ref())
                    .ok_or_else(|| Error::data(&path, format!("column `{name}` is not numeric")))
            };
            let index = int_column("episode_index")?;
            let length = int_column("length")?;
            let chunk = int_column("data/chunk_index")?;
            let file = int_column("data/file_index")?;
            let tasks = column(&batch, "tasks").map(|c| string_lists(c.as_ref()));
            // Per video key: its chunk, file and start time per row.
            let mut videos: Vec<(String, [Vec<f64>; 3])> = Vec::new();
            for key in video_keys {
                let col = |what: &str| int_column(&format!("videos/{key}/{what}"));
                if let (Ok(c), Ok(f), Ok(from)) =
                    (col("chunk_index"), col("file_index"), col("from_timestamp"))
                {
                    videos.push((key.clone(), [c, f, from]));
                }
            }
            for row in 0..batch.num_rows() {
                out.push(EpisodeMeta {
                    index: index[row] as u64,
                    tasks: tasks
                        .as_ref()
                        .and_then(|t| t.get(row).cloned())
                        .unwrap_or_default(),
                    length: Some(length[row] as u64),
                    data_file: Some((chunk[row] as u64, file[row] as u64)),
                    videos: videos
                        .iter()
                        .map(|(k, [c, f, from])| {
                            (k.clone(), (c[row] as u64, f[row] as u64, from[row]))
                        })
                        .collect(),
                });
            }
        }
    }
    out.sort_by_key(|m| m.index);
    if let Some(w) = out.windows(2).find(|w| w[0].index == w[1].index) {
        return Err(Error::data(
            &meta_dir,
            format!(
                "episode {} is listed twice in the episode metadata",
                w[0].index
            ),
        ));
    }
    Ok(out)
}

/// A `list<string>` column as one list per row (empty for other types).
fn string_lists(array: &dyn Array) -> Vec<Vec<String>> {
    let strings = |a: &dyn Array| -> Vec<String> {
        let cast = arrow_cast::cast(a, &DataType::Utf8).ok();
        cast.as_ref()
            .and_then(|c| c.as_any().downcast_ref::<arrow_array::StringArray>())
            .map(|s| {
                (0..s.len())
                    .filter(|i| !s.is_null(*i))
                    .map(|i| s.value(i).to_string())
                    .collect()
            })
            .unwrap_or_default()
    };
    if let Some(l) = array.as_any().downcast_ref::<arrow_array::ListArray>() {
        (0..l.len()).map(|i| strings(l.value(i).as_ref())).collect()
    } else if let Some(l) = array.as_any().downcast_ref::<arrow_array::LargeListArray>() {
        (0..l.len()).map(|i| strings(l.value(i).as_ref())).collect()
    } else {
        Vec::new()
    }
}

/// v2.x: `meta/episodes.jsonl`, one `{"episode_index", "tasks", "length"}` per line.
fn episodes_v2(dir: &Path) -> Result<Vec<EpisodeMeta>> {
    let path = dir.join("meta").join("episodes.jsonl");
    let text = crate::read::read_text(&path)?;
    let mut out = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let v: Value = serde_json::from_str(line)
            .map_err(|e| Error::data(&path, format!("line {}: {e}", line_no + 1)))?;
        let index = v["episode_index"]
            .as_u64()
            .ok_or_else(|| Error::data(&path, format!("line {}: no episode_index", line_no + 1)))?;
        if out.iter().any(|m: &EpisodeMeta| m.index == index) {
            return Err(Error::data(
                &path,
                format!("line {}: episode {index} is listed twice", line_no + 1),
            ));
        }
        let tasks = v["tasks"]
            .as_array()
            .map(|a| {
                a.iter()
                    .filter_map(|t| t.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        out.push(EpisodeMeta {
            index,
            tasks,
            length: v["length"].as_u64(),
            data_file: None,
            videos: BTreeMap::new(),
        });
    }
    out.sort_by_key(|m| m.index);
    Ok(out)
}

fn sorted_entries(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| Error::io(dir, "cannot list", e))?
        .flatten()
        .map(|e| e.path())
        .collect();
    entries.sort();
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_templates_fill_as_python_does() {
        assert_eq!(
            fill(
                "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
                &[("chunk_index", 0), ("file_index", 12)],
                &[]
            ),
            "data/chunk-000/file-012.parquet"
        );
        assert_eq!(
            fill(
                "videos/chunk-{episode_chunk:03d}/{video_key}/episode_{episode_index:06d}.mp4",
                &[("episode_chunk", 1), ("episode_index", 1042)],
                &[("video_key", "observation.images.top")]
            ),
            "videos/chunk-001/observation.images.top/episode_001042.mp4"
        );
    }

    #[test]
    fn dimension_names_in_every_form_lerobot_writes() {
        let n = |v: Value| dimension_names(&v);
        assert_eq!(n(json!(["a", "b"])), Some(vec!["a".into(), "b".into()]));
        assert_eq!(
            n(json!({"motors": ["a", "b"]})),
            Some(vec!["a".into(), "b".into()])
        );
        assert_eq!(
            n(json!({"y": 1, "x": 0})),
            Some(vec!["x".into(), "y".into()])
        );
        assert_eq!(n(json!([["a", "b"]])), Some(vec!["a".into(), "b".into()]));
        assert_eq!(n(Value::Null), None);
    }
}
