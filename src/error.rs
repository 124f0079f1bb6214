//! The library's error type: one variant per kind of bad input, each naming what is wrong.

use std::path::PathBuf;

/// Errors raised by the library. Messages name the file, the row or field, and the problem.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {action}: {source}")]
    Io {
        path: PathBuf,
        action: &'static str,
        #[source]
        source: std::io::Error,
    },
    /// A file was read but its content is invalid.
    #[error("{path}: {message}")]
    Data { path: PathBuf, message: String },
    /// A configuration value is out of its valid range.
    #[error("invalid {name}: {message}")]
    Param { name: &'static str, message: String },
    /// A dataset name that is neither bundled nor an existing file.
    #[error("unknown dataset `{0}`: not a bundled set (see `mixrank datasets`) and no such file")]
    UnknownDataset(String),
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

    pub(crate) fn io(
        path: impl Into<PathBuf>,
        action: &'static str,
        source: std::io::Error,
    ) -> Self {
        Error::Io {
            path: path.into(),
            action,
            source,
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
