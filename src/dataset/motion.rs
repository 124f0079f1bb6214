//! Motion data: the time series of each trajectory's state, enough to redraw it (for replay).
//!
//! A set stores it as one JSON file, gzip-compressed when its name ends in `.gz`:
//! `{"format_version": 1, "kind": "lunar_lander" | "fetch", "trajectories": {id: motion}}` for
//! the bundled simulators, and version 2 adds the `generic` kind that any robot's trajectory fits
//! (`{"format_version": 2, "kind": "generic", "dimension_names": {...}, "scene": {...},
//! "trajectories": {id: motion}}`, see [`super::generic`]).

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::Path;

use serde::{Deserialize, Serialize};

use super::fetch::FetchMotion;
use super::generic::{self, GenericMotion, Scene};
use super::lunar_lander::LunarMotion;
use super::Dataset;
use crate::{Error, Result};

/// The newest motion version this build reads; version 2 added the `generic` kind.
pub const MOTION_FORMAT_VERSION: u64 = 2;

/// The motions of a whole set, by trajectory id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum MotionSet {
    /// LunarLander episodes.
    LunarLander {
        /// Motion per id.
        trajectories: BTreeMap<String, LunarMotion>,
    },
    /// Fetch-like arm motions.
    Fetch {
        /// Motion per id.
        trajectories: BTreeMap<String, FetchMotion>,
    },
    /// Any robot's motion: series, tracks, poses, media (a user's own set).
    Generic {
        /// Names of the dimensions of vector series, by series name (optional per series).
        #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
        dimension_names: BTreeMap<String, Vec<String>>,
        /// Static items shared by every trajectory.
        #[serde(default, skip_serializing_if = "Scene::is_empty")]
        scene: Scene,
        /// Motion per id.
        trajectories: BTreeMap<String, GenericMotion>,
    },
}

/// One trajectory's motion.
#[derive(Debug, Clone, Copy)]
pub enum Motion<'a> {
    /// A LunarLander episode.
    LunarLander(&'a LunarMotion),
    /// A Fetch arm motion.
    Fetch(&'a FetchMotion),
    /// A generic motion.
    Generic(&'a GenericMotion),
}

#[derive(Serialize, Deserialize)]
struct MotionFile {
    format_version: u64,
    #[serde(flatten)]
    set: MotionSet,
}

impl MotionSet {
    /// The motion of trajectory `id`.
    pub fn get(&self, id: &str) -> Option<Motion<'_>> {
        match self {
            MotionSet::LunarLander { trajectories } => {
                trajectories.get(id).map(Motion::LunarLander)
            }
            MotionSet::Fetch { trajectories } => trajectories.get(id).map(Motion::Fetch),
            MotionSet::Generic { trajectories, .. } => trajectories.get(id).map(Motion::Generic),
        }
    }

    /// The version a file of this kind is written as: the bundled kinds keep version 1, so
    /// regenerated files stay byte-identical to the shipped ones.
    fn format_version(&self) -> u64 {
        match self {
            MotionSet::Generic { .. } => 2,
            _ => 1,
        }
    }

    /// How many trajectories have a motion.
    pub fn len(&self) -> usize {
        match self {
            MotionSet::LunarLander { trajectories } => trajectories.len(),
            MotionSet::Fetch { trajectories } => trajectories.len(),
            MotionSet::Generic { trajectories, .. } => trajectories.len(),
        }
    }

    /// Whether no trajectory has a motion.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Reads and checks a motion file against its set: a motion for every id, every value finite,
    /// every series of one motion equally long. Media files are looked for relative to the
    /// file's folder; those missing are left out, so the rest still replays, and returned by
    /// trajectory id (one line per file).
    pub fn read(path: &Path, dataset: &Dataset) -> Result<(Self, MissingMedia)> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, "cannot read", e))?;
        let mut bytes = Vec::new();
        if path.extension().is_some_and(|e| e == "gz") {
            flate2::read::GzDecoder::new(file)
                .read_to_end(&mut bytes)
                .map_err(|e| Error::data(path, format!("not a gzip-compressed JSON file: {e}")))?;
        } else {
            std::io::BufReader::new(file)
                .read_to_end(&mut bytes)
                .map_err(|e| Error::io(path, "cannot read", e))?;
        }
        // Checked as every text a user hands mixrank: the bad byte placed, a BOM dropped.
        let text = crate::read::text_of(path, bytes)?;
        let parsed: MotionFile =
            serde_json::from_str(&text).map_err(|e| Error::data(path, explain(&text, &e)))?;
        if parsed.format_version > MOTION_FORMAT_VERSION {
            return Err(Error::data(
                path,
                format!(
                    "motion format_version {} is newer than this mixrank reads ({MOTION_FORMAT_VERSION})",
                    parsed.format_version
                ),
            ));
        }
        let mut set = parsed.set;
        if let MotionSet::Generic {
            dimension_names,
            scene,
            trajectories,
        } = &set
        {
            generic::check_set(dimension_names, scene, trajectories)
                .map_err(|m| Error::data(path, m))?;
        }
        for t in &dataset.trajectories {
            let Some(motion) = set.get(&t.id) else {
                return Err(Error::data(
                    path,
                    format!("no motion for trajectory `{}`", t.id),
                ));
            };
            motion
                .check()
                .map_err(|m| Error::data(path, format!("trajectory `{}`: {m}", t.id)))?;
        }
        let mut missing = MissingMedia::new();
        if let MotionSet::Generic { trajectories, .. } = &mut set {
            let set_dir = path.parent().unwrap_or(Path::new("."));
            for (id, m) in trajectories.iter_mut() {
                let lines = m.drop_missing_media(set_dir);
                if !lines.is_empty() {
                    missing.insert(id.clone(), lines);
                }
            }
        }
        Ok((set, missing))
    }

    /// Writes the set as gzip-compressed JSON (deterministic bytes: no timestamp in the header).
    pub fn to_gzip(&self) -> Result<Vec<u8>> {
        let file = MotionFile {
            format_version: self.format_version(),
            set: self.clone(),
        };
        let json = serde_json::to_vec(&file).map_err(Error::encode("the motion file"))?;
        let mut enc = flate2::GzBuilder::new()
            .mtime(0)
            .write(Vec::new(), flate2::Compression::best());
        enc.write_all(&json)
            .and_then(|_| enc.finish())
            .map_err(|e| Error::invariant(format!("gzip into memory failed: {e}")))
    }
}

impl Motion<'_> {
    /// Duration in seconds.
    pub fn duration(&self) -> f64 {
        let (frames, rate) = match self {
            Motion::LunarLander(m) => (m.x.len(), m.rate_hz),
            Motion::Fetch(m) => (m.joints.len(), m.rate_hz),
            Motion::Generic(m) => return m.duration(),
        };
        frames.saturating_sub(1) as f64 / rate
    }

    /// Checks lengths and finiteness; the message says what is wrong.
    pub fn check(&self) -> std::result::Result<(), String> {
        fn finite(
            name: &str,
            xs: &mut dyn Iterator<Item = f64>,
        ) -> std::result::Result<(), String> {
            for x in xs {
                if !x.is_finite() {
                    return Err(format!(
                        "motion field `{name}` has a value that is not finite"
                    ));
                }
            }
            Ok(())
        }
        /// Every field has `n` frames, as many as the reference field `first`.
        fn frames(
            first: &str,
            n: usize,
            fields: &[(&str, usize)],
        ) -> std::result::Result<(), String> {
            if n == 0 {
                return Err("motion has no frames".into());
            }
            match fields.iter().find(|(_, len)| *len != n) {
                Some((name, len)) => Err(format!(
                    "motion field `{name}` has {len} frames, `{first}` has {n}"
                )),
                None => Ok(()),
            }
        }
        fn rate(rate_hz: f64) -> std::result::Result<(), String> {
            (rate_hz > 0.0 && rate_hz.is_finite())
                .then_some(())
                .ok_or_else(|| "rate_hz must be positive".to_string())
        }
        match self {
            Motion::LunarLander(m) => {
                let n = m.x.len();
                frames(
                    "x",
                    n,
                    &[
                        ("y", m.y.len()),
                        ("angle", m.angle.len()),
                        ("vx", m.vx.len()),
                        ("vy", m.vy.len()),
                        ("leg_left", m.leg_left.len()),
                        ("leg_right", m.leg_right.len()),
                        ("engine", m.engine.len()),
                    ],
                )?;
                if m.terrain_x.len() != m.terrain_y.len() || m.terrain_x.len() < 2 {
                    return Err("terrain_x and terrain_y must be equally long (at least 2)".into());
                }
                for (name, xs) in [
                    ("x", &m.x),
                    ("y", &m.y),
                    ("angle", &m.angle),
                    ("vx", &m.vx),
                    ("vy", &m.vy),
                    ("terrain_x", &m.terrain_x),
                    ("terrain_y", &m.terrain_y),
                ] {
                    finite(name, &mut xs.iter().copied())?;
                }
                finite("helipad", &mut m.helipad.iter().copied())?;
                rate(m.rate_hz)
            }
            Motion::Fetch(m) => {
                let n = m.joints.len();
                frames(
                    "joints",
                    n,
                    &[
                        ("torso", m.torso.len()),
                        ("gripper", m.gripper.len()),
                        ("banana", m.banana.len()),
                        ("banana_held", m.banana_held.len()),
                    ],
                )?;
                finite("torso", &mut m.torso.iter().copied())?;
                finite("gripper", &mut m.gripper.iter().copied())?;
                finite("joints", &mut m.joints.iter().flatten().copied())?;
                finite("banana", &mut m.banana.iter().flatten().copied())?;
                if let Some(f) = &m.falling_object {
                    if f.positions.len() != n {
                        return Err("falling_object.positions must have one entry per frame".into());
                    }
                    finite("falling_object", &mut f.positions.iter().flatten().copied())?;
                }
                rate(m.rate_hz)
            }
            Motion::Generic(m) => m.check(),
        }
    }
}

/// Media files a motion names but that are missing, by trajectory id: one line per file.
pub type MissingMedia = BTreeMap<String, Vec<String>>;

impl Dataset {
    /// Reads and checks this set's motion, if it has any; missing media are left out.
    pub fn motion(&self) -> Result<Option<MotionSet>> {
        self.motion_and_missing().map(|(m, _)| m)
    }

    /// [`Self::motion`], and the media files left out because they are missing.
    pub fn motion_and_missing(&self) -> Result<(Option<MotionSet>, MissingMedia)> {
        match &self.motion_path {
            Some(p) => MotionSet::read(p, self).map(|(m, missing)| (Some(m), missing)),
            None => Ok((None, MissingMedia::new())),
        }
    }
}

/// What is wrong with a motion file that does not parse, in the writer's terms: a NaN or
/// Infinity (which JSON has no words for), or the trajectory and series whose values are not
/// numbers; else serde's own message. Only runs on a file that failed, so it may re-parse it.
fn explain(text: &str, e: &serde_json::Error) -> String {
    let plain = format!("invalid motion JSON: {e}");
    if e.is_syntax() {
        return format!("invalid motion JSON: {}", crate::read::json_error(text, e));
    }
    let Ok(value) = serde_json::from_str::<serde_json::Value>(text) else {
        return plain;
    };
    let trajectories = value.get("trajectories").and_then(|t| t.as_object());
    for (id, motion) in trajectories.into_iter().flatten() {
        let series = motion.get("series").and_then(|s| s.as_object());
        for (name, values) in series.into_iter().flatten() {
            if serde_json::from_value::<super::generic::Series>(values.clone()).is_err() {
                let null = values.as_array().is_some_and(|v| {
                    v.iter().any(|x| {
                        x.is_null() || x.as_array().is_some_and(|r| r.iter().any(|y| y.is_null()))
                    })
                });
                return format!(
                    "invalid motion JSON: trajectory `{id}`, series `{name}`: {}",
                    if null {
                        "holds null; every value of a motion must be a finite number"
                    } else {
                        "is neither a list of numbers nor a list of number lists"
                    }
                );
            }
        }
    }
    plain
}
