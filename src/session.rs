//! Annotation sessions (paper Sec. 6 and App. I.2): the session file, its durable
//! writes, resuming, the user-study protocol, and the export of the learned model.
//!
//! A session is one JSON document rewritten atomically (temporary file, fsync, rename, fsync of
//! the folder) after every submitted ranking, so a crash at any moment leaves either the previous
//! or the new version on disk, never a mix. The file stores everything needed to rebuild the
//! learner exactly: the set's name and content hash, the standardisation statistics, the
//! configuration and seed, and every query with its items, method, instruction and ranking.
//!
//! Determinism: step `i` (choosing the query shown after `i` answers) draws all its randomness
//! from `rng::derive(seed, i)`, so a resumed session presents the same next query as the
//! original would have.

mod engines;
mod export;
mod format;
pub mod protocol;
pub mod report;
mod store;
mod study;

pub use engines::{SessionEngines, Stage, Step};
pub use export::{export_json, pooled_model_json};
pub use format::{
    DatasetRef, InstructionRecord, QueryRecord, SessionConfig, SessionFile, FORMAT, VERSION,
};
pub use protocol::{Role, StudyCurve, StudyResult};
pub use store::{
    default_session_path, load_dataset_for, stored_source, Rebased, SessionLock, SessionStore,
};
