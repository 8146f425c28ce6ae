//! What a loaded glTF keeps for the outputs that write the asset back: its document, its data
//! and where each drawn primitive sits in the loaded mesh.

/// A loaded glTF's document and data, kept so that outputs can write the asset back with the
/// baked values added (`bake --per-vertex OUT.glb`, `bake --lightmap … --out OUT.glb`).
#[derive(Clone, Debug)]
pub struct GltfSource {
    /// The document's JSON as read, every field kept.
    pub json: serde_json::Value,
    /// Each buffer's bytes, in the document's order (GLB chunk, data URI or external file);
    /// empty for a buffer the load did not need (without
    /// the load options' `images`, every buffer the mesh is not built from).
    pub buffers: Vec<Vec<u8>>,
    /// Each image's bytes and MIME type where the image is a URI (external file or data URI)
    /// the load read, so that an output can embed it; `None` for images in a buffer view, and
    /// for every image without the load options' `images`.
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
