//! Trajectory sets: the format, loading and validation, standardisation, and the generators
//! (paper App. G).
//!
//! A set is loaded from one of:
//! - a bundled name (`trajectories/<name>/manifest.json`, see docs/own-data.md for the format),
//!   refused when the same bare name is also a file or folder in the working directory;
//! - a directory holding such a manifest;
//! - a single JSON file `{"name", "feature_names", "trajectories": [{"id", "features", ...}]}`
//!   (extra fields are kept as metadata);
//! - a CSV file with the header row `id,<feature name>,...`.
//!
//! One loader serves every command and validates every set the same way.

pub mod bundle;
pub mod describe;
pub mod feature_spec;
pub mod fetch;
pub mod generic;
mod load;
pub mod lunar_lander;
pub mod motion;
pub mod reach;
mod standardize;
pub mod summary;
pub mod synthetic;

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

pub use load::{
    bundled_dir, bundled_dirs, bundled_folder, bundled_names, bundled_set_named, load,
    load_bundled, load_file, load_path,
};
pub use motion::{MissingMedia, Motion, MotionSet};
pub use standardize::Standardizer;

use crate::model::Features;

/// A task instruction shown to the annotator with some probability (never given to the learner).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Instruction {
    /// What the annotator reads.
    pub text: String,
    /// How often it is drawn, per query.
    pub probability: f64,
}

/// One trajectory: an id, its raw feature vector, and any metadata fields of its source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// Unique within its set.
    pub id: String,
    /// Raw (unstandardised) features, one per feature name.
    pub features: Vec<f64>,
    /// Every other field of the source record, kept as is.
    #[serde(flatten)]
    pub metadata: Map<String, Value>,
}

/// A validated trajectory set.
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    /// The set's name.
    pub name: String,
    /// What the set is and how it was made.
    pub description: String,
    /// One name per feature column.
    pub feature_names: Vec<String>,
    /// The items.
    pub trajectories: Vec<Trajectory>,
    /// Task instructions with their probabilities (may be empty).
    pub instructions: Vec<Instruction>,
    /// How the set was generated (generator, seed, parameters), when known.
    pub generator: Option<Value>,
    /// The motion file of a set folder, when it has one.
    pub motion_path: Option<std::path::PathBuf>,
    /// Where the set was read from (for messages).
    pub source: std::path::PathBuf,
    /// Where each id sits, built on the first lookup.
    pub ids: IdIndex,
}

/// The position of every id, built on first use: sessions and recordings look ids up often, and
/// a set may hold a million items. Lookups check the position found against the trajectories
/// (which are public and may change), so a stale index only costs a scan, never a wrong answer.
#[derive(Debug, Clone, Default)]
pub struct IdIndex(std::sync::OnceLock<std::collections::HashMap<String, usize>>);

impl PartialEq for IdIndex {
    /// A cache: two sets are equal whatever their indexes hold.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Dataset {
    /// Number of items.
    pub fn len(&self) -> usize {
        self.trajectories.len()
    }

    /// Whether the set has no items.
    pub fn is_empty(&self) -> bool {
        self.trajectories.is_empty()
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.feature_names.len()
    }

    /// The index of the trajectory with this id.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        let index = self.ids.0.get_or_init(|| {
            self.trajectories
                .iter()
                .enumerate()
                .map(|(i, t)| (t.id.clone(), i))
                .collect()
        });
        match index.get(id) {
            Some(&i) if self.trajectories.get(i).is_some_and(|t| t.id == id) => Some(i),
            _ => self.trajectories.iter().position(|t| t.id == id),
        }
    }

    /// The standardisation fitted to this set.
    pub fn standardizer(&self) -> Standardizer {
        Standardizer::fit_rows(self.trajectories.len(), |i| &self.trajectories[i].features)
    }

    /// Features standardised by `standardizer`, as the model sees them (written straight into
    /// the matrix: no per-row copies, which matters for a million items).
    pub fn features(&self, standardizer: &Standardizer) -> Features {
        let d = self.dim();
        let mut data = Vec::with_capacity(self.trajectories.len() * d);
        for t in &self.trajectories {
            data.extend(standardizer.apply(&t.features));
        }
        Features::new(self.trajectories.len(), d, data)
    }

    /// The first 12 characters of a [`Dataset::content_hash`], as messages and file names show it.
    pub fn short_hash(hash: &str) -> &str {
        hash.get(..12).unwrap_or(hash)
    }

    /// A hash of ids and raw features, so a session can tell whether it sees the same set.
    pub fn content_hash(&self) -> String {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for name in &self.feature_names {
            h.update(name.as_bytes());
            h.update([0]);
        }
        for t in &self.trajectories {
            h.update(t.id.as_bytes());
            h.update([0]);
            for f in &t.features {
                h.update(f.to_le_bytes());
            }
        }
        format!("{:x}", h.finalize())
    }

    /// The feature table as CSV (`id,<feature>,...`), the CSV import format.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let header = std::iter::once("id").chain(self.feature_names.iter().map(String::as_str));
        // Writing into memory cannot fail.
        let _ = w.write_record(header);
        for t in &self.trajectories {
            let row = std::iter::once(t.id.clone()).chain(t.features.iter().map(f64::to_string));
            let _ = w.write_record(row);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// The set in the single-file JSON import format (each trajectory keeps its metadata).
    pub fn to_json(&self) -> Value {
        serde_json::json!({
            "name": self.name,
            "description": self.description,
            "feature_names": self.feature_names,
            "instructions": self.instructions,
            "trajectories": self.trajectories,
        })
    }
}
