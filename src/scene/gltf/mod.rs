//! glTF 2.0 input (`.gltf` with external or data-URI buffers, `.glb`), read with the `gltf`
//! crate, and the document kept for outputs that keep the asset.
//!
//! What is loaded: the default scene (else scene 0; with no scene, every root node), each
//! node's mesh moved to world space by the node hierarchy's matrix or TRS transforms
//! (normals by the normal matrix, renormalised; a mirroring transform reverses the
//! triangles' winding so that geometric normals stay outward), every primitive of mode
//! TRIANGLES, TRIANGLE_STRIP or TRIANGLE_FAN, indexed or not. Each (node, primitive)
//! instance appends its vertices in the primitive's own order, unwelded
//! ([`PrimitiveInstance`]). POINTS and LINES primitives are counted in
//! [`AssetInfo`] and left out. Vertex normals are kept where every triangle
//! primitive has `NORMAL`, else the mesh is flat. Texture coordinates are `TEXCOORD_n` for
//! `n` = [`LoadOptions::uv_set`](super::LoadOptions), where every triangle primitive has that
//! set, converted to the mesh's OBJ convention: u unchanged, **v = 1 − v_glTF** (glTF's v
//! runs down from the image's top edge, OBJ's up from its bottom edge); where the set is
//! missing the mesh has none and [`AssetInfo::missing_uvs`](super::AssetInfo) says why, for
//! the lightmap bake to refuse with. Normalised integer attributes (u8/u16 texture
//! coordinates, `KHR_mesh_quantization` positions and normals) are decoded. Skins and morph
//! targets give the bind pose and the base mesh, with a warning.
//!
//! What is refused, in one line naming the file and the JSON path or byte offset: glTF 1.0,
//! JSON or schema errors, a required extension the loader cannot read (Draco, meshopt),
//! truncated or inconsistent GLB chunks, missing or short buffers, buffer views or accessors
//! beyond their data, indices out of range, node loops and nodes with two parents,
//! non-finite positions or texture coordinates.

mod accessor;
mod buffers;
mod build;
mod document;
#[cfg(test)]
mod tests;
mod walk;

use std::path::Path;
use std::sync::Arc;

use super::asset::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat};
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

/// Loads a glTF 2.0 file (JSON or GLB) whose contents are `bytes`; external buffers and
/// images are read relative to `path`.
pub(super) fn load_gltf(path: &Path, bytes: Vec<u8>, options: &LoadOptions) -> Result<LoadedMesh> {
    let parsed = document::parse(path, &bytes)?;
    let format = match parsed.blob.is_some() || bytes.starts_with(b"glTF") {
        true => MeshFormat::Glb,
        false => MeshFormat::Gltf,
    };
    let doc = &parsed.document;
    let buffers = buffers::read_buffers(path, doc, parsed.blob)?;
    let mut info = AssetInfo::new(format);
    let images = buffers::read_images(path, doc, &mut info.warnings);
    let placed = walk::placed_nodes(path, doc)?;
    // An accessor without a buffer view (zeros but its sparse values) is bounded by nothing
    // in the file: it may have at most one element per byte of the file and its buffers.
    let max_elements = bytes.len() as u64 + buffers.iter().map(|b| b.len() as u64).sum::<u64>();
    let built = build::build(
        path,
        doc,
        &buffers,
        &placed,
        options,
        max_elements,
        &mut info,
    )?;
    let json = parsed.json;
    Ok(LoadedMesh {
        mesh: built.mesh,
        info,
        gltf: Some(Arc::new(GltfSource {
            json,
            buffers,
            images,
            instances: built.instances,
        })),
    })
}

/// A refusal of the glTF `path`: one line, `path: message`.
fn refuse(path: &Path, message: String) -> Error {
    Error::Parse {
        path: path.to_owned(),
        line: 0,
        message,
    }
}
