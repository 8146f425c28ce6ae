//! glTF 2.0 input (`.gltf` with external or data-URI buffers, `.glb`), read with the `gltf`
//! crate, and the document kept for outputs that keep the asset.

use std::path::Path;

use super::asset::{LoadOptions, LoadedMesh};
use crate::error::{Error, Result};

/// A loaded glTF's document and data, kept so that outputs can write the asset back with the
/// baked values added (`bake --per-vertex OUT.glb`, `bake --lightmap … --out OUT.glb`).
#[derive(Clone, Debug)]
pub struct GltfSource {
    /// The document's JSON as read, every field kept.
    pub json: serde_json::Value,
    /// Each buffer's bytes, in the document's order (GLB chunk, data URI or external file).
    pub buffers: Vec<Vec<u8>>,
    /// Each image's bytes and MIME type where the image is a URI (external file or data URI),
    /// so that an output can embed it; `None` for images in a buffer view.
    pub images: Vec<Option<(Vec<u8>, String)>>,
    /// Where each primitive drawn by a node sits in the loaded mesh, in the mesh's order.
    pub instances: Vec<PrimitiveInstance>,
}

/// One primitive drawn by one node: its vertices are the mesh's `first_vertex ..
/// first_vertex + vertex_count`, in the primitive's own order (vertex `i` of the primitive's
/// accessors is mesh vertex `first_vertex + i`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PrimitiveInstance {
    /// The node's index.
    pub node: usize,
    /// The mesh's index.
    pub mesh: usize,
    /// The primitive's index within the mesh.
    pub primitive: usize,
    /// The first mesh vertex.
    pub first_vertex: u32,
    /// Number of vertices.
    pub vertex_count: u32,
}

/// Loads a glTF 2.0 file (JSON or GLB) whose contents are `bytes`.
pub(super) fn load_gltf(path: &Path, bytes: Vec<u8>, options: &LoadOptions) -> Result<LoadedMesh> {
    let _ = (bytes, options);
    Err(Error::UnsupportedFormat {
        path: path.to_owned(),
        message: "glTF input is not built yet".into(),
    })
}
