//! The files a shard writes (`simulate --shard I/N --out`, `experiment NAME --shard I/N`) and
//! `merge` reads back.

use std::path::Path;

use super::paper::ExperimentPart;
use super::simulate::SimResults;
use crate::{Error, Result};

/// One shard's part of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum Part {
    /// Of a `simulate` sweep.
    Simulation(SimResults),
    /// Of an experiment.
    Experiment(ExperimentPart),
}

/// Reads a part file; the error names the file and what is wrong with it.
pub fn read_part(path: &Path) -> Result<Part> {
    let text = crate::read::read_text(path)?;
    let value: serde_json::Value = serde_json::from_str(&text).map_err(|e| {
        let e = crate::read::json_error(&text, &e);
        Error::data(path, format!("not JSON ({e}); expected a part file"))
    })?;
    let not_a_part = |e: serde_json::Error| {
        Error::data(path, format!("not a part written by `--shard I/N` ({e})"))
    };
    if value.get("experiment").is_some() {
        Ok(Part::Experiment(
            serde_json::from_value(value).map_err(not_a_part)?,
        ))
    } else if value.get("shard").is_some() && value.get("config").is_some() {
        Ok(Part::Simulation(
            serde_json::from_value(value).map_err(not_a_part)?,
        ))
    } else {
        Err(Error::data(
            path,
            "not a part: it has no `shard` (parts are written by `simulate --shard I/N --out` \
             and `experiment NAME --shard I/N`)",
        ))
    }
}
