//! Writers of mesh files in the formats the loader reads, from one in-memory mesh, so tests
//! generate their inputs instead of committing hand-edited files: PLY (ASCII, binary little-
//! and big-endian) and STL (ASCII, binary). Coordinates are written so that they read back
//! bit for bit (Rust's shortest round-trip decimal for ASCII, raw `f32` for binary).

use glam::{Vec2, Vec3};
use obscurance::scene::TriangleMesh;

/// A mesh as a writer takes it: positions, triangles, and optional per-vertex normals and
/// texture coordinates (one per position).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshData {
    /// Vertex positions.
    pub positions: Vec<Vec3>,
    /// Triangles, as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
    /// Per-vertex normals, where the mesh has them.
    pub normals: Option<Vec<Vec3>>,
    /// Per-vertex texture coordinates (u right, v up), where the mesh has them.
    pub uvs: Option<Vec<Vec2>>,
}

impl MeshData {
    /// The vertices, triangles, normals and UVs of a loaded mesh.
    pub fn from_mesh(mesh: &TriangleMesh) -> Self {
        MeshData {
            positions: (0..mesh.num_vertices() as u32)
                .map(|i| mesh.vertex(i))
                .collect(),
            triangles: mesh.indices().to_vec(),
            normals: mesh.vertex_normals().map(<[Vec3]>::to_vec),
            uvs: mesh.uvs().map(<[Vec2]>::to_vec),
        }
    }

    fn corners(&self, t: &[u32; 3]) -> [Vec3; 3] {
        t.map(|i| self.positions[i as usize])
    }
}

/// How a PLY body is written.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyEncoding {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    LittleEndian,
    /// `format binary_big_endian 1.0`.
    BigEndian,
}

/// A PLY of `mesh`: a `vertex` element with `x y z` (float), `nx ny nz` and `s t` where the
/// mesh has them, and a `face` element with a `uchar`-counted `int` list `vertex_indices`.
pub fn ply_bytes(mesh: &MeshData, encoding: PlyEncoding) -> Vec<u8> {
    let format = match encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::LittleEndian => "binary_little_endian",
        PlyEncoding::BigEndian => "binary_big_endian",
    };
    let mut header = format!(
        "ply\nformat {format} 1.0\ncomment written by the tests\nelement vertex {}\n\
         property float x\nproperty float y\nproperty float z\n",
        mesh.positions.len()
    );
    if mesh.normals.is_some() {
        header += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if mesh.uvs.is_some() {
        header += "property float s\nproperty float t\n";
    }
    header += &format!(
        "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
        mesh.triangles.len()
    );
    let mut out = header.into_bytes();
    for (i, p) in mesh.positions.iter().enumerate() {
        let mut values = p.to_array().to_vec();
        if let Some(n) = &mesh.normals {
            values.extend(n[i].to_array());
        }
        if let Some(t) = &mesh.uvs {
            values.extend(t[i].to_array());
        }
        match encoding {
            PlyEncoding::Ascii => {
                let words: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
                out.extend(words.join(" ").bytes());
                out.push(b'\n');
            }
            PlyEncoding::LittleEndian => out.extend(values.iter().flat_map(|v| v.to_le_bytes())),
            PlyEncoding::BigEndian => out.extend(values.iter().flat_map(|v| v.to_be_bytes())),
        }
    }
    for t in &mesh.triangles {
        match encoding {
            PlyEncoding::Ascii => out.extend(format!("3 {} {} {}\n", t[0], t[1], t[2]).bytes()),
            PlyEncoding::LittleEndian => {
                out.push(3);
                out.extend(t.iter().flat_map(|&i| (i as i32).to_le_bytes()));
            }
            PlyEncoding::BigEndian => {
                out.push(3);
                out.extend(t.iter().flat_map(|&i| (i as i32).to_be_bytes()));
            }
        }
    }
    out
}

/// The unit normal STL files carry (readers that follow the winding ignore it).
fn facet_normal([a, b, c]: [Vec3; 3]) -> Vec3 {
    (b - a).cross(c - a).normalize_or_zero()
}

/// An ASCII STL of `mesh` (one solid named `name`): positions per facet, normals from the
/// winding, vertex normals and UVs dropped (STL has none). The loader welds identical
/// positions, so it gives back `mesh`'s vertices in order of first use by the triangles.
pub fn stl_ascii(mesh: &MeshData, name: &str) -> Vec<u8> {
    let mut out = format!("solid {name}\n");
    for t in &mesh.triangles {
        let corners = mesh.corners(t);
        let n = facet_normal(corners);
        out += &format!(
            "  facet normal {:?} {:?} {:?}\n    outer loop\n",
            n.x, n.y, n.z
        );
        for p in corners {
            out += &format!("      vertex {:?} {:?} {:?}\n", p.x, p.y, p.z);
        }
        out += "    endloop\n  endfacet\n";
    }
    out += &format!("endsolid {name}\n");
    out.into_bytes()
}

/// A binary STL of `mesh` (as [`stl_ascii`]), its 80-byte header beginning with `header`.
pub fn stl_binary(mesh: &MeshData, header: &[u8]) -> Vec<u8> {
    let mut out = header[..header.len().min(80)].to_vec();
    out.resize(80, 0);
    out.extend((mesh.triangles.len() as u32).to_le_bytes());
    for t in &mesh.triangles {
        let corners = mesh.corners(t);
        let mut values = facet_normal(corners).to_array().to_vec();
        values.extend(corners.iter().flat_map(|p| p.to_array()));
        out.extend(values.iter().flat_map(|v| v.to_le_bytes()));
        out.extend([0, 0]);
    }
    out
}

/// The vertices of `mesh` in order of first use by its triangles, and the triangles
/// renumbered to match: what a loader that welds STL positions gives back (where `mesh` has
/// no two vertices at one position).
pub fn in_order_of_use(mesh: &MeshData) -> MeshData {
    let mut new_index = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    let triangles = mesh
        .triangles
        .iter()
        .map(|t| {
            t.map(|i| {
                let slot = &mut new_index[i as usize];
                if *slot == u32::MAX {
                    *slot = positions.len() as u32;
                    positions.push(mesh.positions[i as usize]);
                }
                *slot
            })
        })
        .collect();
    MeshData {
        positions,
        triangles,
        normals: None,
        uvs: None,
    }
}
