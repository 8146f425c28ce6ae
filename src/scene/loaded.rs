//! What a mesh loader returns and takes, shared by every format's reader and by
//! [`load_mesh`](super::load_mesh), which picks the reader: the format ([`MeshFormat`]), what
//! the loader learnt ([`AssetInfo`]), the options ([`LoadOptions`]) and the loaded mesh with
//! every file it read ([`LoadedMesh`]).

use std::path::PathBuf;
use std::sync::Arc;

use super::TriangleMesh;
use super::gltf::source::GltfSource;
use crate::files::FilePolicy;
use crate::hash::fnv1a64;
use crate::limits::{BASE_BYTES, MemoryEstimate};

/// A mesh file format the loader reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeshFormat {
    /// Wavefront OBJ (text).
    Obj,
    /// glTF 2.0, JSON with external or embedded buffers.
    Gltf,
    /// glTF 2.0, binary container.
    Glb,
    /// PLY, ASCII.
    PlyAscii,
    /// PLY, binary little-endian.
    PlyBinaryLittleEndian,
    /// PLY, binary big-endian.
    PlyBinaryBigEndian,
    /// STL, ASCII.
    StlAscii,
    /// STL, binary.
    StlBinary,
}

impl MeshFormat {
    /// The format's name as messages and `info` print it.
    pub fn name(self) -> &'static str {
        match self {
            MeshFormat::Obj => "OBJ",
            MeshFormat::Gltf => "glTF 2.0 (JSON)",
            MeshFormat::Glb => "glTF 2.0 (GLB)",
            MeshFormat::PlyAscii => "PLY (ASCII)",
            MeshFormat::PlyBinaryLittleEndian => "PLY (binary little-endian)",
            MeshFormat::PlyBinaryBigEndian => "PLY (binary big-endian)",
            MeshFormat::StlAscii => "STL (ASCII)",
            MeshFormat::StlBinary => "STL (binary)",
        }
    }
}

/// What loading found besides the triangles, for `info` and for outputs that keep the asset.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AssetInfo {
    /// The format read.
    pub format: MeshFormat,
    /// Objects: OBJ `o`/`g` groups with faces, glTF nodes instancing a mesh; 1 for PLY and STL.
    pub objects: usize,
    /// Primitives: glTF mesh primitives with triangles (per instancing node); OBJ and PLY
    /// count 1 per object, STL 1.
    pub primitives: usize,
    /// Whether the file gave vertex normals for every vertex (else the mesh is flat-shaded).
    pub normals: bool,
    /// Number of texture-coordinate sets the file has (OBJ, PLY: 0 or 1).
    pub uv_sets: usize,
    /// The texture-coordinate set loaded into the mesh, where it has one.
    pub uv_set: Option<usize>,
    /// Why the mesh has no texture coordinates, where the reader can say more than that it
    /// has none (glTF: the set asked for is missing from some or all primitives, with the
    /// sets they have); a lightmap bake refuses with this message.
    pub missing_uvs: Option<String>,
    /// Line elements ignored (OBJ `l` segments, glTF line primitives).
    pub lines_ignored: usize,
    /// Point elements ignored (OBJ `p` points, glTF point primitives).
    pub points_ignored: usize,
    /// What was loaded differently from the file, one line each (printed as warnings).
    pub warnings: Vec<String>,
}

impl AssetInfo {
    /// The info of a `format` file of one object and one primitive, nothing ignored.
    pub fn new(format: MeshFormat) -> Self {
        AssetInfo {
            format,
            objects: 1,
            primitives: 1,
            normals: false,
            uv_sets: 0,
            uv_set: None,
            missing_uvs: None,
            lines_ignored: 0,
            points_ignored: 0,
            warnings: Vec::new(),
        }
    }
}

/// How to load.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// The texture-coordinate set to load (glTF `TEXCOORD_n`; OBJ and PLY have only 0).
    pub uv_set: usize,
    /// Read the images a glTF names, for an output that keeps the asset (a GLB); without it
    /// no image is read.
    pub images: bool,
    /// The most bytes the load may need, checked against its estimates (from the file's size
    /// and its own structure: a glTF's instancing, accessors, buffers and images, PLY and STL
    /// counts) before it allocates; `None`: the default limit ([`crate::limits`]).
    pub max_memory: Option<u64>,
    /// Where the file and its references may be ([`crate::files`]).
    pub files: FilePolicy,
}

/// A loaded mesh file.
#[derive(Clone, Debug)]
pub struct LoadedMesh {
    /// The triangles, in world space.
    pub mesh: TriangleMesh,
    /// What the loader learnt.
    pub info: AssetInfo,
    /// The glTF document and buffers, when the file was glTF (outputs that keep the asset).
    pub gltf: Option<Arc<GltfSource>>,
    /// The files read besides the mesh file itself (a glTF's external buffers and images), in
    /// the order read.
    pub references: Vec<PathBuf>,
    /// The hash of every byte the geometry was read from ([`content_hash`]): the file's, and
    /// each external buffer's.
    pub content_hash: u64,
}

/// The hash of a mesh's geometry: the FNV-1a hash of its file's bytes, followed, for each
/// external file its geometry was read from (a glTF's `.bin` buffers), by that file's length
/// (8 bytes, little-endian) and bytes. A file with no external data hashes as its bytes alone.
pub fn content_hash<'a>(file: &[u8], external: impl IntoIterator<Item = &'a [u8]>) -> u64 {
    let mut hash = crate::hash::Fnv64::default();
    hash.update(file);
    for bytes in external {
        hash.update(&(bytes.len() as u64).to_le_bytes());
        hash.update(bytes);
    }
    hash.finish()
}

/// The estimate of a load's arrays: `what` they come from, in words, and their bytes.
pub(crate) fn structure_estimate(bytes: u64, what: String) -> MemoryEstimate {
    MemoryEstimate {
        job: "loading the mesh",
        bytes: BASE_BYTES.saturating_add(bytes),
        detail: what,
    }
}

/// What a reader returns besides the mesh: the hash of the file's bytes and no references,
/// for the formats that read nothing else.
pub(super) fn self_contained(mesh: TriangleMesh, info: AssetInfo, bytes: &[u8]) -> LoadedMesh {
    LoadedMesh {
        mesh,
        info,
        gltf: None,
        references: Vec::new(),
        content_hash: fnv1a64(bytes),
    }
}
