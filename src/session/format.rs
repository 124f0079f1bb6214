//! The session file format (version 1) and its validation.
//!
//! ```json
//! { "format": "mixrank-session", "version": 1, "created": "2025-01-01T12:00:00+00:00",
//!   "dataset": { "name": "lunar_lander", "content_hash": "…", "source": "…" },
//!   "standardizer": { "mean": [..], "std": [..] },
//!   "config": { "method": "ig", "study": false, "seed": 0, "engine": { … } },
//!   "queries": [ { "index": 0, "role": "learn", "method": "random", "items": ["p3_r17", …],
//!                  "instruction": { "text": "…", "probability": 0.6 }, "information": null,
//!                  "ranking": ["p3_r17", …], "ties": [2], "seconds": 12.5, "timestamp": "…" } ],
//!   "study_result": null }
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::dataset::{Dataset, Standardizer};
use crate::engine::EngineConfig;
use crate::query::Method;
use crate::{Error, Result};

use super::protocol::{self, Role, StudyResult};

/// The value of the `format` field of every session file.
pub const FORMAT: &str = "mixrank-session";
/// The newest format version this build reads and the one it writes.
pub const VERSION: u32 = 1;

/// A whole session file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The format version.
    pub version: u32,
    /// When the session was created (RFC 3339).
    pub created: String,
    /// The trajectory set it annotates.
    pub dataset: DatasetRef,
    /// The standardisation the learner saw (so it never changes under a resumed session).
    pub standardizer: Standardizer,
    /// The configuration and seed.
    pub config: SessionConfig,
    /// Every answered query, in order.
    pub queries: Vec<QueryRecord>,
    /// The study evaluation, once a study session is complete.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub study_result: Option<StudyResult>,
}

/// Which set a session annotates.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DatasetRef {
    /// The set's name.
    pub name: String,
    /// [`Dataset::content_hash`] of the set.
    pub content_hash: String,
    /// Where it was loaded from (a bundled name or a path), to find it again on resume.
    pub source: String,
}

/// How a session learns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SessionConfig {
    /// The query method (ignored by study sessions, which follow the protocol).
    pub method: Method,
    /// Whether this is a user-study session (paper Sec. 6).
    pub study: bool,
    /// The seed of every random choice.
    pub seed: u64,
    /// The learner's settings.
    pub engine: EngineConfig,
}

/// The task instruction shown with a query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InstructionRecord {
    /// What the annotator read.
    pub text: String,
    /// Its probability of being drawn.
    pub probability: f64,
}

/// One answered query.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QueryRecord {
    /// Position in the session, from 0.
    pub index: usize,
    /// What the query was for.
    pub role: Role,
    /// The method the query was asked for. Before any answer, `ig` and `volume` draw their
    /// query at random unless the session chooses its first query from the prior; such a query
    /// has no `information`.
    pub method: Method,
    /// Trajectory ids in display order.
    pub items: Vec<String>,
    /// The instruction shown (never given to the learner).
    pub instruction: Option<InstructionRecord>,
    /// The estimated information of the query in nats, when a posterior existed.
    pub information: Option<f64>,
    /// Trajectory ids, best first: all K items; or the best k of them, the rest unranked
    /// (top-k); or none, for a query the annotator skipped ("can't tell").
    pub ranking: Vec<String>,
    /// Positions in `ranking` tied with the one before (empty: a strict ranking).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub ties: Vec<usize>,
    /// Seconds from showing the query to submitting the ranking.
    pub seconds: f64,
    /// When the ranking was submitted (RFC 3339).
    pub timestamp: String,
}

impl QueryRecord {
    /// The answer this record holds, its ids as item indices of `set`.
    pub fn answer_in(&self, set: &Dataset) -> Result<crate::model::Answer> {
        let index = |id: &String| {
            set.index_of(id)
                .ok_or_else(|| Error::answer(format!("item `{id}` is not in set `{}`", set.name)))
        };
        Ok(crate::model::Answer {
            query: self.items.iter().map(index).collect::<Result<_>>()?,
            ranking: self.ranking.iter().map(index).collect::<Result<_>>()?,
            ties: self.ties.clone(),
        })
    }
}

impl SessionFile {
    /// What the session holds, for messages: "6 rankings, 1 skipped" (skips are not answers).
    pub fn held(&self) -> String {
        let skipped = self.queries.iter().filter(|q| q.ranking.is_empty()).count();
        let rankings = self.queries.len() - skipped;
        let plural = if rankings == 1 { "" } else { "s" };
        match skipped {
            0 => format!("{rankings} ranking{plural}"),
            s => format!("{rankings} ranking{plural}, {s} skipped"),
        }
    }

    /// Parses and checks a session file's bytes: truncated, corrupt, foreign and future-version
    /// files each get their own message naming `path`.
    pub fn parse(path: &Path, bytes: &[u8]) -> Result<SessionFile> {
        // An editor may have added one; mixrank never writes it.
        let bytes = crate::read::strip_byte_order_mark(bytes);
        if bytes.iter().all(u8::is_ascii_whitespace) {
            return Err(Error::data(
                path,
                "the session file is empty (truncated?); it was left untouched",
            ));
        }
        let value: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| {
            let what = if e.is_eof() {
                "the session file is truncated"
            } else {
                "the session file is not valid JSON"
            };
            Error::data(
                path,
                format!(
                    "{what} (line {}, column {}); it was left untouched",
                    e.line(),
                    e.column()
                ),
            )
        })?;
        let format = value.get("format").and_then(|f| f.as_str());
        if format != Some(FORMAT) {
            return Err(Error::data(
                path,
                format!(
                    "not a mixrank session file (its `format` field is {}, expected \
                     \"{FORMAT}\"); it was left untouched",
                    format.map_or("missing".to_string(), |f| format!("\"{f}\""))
                ),
            ));
        }
        let version = value.get("version").and_then(|v| v.as_u64());
        match version {
            Some(v) if v > u64::from(VERSION) => {
                return Err(Error::data(
                    path,
                    format!(
                        "session format version {v} was written by a newer mixrank; this \
                         build reads up to version {VERSION}; it was left untouched"
                    ),
                ))
            }
            Some(v) if v >= 1 => {}
            _ => {
                return Err(Error::data(
                    path,
                    "the session file has no valid `version` field; it was left untouched",
                ))
            }
        }
        // Read again from the bytes, so that an error says where: "at line 57 column 20".
        drop(value);
        serde_json::from_slice(bytes).map_err(|e| {
            Error::data(
                path,
                format!("the session file has an invalid field: {e}; it was left untouched"),
            )
        })
    }

    /// Checks that the file belongs to `dataset` and that every query is consistent with it
    /// and with the protocol.
    pub fn check_against(&self, path: &Path, dataset: &Dataset) -> Result<()> {
        if self.dataset.content_hash != dataset.content_hash() {
            return Err(Error::data(
                path,
                format!(
                    "the session was recorded on set `{}` (content hash {}…) but `{}` loaded \
                     from {} has content hash {}…; refusing to mix sets{}",
                    self.dataset.name,
                    Dataset::short_hash(&self.dataset.content_hash),
                    dataset.name,
                    dataset.source.display(),
                    Dataset::short_hash(&dataset.content_hash()),
                    // Only a set of the same name can be the session's own with new features.
                    if self.dataset.name == dataset.name {
                        " (if the set's features were recomputed since, by `mixrank features`, \
                         move the session onto them with `mixrank rebase --sessions FILE \
                         [--dataset PATH]`)"
                    } else {
                        ""
                    }
                ),
            ));
        }
        // A bad stored configuration is a bad file: say which one.
        self.config
            .engine
            .validate(dataset.len())
            .map_err(|e| Error::data(path, format!("stored configuration: {e}")))?;
        let k = self.config.engine.query_size;
        let fitted = dataset.standardizer();
        let close = |a: &[f64], b: &[f64]| {
            a.len() == b.len()
                && a.iter()
                    .zip(b)
                    .all(|(x, y)| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1.0))
        };
        if !close(&self.standardizer.mean, &fitted.mean)
            || !close(&self.standardizer.std, &fitted.std)
        {
            return Err(Error::data(
                path,
                format!(
                    "standardizer: the stored statistics do not match set `{}` ({} features)",
                    dataset.name,
                    dataset.dim()
                ),
            ));
        }
        let schedule = self
            .config
            .study
            .then(|| protocol::schedule(self.config.seed));
        if let Some(s) = &schedule {
            if self.queries.len() > s.len() {
                return Err(Error::data(
                    path,
                    format!("a study session holds at most {} queries", s.len()),
                ));
            }
        }
        for (i, q) in self.queries.iter().enumerate() {
            let at = |m: String| Error::data(path, format!("queries[{i}]: {m}"));
            if q.index != i {
                return Err(at(format!("index is {}, expected {i}", q.index)));
            }
            let expected_role = schedule.as_ref().map_or(Role::Learn, |s| s[i]);
            if q.role != expected_role {
                // As the file spells them.
                let name = |r: Role| serde_json::to_string(&r).unwrap_or_default();
                return Err(at(format!(
                    "role is {}, expected {} for this session",
                    name(q.role),
                    name(expected_role)
                )));
            }
            if q.items.len() != k {
                return Err(at(format!("{} items, expected K = {k}", q.items.len())));
            }
            if !(q.seconds >= 0.0 && q.seconds.is_finite()) {
                return Err(at(format!(
                    "seconds is {}: the time taken to answer is never negative",
                    q.seconds
                )));
            }
            if let Some(bad) = q.items.iter().find(|id| dataset.index_of(id).is_none()) {
                return Err(at(format!("item `{bad}` is not in set `{}`", dataset.name)));
            }
            let mut a = q.items.clone();
            a.sort();
            a.dedup();
            if a.len() != k {
                return Err(at("the query lists an item twice".into()));
            }
            // All K items; or the best k, in order (top-k); or none (skipped).
            if let Some(bad) = q.ranking.iter().find(|id| a.binary_search(id).is_err()) {
                return Err(at(format!(
                    "the ranking names `{bad}`, which is not one of the query's items"
                )));
            }
            let mut b = q.ranking.clone();
            b.sort();
            b.dedup();
            if b.len() != q.ranking.len() || b.iter().any(|id| a.binary_search(id).is_err()) {
                return Err(at(
                    "the ranking must list distinct items of its query (all of them, the best \
                     few, or none for a skipped query)"
                        .into(),
                ));
            }
            let tied = crate::model::Answer {
                query: Vec::new(),
                ranking: vec![0; q.ranking.len()],
                ties: q.ties.clone(),
            };
            tied.check_ties().map_err(|m| at(format!("ties: {m}")))?;
        }
        Ok(())
    }
}
