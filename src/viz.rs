//! Rerun recordings of trajectories, so the annotator judges motion, not numbers.
//!
//! The paper's user studies showed each trajectory as a video, and the web study had a "Sync"
//! button that restarted all videos of a query at once (Sec. 5, App. I). Here a trajectory's
//! stored motion ([`crate::dataset::MotionSet`]) becomes a Rerun recording (`.rrd`) on one
//! duration timeline, [`TIMELINE`], at the episode's real rate:
//!
//! - LunarLander ([`lunar`]): terrain, helipad and flags as static 2D line strips; the hull, legs
//!   and engine flames as shapes that move; the path flown so far; altitude, speed and angle as
//!   time series.
//! - Fetch ([`fetch`]): table, shelves and objects as static 3D boxes; the arm's links moving
//!   (forward kinematics of the stored joints); the gripper path; the banana riding in the
//!   gripper and falling when dropped, and a knocked-off fruit falling.
//! - Generic motion, a user's own robot data ([`generic`]): tracks with a moving marker, poses
//!   with axes and trails, the static scene, every series as time series with named
//!   dimensions, linked videos in sync; a trajectory's own linked `.rrd` opens as it is.
//! - A set without motion ([`points`]): the item as a big point among the whole set (first three
//!   standardised features), coloured by group.
//!
//! Every recording also holds the trajectory's features as a text document, so a file is
//! readable alone. A query's trajectories share the timeline, each under `query/<i>/` in the
//! order given (1-based), with a blueprint that lays them out side by side and plays them once
//! together, holding the last frame where every ending shows: the "Sync". A single trajectory
//! lives under `trajectory/`.
//!
//! Recordings are made on demand into a cache folder ([`default_cache_dir`]), keyed by the set's
//! content, its motion file, the ids and [`RECORDING_FORMAT_VERSION`], so a changed set is never
//! served a stale file. This is the only module that imports `rerun`.

pub mod fetch;
pub mod generic;
pub mod lunar;
pub mod points;
mod viewer;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use rerun::blueprint::{
    Blueprint, ContainerLike, Grid, Horizontal, Spatial2DView, Spatial3DView, TextDocumentView,
    TimePanel, TimeSeriesView, Vertical,
};
use rerun::datatypes::{Range1D, Range2D};
use rerun::external::re_sdk_types::blueprint::archetypes::{PlotLegend, VisualBounds2D};
use rerun::{RecordingStream, RecordingStreamBuilder};
use sha2::{Digest, Sha256};

use crate::dataset::{Dataset, Motion, MotionSet};
use crate::{Error, Result};

pub use viewer::{
    file_url, hyperlink, no_viewer_message, open_in_viewer, open_in_viewer_with,
    terminal_supports_hyperlinks, viewer_on_path, OpenOutcome, VIEWER_INSTALL,
};

/// Bumped whenever what a recording contains changes, so cached files are remade.
pub const RECORDING_FORMAT_VERSION: u32 = 7;
/// The one timeline every recording uses: seconds since the start of the motion.
pub const TIMELINE: &str = "time";
/// Entity of a query's feature comparison table.
const COMPARISON: &str = "query/compared";
/// Environment variable that overrides the cache folder.
pub const CACHE_DIR_ENV: &str = "MIXRANK_CACHE_DIR";

/// The most the recording cache keeps: past it, the least recently made recordings go first.
/// Recordings embed their videos, so a few queries of a video set can reach gigabytes.
pub const CACHE_LIMIT_BYTES: u64 = 2 * 1024 * 1024 * 1024;

/// Colours of the trajectories of a query, in order (the single trajectory gets the first).
pub(crate) const PALETTE: [[u8; 4]; 8] = [
    [66, 165, 245, 255],
    [239, 83, 80, 255],
    [102, 187, 106, 255],
    [255, 167, 38, 255],
    [171, 71, 188, 255],
    [38, 198, 218, 255],
    [236, 64, 122, 255],
    [212, 225, 87, 255],
];

/// A recording on disk, and what the viewer will show differently from what was asked.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recording {
    /// The `.rrd` file.
    pub path: PathBuf,
    /// E.g. "this set has no motion: showing the item as a point among the whole set".
    pub note: Option<String>,
}

/// What a recording holds, read back from the SDK's in-memory sink (for tests and checks).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordingSummary {
    /// Every entity path that received data, without the leading `/`.
    pub entity_paths: BTreeSet<String>,
    /// Entity paths logged as static (timeless) data.
    pub static_paths: BTreeSet<String>,
    /// Per timeline, the smallest and largest time logged (nanoseconds for [`TIMELINE`]).
    pub timelines: BTreeMap<String, (i64, i64)>,
    /// Whether a blueprint (the viewer layout) is included.
    pub has_blueprint: bool,
    /// The blueprint's entity paths (views, containers, their settings), without the `/`.
    pub blueprint_paths: BTreeSet<String>,
    /// The application id the recording is filed under (the viewer keeps one layout per id).
    pub application_id: String,
    /// The recording's name, as the viewer lists it.
    pub recording_name: Option<String>,
    /// The note the recording would carry.
    pub note: Option<String>,
}

impl RecordingSummary {
    /// First and last time on [`TIMELINE`], in seconds.
    pub fn time_span_secs(&self) -> Option<(f64, f64)> {
        self.timelines
            .get(TIMELINE)
            .map(|&(lo, hi)| (lo as f64 * 1e-9, hi as f64 * 1e-9))
    }
}

/// Makes (and caches) recordings of one set's trajectories.
pub struct Recorder {
    dataset: Arc<Dataset>,
    motion: Option<MotionSet>,
    /// Media the motion names that are missing (left out of the recordings), by id.
    missing: crate::dataset::MissingMedia,
    cache_dir: PathBuf,
    /// Hash of the set's content, its motion file and the format version.
    key: String,
}

impl std::fmt::Debug for Recorder {
    // The motion set is megabytes; name it instead of printing it.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Recorder")
            .field("dataset", &self.dataset.name)
            .field("has_motion", &self.motion.is_some())
            .field("cache_dir", &self.cache_dir)
            .finish()
    }
}

/// What is being recorded: one trajectory, or a query shown together.
#[derive(Clone, Copy)]
enum Subject<'a> {
    Trajectory(&'a str),
    Query(&'a [String]),
}

impl Subject<'_> {
    fn ids(&self) -> Vec<&str> {
        match self {
            Subject::Trajectory(id) => vec![id],
            Subject::Query(ids) => ids.iter().map(String::as_str).collect(),
        }
    }

    fn prefix(&self, index: usize) -> String {
        match self {
            Subject::Trajectory(_) => "trajectory".into(),
            Subject::Query(_) => format!("query/{}", index + 1),
        }
    }

    /// The viewer keeps one active layout per application id, so recordings that share an id
    /// must share their layout: one id per set and kind (a trajectory, or a query of K).
    /// Rerun turns characters it does not allow (dots among them) into `-` and adds a short
    /// hash of the original.
    fn application_id(&self, set: &str) -> String {
        match self {
            Subject::Trajectory(_) => format!("mixrank_{set}_trajectory"),
            Subject::Query(ids) => format!("mixrank_{set}_query_of_{}", ids.len()),
        }
    }

    /// What the viewer lists the recording as: the set and the ids.
    fn recording_name(&self, set: &str) -> String {
        let shown = |id: &str| crate::text::escape_control(id).into_owned();
        match self {
            Subject::Trajectory(id) => format!("{set}: {}", shown(id)),
            Subject::Query(ids) => format!(
                "{set} query: {}",
                ids.iter()
                    .map(|id| shown(id))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// The cache folder: `$MIXRANK_CACHE_DIR`, else `mixrank/recordings` in the platform's cache
/// folder (`$XDG_CACHE_HOME` or `~/.cache` on Linux, `~/Library/Caches` on macOS), else a
/// folder under the system's temporary directory.
pub fn default_cache_dir() -> PathBuf {
    if let Some(dir) = std::env::var_os(CACHE_DIR_ENV).filter(|v| !v.is_empty()) {
        return PathBuf::from(dir);
    }
    match dirs::cache_dir() {
        Some(cache) => cache.join("mixrank").join("recordings"),
        None => std::env::temp_dir().join("mixrank-recordings"),
    }
}

/// Whether `name` is a recording this cache made: `…-r<digits>.rrd` ([`Recorder`]'s names).
fn is_cached_recording(name: &str) -> bool {
    name.strip_suffix(".rrd")
        .and_then(|stem| stem.rsplit_once("-r"))
        .is_some_and(|(_, v)| !v.is_empty() && v.bytes().all(|b| b.is_ascii_digit()))
}

/// Deletes the oldest recordings this cache made (names ending `-r<version>.rrd`, by
/// modification time) in the folder `dir` until they hold at most `limit` bytes, never `keep`
/// (the one just made); other files, a user's own recordings among them, are never touched.
/// Best effort: a file that cannot be read or deleted is skipped, since the cache is a cache.
pub fn prune_cache(dir: &Path, keep: &Path, limit: u64) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut files: Vec<(std::time::SystemTime, u64, PathBuf)> = entries
        .filter_map(|e| e.ok())
        .filter(|e| is_cached_recording(&e.file_name().to_string_lossy()))
        .filter_map(|e| {
            let meta = e.metadata().ok().filter(std::fs::Metadata::is_file)?;
            Some((meta.modified().ok()?, meta.len(), e.path()))
        })
        .collect();
    let mut total: u64 = files.iter().map(|f| f.1).sum();
    // (Counts only the cache's own files: the limit is on what it keeps.)
    files.sort();
    for (_, len, path) in files {
        if total <= limit {
            break;
        }
        if path != keep && std::fs::remove_file(&path).is_ok() {
            total -= len;
        }
    }
}

impl Recorder {
    /// Loads and checks the set's motion once (a set without motion is shown as points);
    /// `cache_dir` `None` means [`default_cache_dir`]. The folder is created on first write.
    pub fn new(dataset: Arc<Dataset>, cache_dir: Option<PathBuf>) -> Result<Recorder> {
        let (motion, missing) = dataset.motion_and_missing()?;
        let mut h = Sha256::new();
        h.update(dataset.content_hash().as_bytes());
        h.update(RECORDING_FORMAT_VERSION.to_le_bytes());
        if let Some(path) = &dataset.motion_path {
            // The content hash covers ids and features only; the motion file matters too.
            let bytes = std::fs::read(path).map_err(|e| Error::io(path, "cannot read", e))?;
            h.update(Sha256::digest(&bytes));
            // Linked videos are embedded: a changed file (size or time) makes new recordings.
            if let Some(MotionSet::Generic { trajectories, .. }) = &motion {
                let dir = path.parent().unwrap_or(Path::new("."));
                for v in trajectories.values().flat_map(|m| &m.videos) {
                    // Paths are resolved already; the file name and metadata key the cache.
                    let file = crate::dataset::generic::media_path(dir, &v.path);
                    if let Ok(meta) = std::fs::metadata(&file) {
                        h.update(file.to_string_lossy().as_bytes());
                        h.update(meta.len().to_le_bytes());
                        let modified = meta
                            .modified()
                            .ok()
                            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
                            .map_or(0, |d| d.as_nanos());
                        h.update(modified.to_le_bytes());
                    }
                }
            }
        }
        let key = format!("{:x}", h.finalize());
        Ok(Recorder {
            dataset,
            motion,
            missing,
            cache_dir: cache_dir.unwrap_or_else(default_cache_dir),
            key,
        })
    }

    /// The set.
    pub fn dataset(&self) -> &Dataset {
        &self.dataset
    }

    /// Whether the set has motion (otherwise items are shown as points).
    pub fn has_motion(&self) -> bool {
        self.motion.is_some()
    }

    /// Where recordings are cached.
    pub fn cache_dir(&self) -> &Path {
        &self.cache_dir
    }

    /// One trajectory's recording, made now or reused from the cache.
    pub fn record_trajectory(&self, id: &str) -> Result<Recording> {
        self.record(Subject::Trajectory(id))
    }

    /// All of a query's trajectories side by side on one timeline (the "Sync"), made now or
    /// reused from the cache.
    pub fn record_query(&self, ids: &[String]) -> Result<Recording> {
        self.record(Subject::Query(ids))
    }

    /// The cache file [`Self::record_trajectory`] writes, whether or not it exists yet.
    pub fn trajectory_cache_path(&self, id: &str) -> Result<PathBuf> {
        self.check(Subject::Trajectory(id))?;
        Ok(self.cache_path(Subject::Trajectory(id)))
    }

    /// The cache file [`Self::record_query`] writes, whether or not it exists yet.
    pub fn query_cache_path(&self, ids: &[String]) -> Result<PathBuf> {
        self.check(Subject::Query(ids))?;
        Ok(self.cache_path(Subject::Query(ids)))
    }

    /// What [`Self::record_trajectory`] would write, read back from an in-memory sink.
    pub fn summarize_trajectory(&self, id: &str) -> Result<RecordingSummary> {
        self.summarize(Subject::Trajectory(id))
    }

    /// What [`Self::record_query`] would write, read back from an in-memory sink.
    pub fn summarize_query(&self, ids: &[String]) -> Result<RecordingSummary> {
        self.summarize(Subject::Query(ids))
    }

    fn check(&self, sel: Subject<'_>) -> Result<()> {
        let ids = sel.ids();
        if ids.is_empty() {
            return Err(Error::param("query", "names no trajectory"));
        }
        for (i, id) in ids.iter().enumerate() {
            if self.dataset.index_of(id).is_none() {
                let t = &self.dataset.trajectories;
                let first: Vec<String> = t.iter().take(3).map(|t| format!("`{}`", t.id)).collect();
                let more = if t.len() > 3 { ", …" } else { "" };
                return Err(Error::UnknownTrajectory {
                    set: self.dataset.name.clone(),
                    id: id.to_string(),
                    known: format!(
                        "it has {}: {}{more}",
                        crate::text::count(t.len(), "trajectory"),
                        first.join(", ")
                    ),
                });
            }
            if ids[..i].contains(id) {
                return Err(Error::param("query", format!("lists `{id}` twice")));
            }
        }
        Ok(())
    }

    fn note(&self, sel: Subject<'_>) -> Option<String> {
        if !self.has_motion() {
            return Some(format!(
                "set `{}` has no motion: showing the item as a point among the whole set",
                self.dataset.name
            ));
        }
        let set_dir = self.set_dir();
        let large: Vec<String> = sel
            .ids()
            .iter()
            .filter_map(|id| match self.motion.as_ref().and_then(|m| m.get(id)) {
                Some(Motion::Generic(m)) => Some(m),
                _ => None,
            })
            .flat_map(|m| &m.videos)
            .filter(|v| {
                std::fs::metadata(crate::dataset::generic::media_path(&set_dir, &v.path))
                    .is_ok_and(|f| f.len() > generic::MAX_VIDEO_BYTES)
            })
            .map(|v| v.path.clone())
            .collect();
        // One video file often holds many episodes: name each missing file once.
        let mut notes: Vec<String> = Vec::new();
        for line in sel
            .ids()
            .iter()
            .filter_map(|id| self.missing.get(*id))
            .flatten()
        {
            if !notes.contains(line) {
                notes.push(line.clone());
            }
        }
        if !large.is_empty() {
            notes.push(format!(
                "video(s) larger than {} MB not embedded: {}",
                generic::MAX_VIDEO_BYTES / (1024 * 1024),
                large.join(", ")
            ));
        }
        (!notes.is_empty()).then(|| notes.join("; "))
    }

    /// The folder media paths of a generic set are relative to: the motion file's.
    fn set_dir(&self) -> PathBuf {
        self.dataset
            .motion_path
            .as_deref()
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .unwrap_or_else(|| self.dataset.source.clone())
    }

    /// A trajectory's own Rerun recording, when its generic motion links one.
    fn linked_rrd(&self, sel: Subject<'_>) -> Option<PathBuf> {
        let Subject::Trajectory(id) = sel else {
            return None;
        };
        match self.motion.as_ref().and_then(|m| m.get(id)) {
            Some(Motion::Generic(m)) => m
                .rrd
                .as_ref()
                .map(|r| crate::dataset::generic::media_path(&self.set_dir(), r)),
            _ => None,
        }
    }

    fn cache_path(&self, sel: Subject<'_>) -> PathBuf {
        let ids = sel.ids();
        let mut h = Sha256::new();
        for id in &ids {
            h.update(id.as_bytes());
            h.update([0]);
        }
        let ids_hash = format!("{:x}", h.finalize());
        let kind = match sel {
            Subject::Trajectory(_) => "t",
            Subject::Query(_) => "q",
        };
        // Readable but bounded; the hash keeps sanitised or truncated names apart.
        let mut readable: String = ids.join("+").chars().map(sanitize).take(60).collect();
        if readable.is_empty() {
            readable.push('_');
        }
        let name = format!(
            "{}-{}-{kind}-{readable}-{}-r{RECORDING_FORMAT_VERSION}.rrd",
            self.dataset
                .name
                .chars()
                .map(sanitize)
                .take(40)
                .collect::<String>(),
            &self.key[..16],
            &ids_hash[..12],
        );
        self.cache_dir.join(name)
    }

    fn record(&self, sel: Subject<'_>) -> Result<Recording> {
        self.check(sel)?;
        if let Some(path) = self.linked_rrd(sel) {
            return Ok(Recording {
                path,
                note: Some("the trajectory's own Rerun recording, opened as it is".into()),
            });
        }
        let path = self.cache_path(sel);
        let note = self.note(sel);
        if path.is_file() {
            return Ok(Recording { path, note });
        }
        let (rec, storage) = self.memory_stream(sel)?;
        self.log_all(&rec, sel)?;
        let bytes = storage
            .drain_as_bytes()
            .map_err(|e| recording_error(&self.describe(sel), e))?;
        std::fs::create_dir_all(&self.cache_dir).map_err(|e| {
            Error::io(
                &self.cache_dir,
                "cannot create the recording cache folder",
                e,
            )
        })?;
        crate::fsutil::write_atomic(&path, &bytes)?;
        prune_cache(&self.cache_dir, &path, CACHE_LIMIT_BYTES);
        Ok(Recording { path, note })
    }

    fn summarize(&self, sel: Subject<'_>) -> Result<RecordingSummary> {
        self.check(sel)?;
        let (rec, storage) = self.memory_stream(sel)?;
        self.log_all(&rec, sel)?;
        let mut summary = RecordingSummary {
            note: self.note(sel),
            ..Default::default()
        };
        for msg in storage.take() {
            let (store, arrow) = match &msg {
                rerun::log::LogMsg::SetStoreInfo(info)
                    if info.info.store_id.kind() == rerun::StoreKind::Recording =>
                {
                    summary.application_id = info.info.store_id.application_id().to_string();
                    continue;
                }
                rerun::log::LogMsg::ArrowMsg(store, arrow) => (store, arrow),
                _ => continue,
            };
            let chunk = rerun::log::Chunk::from_arrow_msg(arrow)
                .map_err(|e| recording_error(&self.describe(sel), e))?;
            if store.kind() == rerun::StoreKind::Blueprint {
                summary.has_blueprint = true;
                let path = chunk.entity_path().to_string();
                summary
                    .blueprint_paths
                    .insert(path.trim_start_matches('/').to_string());
                continue;
            }
            let path = chunk.entity_path().to_string();
            let path = path.trim_start_matches('/').to_string();
            if path.starts_with("__properties") {
                summary.recording_name = chunk
                    .iter_slices::<String>("RecordingInfo:name".into())
                    .flatten()
                    .map(|s| s.to_string())
                    .last()
                    .or(summary.recording_name.take());
                continue;
            }
            if chunk.is_static() {
                summary.static_paths.insert(path.clone());
            }
            for (name, column) in chunk.timelines() {
                let range = column.time_range();
                let entry = summary
                    .timelines
                    .entry(name.to_string())
                    .or_insert((i64::MAX, i64::MIN));
                entry.0 = entry.0.min(range.min().as_i64());
                entry.1 = entry.1.max(range.max().as_i64());
            }
            summary.entity_paths.insert(path);
        }
        Ok(summary)
    }

    fn describe(&self, sel: Subject<'_>) -> String {
        match sel {
            Subject::Trajectory(id) => format!("of `{id}` in set `{}`", self.dataset.name),
            Subject::Query(ids) => {
                format!("of query {} in set `{}`", ids.join(","), self.dataset.name)
            }
        }
    }

    fn memory_stream(
        &self,
        sel: Subject<'_>,
    ) -> Result<(RecordingStream, rerun::sink::MemorySinkStorage)> {
        let name = self.cache_path(sel);
        let recording_id = name
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| self.key.clone());
        let set = &self.dataset.name;
        let err = |e| recording_error(&self.describe(sel), e);
        let app = rerun::ApplicationId::try_new(sel.application_id(set))
            .map_err(|e| recording_error(&self.describe(sel), e))?;
        let (rec, storage) = RecordingStreamBuilder::new(app)
            .recording_id(recording_id)
            .memory()
            .map_err(err)?;
        // One timeline only: wall-clock `log_time` would be noise beside the motion's time.
        rec.set_log_time_enabled(false);
        // A fixed recording id stops the builder from sending the name (and a start time that
        // would make the file differ from run to run), so the name is sent alone.
        rec.send_recording_name(sel.recording_name(set))
            .map_err(err)?;
        Ok((rec, storage))
    }

    /// Logs the blueprint, then every trajectory of the selection under its prefix.
    fn log_all(&self, rec: &RecordingStream, sel: Subject<'_>) -> Result<()> {
        let what = self.describe(sel);
        let err = |e: rerun::RecordingStreamError| recording_error(&what, e);
        let ids = sel.ids();
        let prefixes: Vec<String> = (0..ids.len()).map(|i| sel.prefix(i)).collect();
        let motions: Vec<Option<Motion<'_>>> = ids
            .iter()
            .map(|id| self.motion.as_ref().and_then(|m| m.get(id)))
            .collect();
        // One box for every view of a query, so its landers keep one scale.
        let lunar_box = lunar::shared_bounds(motions.iter().map(|m| match m {
            Some(Motion::LunarLander(m)) => Some(*m),
            _ => None,
        }));
        let fetch_bounds = fetch::bounds(motions.iter().filter_map(|m| match m {
            Some(Motion::Fetch(m)) => Some(*m),
            _ => None,
        }));
        let generic_motions: Vec<&crate::dataset::generic::GenericMotion> = motions
            .iter()
            .filter_map(|m| match m {
                Some(Motion::Generic(m)) => Some(*m),
                _ => None,
            })
            .collect();
        let (dimension_names, scene) = match &self.motion {
            Some(MotionSet::Generic {
                dimension_names,
                scene,
                ..
            }) => (dimension_names.clone(), scene.clone()),
            _ => Default::default(),
        };
        let generic_bounds = generic::bounds(generic_motions.iter().copied(), &scene);
        let box_size = (0..3)
            .map(|i| generic_bounds[1][i] - generic_bounds[0][i])
            .fold(0.0f32, f32::max);
        let (blueprint, properties) = if self.motion_is_generic() {
            self.generic_blueprint(
                &ids,
                &prefixes,
                &generic_motions,
                &scene,
                &dimension_names,
                generic_bounds,
            )
        } else {
            self.blueprint(&ids, &prefixes, lunar_box, fetch_bounds)
        };
        let set_dir = self.set_dir();
        send_blueprint(rec, blueprint, &properties).map_err(err)?;
        if self.motion.is_none() {
            points::log_set(rec, &self.dataset).map_err(err)?;
        }
        let mut video_assets = BTreeMap::new();
        for (i, ((id, prefix), motion)) in ids.iter().zip(&prefixes).zip(&motions).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            // Labels and texts quote the id: shown with its control characters written out.
            let shown = crate::text::escape_control(id);
            let label = match sel {
                Subject::Trajectory(_) => shown.to_string(),
                Subject::Query(_) => format!("{}: {shown}", i + 1),
            };
            rec.log_static(
                format!("{prefix}/features"),
                &rerun::TextDocument::from_markdown(self.features_markdown(id, &label)),
            )
            .map_err(err)?;
            match motion {
                Some(Motion::LunarLander(m)) => {
                    lunar::log(rec, prefix, m, color, &label, lunar_box)
                }
                Some(Motion::Fetch(m)) => fetch::log(rec, prefix, m, color, &label, fetch_bounds),
                Some(Motion::Generic(m)) => generic::log(
                    rec,
                    &mut video_assets,
                    prefix,
                    m,
                    &dimension_names,
                    &scene,
                    &set_dir,
                    color,
                    &label,
                    box_size,
                    ids.len() == 1,
                )
                .map(|_| ()),
                None => points::log_item(rec, prefix, &self.dataset, id, color, &label),
            }
            .map_err(err)?;
            rec.reset_time();
        }
        if ids.len() > 1 {
            rec.log_static(
                COMPARISON,
                &rerun::TextDocument::from_markdown(self.comparison_markdown(&ids)),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// A query's features side by side: one row per feature, one column per trajectory, the
    /// highest value of each row in bold and the lowest in italics (ranking is comparing).
    fn comparison_markdown(&self, ids: &[&str]) -> String {
        use std::fmt::Write as _;
        let set = &self.dataset;
        let esc = crate::text::escape_control;
        let rows: Vec<&[f64]> = ids
            .iter()
            .filter_map(|id| set.index_of(id))
            .map(|i| set.trajectories[i].features.as_slice())
            .collect();
        let mut s = format!(
            "## query of {} in `{}`\n\n| feature |",
            ids.len(),
            esc(&set.name)
        );
        for (i, id) in ids.iter().enumerate() {
            let _ = write!(s, " {}: `{}` |", i + 1, esc(id));
        }
        s.push_str("\n|---|");
        s.push_str(&"---:|".repeat(ids.len()));
        s.push('\n');
        for (f, name) in set.feature_names.iter().enumerate() {
            let values: Vec<f64> = rows.iter().map(|r| r[f]).collect();
            let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
            let _ = write!(s, "| {} |", esc(name));
            for v in values {
                let cell = format!("{v:.3}");
                let _ = if hi > lo && v == hi {
                    write!(s, " **{cell}** |")
                } else if hi > lo && v == lo {
                    write!(s, " *{cell}* |")
                } else {
                    write!(s, " {cell} |")
                };
            }
            s.push('\n');
        }
        s.push_str("\nbold: highest of the row · italics: lowest\n");
        s
    }

    /// The layout: one spatial view per trajectory side by side, the time series below, the
    /// features below them; playback starts at once and stops on the last frame. Also the view settings the
    /// layout API cannot express, as (blueprint entity, archetype) pairs: each LunarLander view's
    /// fixed 2D bounds (the screen, grown to hold every lander's path of the query, the same for all its views), the fixed Fetch camera, the plot legends hidden
    /// (the colours are the views' colours, named in each view's corner).
    fn blueprint(
        &self,
        ids: &[&str],
        prefixes: &[String],
        lunar_box: [[f32; 2]; 2],
        fetch_bounds: [[f32; 3]; 2],
    ) -> (Blueprint, Vec<ViewProperty>) {
        let mut properties: Vec<ViewProperty> = Vec::new();
        let is_lunar = matches!(self.motion, Some(MotionSet::LunarLander { .. }));
        let is_fetch = matches!(self.motion, Some(MotionSet::Fetch { .. }));
        // Recordings of one set and kind share an application id and so one layout in the
        // viewer: titles name the position, the data (corner label, table) names the id.
        let title = |i: usize| {
            if ids.len() == 1 {
                "trajectory".to_string()
            } else {
                format!("{}", i + 1)
            }
        };
        let mut rows: Vec<ContainerLike> = Vec::new();
        let scenes: Vec<ContainerLike> = if is_lunar || is_fetch {
            (0..ids.len())
                .map(|i| {
                    let origin = format!("/{}", prefixes[i]);
                    if is_lunar {
                        let [lo, hi] = lunar_box;
                        let bounds = VisualBounds2D::new(Range2D {
                            x_range: Range1D([f64::from(lo[0]), f64::from(hi[0])]),
                            y_range: Range1D([f64::from(lo[1]), f64::from(hi[1])]),
                        });
                        let view = Spatial2DView::new(title(i)).with_origin(origin).into();
                        with_view_property(
                            &mut properties,
                            view,
                            "VisualBounds2D",
                            Box::new(bounds),
                        )
                    } else {
                        let view = Spatial3DView::new(title(i)).with_origin(origin).into();
                        with_view_property(
                            &mut properties,
                            view,
                            "EyeControls3D",
                            Box::new(fetch::eye(fetch_bounds)),
                        )
                    }
                })
                .collect()
        } else {
            // The camera frames the whole set: the viewer's own framing left most of the
            // synthetic set's spread-out points out of the picture.
            let view = Spatial3DView::new(format!("{} (features)", self.dataset.name))
                .with_origin("/")
                .into();
            let eye = fixed_eye(points::set_bounds(&self.dataset), GENERIC_EYE);
            vec![with_view_property(
                &mut properties,
                view,
                "EyeControls3D",
                Box::new(eye),
            )]
        };
        rows.push(if scenes.len() <= 3 {
            Horizontal::new(scenes).into()
        } else {
            // Three to a row whatever the window's shape, in the query's order.
            Grid::new(scenes).with_grid_columns(3).into()
        });
        let series: &[(&str, &str)] = if is_lunar {
            &lunar::SERIES
        } else if is_fetch {
            &fetch::SERIES
        } else {
            &[]
        };
        if !series.is_empty() {
            let views: Vec<ContainerLike> = series
                .iter()
                .map(|(entity, name)| {
                    let contents: Vec<String> = prefixes
                        .iter()
                        .map(|p| format!("+ /{p}/series/{entity}"))
                        .collect();
                    let view = TimeSeriesView::new(*name)
                        .with_origin("/")
                        .with_contents(contents)
                        .into();
                    let hidden = PlotLegend::new().with_visible(false);
                    with_view_property(&mut properties, view, "PlotLegend", Box::new(hidden))
                })
                .collect();
            rows.push(Horizontal::new(views).into());
        }
        let features: ContainerLike = if ids.len() == 1 {
            TextDocumentView::new("features")
                .with_origin(format!("/{}/features", prefixes[0]))
                .into()
        } else {
            TextDocumentView::new("features compared")
                .with_origin(format!("/{COMPARISON}"))
                .into()
        };
        rows.push(if self.motion.is_some() {
            features
        } else {
            let about: ContainerLike = TextDocumentView::new("what this view shows")
                .with_origin(format!("/{}", points::ABOUT))
                .into();
            Horizontal::new(vec![about, features]).into()
        });
        // A query's feature table has a row per feature: it gets the room to show them.
        let shares: Vec<f32> = match (rows.len(), ids.len()) {
            (3, 1) => vec![3.0, 1.4, 1.6],
            (3, _) => vec![3.0, 1.4, 2.4],
            _ => vec![3.0, 1.0],
        };
        let time_panel = if self.motion.is_some() {
            // Played once, it stops on the last frame, so how each trajectory ended stays on
            // screen (looping showed the longest one's ending for an instant).
            TimePanel::new()
                .with_timeline(TIMELINE)
                .with_state(rerun::blueprint::components::PanelState::Collapsed)
                .with_play_state(rerun::blueprint::components::PlayState::Playing)
                .with_loop_mode(rerun::blueprint::components::LoopMode::Off)
        } else {
            // Nothing moves: a time panel would only say there is no timeline.
            TimePanel::new().with_state(rerun::blueprint::components::PanelState::Hidden)
        };
        let blueprint = views_first(
            Blueprint::new(Vertical::new(rows).with_row_shares(shares)).with_time_panel(time_panel),
        );
        (blueprint, properties)
    }

    fn motion_is_generic(&self) -> bool {
        matches!(self.motion, Some(MotionSet::Generic { .. }))
    }

    /// The layout of generic motion: per trajectory a spatial view (3D or 2D, one scale for
    /// the whole query) or, without spatial data, its first video; a single trajectory also
    /// gets its other videos. Below: one time-series view per series, in a query one per
    /// dimension of a series of up to [`generic::MAX_SPLIT_DIMS`] (up to [`MAX_SERIES_VIEWS`] views, the
    /// rest stay in the recording), then the features.
    fn generic_blueprint(
        &self,
        ids: &[&str],
        prefixes: &[String],
        motions: &[&crate::dataset::generic::GenericMotion],
        scene: &crate::dataset::generic::Scene,
        dimension_names: &std::collections::BTreeMap<String, Vec<String>>,
        bounds: [[f32; 3]; 2],
    ) -> (Blueprint, Vec<ViewProperty>) {
        let mut properties: Vec<ViewProperty> = Vec::new();
        let title = |i: usize| {
            if ids.len() == 1 {
                "trajectory".to_string()
            } else {
                format!("{}", i + 1)
            }
        };
        let space = generic::space(motions.iter().copied(), scene);
        let mut scenes: Vec<ContainerLike> = Vec::new();
        for (i, prefix) in prefixes.iter().enumerate() {
            let origin = format!("/{prefix}");
            let spatial_contents = [
                format!("+ {origin}/**"),
                format!("- {origin}/video/**"),
                format!("- {origin}/series/**"),
            ];
            let videos: Vec<String> = motions
                .get(i)
                .map(|m| m.videos.iter().map(|v| generic::part(&v.name)).collect())
                .unwrap_or_default();
            match space {
                generic::Space::ThreeD => {
                    let view = Spatial3DView::new(title(i))
                        .with_origin(origin.clone())
                        .with_contents(spatial_contents)
                        .into();
                    let eye = Box::new(fixed_eye(bounds, GENERIC_EYE));
                    scenes.push(with_view_property(
                        &mut properties,
                        view,
                        "EyeControls3D",
                        eye,
                    ));
                }
                generic::Space::TwoD => {
                    let [lo, hi] = bounds;
                    let view = Spatial2DView::new(title(i))
                        .with_origin(origin.clone())
                        .with_contents(spatial_contents)
                        .into();
                    let bounds = Box::new(VisualBounds2D::new(Range2D {
                        x_range: Range1D([f64::from(lo[0]), f64::from(hi[0])]),
                        y_range: Range1D([f64::from(lo[1]), f64::from(hi[1])]),
                    }));
                    scenes.push(with_view_property(
                        &mut properties,
                        view,
                        "VisualBounds2D",
                        bounds,
                    ));
                }
                generic::Space::None => {}
            }
            let shown = if space == generic::Space::None { 1 } else { 0 };
            let take = if ids.len() == 1 { videos.len() } else { shown };
            for (k, v) in videos.iter().take(take).enumerate() {
                let name = if ids.len() == 1 {
                    v.clone()
                } else if k == 0 {
                    title(i)
                } else {
                    format!("{} {v}", title(i))
                };
                scenes.push(
                    Spatial2DView::new(name)
                        .with_origin(format!("{origin}/video/{v}"))
                        .into(),
                );
            }
        }
        let mut rows: Vec<ContainerLike> = Vec::new();
        if !scenes.is_empty() {
            rows.push(if scenes.len() <= 3 {
                Horizontal::new(scenes).into()
            } else {
                Grid::new(scenes).with_grid_columns(3).into()
            });
        }
        // Each plot: its title, the part of the series' path it shows (a dimension, or all of
        // them) and how many curves per trajectory it draws.
        let mut plots: Vec<(String, String, usize)> = Vec::new();
        for name in generic::series_names(motions.iter().copied()) {
            let dims = motions
                .iter()
                .filter_map(|m| m.series.get(&name))
                .map(|s| s.dims())
                .max()
                .unwrap_or(1);
            let path = generic::part(&name);
            // A query draws every trajectory in its own colour, so one dimension per plot keeps
            // six trajectories' vx, vy and vz from being eighteen curves in shades of six.
            if ids.len() > 1 && (2..=generic::MAX_SPLIT_DIMS).contains(&dims) {
                for d in 0..dims {
                    let dim = generic::dimension(dimension_names.get(&name), d, dims);
                    let part = format!("{path}/{}", generic::part(&dim));
                    plots.push((format!("{name} {dim}"), part, 1));
                }
            } else {
                plots.push((name, format!("{path}/**"), dims));
            }
        }
        if !plots.is_empty() {
            let views: Vec<ContainerLike> = plots
                .iter()
                .take(MAX_SERIES_VIEWS)
                .map(|(title, part, dims)| {
                    let contents: Vec<String> = prefixes
                        .iter()
                        .map(|p| format!("+ /{p}/series/{part}"))
                        .collect();
                    let view: ContainerLike = TimeSeriesView::new(title.as_str())
                        .with_origin("/")
                        .with_contents(contents)
                        .into();
                    // A query's curves are told apart by their view's colour: no legend over
                    // them. A single trajectory's few dimensions get their names, top right.
                    // Beyond a handful of names the legend only covers the curves (hovering a
                    // curve names it).
                    let legend = if ids.len() > 1 || *dims > MAX_LEGEND_ENTRIES {
                        PlotLegend::new().with_visible(false)
                    } else {
                        PlotLegend::new()
                            .with_corner(rerun::blueprint::components::Corner2D::RightTop)
                    };
                    with_view_property(&mut properties, view, "PlotLegend", Box::new(legend))
                })
                .collect();
            rows.push(Horizontal::new(views).into());
        }
        rows.push(if ids.len() == 1 {
            TextDocumentView::new("features")
                .with_origin(format!("/{}/features", prefixes[0]))
                .into()
        } else {
            TextDocumentView::new("features compared")
                .with_origin(format!("/{COMPARISON}"))
                .into()
        });
        let shares: Vec<f32> = match rows.len() {
            3 => vec![3.0, 1.5, 1.6],
            2 => vec![3.0, 1.4],
            _ => vec![1.0],
        };
        let time_panel = TimePanel::new()
            .with_timeline(TIMELINE)
            .with_state(rerun::blueprint::components::PanelState::Collapsed)
            .with_play_state(rerun::blueprint::components::PlayState::Playing)
            .with_loop_mode(rerun::blueprint::components::LoopMode::Off);
        let blueprint = views_first(
            Blueprint::new(Vertical::new(rows).with_row_shares(shares)).with_time_panel(time_panel),
        );
        (blueprint, properties)
    }

    /// The features (and scalar metadata) of one trajectory as Markdown.
    fn features_markdown(&self, id: &str, label: &str) -> String {
        use std::fmt::Write as _;
        let set = &self.dataset;
        let esc = crate::text::escape_control;
        // One line above the table, so the values show without scrolling.
        let mut s = format!(
            "**{label}** · set `{}` · trajectory `{}`\n\n",
            esc(&set.name),
            esc(id)
        );
        let Some(t) = set.index_of(id).map(|i| &set.trajectories[i]) else {
            return s;
        };
        // Side by side in up to three column pairs: the view is wide and short.
        let n = set.feature_names.len();
        let pairs = match n {
            0..=4 => 1,
            5..=12 => 2,
            _ => 3,
        };
        let rows = n.div_ceil(pairs);
        let _ = writeln!(
            s,
            "|{}\n|{}",
            " feature | value |".repeat(pairs),
            "---|---:|".repeat(pairs)
        );
        for r in 0..rows {
            s.push('|');
            for c in 0..pairs {
                match set.feature_names.get(c * rows + r) {
                    Some(name) => {
                        let _ = write!(s, " {} | {:.6} |", esc(name), t.features[c * rows + r]);
                    }
                    None => s.push_str("  |  |"),
                }
            }
            s.push('\n');
        }
        let scalars: Vec<(&String, String)> = t
            .metadata
            .iter()
            .filter_map(|(k, v)| match v {
                serde_json::Value::Number(n) => Some((k, n.to_string())),
                serde_json::Value::Bool(b) => Some((k, b.to_string())),
                serde_json::Value::String(x) => Some((k, x.clone())),
                _ => None,
            })
            .collect();
        if !scalars.is_empty() {
            let _ = writeln!(s, "\n| field | value |\n|---|---:|");
            for (k, v) in scalars {
                let _ = writeln!(s, "| {k} | {v} |");
            }
        }
        if let Some(m) = self.motion.as_ref().and_then(|m| m.get(id)) {
            let _ = writeln!(s, "\nduration {:.2} s", m.duration());
        }
        s
    }
}

/// At most this many time-series views in a generic layout (the rest stay in the recording,
/// one click away in the viewer).
const MAX_SERIES_VIEWS: usize = 4;

/// A single trajectory's plot shows a legend up to this many dimensions.
const MAX_LEGEND_ENTRIES: usize = 6;

/// Where the generic camera stands, in sizes of the query's box from its centre: behind (−x),
/// to the left (+y) and above. With a robot's usual frame (x forward, y left, ROS REP 103) the
/// robot's left shows on the left; seen from the front, as before 2026-12-21, the reach set's
/// left cup showed on the right.
const GENERIC_EYE: [f32; 3] = [-0.7, 0.7, 0.5];

/// Where a camera `offset` box sizes from the centre of `bounds` stands, and what it looks at
/// (the centre).
pub(crate) fn eye_at(bounds: [[f32; 3]; 2], offset: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let [lo, hi] = bounds;
    let centre = [0, 1, 2].map(|i| (lo[i] + hi[i]) / 2.0);
    let size = (0..3).map(|i| hi[i] - lo[i]).fold(0.0f32, f32::max);
    ([0, 1, 2].map(|i| centre[i] + offset[i] * size), centre)
}

/// A fixed orbital camera, Z up, at [`eye_at`] of `bounds` and `offset`.
pub(crate) fn fixed_eye(
    bounds: [[f32; 3]; 2],
    offset: [f32; 3],
) -> rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D {
    let (position, centre) = eye_at(bounds, offset);
    rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D::new()
        .with_kind(rerun::blueprint::components::Eye3DKind::Orbital)
        .with_position(position)
        .with_look_target(centre)
        .with_eye_up([0.0, 0.0, 1.0])
}

/// A view setting the layout API does not offer: its blueprint entity and its archetype.
type ViewProperty = (String, Box<dyn rerun::AsComponents>);

/// Records `property` (archetype `name`) for `view`, if it is a view, and hands the view back.
fn with_view_property(
    properties: &mut Vec<ViewProperty>,
    view: ContainerLike,
    name: &str,
    property: Box<dyn rerun::AsComponents>,
) -> ContainerLike {
    if let ContainerLike::View(v) = &view {
        properties.push((format!("{}/{name}", v.blueprint_path()), property));
    }
    view
}

/// The views get the window: the blueprint and selection panels start collapsed and the time
/// panel as its bar of play controls (each opens again with a click), since a replay is watched,
/// not edited.
fn views_first(blueprint: Blueprint) -> Blueprint {
    use rerun::blueprint::components::PanelState;
    use rerun::blueprint::{BlueprintPanel, SelectionPanel};
    blueprint
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
}

/// Sends `blueprint` with `properties` logged into the same blueprint, then activates it. The
/// SDK's `Blueprint::send` builds and activates in one go, so it writes into a stream of our own
/// first; its messages are forwarded with the properties added before the activation.
fn send_blueprint(
    rec: &RecordingStream,
    blueprint: Blueprint,
    properties: &[ViewProperty],
) -> rerun::RecordingStreamResult<()> {
    use rerun::log::LogMsg;
    let app = rec
        .store_info()
        .map(|info| info.application_id().clone())
        .unwrap_or_else(|| rerun::ApplicationId::from("mixrank"));
    let (layout, layout_storage) = RecordingStreamBuilder::new(app).memory()?;
    blueprint.send(&layout, Default::default())?;
    let mut messages = Vec::new();
    let mut activation = None;
    for msg in layout_storage.take() {
        match msg {
            LogMsg::BlueprintActivationCommand(cmd) => activation = Some(cmd),
            m if m.store_id().kind() == rerun::StoreKind::Blueprint => messages.push(m),
            _ => {}
        }
    }
    let Some(activation) = activation else {
        return Ok(());
    };
    let (extra, extra_storage) = RecordingStreamBuilder::from_store_id(&activation.blueprint_id)
        .send_properties(false)
        .memory()?;
    // The viewer reads blueprint data on this timeline.
    extra.set_time_sequence("blueprint", 0);
    for (path, property) in properties {
        extra.log(path.as_str(), property.as_ref())?;
    }
    messages.extend(
        extra_storage
            .take()
            .into_iter()
            .filter(|m| matches!(m, LogMsg::ArrowMsg(..))),
    );
    rec.send_blueprint(messages, activation);
    Ok(())
}

/// Logs, once, the colour and legend name of each time series `prefix/series/<entity>`.
pub(crate) fn log_series_styles(
    rec: &RecordingStream,
    prefix: &str,
    color: impl Into<rerun::Color> + Copy,
    label: &str,
    series: &[(&str, &str)],
) -> rerun::RecordingStreamResult<()> {
    for (entity, name) in series {
        rec.log_static(
            format!("{prefix}/series/{entity}"),
            &rerun::SeriesLines::new()
                .with_colors([color.into()])
                .with_names([format!("{label} {name}")]),
        )?;
    }
    Ok(())
}

fn sanitize(c: char) -> char {
    if c.is_ascii_alphanumeric() || c == '.' || c == '_' || c == '-' {
        c
    } else {
        '_'
    }
}

fn recording_error(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Recording {
        what: what.to_string(),
        message: e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cache_drops_its_oldest_recordings_past_its_limit() {
        let dir = tempfile::tempdir().unwrap();
        let at = |name: &str, age_s: u64| {
            let p = dir.path().join(name);
            std::fs::write(&p, [0u8; 100]).unwrap();
            let t = std::time::SystemTime::now() - std::time::Duration::from_secs(age_s);
            std::fs::File::options()
                .write(true)
                .open(&p)
                .unwrap()
                .set_modified(t)
                .unwrap();
            p
        };
        let oldest = at("set-k-t-a-h-r4.rrd", 300);
        let old = at("set-k-t-b-h-r3.rrd", 200);
        let other = at("notes.txt", 400);
        // A user's own recording kept in the folder is not the cache's to delete.
        let own = at("my-run.rrd", 600);
        // The one just made goes nowhere, even when it is the oldest by its clock.
        let newest = at("set-k-t-c-h-r4.rrd", 500);
        prune_cache(dir.path(), &newest, 150);
        assert!(
            !oldest.exists() && !old.exists(),
            "oldest first, down to the limit"
        );
        assert!(newest.exists() && other.exists() && own.exists());
        let kept = at("set-k-q-d-h-r4.rrd", 100);
        prune_cache(dir.path(), &kept, 250);
        assert!(
            newest.exists() && kept.exists(),
            "under the limit nothing goes"
        );
    }

    /// Seen from the generic camera, a robot's left (+y, its x forward) is on the screen's left:
    /// the reach set's left cup shows left of its right cup.
    #[test]
    fn the_generic_camera_keeps_the_robots_left_on_the_left() {
        let (eye, target) = eye_at([[0.0, -0.4, 0.0], [0.8, 0.4, 0.6]], GENERIC_EYE);
        let d = [0, 1, 2].map(|i| target[i] - eye[i]);
        // The screen's left is up × view direction, with Z up.
        let left = [-d[1], d[0], 0.0];
        let (left_cup, right_cup) = ([0.55f32, 0.25, 0.12], [0.55f32, -0.25, 0.12]);
        let across: f32 = (0..3).map(|i| (left_cup[i] - right_cup[i]) * left[i]).sum();
        assert!(across > 0.0, "left cup {across} to the right");
        assert!(eye[0] < target[0] && eye[2] > target[2], "behind and above");
    }

    #[test]
    fn sanitize_keeps_safe_characters_only() {
        let s: String = "a/b c:d_e-1.2".chars().map(sanitize).collect();
        assert_eq!(s, "a_b_c_d_e-1.2");
    }

    #[test]
    fn texts_in_recordings_show_control_characters_written_out() {
        let dir = std::env::temp_dir().join(format!("mixrank-viz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let csv = dir.join("evil.csv");
        std::fs::write(&csv, "id,a\x1b]2;x\x07,b\nt\x1b[2J,1,2\nu,3,4\n").unwrap();
        let set = Arc::new(crate::dataset::load_file(&csv).unwrap());
        let rec = Recorder::new(set, Some(dir.join("cache"))).unwrap();
        let text = rec.features_markdown("t\x1b[2J", "label");
        assert!(!text.contains('\x1b') && !text.contains('\x07'), "{text:?}");
        assert!(
            text.contains("t\\x1b[2J") && text.contains("a\\x1b]2;x\\x07"),
            "{text}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
