//! The library's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the library. Messages are lower-case, without a trailing
/// period, and name the file (and line) where one is known.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// An OBJ file could not be loaded.
    #[error("{}: {message}", path.display())]
    ObjLoad {
        /// The file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// A text input (CSV, TOML sidecar) was malformed.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line, 0 where unknown.
        line: usize,
        /// What was wrong.
        message: String,
    },
    /// The scene has no usable triangle.
    #[error("{}: no usable triangles ({skipped} degenerate skipped)", path.display())]
    EmptyScene {
        /// The file.
        path: PathBuf,
        /// Degenerate triangles skipped.
        skipped: usize,
    },
    /// Writing an EXR failed.
    #[error("{}: {message}", path.display())]
    Exr {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Embree reported an error.
    #[error("embree: {message} (code {code})")]
    Embree {
        /// Embree's `RTCError` value.
        code: u32,
        /// Embree's message.
        message: String,
    },
    /// A configuration value is invalid.
    #[error("{0}")]
    InvalidConfig(String),
    /// The requested backend is not compiled in.
    #[error("backend {0} is not compiled in (enable cargo feature `{0}`)")]
    BackendUnavailable(&'static str),
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}
