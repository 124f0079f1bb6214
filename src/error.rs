//! The library's error type: one variant per kind of bad input, each naming what is wrong.

use std::path::PathBuf;

/// Errors raised by the library. Messages name the file, the row or field, and the problem.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written. The cause is part of the message and not also a
    /// `source()`, so a printed chain shows it once.
    #[error("{path}: {action}: {cause}")]
    Io {
        path: PathBuf,
        action: &'static str,
        cause: std::io::Error,
    },
    /// A file was read but its content is invalid.
    #[error("{path}: {message}")]
    Data { path: PathBuf, message: String },
    /// A configuration value is out of its valid range.
    #[error("invalid {name}: {message}")]
    Param { name: &'static str, message: String },
    /// An answer that does not fit its query or set.
    #[error("invalid answer: {0}")]
    Answer(String),
    /// A name (method, generator, experiment) that is not one of the known ones.
    #[error("unknown {kind} `{name}` (expected {expected})")]
    UnknownName {
        kind: &'static str,
        name: String,
        expected: String,
    },
    /// A value could not be written as JSON.
    #[error("cannot encode {what} as JSON: {cause}")]
    Encode {
        what: &'static str,
        cause: serde_json::Error,
    },
    /// A figure could not be drawn.
    #[error("{path}: cannot draw the figure: {message}")]
    Plot { path: PathBuf, message: String },
    /// A broken internal invariant: a bug in mixrank, not bad input.
    #[error("internal error (please report it): {0}")]
    Invariant(String),
    /// A dataset name that is neither bundled nor an existing file; `searched` lists the
    /// folders of bundled sets that were looked in.
    #[error(
        "unknown dataset `{name}`: not a bundled set (looked in {searched}; see `mixrank \
         datasets`) and no such file"
    )]
    UnknownDataset { name: String, searched: String },
    /// A trajectory id that the set does not have.
    #[error("set `{set}` has no trajectory `{id}` ({known})")]
    UnknownTrajectory {
        set: String,
        id: String,
        /// What ids it has, in a few words.
        known: String,
    },
    /// The Rerun SDK failed to make a recording.
    #[error("cannot make the Rerun recording {what}: {message}")]
    Recording { what: String, message: String },
    /// Every possible query has already been asked.
    #[error("no query left to ask: all {0} distinct queries of this set have been asked")]
    QueriesExhausted(u128),
}

impl Error {
    pub(crate) fn data(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Data {
            path: path.into(),
            message: message.into(),
        }
    }

    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        Error::Param {
            name,
            message: message.into(),
        }
    }

    pub(crate) fn answer(message: impl Into<String>) -> Self {
        Error::Answer(message.into())
    }

    pub(crate) fn encode(what: &'static str) -> impl Fn(serde_json::Error) -> Self + Copy {
        move |cause| Error::Encode { what, cause }
    }

    pub(crate) fn invariant(message: impl Into<String>) -> Self {
        Error::Invariant(message.into())
    }

    /// The same error with the paths below `from` named below `to` instead: a file written
    /// into a folder made beside its destination is named where it ends up.
    pub(crate) fn relocated(self, from: &std::path::Path, to: &std::path::Path) -> Self {
        let moved = |path: PathBuf| match path.strip_prefix(from) {
            Ok(rest) if rest.as_os_str().is_empty() => to.to_path_buf(),
            Ok(rest) => to.join(rest),
            Err(_) => path,
        };
        let (old, new) = (from.display().to_string(), to.display().to_string());
        match self {
            Error::Io {
                path,
                action,
                cause,
            } => Error::Io {
                path: moved(path),
                action,
                cause,
            },
            Error::Data { path, message } => Error::Data {
                path: moved(path),
                message: message.replace(&old, &new),
            },
            Error::Plot { path, message } => Error::Plot {
                path: moved(path),
                message: message.replace(&old, &new),
            },
            other => other,
        }
    }

    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        Error::Io {
            path: path.into(),
            action,
            cause: source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
