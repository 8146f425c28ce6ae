//! The library's error type.

use std::path::PathBuf;

/// Everything that can go wrong in the library. Messages are lower-case, without a trailing
/// period, and name the file (and line) where one is known.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// Reading or writing a file failed. The message names the file; the OS error is the
    /// [`source`](std::error::Error::source), so a report that prints the chain (`{:#}` of
    /// anyhow) shows it once.
    #[error("{}", path.display())]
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
    /// A file is not in a format the mesh loader reads (or is empty).
    #[error("{}: {message}", path.display())]
    UnsupportedFormat {
        /// The file.
        path: PathBuf,
        /// Which format it is, and the supported ones.
        message: String,
    },
    /// A text input (CSV, TOML sidecar) was malformed.
    #[error("{}: {message}", location(path, *line))]
    Parse {
        /// The file.
        path: PathBuf,
        /// The 1-based line, 0 where the error is about the whole file.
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
    /// A mesh's texture coordinates cannot be used (missing for a lightmap).
    #[error("{}: {message}", path.display())]
    Uv {
        /// The mesh file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// Triangles with zero UV area, where the plan does not skip them
    /// (`skip_degenerate_uvs`).
    #[error(
        "{}: {count} triangle(s) have degenerate texture coordinates (zero UV area), the first is triangle {first} of the loaded mesh; fix the UVs or set skip_degenerate_uvs",
        path.display()
    )]
    DegenerateUvs {
        /// The mesh file.
        path: PathBuf,
        /// Triangles with zero UV area.
        count: usize,
        /// The first of them, as an index into the loaded mesh.
        first: usize,
    },
    /// Writing an EXR failed.
    #[error("{}: {message}", path.display())]
    Exr {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Encoding or writing a PNG failed.
    #[error("{}: {message}", path.display())]
    Png {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// Drawing a chart failed.
    #[error("{}: {message}", path.display())]
    Chart {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A shard file is malformed, or the shards of a bake do not fit together.
    #[error("{}: {message}", path.display())]
    Shard {
        /// The shard file.
        path: PathBuf,
        /// What was wrong.
        message: String,
    },
    /// The shards of a bake name their mesh by paths that are not one file here (spelled
    /// differently from another folder, or moved), and the merge was given no mesh to use.
    #[error(
        "{}: baked from {theirs}, but {} from {ours}, which is not the same file here; give the mesh to merge with",
        path.display(),
        first.display()
    )]
    ShardMeshPaths {
        /// The shard whose path differs.
        path: PathBuf,
        /// The shard it differs from.
        first: PathBuf,
        /// The mesh path `path` records.
        theirs: String,
        /// The mesh path `first` records.
        ours: String,
    },
    /// Embree reported an error.
    #[error("embree: {message} (code {code})")]
    Embree {
        /// Embree's `RTCError` value.
        code: u32,
        /// Embree's message.
        message: String,
    },
    /// A configuration field holds a value it cannot take.
    #[error("{field} {value}: {reason}")]
    InvalidField {
        /// The field, as the library names it (`max_distance`, `fov`, `size`, ...).
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// What the field must be.
        reason: String,
    },
    /// An output of a job is one of its inputs, or another of its outputs: the same file by
    /// device and inode (or, not existing yet, by canonical folder and name).
    #[error("{output} and {other} are the same file: {}", path.display())]
    SameFile {
        /// The output's field (or flag).
        output: &'static str,
        /// The input's or the other output's field (or flag).
        other: &'static str,
        /// The output, as given.
        path: PathBuf,
    },
    /// An output the user did not name (a PNG preview, an unwrapped OBJ, a shard file) would
    /// replace an existing file that obscurance did not write.
    #[error(
        "{}: the {output} would replace this file, which obscurance did not write; remove it or ask to replace it",
        path.display()
    )]
    NotWrittenByUs {
        /// The output's field.
        output: &'static str,
        /// The file.
        path: PathBuf,
    },
    /// A configuration value is invalid.
    #[error("{0}")]
    InvalidConfig(String),
    /// A job was stopped by its cancellation flag before it finished; nothing was written.
    #[error("interrupted: the job was stopped before it finished; nothing was written")]
    Interrupted,
    /// A job would need more memory than its limit allows (the backend configuration's
    /// `max_memory`, or the default limit); it stopped before allocating its large buffers.
    #[error(
        "{job} needs about {} ({detail}), more than {}",
        crate::units::format_bytes(*needs),
        match default {
            Some(_) => crate::units::describe_limit("memory limit", *limit, *default),
            None => crate::units::describe_limit("the memory limit", *limit, None),
        }
    )]
    Memory {
        /// The job (`render`, `lightmap bake`, ...).
        job: &'static str,
        /// Its estimated peak, in bytes.
        needs: u64,
        /// What the estimate comes from (`16384×16384 image`).
        detail: String,
        /// The limit, in bytes.
        limit: u64,
        /// Where the limit is the default one (none was set): what it is a fraction of.
        default: Option<crate::units::LimitSource>,
    },
    /// The requested backend is not compiled in.
    #[error("backend {0} is not compiled in (enable cargo feature `{0}`)")]
    BackendUnavailable(&'static str),
}

/// `PATH:LINE`, or `PATH` for line 0 (the whole file).
fn location(path: &std::path::Path, line: usize) -> String {
    match line {
        0 => path.display().to_string(),
        _ => format!("{}:{line}", path.display()),
    }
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

    /// An [`Error::InvalidField`].
    pub fn invalid_field(
        field: &'static str,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidField {
            field,
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}
