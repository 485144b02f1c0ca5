//! The library's error type: every message names the file (or view) and what was expected.

use std::path::PathBuf;

/// Errors of the core library. `Display` gives a complete, user-facing message, the
/// underlying error's text included once: the wrapped errors are fields named `cause`, not
/// error sources, so a report that also prints the source chain (anyhow's `{:#}`) does not
/// repeat them.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file or folder could not be read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's error.
        cause: std::io::Error,
    },
    /// A JSON file is not valid JSON or does not have the expected fields.
    #[error("{path}: malformed JSON: {cause}")]
    Json {
        /// The JSON file.
        path: PathBuf,
        /// The parser's error (with line and column).
        cause: serde_json::Error,
    },
    /// An image could not be decoded or encoded.
    #[error("{path}: cannot read or write image: {cause}")]
    Image {
        /// The image file.
        path: PathBuf,
        /// The codec's error.
        cause: image::ImageError,
    },
    /// A file parsed, but its content is not what the format requires.
    #[error("{path}: {message}")]
    Format {
        /// The offending file.
        path: PathBuf,
        /// What was expected and what was found.
        message: String,
    },
    /// In-memory input that violates a stage's contract (names the view or item).
    #[error("{0}")]
    Invalid(String),
    /// The run was cancelled by the caller.
    #[error("cancelled")]
    Cancelled,
    /// A geometric computation had no well-defined answer (degenerate input).
    #[error("degenerate geometry: {0}")]
    Degenerate(String),
}

impl Error {
    /// Shorthand for [`Error::Format`].
    pub fn format(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.into(),
            message: message.into(),
        }
    }

    /// Shorthand for [`Error::Io`].
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            cause: source,
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;
