//! The one error type of the `sim` crate.

use std::path::PathBuf;

/// Everything that can go wrong while loading, converting or writing humanoids and motions.
///
/// Every variant renders as one line that names the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The file is not what it claims to be (syntax, missing fields, wrong shapes).
    #[error("{path}: {message}")]
    Format {
        /// The file (or a description of the input where there is no file).
        path: PathBuf,
        /// What is wrong, in one line.
        message: String,
    },
    /// A value is outside what it may be (NaN, Inf, zero quaternion, non-positive fps...).
    #[error("{0}")]
    Invalid(String),
}

impl SimError {
    /// A [`SimError::Format`] for `path` with `message`.
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Self::Format {
            path: path.into(),
            message: message.into(),
        }
    }

    /// A [`SimError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result with [`SimError`].
pub type Result<T> = std::result::Result<T, SimError>;
