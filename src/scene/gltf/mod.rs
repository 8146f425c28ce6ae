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
pub(crate) mod refs;
pub(in crate::scene) mod source;
#[cfg(test)]
mod tests;
mod walk;

use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use self::source::{GltfSource, PrimitiveInstance};
use super::loaded::{
    AssetInfo, LoadOptions, LoadedMesh, MeshFormat, content_hash, structure_estimate,
};
use crate::error::{Error, Result};
use crate::units::format_bytes;

/// Loads a glTF 2.0 file (JSON or GLB) whose contents are `bytes`: the document and its
/// scene graph first, then what the placed nodes draw is estimated from the document alone
/// (vertices and triangles drawn, the buffers and images to read) and checked against the
/// memory limit, then only the buffers the mesh needs are read (with `options.images`, also
/// every buffer and image the asset uses, for an output that keeps it), each URI inside the
/// asset's folder ([`crate::files`]).
pub(super) fn load_gltf(path: &Path, bytes: Vec<u8>, options: &LoadOptions) -> Result<LoadedMesh> {
    let parsed = document::parse(path, &bytes, options.max_memory)?;
    let format = match parsed.blob.is_some() || bytes.starts_with(b"glTF") {
        true => MeshFormat::Glb,
        false => MeshFormat::Gltf,
    };
    let doc = &parsed.document;
    let mut info = AssetInfo::new(format);
    let placed = walk::placed_nodes(path, doc)?;
    let list = build::draw_list(doc, &placed, options, &mut info);
    // The buffers the mesh is built from, and with `images` every buffer and image the asset
    // uses: an output that keeps the asset writes them.
    let geometry = geometry_buffers(doc, &list);
    let used = refs::Used::of(&parsed.json);
    let read: Vec<bool> = match options.images {
        true => geometry
            .iter()
            .zip(&used.buffers)
            .map(|(g, u)| *g || *u)
            .collect(),
        false => geometry.clone(),
    };
    let images: Vec<bool> = match options.images {
        true => used.images.clone(),
        false => vec![false; used.images.len()],
    };
    let (mut need, mut detail) = list.estimate(doc, placed.len());
    need = need.saturating_add(parsed.parse_bytes);
    let buffer_bytes: u64 = doc
        .buffers()
        .filter(|b| read.get(b.index()).copied().unwrap_or(false))
        .map(|b| b.length() as u64)
        .sum();
    let image_bytes: u64 = doc
        .images()
        .filter(|i| images.get(i.index()).copied().unwrap_or(false))
        .map(|i| match i.source() {
            gltf::image::Source::Uri { uri, .. } => buffers::uri_bytes(path, uri, &options.files),
            gltf::image::Source::View { .. } => 0,
        })
        .sum();
    // An output that keeps the asset holds its buffers and images again, in its binary chunk.
    let copies = if options.images { 2 } else { 1 };
    need = need.saturating_add(copies * buffer_bytes.saturating_add(image_bytes));
    if buffer_bytes > 0 {
        detail.push_str(&format!(", {} of buffers", format_bytes(buffer_bytes)));
    }
    if image_bytes > 0 {
        detail.push_str(&format!(", {} of images", format_bytes(image_bytes)));
    }
    structure_estimate(need, detail).check(options.max_memory)?;
    let read_buffers = buffers::read_buffers(path, doc, parsed.blob, &read, &options.files)?;
    let read_images = buffers::read_images(path, doc, &images, &options.files, &mut info.warnings)?;
    // An accessor without a buffer view (zeros but its sparse values) is bounded by nothing
    // in the file: it may have at most one element per byte of the file and its buffers.
    let data = &read_buffers.data;
    let max_elements = bytes.len() as u64 + data.iter().map(|b| b.len() as u64).sum::<u64>();
    let built = build::build(path, doc, data, &placed, &list, max_elements)?;
    // The geometry's identity: the file, then each external buffer it was built from.
    let external = read_buffers.files.iter().zip(data).zip(&geometry);
    let hashed = external
        .filter(|((file, _), g)| file.is_some() && **g)
        .map(|((_, d), _)| d.as_slice());
    let content_hash = content_hash(&bytes, hashed);
    let mut references: Vec<PathBuf> = read_buffers.files.iter().flatten().cloned().collect();
    references.extend(read_images.files);
    let json = parsed.json;
    Ok(LoadedMesh {
        mesh: built.mesh,
        info,
        gltf: Some(Arc::new(GltfSource {
            json,
            buffers: read_buffers.data,
            images: read_images.data,
            instances: built.instances,
        })),
        references,
        content_hash,
    })
}

/// The buffers (one flag each) that the accessors the mesh is built from lie in, their sparse
/// indices and values included.
fn geometry_buffers(doc: &gltf::Document, list: &build::DrawList) -> Vec<bool> {
    let mut flags = vec![false; doc.buffers().len()];
    let accessors: Vec<gltf::Accessor> = doc.accessors().collect();
    let mut mark = |view: Option<gltf::buffer::View>| {
        if let Some(flag) = view.and_then(|v| flags.get_mut(v.buffer().index())) {
            *flag = true;
        }
    };
    for a in list.accessors(doc) {
        let Some(accessor) = accessors.get(a) else {
            continue;
        };
        mark(accessor.view());
        if let Some(sparse) = accessor.sparse() {
            mark(Some(sparse.indices().view()));
            mark(Some(sparse.values().view()));
        }
    }
    flags
}

/// A refusal of the glTF `path`: one line, `path: message`.
fn refuse(path: &Path, message: String) -> Error {
    Error::Parse {
        path: path.to_owned(),
        line: 0,
        message,
    }
}
