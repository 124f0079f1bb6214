//! Writing a bundled set (`trajectories/<name>/`) and regenerating the shipped ones.
//!
//! A set folder holds `manifest.json` (name, description, feature names, instructions, how it
//! was generated), `trajectories.json` (the single-file JSON import format, each trajectory with
//! its metadata) and, when the set has motion, `motion.json.gz`.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{json, Map, Value};

use super::feature_spec::{FeatureSpec, SPEC_FILE};
use super::load::FORMAT_VERSION;
use super::motion::MotionSet;
use super::{fetch, lunar_lander, reach, synthetic, Dataset, Instruction, Trajectory};
use crate::fsutil::write_atomic;
use crate::{Error, Result};

/// The sets mixrank can generate.
pub const GENERATORS: [&str; 4] = ["lunar_lander", "fetch", "synthetic", "reach"];

/// The LunarLander instructions of the paper's user study (Sec. 6).
pub fn lunar_lander_instructions() -> Vec<Instruction> {
    vec![
        Instruction {
            text: "Land softly on the landing pad".into(),
            probability: 0.6,
        },
        Instruction {
            text: "Stay in the air as long as possible".into(),
            probability: 0.4,
        },
    ]
}

/// The Fetch instruction: the task with the three shelf descriptions of App. I.1.
pub fn fetch_instructions() -> Vec<Instruction> {
    let shelves = ["Top", "Middle", "Bottom"];
    let mut text = String::from("Put the banana on a shelf.");
    for (shelf, desc) in shelves.iter().zip(fetch::INSTRUCTIONS) {
        text.push_str(&format!(" {shelf}: {desc}"));
    }
    vec![Instruction {
        text,
        probability: 1.0,
    }]
}

/// A generated set and its motion, ready to be written.
pub struct Generated {
    /// The set (its `source` is meaningless until written).
    pub dataset: Dataset,
    /// Its motion, if any.
    pub motion: Option<MotionSet>,
    /// The feature spec its features came from, written beside it as `features.toml`.
    pub spec: Option<FeatureSpec>,
}

/// Generates a named set with `seed` (ignored by the deterministic Fetch grid).
pub fn generate(name: &str, seed: u64) -> Result<Generated> {
    match name {
        "lunar_lander" => Ok(generate_lunar_lander(seed)),
        "fetch" => Ok(generate_fetch()),
        "synthetic" => Ok(Generated {
            dataset: synthetic::generate(seed),
            motion: None,
            spec: None,
        }),
        "reach" => {
            let (dataset, dimension_names, scene, trajectories) = reach::generate(seed);
            Ok(Generated {
                dataset,
                motion: Some(MotionSet::Generic {
                    dimension_names,
                    scene,
                    trajectories,
                }),
                spec: Some(reach::spec()),
            })
        }
        other => Err(Error::UnknownName {
            kind: "generator",
            name: other.to_string(),
            expected: format!("one of {}", GENERATORS.join(", ")),
        }),
    }
}

/// One generated trajectory: its id, features, metadata fields (in order) and motion.
struct Item<M> {
    id: String,
    features: Vec<f64>,
    metadata: Vec<(&'static str, Value)>,
    motion: M,
}

/// Splits generated items into the set's trajectories and the motion by id.
fn split<M>(items: Vec<Item<M>>) -> (Vec<Trajectory>, BTreeMap<String, M>) {
    let mut motions = BTreeMap::new();
    let trajectories = items
        .into_iter()
        .map(|item| {
            motions.insert(item.id.clone(), item.motion);
            Trajectory {
                id: item.id,
                features: item.features,
                metadata: item
                    .metadata
                    .into_iter()
                    .map(|(k, v)| (k.to_string(), v))
                    .collect::<Map<String, Value>>(),
            }
        })
        .collect();
    (trajectories, motions)
}

fn generate_lunar_lander(seed: u64) -> Generated {
    let set = lunar_lander::generate(seed);
    let (trajectories, motions) = split(
        set.trajectories
            .into_iter()
            .map(|t| Item {
                metadata: vec![
                    ("policy", json!(t.policy)),
                    ("seed", json!(t.seed)),
                    ("landed_on_pad", json!(t.landed_on_pad)),
                    ("episode_return", json!(t.episode_return)),
                ],
                id: t.id,
                features: t.features,
                motion: t.motion,
            })
            .collect(),
    );
    let description = format!(
        "LunarLander (our Gymnasium port on box2d-rs): 10 policies x 100 rollouts, 8 features (App. G.1).\n{}",
        set.description
    );
    Generated {
        dataset: Dataset {
            name: "lunar_lander".into(),
            description,
            feature_names: set.feature_names,
            trajectories,
            instructions: lunar_lander_instructions(),
            generator: Some(
                json!({"generator": "lunar_lander", "seed": seed, "parameters": set.parameters}),
            ),
            motion_path: None,
            source: "generated".into(),
            ids: Default::default(),
        },
        motion: Some(MotionSet::LunarLander {
            trajectories: motions,
        }),
        spec: None,
    }
}

fn generate_fetch() -> Generated {
    let set = fetch::generate();
    let (trajectories, motions) = split(
        set.trajectories
            .into_iter()
            .map(|t| Item {
                metadata: vec![
                    ("shelf", json!(t.shelf)),
                    ("speed", json!(t.speed)),
                    ("grasp", json!(t.grasp)),
                    ("height", json!(t.height)),
                    ("width", json!(t.width)),
                    ("success", json!(t.success)),
                ],
                id: t.id,
                features: t.features,
                motion: t.motion,
            })
            .collect(),
    );
    let description = format!(
        "Fetch-like arm placing a banana on a shelf (kinematic re-creation of App. G.2, not the paper's robot recordings): 351 trajectories, 13 features.\n{}",
        set.description
    );
    Generated {
        dataset: Dataset {
            name: "fetch".into(),
            description,
            feature_names: set.feature_names,
            trajectories,
            instructions: fetch_instructions(),
            generator: Some(json!({"generator": "fetch", "parameters": set.parameters})),
            motion_path: None,
            source: "generated".into(),
            ids: Default::default(),
        },
        motion: Some(MotionSet::Fetch {
            trajectories: motions,
        }),
        spec: None,
    }
}

/// Writes a generated set into `dir` (created if needed), each file atomically.
pub fn write(dir: &Path, generated: &Generated) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, "cannot create", e))?;
    let set = &generated.dataset;
    let mut manifest = json!({
        "format_version": FORMAT_VERSION,
        "name": set.name,
        "description": set.description,
        "feature_names": set.feature_names,
        "instructions": set.instructions,
        "generator": set.generator.clone().unwrap_or(Value::Null),
        "features": "trajectories.json",
    });
    if let Some(motion) = &generated.motion {
        manifest["motion"] = json!("motion.json.gz");
        write_atomic(&dir.join("motion.json.gz"), &motion.to_gzip()?)?;
    }
    if let Some(spec) = &generated.spec {
        write_atomic(&dir.join(SPEC_FILE), spec.to_toml()?.as_bytes())?;
    }
    let table = json!({
        "name": set.name,
        "feature_names": set.feature_names,
        "trajectories": set.trajectories,
    });
    write_atomic(&dir.join("trajectories.json"), &to_json_lines(&table)?)?;
    let mut text = serde_json::to_vec_pretty(&manifest).map_err(Error::encode("the manifest"))?;
    text.push(b'\n');
    write_atomic(&dir.join("manifest.json"), &text)
}

/// Rewrites the feature table of the set folder `dir` (`trajectories.json`, then the manifest's
/// feature names), each file atomically; the motion and everything else stay.
/// `notes` are the recomputation's notes about the features: they replace the description's
/// old ones (an import's), so the manifest never describes features the set no longer has.
pub fn write_table(dir: &Path, set: &Dataset, notes: &[String]) -> Result<()> {
    let manifest_path = dir.join("manifest.json");
    let text = crate::read::read_text(&manifest_path)?;
    let mut manifest: Value = serde_json::from_str(&text).map_err(|e| {
        Error::data(
            &manifest_path,
            format!("invalid manifest: {}", crate::read::json_error(&text, &e)),
        )
    })?;
    let table_name = manifest["features"]
        .as_str()
        .unwrap_or("trajectories.json")
        .to_string();
    if !table_name.ends_with(".json") {
        return Err(Error::data(
            &manifest_path,
            format!("the feature table {table_name} is not JSON: write it with --out instead"),
        ));
    }
    let table = json!({
        "name": set.name,
        "feature_names": set.feature_names,
        "trajectories": set.trajectories,
    });
    write_atomic(&dir.join(&table_name), &to_json_lines(&table)?)?;
    manifest["feature_names"] = json!(set.feature_names);
    if let Some(description) = manifest["description"].as_str() {
        manifest["description"] = json!(refreshed_description(description, set, notes));
    }
    let mut text = serde_json::to_vec_pretty(&manifest).map_err(Error::encode("the manifest"))?;
    text.push(b'\n');
    write_atomic(&manifest_path, &text)
}

/// `description` with its notes about the features (see
/// [`super::feature_spec::is_feature_note`]) replaced by those of a recomputation that made
/// `set`'s table: the recomputation's own `notes`, then the directions note for the new count.
pub fn refreshed_description(description: &str, set: &Dataset, notes: &[String]) -> String {
    use super::feature_spec::{directions_note, is_feature_note};
    let mut lines: Vec<String> = description
        .lines()
        .filter(|l| !is_feature_note(l))
        .map(str::to_string)
        .collect();
    let directions = directions_note(set.len(), set.dim());
    lines.extend(
        notes
            .iter()
            .map(|n| format!("note: {n}"))
            .filter(|n| is_feature_note(n))
            .filter(|n| !directions.as_ref().is_some_and(|d| n.ends_with(d.as_str()))),
    );
    lines.extend(directions.map(|n| format!("note: {n}")));
    lines.join("\n")
}

/// JSON with one trajectory per line, so diffs of a regenerated set stay readable.
fn to_json_lines(table: &Value) -> Result<Vec<u8>> {
    let err = Error::encode("the trajectory table");
    let mut out = format!(
        "{{\"name\":{},\"feature_names\":{},\"trajectories\":[\n",
        serde_json::to_string(&table["name"]).map_err(err)?,
        serde_json::to_string(&table["feature_names"]).map_err(err)?
    );
    let rows = table["trajectories"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    for (i, row) in rows.iter().enumerate() {
        out.push_str(&serde_json::to_string(row).map_err(err)?);
        out.push_str(if i + 1 < rows.len() { ",\n" } else { "\n" });
    }
    out.push_str("]}\n");
    Ok(out.into_bytes())
}
