//! PLY input: ASCII and binary (little- and big-endian).

use std::path::Path;

use super::asset::{LoadOptions, LoadedMesh};
use crate::error::{Error, Result};

/// Loads a PLY file whose contents are `bytes`.
pub(super) fn load_ply(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<LoadedMesh> {
    let _ = (bytes, options);
    Err(Error::UnsupportedFormat {
        path: path.to_owned(),
        message: "PLY input is not built yet".into(),
    })
}
