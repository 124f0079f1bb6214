//! Minari datasets (the Farama offline-RL format) in its HDF5 storage: `data/main_data.hdf5`
//! with one `episode_N` group per episode and `data/metadata.json` beside it (Minari ≥ 0.5;
//! older files keep the metadata as root attributes). Read with the pure-Rust `hdf5-pure`.
//!
//! An episode of N steps has N + 1 observations (the reset first) and N actions, rewards,
//! terminations and truncations. Its motion has N + 1 frames, one per observation: the reward
//! and the flags are put on the frame the step arrives at (frame 0 gets 0 / false), and each
//! action on the frame it is taken from (the last frame repeats the last action). `t` counts
//! steps divided by `fps` (1 when not given: Minari records no rate). Dict observations and
//! infos become one series per key (`observations/achieved_goal`); data of more than two
//! dimensions (images) is not read.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hdf5_pure::{AttrValue, File, Group};
use serde_json::{json, Map, Value};

use super::{check_selection, selected, Episode, EpisodeRange, Imported};
use crate::dataset::generic::{GenericMotion, Series};
use crate::{Error, Result};

/// Where a Minari dataset's files are, from a dataset folder, its `data/` folder or the HDF5
/// file itself.
fn locate(path: &Path) -> Result<(PathBuf, Option<PathBuf>)> {
    if !path.exists() {
        return Err(Error::data(path, "no such file or folder"));
    }
    let hdf5 = if path.is_file() {
        path.to_path_buf()
    } else if path.join("data").join("main_data.hdf5").is_file() {
        path.join("data").join("main_data.hdf5")
    } else if path.join("main_data.hdf5").is_file() {
        path.join("main_data.hdf5")
    } else if path.join("data").join("metadata.json").is_file()
        || path.join("metadata.json").is_file()
    {
        let meta = if path.join("metadata.json").is_file() {
            path.join("metadata.json")
        } else {
            path.join("data").join("metadata.json")
        };
        let format = super::read_json(&meta)?["data_format"]
            .as_str()
            .unwrap_or("hdf5")
            .to_string();
        return Err(Error::data(
            &meta,
            format!("data_format `{format}`: mixrank reads Minari's hdf5 storage only"),
        ));
    } else {
        return Err(Error::data(
            path,
            "not a Minari dataset: no data/main_data.hdf5 (give the dataset folder, its data/ \
             folder or the HDF5 file)",
        ));
    };
    let meta = hdf5.with_file_name("metadata.json");
    Ok((hdf5.clone(), meta.is_file().then_some(meta)))
}

/// Reads the Minari dataset at `path`, the episodes `range` selects, with `fps` frames per
/// second for `t` (1 when `None`).
pub fn read(path: &Path, range: Option<&EpisodeRange>, fps: Option<f64>) -> Result<Imported> {
    let (hdf5, meta_path) = locate(path)?;
    let meta = match &meta_path {
        Some(p) => super::read_json(p)?,
        None => Value::Object(Map::new()),
    };
    if let Some(format) = meta["data_format"].as_str() {
        if format != "hdf5" {
            return Err(Error::data(
                meta_path.as_deref().unwrap_or(path),
                format!("data_format `{format}`: mixrank reads Minari's hdf5 storage only"),
            ));
        }
    }
    let fps = fps.unwrap_or(1.0);
    if !(fps > 0.0 && fps.is_finite()) {
        return Err(Error::param("fps", "must be a positive number"));
    }
    let file = File::open(&hdf5)
        .map_err(|e| Error::data(&hdf5, format!("not a readable HDF5 file: {e}")))?;
    let root = file.root();
    let h5 = |what: String| {
        let file = hdf5.clone();
        move |e: hdf5_pure::Error| Error::data(&file, format!("{what}: {e}"))
    };
    // `episode_10` sorts before `episode_2` by name: order by number.
    let mut names: Vec<(u64, String)> = root
        .groups()
        .map_err(h5("cannot list the groups".into()))?
        .into_iter()
        .filter_map(|g| {
            g.strip_prefix("episode_")
                .and_then(|n| n.parse::<u64>().ok())
                .map(|n| (n, g))
        })
        .collect();
    names.sort();
    if names.is_empty() {
        return Err(Error::data(
            &hdf5,
            "no episode_N group: not a Minari dataset",
        ));
    }
    check_selection(range, names.iter().map(|(n, _)| *n), &hdf5)?;
    let names: Vec<(u64, String)> = names
        .into_iter()
        .filter(|(n, _)| selected(range, *n))
        .collect();
    if names.is_empty() {
        return Err(Error::data(&hdf5, "no episode matches --episodes"));
    }
    let mut notes: BTreeMap<String, usize> = BTreeMap::new();
    let mut episodes = Vec::with_capacity(names.len());
    for (n, name) in &names {
        let group = root
            .group(name)
            .map_err(h5(format!("cannot open group {name}")))?;
        let at = |m: String| Error::data(&hdf5, format!("{name}: {m}"));
        let attrs = group.attrs().map_err(h5(format!("{name}: attributes")))?;
        // The steps are the actions' rows; total_steps, when there, must agree (it sizes
        // nothing, so a wrong one cannot ask for a terabyte).
        let steps = group
            .dataset("actions")
            .ok()
            .and_then(|d| d.shape().ok())
            .and_then(|s| s.first().copied())
            .map(|s| s as usize)
            .ok_or_else(|| at("no actions dataset".into()))?;
        if let Some(total) = attrs.get("total_steps").and_then(AttrValue::as_i64) {
            if usize::try_from(total).ok() != Some(steps) {
                return Err(at(format!(
                    "total_steps is {total}, but actions has {steps} rows: both count the \
                     episode's steps"
                )));
            }
        }
        if steps == 0 {
            return Err(at(
                "has no steps (total_steps is 0): an episode needs at least one".into(),
            ));
        }
        let mut motion = GenericMotion {
            t: (0..=steps).map(|i| i as f64 / fps).collect(),
            ..Default::default()
        };
        for key in ["observations", "infos"] {
            if group
                .groups()
                .map_err(h5(format!("{name}: groups")))?
                .iter()
                .any(|g| g == key)
            {
                let sub = group.group(key).map_err(h5(format!("{name}/{key}")))?;
                read_tree(&sub, key, steps + 1, &mut motion, &mut notes).map_err(at)?;
            } else if has_dataset(&group, key) {
                let ds = group.dataset(key).map_err(h5(format!("{name}/{key}")))?;
                if let Some(s) = read_series(&ds, key, steps + 1, &mut notes).map_err(at)? {
                    motion.series.insert(key.into(), s);
                }
            } else if key == "observations" {
                return Err(at("no observations".into()));
            }
        }
        for key in ["actions", "rewards", "terminations", "truncations"] {
            if !has_dataset(&group, key) {
                if key == "actions" || key == "rewards" {
                    return Err(at(format!("no {key} dataset")));
                }
                continue;
            }
            let ds = group.dataset(key).map_err(h5(format!("{name}/{key}")))?;
            let Some(s) = read_series(&ds, key, steps, &mut notes).map_err(at)? else {
                continue;
            };
            motion.series.insert(key.into(), onto_frames(key, s));
        }
        let mut metadata = Map::new();
        metadata.insert("episode".into(), json!(n));
        metadata.insert("steps".into(), json!(steps));
        if let Some(seed) = attrs.get("seed").and_then(AttrValue::as_i64) {
            metadata.insert("seed".into(), json!(seed));
        }
        for (flag, field) in [("terminations", "terminated"), ("truncations", "truncated")] {
            if let Some(Series::Scalar(v)) = motion.series.get(flag) {
                metadata.insert(field.into(), json!(v.last().copied().unwrap_or(0.0) > 0.5));
            }
        }
        episodes.push(Episode {
            id: n.to_string(),
            motion,
            metadata,
        });
    }
    let id = meta["dataset_id"]
        .as_str()
        .map(str::to_string)
        .or_else(|| {
            root.attrs().ok().and_then(|a| {
                a.get("dataset_id")
                    .and_then(|v| v.as_str().map(str::to_string))
            })
        })
        .unwrap_or_else(|| "unknown id".into());
    let mut description = format!(
        "Imported from the Minari dataset {id} ({}): {} episodes; t counts steps at {fps} per second.",
        crate::fsutil::resolved(&hdf5).display(),
        episodes.len()
    );
    if let Some(d) = meta["description"].as_str() {
        description.push('\n');
        description.push_str(d);
    }
    let notes = notes
        .iter()
        .map(|(what, count)| format!("{what} (in {count} episodes)"))
        .collect();
    Ok(Imported {
        source: hdf5.clone(),
        description,
        notes,
        dimension_names: BTreeMap::new(),
        episodes,
        instructions: Vec::new(),
        generator: json!({
            "generator": "mixrank import minari",
            "source": crate::fsutil::resolved(&hdf5).to_string_lossy(),
            "dataset_id": id,
            "minari_version": meta["minari_version"],
            "fps": fps,
        }),
        rewards: vec!["rewards".into()],
        lenient: vec!["infos".into()],
    })
}

fn has_dataset(group: &Group, name: &str) -> bool {
    group.datasets().is_ok_and(|d| d.iter().any(|x| x == name))
}

/// Puts a per-step series on the N + 1 frames: rewards and flags on the frame a step arrives
/// at (0 at the reset), actions on the frame they are taken from (the last one repeated).
fn onto_frames(key: &str, s: Series) -> Series {
    match (key, s) {
        ("actions", Series::Scalar(mut v)) => {
            v.push(v.last().copied().unwrap_or(0.0));
            Series::Scalar(v)
        }
        ("actions", Series::Vector(mut v)) => {
            let last = v.last().cloned().unwrap_or_default();
            v.push(last);
            Series::Vector(v)
        }
        (_, Series::Scalar(mut v)) => {
            v.insert(0, 0.0);
            Series::Scalar(v)
        }
        (_, Series::Vector(mut v)) => {
            let zero = vec![0.0; v.first().map_or(0, Vec::len)];
            v.insert(0, zero);
            Series::Vector(v)
        }
    }
}

/// Reads every dataset under `group` (recursively) as series named `prefix/key`.
fn read_tree(
    group: &Group,
    prefix: &str,
    rows: usize,
    motion: &mut GenericMotion,
    notes: &mut BTreeMap<String, usize>,
) -> std::result::Result<(), String> {
    for name in group.datasets().map_err(|e| format!("{prefix}: {e}"))? {
        let what = format!("{prefix}/{name}");
        let ds = group.dataset(&name).map_err(|e| format!("{what}: {e}"))?;
        if let Some(s) = read_series(&ds, &what, rows, notes)? {
            motion.series.insert(what, s);
        }
    }
    for name in group.groups().map_err(|e| format!("{prefix}: {e}"))? {
        let what = format!("{prefix}/{name}");
        let sub = group.group(&name).map_err(|e| format!("{what}: {e}"))?;
        read_tree(&sub, &what, rows, motion, notes)?;
    }
    Ok(())
}

/// One dataset as a series of `rows` rows: 1-D as scalars, 2-D as vectors. Data of other
/// shapes (images, JPEG bytes) and non-numeric data are skipped with a note; a wrong number of
/// rows is an error (a ragged episode).
fn read_series(
    ds: &hdf5_pure::Dataset,
    what: &str,
    rows: usize,
    notes: &mut BTreeMap<String, usize>,
) -> std::result::Result<Option<Series>, String> {
    let shape = ds.shape().map_err(|e| format!("{what}: {e}"))?;
    let Some(&first) = shape.first() else {
        *notes
            .entry(format!("{what} is a scalar, not read"))
            .or_default() += 1;
        return Ok(None);
    };
    if first as usize != rows {
        return Err(format!(
            "{what} has {first} rows where {rows} were expected (a ragged episode)"
        ));
    }
    if shape.len() > 2 {
        *notes
            .entry(format!(
                "{what} has {} dimensions (an image?), not read",
                shape.len()
            ))
            .or_default() += 1;
        return Ok(None);
    }
    let values = match ds.read_f64() {
        Ok(v) => v,
        Err(_) => match ds.read_i8() {
            // h5py stores booleans as an enum over int8.
            Ok(v) => v.into_iter().map(f64::from).collect(),
            Err(_) => {
                *notes
                    .entry(format!("{what} is not numeric, not read"))
                    .or_default() += 1;
                return Ok(None);
            }
        },
    };
    let width = shape.get(1).copied().unwrap_or(1) as usize;
    if values.len() != rows * width {
        return Err(format!(
            "{what}: read {} values, the shape {shape:?} needs {}",
            values.len(),
            rows * width
        ));
    }
    Ok(Some(if shape.len() == 1 {
        Series::Scalar(values)
    } else {
        Series::Vector(values.chunks(width.max(1)).map(<[f64]>::to_vec).collect())
    }))
}
