//! Lightmaps over a new UV atlas ([`crate::scene::unwrap`]): the atlas made for the map's
//! size and padding, and where the unwrapped mesh is written so the map can be used.

use std::path::{Path, PathBuf};

use super::lightmap::MapSize;
use crate::error::{Error, Result};
use crate::output::is_glb;
use crate::scene::TriangleMesh;
use crate::scene::unwrap::{Unwrapped, unwrap};

/// The atlas of `mesh` (loaded from `path`) for a map of `size` with `padding`, its failure an
/// [`Error::Uv`] naming the mesh. The atlas fills the unit UV square; a non-square map is
/// unwrapped as the square of its shorter edge, so the gutter holds `padding` texels along
/// both axes (more along the longer one).
pub(crate) fn unwrap_mesh(
    mesh: &TriangleMesh,
    path: &Path,
    size: MapSize,
    padding: u32,
) -> Result<Unwrapped> {
    let edge = size.width.min(size.height);
    unwrap(mesh, edge, padding).map_err(|e| Error::Uv {
        path: path.to_owned(),
        message: match e {
            // The message names the square unwrapped; the user gave the map's own size.
            Error::InvalidConfig(m) if !size.is_square() => m.replace(
                &format!("{edge}×{edge} lightmap"),
                &format!(
                    "{}×{} lightmap (unwrapped as {edge}×{edge}, its shorter edge)",
                    size.width, size.height
                ),
            ),
            Error::InvalidConfig(m) => m,
            e => e.to_string(),
        },
    })
}

/// The OBJ that carries an unwrapped mesh beside the lightmap `out`: `out` with `.obj` for an
/// EXR; none for a GLB, which carries the mesh itself.
pub fn unwrapped_obj_path(out: &Path) -> Option<PathBuf> {
    (!is_glb(out)).then(|| out.with_extension("obj"))
}
