//! Features from motion: a small spec file (TOML or JSON, documented in docs/own-data.md) turns
//! each trajectory's generic motion into its feature vector, so a user need not write code.
//!
//! ```toml
//! extra_columns = "labels.csv"   # optional: a CSV keyed by id whose columns join in
//!
//! [[feature]]
//! name = "duration"
//! reducer = "duration"
//!
//! [[feature]]
//! name = "closest approach to the cup"
//! reducer = "min_distance"
//! of = "end_effector"            # a series, a track or a pose (its position)
//! point = [0.4, 0.0, 0.1]
//!
//! [[feature]]
//! name = "final gripper"
//! reducer = "final"
//! of = "observation.state"
//! dim = "gripper"                # a dimension by name (from dimension_names) or index
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::generic::{GenericMotion, Series};
use crate::{Error, Result};

/// How a feature reduces a signal over time to one number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reducer {
    /// Last time minus first, seconds (no `of`).
    Duration,
    /// First value.
    Initial,
    /// Last value.
    Final,
    /// Mean over frames.
    Mean,
    /// Smallest value.
    Min,
    /// Largest value.
    Max,
    /// Sum over frames (a return, for a reward series).
    Sum,
    /// Mean absolute change between consecutive frames.
    MeanAbsChange,
    /// Length of the path (sum of distances between consecutive frames).
    PathLength,
    /// Distance from the last frame to `point`.
    FinalDistance,
    /// Smallest distance to `point`.
    MinDistance,
    /// Path length over duration.
    MeanSpeed,
    /// Largest speed between two consecutive frames.
    MaxSpeed,
    /// Mean squared norm of the third time derivative (lower is smoother); 0 below 4 frames.
    MeanSquaredJerk,
    /// Seconds from the start until a condition first holds (`below`, `above`, or `within` of
    /// `point`); the duration if it never does.
    TimeUntil,
}

impl Reducer {
    /// Reducers of one number per frame.
    fn needs_one_dim(self) -> bool {
        use Reducer::*;
        matches!(
            self,
            Initial | Final | Mean | Min | Max | Sum | MeanAbsChange
        )
    }

    fn needs_point(self) -> bool {
        matches!(self, Reducer::FinalDistance | Reducer::MinDistance)
    }
}

/// A dimension of a vector signal: by index or by name.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum Dim {
    /// Zero-based index.
    Index(usize),
    /// A name from the set's `dimension_names` (or `x`, `y`, `z` for tracks and poses).
    Name(String),
}

// By hand rather than derived: serde's untagged enums say only "data did not match any
// variant" for `dim = -1` or `dim = 1.5`.
impl<'de> Deserialize<'de> for Dim {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct DimVisitor;
        const EXPECTED: &str = "a zero-based index (0, 1, ...) or a dimension's name";
        impl serde::de::Visitor<'_> for DimVisitor {
            type Value = Dim;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(EXPECTED)
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Dim, E> {
                usize::try_from(v)
                    .map(Dim::Index)
                    .map_err(|_| E::custom(format!("dimension {v} is too large")))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Dim, E> {
                match u64::try_from(v) {
                    Ok(v) => self.visit_u64(v),
                    Err(_) => Err(E::custom(format!(
                        "dimension {v}: dimensions count from 0, so none is negative \
                         (name the last one, or give its index)"
                    ))),
                }
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Dim, E> {
                // `{v:?}` keeps the point: "dimension 1.0", not "dimension 1".
                Err(E::custom(format!("dimension {v:?}: expected {EXPECTED}")))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Dim, E> {
                Ok(Dim::Name(v.to_string()))
            }
        }
        deserializer.deserialize_any(DimVisitor)
    }
}

/// One feature column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureDef {
    /// The column's name.
    pub name: String,
    /// How it is computed.
    pub reducer: Reducer,
    /// The series, track or pose it reads (not for `duration`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub of: Option<String>,
    /// One dimension of a vector signal.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dim: Option<Dim>,
    /// Several dimensions of a vector signal (for distances, speeds, path length, jerk).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dims: Option<Vec<Dim>>,
    /// The point of `final_distance`, `min_distance` and `time_until` with `within`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<Vec<f64>>,
    /// `time_until`: the value falls below this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub below: Option<f64>,
    /// `time_until`: the value rises above this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub above: Option<f64>,
    /// `time_until`: the distance to `point` falls below this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub within: Option<f64>,
}

impl FeatureDef {
    /// A column by `reducer` of `of` (none for `duration`), every option unset.
    pub fn new(name: impl Into<String>, reducer: Reducer, of: Option<&str>) -> FeatureDef {
        FeatureDef {
            name: name.into(),
            reducer,
            of: of.map(str::to_string),
            dim: None,
            dims: None,
            point: None,
            below: None,
            above: None,
            within: None,
        }
    }
}

/// A feature spec: the columns, and optional extra columns from a CSV keyed by id.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FeatureSpec {
    /// A CSV (`id,<column>,...`) whose columns are appended, relative to the spec file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extra_columns: Option<String>,
    /// Columns shown in the annotator's "what it did" line (e.g. `["return"]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub headline: Vec<String>,
    /// The columns, in order.
    #[serde(default, rename = "feature")]
    pub features: Vec<FeatureDef>,
}

/// The file name importers write the default spec under, beside the set.
pub const SPEC_FILE: &str = "features.toml";

/// The files a set folder that mixrank writes is made of (besides media a set may name).
const SET_FILE_NAMES: [&str; 4] = [
    "manifest.json",
    "trajectories.json",
    "motion.json.gz",
    SPEC_FILE,
];

/// A signal resolved for one trajectory: its values per frame (the dimensions asked for).
struct Signal {
    what: String,
    rows: Vec<Vec<f64>>,
}

impl FeatureSpec {
    /// Reads a spec: TOML when the name ends in `.toml`, JSON otherwise. Every column is
    /// checked for the fields its reducer needs.
    pub fn read(path: &Path) -> Result<Self> {
        let text = crate::read::read_text(path)?;
        let spec: FeatureSpec = if path.extension().is_some_and(|e| e == "toml") {
            toml::from_str(&text)
                .map_err(|e| Error::data(path, format!("invalid feature spec: {e}")))?
        } else {
            serde_json::from_str(&text).map_err(|e| {
                Error::data(
                    path,
                    format!(
                        "invalid feature spec, read as JSON since the name does not end in \
                         .toml: {}",
                        crate::read::json_error(&text, &e)
                    ),
                )
            })?
        };
        spec.check().map_err(|m| Error::data(path, m))?;
        Ok(spec)
    }

    /// The spec as TOML, with a header that says how to edit and rerun it.
    pub fn to_toml(&self) -> Result<String> {
        let body = toml::to_string(self)
            .map_err(|e| Error::invariant(format!("the feature spec as TOML: {e}")))?;
        Ok(format!(
            "# mixrank feature spec: one [[feature]] per column of the feature table.\n\
             # Reducers: duration, initial, final, mean, min, max, sum, mean_abs_change,\n\
             # path_length, final_distance, min_distance, mean_speed, max_speed,\n\
             # mean_squared_jerk, time_until (below / above / within + point).\n\
             # headline: the columns the annotator sees in each row's \"what it did\" line.\n\
             # Edit it, then run: mixrank features --dataset <this folder> --spec <this file>\n\n\
             {body}"
        ))
    }

    /// Checks each column for the fields its reducer needs (the motion is checked later).
    pub fn check(&self) -> std::result::Result<(), String> {
        if self.features.is_empty() && self.extra_columns.is_none() {
            return Err("the spec has no [[feature]] and no extra_columns".into());
        }
        let mut seen = std::collections::HashSet::new();
        for f in &self.features {
            let what = format!("feature `{}`", f.name);
            if f.name.trim().is_empty() {
                return Err("a feature has an empty name".into());
            }
            if !seen.insert(f.name.as_str()) {
                return Err(format!("{what} appears twice"));
            }
            if f.reducer == Reducer::Duration {
                if f.of.is_some() {
                    return Err(format!("{what}: `duration` reads no series (drop `of`)"));
                }
                continue;
            }
            if f.of.is_none() {
                return Err(format!("{what}: reducer `{:?}` needs `of`", f.reducer).to_lowercase());
            }
            if f.dim.is_some() && f.dims.is_some() {
                return Err(format!("{what}: give `dim` or `dims`, not both"));
            }
            if f.reducer.needs_point() && f.point.is_none() {
                return Err(format!("{what}: this reducer needs `point`"));
            }
            if f.reducer == Reducer::TimeUntil {
                let conditions = [f.below.is_some(), f.above.is_some(), f.within.is_some()];
                if conditions.iter().filter(|c| **c).count() != 1 {
                    return Err(format!(
                        "{what}: `time_until` needs exactly one of `below`, `above`, `within`"
                    ));
                }
                if f.within.is_some() && f.point.is_none() {
                    return Err(format!("{what}: `within` needs `point`"));
                }
            } else if let Some(field) =
                [("below", f.below), ("above", f.above), ("within", f.within)]
                    .iter()
                    .find_map(|(name, v)| v.map(|_| name))
            {
                // Read by no other reducer: a field that does nothing is likely a mistake.
                return Err(format!(
                    "{what}: `{field}` is read by `time_until` only, not by this reducer"
                ));
            }
            if f.point.is_some() && !f.reducer.needs_point() && f.within.is_none() {
                return Err(format!(
                    "{what}: `point` is read by the distance reducers and `time_until` with \
                     `within` only"
                ));
            }
            for x in [f.below, f.above, f.within].into_iter().flatten() {
                if !x.is_finite() {
                    return Err(format!("{what}: thresholds must be finite"));
                }
            }
            if f.point.iter().flatten().any(|x| !x.is_finite()) {
                return Err(format!("{what}: `point` must be finite"));
            }
        }
        Ok(())
    }

    /// The column names: the features', then the extra columns' (as [`Self::extra`] read them).
    pub fn names(&self, extra: Option<&ExtraColumns>) -> Vec<String> {
        let mut names: Vec<String> = self.features.iter().map(|f| f.name.clone()).collect();
        if let Some(x) = extra {
            names.extend(x.names.iter().cloned());
        }
        names
    }

    /// Reads the extra columns, if the spec names a CSV (relative to `spec_dir`).
    pub fn extra(&self, spec_dir: &Path) -> Result<Option<ExtraColumns>> {
        let extra = self
            .extra_columns
            .as_ref()
            .map(|p| ExtraColumns::read(&super::generic::media_path(spec_dir, p)))
            .transpose()?;
        // Every column of the table needs its own name.
        if let Some(x) = &extra {
            if let Some(f) = self.features.iter().find(|f| x.names.contains(&f.name)) {
                return Err(Error::data(
                    &x.path,
                    format!(
                        "column `{}` is also a feature of the spec: rename one of them",
                        f.name
                    ),
                ));
            }
        }
        Ok(extra)
    }

    /// One trajectory's feature row. The message names the feature and the problem.
    pub fn row(
        &self,
        id: &str,
        motion: &GenericMotion,
        dimension_names: &BTreeMap<String, Vec<String>>,
        extra: Option<&ExtraColumns>,
    ) -> std::result::Result<Vec<f64>, String> {
        let mut row = Vec::with_capacity(self.features.len());
        for f in &self.features {
            let value = feature(f, motion, dimension_names)
                .map_err(|m| format!("feature `{}`: {m}", f.name))?;
            if !value.is_finite() {
                return Err(format!("feature `{}` is not finite ({value})", f.name));
            }
            row.push(value);
        }
        if let Some(x) = extra {
            match x.rows.get(id) {
                Some(values) => row.extend(values),
                None => {
                    return Err(format!(
                        "the extra columns of {} have no row for this id",
                        x.path.display()
                    ))
                }
            }
        }
        Ok(row)
    }

    /// This spec as it is kept in the set folder `set_dir`: its extra-columns CSV (relative to
    /// `spec_dir`) copied beside it, so the set's own `features.toml` recomputes the same table.
    pub fn settle_into(&self, spec_dir: &Path, set_dir: &Path) -> Result<FeatureSpec> {
        let mut settled = self.clone();
        if let Some(extra) = &self.extra_columns {
            let from = super::generic::media_path(spec_dir, extra);
            let name = from
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .ok_or_else(|| Error::data(&from, "extra_columns must name a file"))?;
            let to = set_dir.join(&name);
            let same = crate::fsutil::same_file(&from, &to);
            // The copy may replace only the CSV the set's own spec already names, never a
            // file the set is made of.
            let kept = FeatureSpec::read(&set_dir.join(SPEC_FILE))
                .ok()
                .and_then(|s| s.extra_columns)
                .and_then(|p| {
                    Path::new(&p)
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                });
            let taken = SET_FILE_NAMES.contains(&name.as_str())
                || (!same && to.exists() && kept.as_deref() != Some(name.as_str()));
            if taken {
                return Err(Error::data(
                    &from,
                    format!(
                        "the extra-columns CSV is copied beside the set as `{name}`, which would \
                         replace the set's own file {}: rename the CSV",
                        to.display()
                    ),
                ));
            }
            if !same {
                let bytes = std::fs::read(&from).map_err(|e| Error::io(&from, "cannot read", e))?;
                crate::fsutil::write_atomic(&to, &bytes)?;
            }
            settled.extra_columns = Some(name);
        }
        Ok(settled)
    }
}

/// What [`recompute`] made.
#[derive(Debug, Clone)]
pub struct Recomputed {
    /// The set with its new features (ids, order and metadata kept).
    pub set: super::Dataset,
    /// For the user: rows of the extra columns that no trajectory has.
    pub notes: Vec<String>,
    /// [`super::Dataset::content_hash`] of the set before, so a caller can tell a change.
    pub previous_hash: String,
    /// The spec it was computed with.
    pub spec: FeatureSpec,
}

/// The set in folder `dir` with its features recomputed from its generic motion by the spec
/// at `spec_path`, its description's feature notes refreshed. Errors name the file, the id
/// and the feature.
pub fn recompute(dir: &Path, spec_path: &Path) -> Result<Recomputed> {
    let spec = FeatureSpec::read(spec_path)?;
    let extra = spec.extra(spec_path.parent().unwrap_or(Path::new(".")))?;
    let set = super::load_path(dir)?;
    let motion_path = set.motion_path.clone().unwrap_or_else(|| dir.to_path_buf());
    let Some(super::MotionSet::Generic {
        dimension_names,
        trajectories,
        ..
    }) = set.motion()?
    else {
        return Err(Error::data(
            &motion_path,
            "features come from generic motion; this set has none (the bundled kinds are made \
             by `mixrank generate`)",
        ));
    };
    // Rows for ids the set lacks are left out; the caller says so (a typo, or a labels file
    // that covers more episodes than were imported).
    let mut notes = Vec::new();
    if let Some(extra) = &extra {
        notes.extend(extra.unknown_ids_note(set.trajectories.iter().map(|t| t.id.as_str())));
    }
    let mut out = set.clone();
    out.feature_names = spec.names(extra.as_ref());
    if let Some(h) = spec
        .headline
        .iter()
        .find(|h| !out.feature_names.contains(h))
    {
        return Err(Error::data(
            spec_path,
            format!(
                "headline names `{h}`, which is none of the spec's columns ({})",
                out.feature_names.join(", ")
            ),
        ));
    }
    for t in &mut out.trajectories {
        let motion = trajectories
            .get(&t.id)
            .ok_or_else(|| Error::data(&motion_path, format!("no motion for `{}`", t.id)))?;
        t.features = spec
            .row(&t.id, motion, &dimension_names, extra.as_ref())
            .map_err(|m| Error::data(&motion_path, format!("trajectory `{}`: {m}", t.id)))?;
    }
    notes.extend(constant_note(
        &out.trajectories,
        &out.feature_names,
        extra.as_ref(),
    ));
    for name in settle_rounding_noise(&mut out.trajectories, &out.feature_names) {
        notes.push(settled_note(&name));
    }
    super::load::validate(&out, spec_path)?;
    // The description's notes about the features described the old table.
    out.description = super::bundle::refreshed_description(&out.description, &out, &notes);
    Ok(Recomputed {
        set: out,
        notes,
        previous_hash: set.content_hash(),
        spec,
    })
}

/// The relative spread below which a feature column from motion is rounding, not a signal:
/// LeRobot and Minari store float32 (about 6e-8 of a value), and a feature computed from such
/// values keeps their rounding; a real feature varies far more.
const ROUNDING_NOISE: f64 = 1e-6;

/// Sets every feature column whose values differ by no more than [`ROUNDING_NOISE`] of their
/// size to its first value, so that standardising does not blow the rounding up to a full-scale
/// feature; returns the names of those columns.
pub fn settle_rounding_noise(
    trajectories: &mut [super::Trajectory],
    names: &[String],
) -> Vec<String> {
    let mut settled = Vec::new();
    for (f, name) in names.iter().enumerate() {
        let column = || trajectories.iter().map(|t| t.features[f]);
        let (lo, hi) = column().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        });
        let size = lo.abs().max(hi.abs());
        if lo < hi && hi - lo <= ROUNDING_NOISE * size {
            let first = trajectories[0].features[f];
            for t in trajectories.iter_mut() {
                t.features[f] = first;
            }
            settled.push(name.clone());
        }
    }
    settled
}

/// The note for a set of no more trajectories than features, if it is one: rankings then
/// inform fewer directions of the reward than there are features.
pub fn directions_note(trajectories: usize, features: usize) -> Option<String> {
    (trajectories <= features).then(|| {
        format!(
            "{trajectories} trajectories and {features} features: rankings can inform at most \
             {} direction{} of the reward; fewer features (edit {SPEC_FILE}) or more episodes \
             fix that",
            trajectories.saturating_sub(1),
            if trajectories == 2 { "" } else { "s" }
        )
    })
}

/// Whether a line of a set's description is a note about its features ([`settled_note`],
/// [`directions_note`], [`constant_note`]), which a recomputation of the features replaces.
pub fn is_feature_note(line: &str) -> bool {
    line.strip_prefix("note: ").is_some_and(|n| {
        (n.starts_with("feature `") && n.contains("only by rounding"))
            || n.contains(" features: rankings can inform at most ")
            || n.contains(CONSTANT_NOTE_TAIL)
    })
}

const CONSTANT_NOTE_TAIL: &str =
    "the same for every trajectory, so no ranking can inform its weight";

/// The note for the columns that hold one value in every trajectory (before any rounding is
/// settled: [`settled_note`] speaks of those), if there are any; it says where each comes from:
/// the spec, or the `extra` columns' CSV, which joins in whole.
pub fn constant_note(
    trajectories: &[super::Trajectory],
    names: &[String],
    extra: Option<&ExtraColumns>,
) -> Option<String> {
    let first = trajectories.first()?;
    let constant: Vec<&String> = names
        .iter()
        .enumerate()
        .filter(|&(f, _)| {
            trajectories
                .iter()
                .all(|t| t.features[f] == first.features[f])
        })
        .map(|(_, name)| name)
        .collect();
    let from_extra = |name: &String| extra.is_some_and(|e| e.names.contains(name));
    let mut sources = Vec::new();
    if constant.iter().any(|n| !from_extra(n)) {
        sources.push(SPEC_FILE.to_string());
    }
    if let Some(e) = extra.filter(|_| constant.iter().any(|n| from_extra(n))) {
        let file = e.path.file_name().unwrap_or(e.path.as_os_str());
        sources.push(file.to_string_lossy().into_owned());
    }
    let quoted: Vec<String> = constant.iter().map(|n| format!("`{n}`")).collect();
    let sources = sources.join(" or ");
    match quoted.as_slice() {
        [] => None,
        [one] => Some(format!(
            "feature {one} is {CONSTANT_NOTE_TAIL} (leave it out of {sources})"
        )),
        many => Some(format!(
            "features {} are each {CONSTANT_NOTE_TAIL} (leave them out of {sources})",
            many.join(", ")
        )),
    }
}

/// What an import or `mixrank features` says of a column [`settle_rounding_noise`] settled.
pub fn settled_note(name: &str) -> String {
    format!(
        "feature `{name}` varies across the trajectories only by rounding (less than a \
         millionth of its size, as float32 rounding leaves): stored as the constant it is, so it does not \
         count as a feature"
    )
}

/// Columns a user adds by hand: a CSV `id,<column>,...` with a finite number in every cell.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtraColumns {
    /// Where they were read from.
    pub path: PathBuf,
    /// Column names.
    pub names: Vec<String>,
    /// Values by id.
    pub rows: BTreeMap<String, Vec<f64>>,
}

impl ExtraColumns {
    /// A note on the rows for ids that `ids` (the set's) lacks, if any: they are left out,
    /// and a typo in an id would otherwise pass unseen.
    pub fn unknown_ids_note<'a>(&self, ids: impl Iterator<Item = &'a str>) -> Option<String> {
        let ids: std::collections::HashSet<&str> = ids.collect();
        let unknown: Vec<&str> = self
            .rows
            .keys()
            .map(String::as_str)
            .filter(|id| !ids.contains(id))
            .collect();
        if unknown.is_empty() {
            return None;
        }
        let shown: Vec<String> = unknown.iter().take(5).map(|id| format!("`{id}`")).collect();
        Some(format!(
            "{}: {} for ids the set does not have, left out: {}{}",
            self.path.display(),
            crate::text::count(unknown.len(), "row"),
            shown.join(", "),
            if unknown.len() > 5 { ", …" } else { "" }
        ))
    }

    /// Reads and checks the CSV.
    pub fn read(path: &Path) -> Result<Self> {
        if !path.exists() {
            return Err(Error::data(
                path,
                "no such file: the spec's extra_columns names it (a path relative to the spec's \
                 folder)",
            ));
        }
        if path.is_dir() {
            return Err(Error::data(
                path,
                "is a folder; extra_columns names a CSV file `id,<column>,...`",
            ));
        }
        let text = crate::read::read_text(path)?;
        let mut reader = csv::Reader::from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| Error::data(path, format!("no header row: {e}")))?
            .clone();
        if header.get(0) != Some("id") {
            // The same words as for a CSV set: pandas' index column, semicolons, an empty file.
            return Err(Error::data(path, super::load::bad_header(&text, &header)));
        }
        if header.len() < 2 {
            return Err(Error::data(
                path,
                "the header must be `id,<column>,...` with at least one column",
            ));
        }
        let names: Vec<String> = header.iter().skip(1).map(str::to_string).collect();
        if let Some(twice) = names
            .iter()
            .enumerate()
            .find_map(|(i, n)| names[..i].contains(n).then_some(n))
        {
            return Err(Error::data(
                path,
                format!("the header names column `{twice}` twice"),
            ));
        }
        let mut rows = BTreeMap::new();
        for (line, record) in reader.records().enumerate() {
            let record = record.map_err(|e| Error::data(path, format!("row {}: {e}", line + 1)))?;
            let id = record.get(0).unwrap_or("").to_string();
            if record.len() != header.len() {
                return Err(Error::data(
                    path,
                    format!(
                        "row {} (id `{id}`) has {} cells, the header {}",
                        line + 1,
                        record.len(),
                        header.len()
                    ),
                ));
            }
            let values = record
                .iter()
                .skip(1)
                .zip(&names)
                .map(|(cell, name)| {
                    cell.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            Error::data(
                                path,
                                format!(
                                    "id `{id}`, column `{name}`: `{cell}` is not a finite number"
                                ),
                            )
                        })
                })
                .collect::<Result<Vec<f64>>>()?;
            if rows.insert(id.clone(), values).is_some() {
                return Err(Error::data(path, format!("id `{id}` appears twice")));
            }
        }
        Ok(ExtraColumns {
            path: path.to_path_buf(),
            names,
            rows,
        })
    }
}

/// Resolves `of` (a series, then a track, then a pose) restricted to the dimensions asked for.
fn signal(
    f: &FeatureDef,
    motion: &GenericMotion,
    dimension_names: &BTreeMap<String, Vec<String>>,
) -> std::result::Result<Signal, String> {
    let of = f.of.as_deref().unwrap_or_default();
    let xyz = ["x", "y", "z"].map(String::from).to_vec();
    let (what, rows, names): (String, Vec<Vec<f64>>, Vec<String>) =
        if let Some(s) = motion.series.get(of) {
            let rows = match s {
                Series::Scalar(v) => v.iter().map(|x| vec![*x]).collect(),
                Series::Vector(v) => v.clone(),
            };
            let names = dimension_names.get(of).cloned().unwrap_or_default();
            (format!("series `{of}`"), rows, names)
        } else if let Some(t) = motion.tracks.get(of) {
            (format!("track `{of}`"), t.clone(), xyz)
        } else if let Some(p) = motion.poses.get(of) {
            let rows = p.position.iter().map(|x| x.to_vec()).collect();
            (format!("pose `{of}`"), rows, xyz)
        } else {
            let mut known: Vec<&str> = motion
                .series
                .keys()
                .chain(motion.tracks.keys())
                .chain(motion.poses.keys())
                .map(String::as_str)
                .collect();
            known.sort_unstable();
            return Err(format!(
                "no series, track or pose `{of}` (this trajectory has: {})",
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ));
        };
    let width = rows.first().map_or(0, Vec::len);
    let resolve = |d: &Dim| -> std::result::Result<usize, String> {
        match d {
            Dim::Index(i) if *i < width => Ok(*i),
            Dim::Index(i) => Err(format!("{what} has {width} dimensions, no index {i}")),
            Dim::Name(n) => match names.iter().position(|x| x == n) {
                Some(i) if i < width => Ok(i),
                Some(i) => Err(format!(
                    "{what} has {width} values per frame, fewer than its {} dimension names \
                     (`{n}` is number {})",
                    names.len(),
                    i + 1
                )),
                None if names.is_empty() => Err(format!(
                    "{what} has no dimension names: give `dim` as an index"
                )),
                None => Err(format!(
                    "{what} has no dimension `{n}` (it has {})",
                    names.join(", ")
                )),
            },
        }
    };
    let picked: Option<Vec<usize>> = match (&f.dim, &f.dims) {
        (Some(d), _) => Some(vec![resolve(d)?]),
        (None, Some(ds)) => Some(
            ds.iter()
                .map(resolve)
                .collect::<std::result::Result<_, _>>()?,
        ),
        (None, None) => None,
    };
    let rows: Vec<Vec<f64>> = match &picked {
        Some(idx) => rows
            .iter()
            .enumerate()
            .map(|(k, r)| {
                idx.iter()
                    .map(|&i| {
                        r.get(i).copied().ok_or_else(|| {
                            format!(
                                "{what} has {} values at frame {k} and {width} at frame 0",
                                r.len()
                            )
                        })
                    })
                    .collect::<std::result::Result<Vec<f64>, String>>()
            })
            .collect::<std::result::Result<_, _>>()?,
        None => rows,
    };
    for (i, r) in rows.iter().enumerate() {
        if r.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "{what} has a value that is not finite at frame {i}"
            ));
        }
    }
    Ok(Signal { what, rows })
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Computes one feature of one trajectory.
fn feature(
    f: &FeatureDef,
    motion: &GenericMotion,
    dimension_names: &BTreeMap<String, Vec<String>>,
) -> std::result::Result<f64, String> {
    let t = &motion.t;
    if t.is_empty() {
        return Err("the motion has no frames".into());
    }
    if f.reducer == Reducer::Duration {
        return Ok(motion.duration());
    }
    let s = signal(f, motion, dimension_names)?;
    let width = s.rows.first().map_or(0, Vec::len);
    if f.reducer.needs_one_dim() && width != 1 {
        return Err(format!(
            "{} has {width} dimensions and this reducer needs one: give `dim`",
            s.what
        ));
    }
    let point = |what: &Signal| -> std::result::Result<&[f64], String> {
        let p = f.point.as_deref().unwrap_or_default();
        if p.len() == width {
            Ok(p)
        } else {
            Err(format!(
                "`point` has {} values, {} has {width} dimensions here",
                p.len(),
                what.what
            ))
        }
    };
    let x: Vec<f64> = s.rows.iter().map(|r| r[0]).collect();
    let n = s.rows.len();
    let steps = || s.rows.windows(2).map(|w| distance(&w[0], &w[1]));
    Ok(match f.reducer {
        Reducer::Duration => unreachable!("handled above"),
        Reducer::Initial => x[0],
        Reducer::Final => x[n - 1],
        Reducer::Mean => x.iter().sum::<f64>() / n as f64,
        Reducer::Min => x.iter().copied().fold(f64::INFINITY, f64::min),
        Reducer::Max => x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Reducer::Sum => x.iter().sum(),
        Reducer::MeanAbsChange => {
            if n < 2 {
                0.0
            } else {
                x.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (n - 1) as f64
            }
        }
        Reducer::PathLength => steps().sum(),
        Reducer::FinalDistance => distance(&s.rows[n - 1], point(&s)?),
        Reducer::MinDistance => {
            let p = point(&s)?;
            s.rows
                .iter()
                .map(|r| distance(r, p))
                .fold(f64::INFINITY, f64::min)
        }
        Reducer::MeanSpeed => {
            let d = motion.duration();
            if d > 0.0 {
                steps().sum::<f64>() / d
            } else {
                0.0
            }
        }
        Reducer::MaxSpeed => steps()
            .zip(t.windows(2))
            .map(|(step, w)| step / (w[1] - w[0]))
            .fold(0.0, f64::max),
        Reducer::MeanSquaredJerk => mean_squared_jerk(t, &s.rows),
        Reducer::TimeUntil => {
            let holds: Vec<bool> = if let Some(b) = f.below {
                one_dim(&s, width)?.iter().map(|x| *x < b).collect()
            } else if let Some(a) = f.above {
                one_dim(&s, width)?.iter().map(|x| *x > a).collect()
            } else {
                let (p, r) = (point(&s)?, f.within.unwrap_or_default());
                s.rows.iter().map(|row| distance(row, p) < r).collect()
            };
            holds
                .iter()
                .position(|h| *h)
                .map_or(motion.duration(), |i| t[i] - t[0])
        }
    })
}

fn one_dim(s: &Signal, width: usize) -> std::result::Result<Vec<f64>, String> {
    if width == 1 {
        Ok(s.rows.iter().map(|r| r[0]).collect())
    } else {
        Err(format!(
            "{} has {width} dimensions and `below`/`above` need one: give `dim`",
            s.what
        ))
    }
}

/// Finite differences on the (possibly uneven) time axis: velocity between frames,
/// acceleration between those, jerk between those; the mean of its squared norm.
fn mean_squared_jerk(t: &[f64], rows: &[Vec<f64>]) -> f64 {
    if rows.len() < 4 {
        return 0.0;
    }
    let derive = |ts: &[f64], xs: &[Vec<f64>]| -> (Vec<f64>, Vec<Vec<f64>>) {
        let mid: Vec<f64> = ts.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let d = xs
            .windows(2)
            .zip(ts.windows(2))
            .map(|(x, w)| {
                let dt = w[1] - w[0];
                x[1].iter().zip(&x[0]).map(|(b, a)| (b - a) / dt).collect()
            })
            .collect();
        (mid, d)
    };
    let (t1, v) = derive(t, rows);
    let (t2, a) = derive(&t1, &v);
    let (_, j) = derive(&t2, &a);
    j.iter()
        .map(|x| x.iter().map(|c| c * c).sum::<f64>())
        .sum::<f64>()
        / j.len() as f64
}

/// The default spec of an import: the duration; per vector series the final value and the mean
/// absolute change of each dimension (named by `dimension_names` where known); the return of
/// each reward series named in `rewards`. Series in `exclude` are left out.
pub fn default_spec(
    motions: &[&GenericMotion],
    dimension_names: &BTreeMap<String, Vec<String>>,
    rewards: &[&str],
    exclude: &[String],
) -> FeatureSpec {
    let mut features = vec![FeatureDef::new("duration", Reducer::Duration, None)];
    let base = |name: String, reducer: Reducer, of: &str, dim: Option<Dim>| FeatureDef {
        dim,
        ..FeatureDef::new(name, reducer, Some(of))
    };
    if let Some(first) = motions.first() {
        for (series, s) in &first.series {
            if exclude.contains(series) {
                continue;
            }
            if let Series::Vector(_) = s {
                let names = dimension_names.get(series);
                for d in 0..s.dims() {
                    let (label, dim) = match names.and_then(|n| n.get(d)) {
                        Some(n) => (n.clone(), Dim::Name(n.clone())),
                        None => (d.to_string(), Dim::Index(d)),
                    };
                    features.push(base(
                        format!("{series}.{label}.final"),
                        Reducer::Final,
                        series,
                        Some(dim.clone()),
                    ));
                    features.push(base(
                        format!("{series}.{label}.change"),
                        Reducer::MeanAbsChange,
                        series,
                        Some(dim),
                    ));
                }
            }
        }
        for r in rewards {
            if first.series.contains_key(*r) && !exclude.iter().any(|x| x == r) {
                features.push(base("return".into(), Reducer::Sum, r, None));
            }
        }
    }
    let headline = features
        .iter()
        .filter(|f| f.name == "return")
        .map(|f| f.name.clone())
        .collect();
    FeatureSpec {
        extra_columns: None,
        headline,
        features,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A column that differs only by float32 rounding becomes the constant it is; a real
    /// spread, however small next to 1, and an exact constant are left alone.
    #[test]
    fn rounding_noise_is_settled_and_signals_are_not() {
        let rows = [
            [0.09, 1e-9, 5.0],
            [0.09 + 2.5e-9, 3e-9, 5.0],
            [0.09 - 1e-9, 2e-9, 5.0],
        ];
        let mut ts: Vec<crate::dataset::Trajectory> = rows
            .iter()
            .enumerate()
            .map(|(i, r)| crate::dataset::Trajectory {
                id: i.to_string(),
                features: r.to_vec(),
                metadata: Default::default(),
            })
            .collect();
        let names: Vec<String> = ["noise", "tiny", "constant"].map(String::from).to_vec();
        assert_eq!(settle_rounding_noise(&mut ts, &names), ["noise"]);
        assert!(ts.iter().all(|t| t.features[0] == 0.09));
        assert_eq!(
            ts.iter().map(|t| t.features[1]).collect::<Vec<_>>(),
            [1e-9, 3e-9, 2e-9]
        );
    }

    fn motion() -> GenericMotion {
        let mut m = GenericMotion {
            t: vec![0.0, 1.0, 2.0, 3.0, 4.0],
            ..Default::default()
        };
        // Moves along x at 1 m/s, then stops.
        m.tracks.insert(
            "ee".into(),
            vec![
                vec![0.0, 0.0, 0.0],
                vec![1.0, 0.0, 0.0],
                vec![2.0, 0.0, 0.0],
                vec![3.0, 0.0, 0.0],
                vec![3.0, 0.0, 0.0],
            ],
        );
        m.series.insert(
            "state".into(),
            Series::Vector((0..5).map(|i| vec![i as f64, 10.0 - i as f64]).collect()),
        );
        m.series.insert(
            "reward".into(),
            Series::Scalar(vec![1.0, 0.0, 2.0, 0.0, -1.0]),
        );
        m
    }

    fn names() -> BTreeMap<String, Vec<String>> {
        BTreeMap::from([("state".into(), vec!["a".into(), "b".into()])])
    }

    fn value(toml_text: &str) -> std::result::Result<f64, String> {
        let spec: FeatureSpec = toml::from_str(toml_text).map_err(|e| e.to_string())?;
        spec.check()?;
        spec.row("0", &motion(), &names(), None).map(|r| r[0])
    }

    #[test]
    fn reducers_compute_what_they_say() {
        let f = |body: &str| value(&format!("[[feature]]\nname = \"f\"\n{body}")).unwrap();
        assert_eq!(f("reducer = \"duration\""), 4.0);
        assert_eq!(f("reducer = \"final\"\nof = \"state\"\ndim = \"b\""), 6.0);
        assert_eq!(f("reducer = \"initial\"\nof = \"state\"\ndim = 0"), 0.0);
        assert_eq!(f("reducer = \"mean\"\nof = \"state\"\ndim = \"a\""), 2.0);
        assert_eq!(f("reducer = \"sum\"\nof = \"reward\""), 2.0);
        assert_eq!(f("reducer = \"min\"\nof = \"reward\""), -1.0);
        assert_eq!(f("reducer = \"max\"\nof = \"reward\""), 2.0);
        assert_eq!(f("reducer = \"mean_abs_change\"\nof = \"reward\""), 1.5);
        assert_eq!(f("reducer = \"path_length\"\nof = \"ee\""), 3.0);
        assert_eq!(f("reducer = \"mean_speed\"\nof = \"ee\""), 0.75);
        assert_eq!(f("reducer = \"max_speed\"\nof = \"ee\""), 1.0);
        assert_eq!(
            f("reducer = \"final_distance\"\nof = \"ee\"\npoint = [3.0, 4.0, 0.0]"),
            4.0
        );
        assert_eq!(
            f("reducer = \"min_distance\"\nof = \"ee\"\ndims = [\"x\"]\npoint = [2.5]"),
            0.5
        );
        assert_eq!(
            f("reducer = \"time_until\"\nof = \"ee\"\npoint = [2.0, 0.0, 0.0]\nwithin = 0.1"),
            2.0
        );
        assert_eq!(
            f("reducer = \"time_until\"\nof = \"reward\"\nbelow = -0.5"),
            4.0
        );
        // Never above 5: the duration.
        assert_eq!(
            f("reducer = \"time_until\"\nof = \"reward\"\nabove = 5.0"),
            4.0
        );
        // A constant velocity has no jerk; the stop at the end does.
        assert!(f("reducer = \"mean_squared_jerk\"\nof = \"ee\"") > 0.0);
        assert_eq!(
            f("reducer = \"mean_squared_jerk\"\nof = \"state\"\ndim = \"a\""),
            0.0
        );
    }

    #[test]
    fn mistakes_are_named() {
        let e = |body: &str| value(&format!("[[feature]]\nname = \"f\"\n{body}")).unwrap_err();
        assert!(e("reducer = \"median\"").contains("unknown variant `median`"));
        assert!(e("reducer = \"final\"\nof = \"nope\"").contains("no series, track or pose `nope`"));
        assert!(e("reducer = \"final\"\nof = \"state\"\ndim = \"c\"").contains("no dimension `c`"));
        assert!(e("reducer = \"final\"\nof = \"state\"\ndim = 7").contains("no index 7"));
        assert!(e("reducer = \"final\"\nof = \"state\"").contains("needs one: give `dim`"));
        assert!(e("reducer = \"min_distance\"\nof = \"ee\"").contains("needs `point`"));
        assert!(
            e("reducer = \"min_distance\"\nof = \"ee\"\npoint = [1.0]").contains("has 1 values")
        );
        assert!(e("reducer = \"time_until\"\nof = \"reward\"").contains("exactly one of"));
        assert!(e("reducer = \"final\"").contains("needs `of`"));
        assert!(e("reducer = \"final\"\nof = \"reward\"\ncolour = 1").contains("unknown field"));
        // Fields the reducer does not read are refused, not silently ignored.
        assert!(e("reducer = \"final\"\nof = \"reward\"\nabove = 3.0")
            .contains("`above` is read by `time_until` only"));
        assert!(e("reducer = \"max\"\nof = \"reward\"\npoint = [1.0]")
            .contains("`point` is read by the distance reducers"));
        // A dimension is an index or a name, said in those words (not serde's "did not match
        // any variant").
        assert!(e("reducer = \"final\"\nof = \"state\"\ndim = -1")
            .contains("dimension -1: dimensions count from 0"));
        assert!(e("reducer = \"final\"\nof = \"state\"\ndim = 1.5")
            .contains("dimension 1.5: expected a zero-based index"));
        assert!(e("reducer = \"final\"\nof = \"state\"\ndim = 1.0").contains("dimension 1.0:"));
        assert!(e("reducer = \"final\"\nof = \"state\"\ndims = [0, -2]").contains("dimension -2"));
    }

    #[test]
    fn constant_columns_get_one_note() {
        let t = |id: &str, features: Vec<f64>| super::super::Trajectory {
            id: id.into(),
            features,
            metadata: Default::default(),
        };
        let names: Vec<String> = ["a", "b", "c"].map(String::from).to_vec();
        let set = [t("x", vec![1.0, 0.0, 5.0]), t("y", vec![2.0, 0.0, 5.0])];
        let note = constant_note(&set, &names, None).unwrap();
        assert!(note.starts_with("features `b`, `c` are each the same for every trajectory"));
        assert!(
            note.ends_with("(leave them out of features.toml)"),
            "{note}"
        );
        assert!(is_feature_note(&format!("note: {note}")));
        let one = constant_note(&set, &names[..2], None).unwrap();
        assert!(one.starts_with("feature `b` is the same"), "{one}");
        assert_eq!(constant_note(&set, &names[..1], None), None);
        // A column of the extra columns' CSV is named with that file.
        let extra = ExtraColumns {
            path: PathBuf::from("sets/labels.csv"),
            names: vec!["c".to_string()],
            rows: BTreeMap::new(),
        };
        let both = constant_note(&set, &names, Some(&extra)).unwrap();
        assert!(
            both.ends_with("(leave them out of features.toml or labels.csv)"),
            "{both}"
        );
        let only = constant_note(&set, &[names[0].clone(), names[2].clone()], Some(&extra));
        assert!(only.unwrap().ends_with("(leave it out of labels.csv)"));
    }

    #[test]
    fn nan_in_a_series_the_spec_uses_is_named_with_its_frame() {
        let mut m = motion();
        m.series.insert(
            "reward".into(),
            Series::Scalar(vec![1.0, f64::NAN, 0.0, 0.0, 0.0]),
        );
        let spec: FeatureSpec =
            toml::from_str("[[feature]]\nname = \"r\"\nreducer = \"sum\"\nof = \"reward\"")
                .unwrap();
        let e = spec.row("0", &m, &names(), None).unwrap_err();
        assert!(
            e.contains("series `reward`") && e.contains("frame 1"),
            "{e}"
        );
    }

    #[test]
    fn the_default_spec_round_trips_through_toml_and_covers_every_dimension() {
        let m = motion();
        let spec = default_spec(&[&m], &names(), &["reward"], &[]);
        let names: Vec<_> = spec.names(None);
        assert_eq!(
            names,
            [
                "duration",
                "state.a.final",
                "state.a.change",
                "state.b.final",
                "state.b.change",
                "return"
            ]
        );
        let text = spec.to_toml().unwrap();
        let back: FeatureSpec = toml::from_str(&text).unwrap();
        assert_eq!(back, spec);
        let row = spec.row("0", &m, &super::tests::names(), None).unwrap();
        assert_eq!(row, vec![4.0, 4.0, 1.0, 6.0, 1.0, 2.0]);
    }
}
