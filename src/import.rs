//! Importers of the formats robot data lives in: LeRobot ([`lerobot`]) and Minari ([`minari`]).
//!
//! Each reader turns a dataset into episodes of [`GenericMotion`] with their metadata; this
//! module turns those into a set folder: features from a spec (given, or the default one written
//! beside the set as `features.toml`), `manifest.json`, `trajectories.json` and
//! `motion.json.gz`. Everything is written into a temporary folder beside `--out`, loaded back
//! and checked there, and only then renamed into place, so a failed import leaves nothing
//! half-written.

pub mod lerobot;
pub mod minari;

use std::collections::BTreeMap;
use std::ops::RangeInclusive;
use std::path::{Component, Path, PathBuf};

use serde_json::{Map, Value};

use crate::dataset::bundle::{self, Generated};
use crate::dataset::feature_spec::{self, FeatureSpec, SPEC_FILE};
use crate::dataset::generic::{GenericMotion, Scene};
use crate::dataset::{Dataset, Instruction, MotionSet, Trajectory};
use crate::{Error, Result};

/// One episode read from a dataset. Its series may still hold values that are not finite;
/// [`write_set`] refuses those the spec reads and drops the others from the replay.
#[derive(Debug, Clone)]
pub struct Episode {
    /// The trajectory id: the episode index as the dataset writes it.
    pub id: String,
    /// Its motion, media paths absolute.
    pub motion: GenericMotion,
    /// Metadata kept with the trajectory (task text, length, seed, ...).
    pub metadata: Map<String, Value>,
}

/// A dataset read into memory.
#[derive(Debug, Clone)]
pub struct Imported {
    /// Where it was read from (for messages).
    pub source: PathBuf,
    /// What it is (written into the manifest's description).
    pub description: String,
    /// What the import left out or could not find, one line each: printed by `import` and
    /// added to the description.
    pub notes: Vec<String>,
    /// Names of vector series' dimensions.
    pub dimension_names: BTreeMap<String, Vec<String>>,
    /// The episodes, in order.
    pub episodes: Vec<Episode>,
    /// Task texts offered as annotation instructions.
    pub instructions: Vec<Instruction>,
    /// How it was imported (importer, format version, source), for the manifest.
    pub generator: Value,
    /// Series holding rewards, whose sums the default spec adds as `return`.
    pub rewards: Vec<String>,
    /// Prefixes of series where values that are not numbers are normal (Minari's `infos` at
    /// the reset): the default spec leaves such series out instead of failing on them.
    pub lenient: Vec<String>,
}

/// Which episodes to import: `7`, `0..50` (end excluded), `0..=49`, or a comma-separated list
/// of those.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EpisodeRange(Vec<RangeInclusive<u64>>);

impl std::str::FromStr for EpisodeRange {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let bad = |part: &str| format!("`{part}` is not an episode, `A..B` or `A..=B`");
        let mut ranges = Vec::new();
        for part in s.split(',').map(str::trim) {
            let num = |x: &str| x.trim().parse::<u64>().map_err(|_| bad(part));
            let range = if let Some((a, b)) = part.split_once("..=") {
                num(a)?..=num(b)?
            } else if let Some((a, b)) = part.split_once("..") {
                let (a, b) = (num(a)?, num(b)?);
                if b == 0 || b <= a {
                    return Err(format!("`{part}` names no episode"));
                }
                a..=b - 1
            } else {
                let a = num(part)?;
                a..=a
            };
            if range.is_empty() {
                return Err(format!("`{part}` names no episode"));
            }
            // A typo more likely than a wish: say so rather than import it once.
            if let Some(e) = ranges
                .iter()
                .find(|r: &&std::ops::RangeInclusive<u64>| {
                    r.start() <= range.end() && range.start() <= r.end()
                })
                .map(|r| (*r.start()).max(*range.start()))
            {
                return Err(format!("episode {e} is named twice"));
            }
            ranges.push(range);
        }
        Ok(EpisodeRange(ranges))
    }
}

impl EpisodeRange {
    /// Whether episode `index` is selected.
    pub fn contains(&self, index: u64) -> bool {
        self.0.iter().any(|r| r.contains(&index))
    }
}

/// Whether `index` is selected by an optional range (everything when none is given).
pub(crate) fn selected(range: Option<&EpisodeRange>, index: u64) -> bool {
    range.is_none_or(|r| r.contains(index))
}

impl EpisodeRange {
    /// Up to `limit` selected episodes that are not among `available`, smallest first.
    fn missing(&self, available: &std::collections::BTreeSet<u64>, limit: usize) -> Vec<u64> {
        let mut missing = std::collections::BTreeSet::new();
        for r in &self.0 {
            // Walk only as far as needed: past the last available episode, every index is
            // missing.
            for i in r.clone() {
                if !available.contains(&i) {
                    missing.insert(i);
                    if missing.len() >= limit && available.last().is_none_or(|&l| i > l) {
                        break;
                    }
                }
            }
        }
        missing.into_iter().take(limit).collect()
    }
}

/// Refuses an `--episodes` that names episodes the dataset at `source` lacks (importing the
/// rest silently would leave the user with fewer than asked for).
pub(crate) fn check_selection(
    range: Option<&EpisodeRange>,
    available: impl IntoIterator<Item = u64>,
    source: &Path,
) -> Result<()> {
    let Some(range) = range else {
        return Ok(());
    };
    let available: std::collections::BTreeSet<u64> = available.into_iter().collect();
    let missing = range.missing(&available, 5);
    if missing.is_empty() {
        return Ok(());
    }
    let listed: Vec<String> = missing.iter().map(u64::to_string).collect();
    let has = match (available.first(), available.last()) {
        (Some(a), Some(b)) => format!("it has {} episodes, {a} to {b}", available.len()),
        _ => "it has no episodes".to_string(),
    };
    Err(Error::data(
        source,
        format!(
            "--episodes names episodes this dataset lacks: {}{} ({has})",
            listed.join(", "),
            if missing.len() == 5 { ", …" } else { "" }
        ),
    ))
}

/// What [`write_set`] did.
#[derive(Debug, Clone)]
pub struct ImportSummary {
    /// The set folder written.
    pub out: PathBuf,
    /// Trajectories in it.
    pub trajectories: usize,
    /// Its feature names.
    pub feature_names: Vec<String>,
    /// The spec the features came from (in the set folder).
    pub spec: PathBuf,
    /// What the import left out or could not find, and warnings about the set, one line
    /// each (also in the set's description).
    pub notes: Vec<String>,
}

/// Writes `imported` as the set folder `out` (its name is the folder's name). The features come
/// from `spec` when given, else from the default spec; the spec used is written beside the set.
/// `force` replaces an existing `out`; without it an existing non-empty `out` is refused.
pub fn write_set(
    imported: Imported,
    spec: Option<&Path>,
    out: &Path,
    force: bool,
) -> Result<ImportSummary> {
    crate::fsutil::check_names_a_folder(out)?;
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| !n.is_empty())
        .ok_or_else(|| Error::data(out, "--out must name a folder"))?;
    if crate::fsutil::resolved(&imported.source).starts_with(crate::fsutil::resolved(out)) {
        return Err(Error::data(
            out,
            format!(
                "is the dataset being imported ({}) or a folder that holds it, which writing \
                 the set would remove: choose another --out",
                imported.source.display()
            ),
        ));
    }
    crate::fsutil::check_replaceable_set(out, force)?;
    if imported.episodes.len() < 2 {
        return Err(Error::data(
            &imported.source,
            format!(
                "{} episode(s) selected: a set needs at least 2",
                imported.episodes.len()
            ),
        ));
    }
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    std::fs::create_dir_all(&parent).map_err(|e| Error::io(&parent, "cannot create", e))?;
    let out_abs = std::fs::canonicalize(&parent)
        .map_err(|e| Error::io(&parent, "cannot resolve", e))?
        .join(&name);

    let (spec, spec_dir) = match spec {
        Some(p) => (
            FeatureSpec::read(p)?,
            p.parent().unwrap_or(Path::new(".")).to_path_buf(),
        ),
        None => {
            let motions: Vec<&GenericMotion> =
                imported.episodes.iter().map(|e| &e.motion).collect();
            let rewards: Vec<&str> = imported.rewards.iter().map(String::as_str).collect();
            let exclude = lenient_non_finite(&imported);
            (
                feature_spec::default_spec(&motions, &imported.dimension_names, &rewards, &exclude),
                PathBuf::from("."),
            )
        }
    };
    let extra = spec.extra(&spec_dir)?;
    let feature_names = spec.names(extra.as_ref());

    let mut trajectories = Vec::with_capacity(imported.episodes.len());
    let mut motions = BTreeMap::new();
    let mut dropped_series: BTreeMap<String, usize> = BTreeMap::new();
    for mut episode in imported.episodes {
        // Before the features, which pick dimensions by these names.
        if let Some((series, dims, names)) = crate::dataset::generic::miscounted_dimensions(
            &imported.dimension_names,
            &episode.motion,
        ) {
            return Err(Error::data(
                &imported.source,
                format!(
                    "episode `{}`: series `{series}` has {dims} values per frame, but the \
                     dataset's metadata names {} dimensions for it ({})",
                    episode.id,
                    names.len(),
                    names.join(", ")
                ),
            ));
        }
        let features = spec
            .row(
                &episode.id,
                &episode.motion,
                &imported.dimension_names,
                extra.as_ref(),
            )
            .map_err(|m| Error::data(&imported.source, format!("episode `{}`: {m}", episode.id)))?;
        // The replay file holds finite numbers only (JSON has no NaN).
        episode.motion.series.retain(|series, s| {
            let finite = s.all_finite();
            if !finite {
                *dropped_series.entry(series.clone()).or_default() += 1;
            }
            finite
        });
        // Checked here, so the message names the source and the episode, not the folder the
        // set is first written to.
        episode
            .motion
            .check()
            .map_err(|m| Error::data(&imported.source, format!("episode `{}`: {m}", episode.id)))?;
        // Relative, so the set and its media can move together; the absolute path too, for a
        // set folder moved alone.
        for video in &mut episode.motion.videos {
            let found = Path::new(&video.path);
            let absolute = std::fs::canonicalize(found)
                .or_else(|_| std::path::absolute(found))
                .unwrap_or_else(|_| found.to_path_buf());
            video.path = relative_path(&absolute, &out_abs);
            if Path::new(&video.path).is_relative() {
                video.source = Some(absolute.to_string_lossy().into_owned());
            }
        }
        trajectories.push(Trajectory {
            id: episode.id.clone(),
            features,
            metadata: episode.metadata,
        });
        motions.insert(episode.id, episode.motion);
    }
    let dimension_names: BTreeMap<String, Vec<String>> = imported
        .dimension_names
        .into_iter()
        .filter(|(series, _)| {
            motions
                .values()
                .next()
                .is_some_and(|m| m.series.contains_key(series))
        })
        .collect();
    let mut notes = imported.notes;
    if let Some(extra) = &extra {
        notes.extend(extra.unknown_ids_note(trajectories.iter().map(|t| t.id.as_str())));
    }
    notes.extend(feature_spec::constant_note(
        &trajectories,
        &feature_names,
        extra.as_ref(),
    ));
    for name in feature_spec::settle_rounding_noise(&mut trajectories, &feature_names) {
        notes.push(feature_spec::settled_note(&name));
    }
    for (series, episodes) in &dropped_series {
        notes.push(format!(
            "series `{series}` holds values that are not numbers in {episodes} episode(s): \
             left out of those episodes' replay"
        ));
    }
    notes.extend(feature_spec::directions_note(
        trajectories.len(),
        feature_names.len(),
    ));
    let mut description = imported.description;
    for note in &notes {
        description.push_str(&format!("\nnote: {note}"));
    }
    let generated = Generated {
        dataset: Dataset {
            name: name.clone(),
            description,
            feature_names: feature_names.clone(),
            trajectories,
            instructions: imported.instructions,
            generator: Some(imported.generator),
            motion_path: None,
            source: out.to_path_buf(),
            ids: Default::default(),
        },
        motion: Some(MotionSet::Generic {
            dimension_names,
            scene: Scene::default(),
            trajectories: motions,
        }),
        spec: None,
    };

    // Written beside `out`, checked by loading it back, then moved into place.
    crate::fsutil::replace_folder(out, |tmp| {
        let settled = spec.settle_into(&spec_dir, tmp)?;
        crate::fsutil::write_atomic(&tmp.join(SPEC_FILE), settled.to_toml()?.as_bytes())?;
        bundle::write(tmp, &generated)?;
        let back = crate::dataset::load_path(tmp)?;
        back.motion()?;
        Ok(())
    })?;
    Ok(ImportSummary {
        out: out.to_path_buf(),
        trajectories: generated.dataset.trajectories.len(),
        feature_names,
        spec: out.join(SPEC_FILE),
        notes,
    })
}

/// The lenient series that hold a value that is not a number in some episode.
fn lenient_non_finite(imported: &Imported) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for e in &imported.episodes {
        for (name, s) in &e.motion.series {
            let lenient = imported
                .lenient
                .iter()
                .any(|p| name == p || name.starts_with(&format!("{p}/")));
            if lenient && !s.all_finite() && !out.contains(name) {
                out.push(name.clone());
            }
        }
    }
    out
}

/// `target` relative to the folder `base` (both absolute, `target` already resolved), so a set
/// folder and its media can move together. Absolute when they share no root.
fn relative_path(target: &Path, base: &Path) -> String {
    let t: Vec<Component> = target.components().collect();
    let b: Vec<Component> = base.components().collect();
    let common = t.iter().zip(&b).take_while(|(x, y)| x == y).count();
    if common == 0 {
        return target.to_string_lossy().into_owned();
    }
    let mut rel = PathBuf::new();
    for _ in common..b.len() {
        rel.push("..");
    }
    for c in &t[common..] {
        rel.push(c.as_os_str());
    }
    rel.to_string_lossy().into_owned()
}

/// Reads a JSON file, naming it in errors.
pub(crate) fn read_json(path: &Path) -> Result<Value> {
    let text = crate::read::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| {
        Error::data(
            path,
            format!("invalid JSON: {}", crate::read::json_error(&text, &e)),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episode_ranges_parse_as_written() {
        let r: EpisodeRange = "0..3, 7, 10..=11".parse().unwrap();
        let picked: Vec<u64> = (0..15).filter(|i| r.contains(*i)).collect();
        assert_eq!(picked, [0, 1, 2, 7, 10, 11]);
        assert!("3..3".parse::<EpisodeRange>().is_err());
        for twice in ["1,1,2", "0..5, 3", "2..=4, 0..=2"] {
            let e = twice.parse::<EpisodeRange>().unwrap_err();
            assert!(e.contains("is named twice"), "{twice}: {e}");
        }
        assert!("a..b"
            .parse::<EpisodeRange>()
            .unwrap_err()
            .contains("`a..b`"));
    }

    #[test]
    fn relative_paths_climb_out_of_the_set_folder() {
        assert_eq!(
            relative_path(
                Path::new("/data/ds/videos/a.mp4"),
                Path::new("/work/trajectories/x")
            ),
            "../../../data/ds/videos/a.mp4"
        );
        assert_eq!(
            relative_path(
                Path::new("/work/trajectories/x/v.mp4"),
                Path::new("/work/trajectories/x")
            ),
            "v.mp4"
        );
    }
}
