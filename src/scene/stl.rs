//! STL input: ASCII and binary.

use std::path::Path;

use super::asset::LoadedMesh;
use crate::error::{Error, Result};

/// Loads an STL file whose contents are `bytes`.
pub(super) fn load_stl(path: &Path, bytes: &[u8]) -> Result<LoadedMesh> {
    let _ = bytes;
    Err(Error::UnsupportedFormat {
        path: path.to_owned(),
        message: "STL input is not built yet".into(),
    })
}
