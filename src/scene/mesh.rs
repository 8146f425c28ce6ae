//! The triangle mesh every backend and driver shares.

use glam::{Vec2, Vec3};

use std::sync::OnceLock;

use super::ContactIndex;
use crate::geom::Bounds;

/// An indexed triangle mesh: positions (padded by one float so SIMD loads of the last vertex
/// stay in bounds, as Embree requires of shared buffers), triangles, unit geometric normals,
/// optional per-vertex shading normals, and bounds. Degenerate triangles never get in.
#[derive(Clone, Debug)]
pub struct TriangleMesh {
    positions: Vec<f32>,
    indices: Vec<[u32; 3]>,
    face_normals: Vec<Vec3>,
    vertex_normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    bounds: Bounds,
    skipped_degenerate: usize,
    contacts: OnceLock<ContactIndex>,
}

impl TriangleMesh {
    /// Builds a mesh from vertex positions, triangles and optional per-vertex normals (one per
    /// position). Triangles with zero area or an out-of-range index are skipped and counted;
    /// positions must be finite (the loader checks and names the line). Vertex normals that
    /// are zero or not finite are replaced by the face normal where used.
    pub fn new(
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        vertex_normals: Option<Vec<Vec3>>,
    ) -> Self {
        let mut indices = Vec::with_capacity(triangles.len());
        let mut face_normals = Vec::with_capacity(triangles.len());
        let mut skipped = 0;
        for tri in triangles {
            if tri.iter().any(|&i| i as usize >= positions.len()) {
                skipped += 1;
                continue;
            }
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            let cross = (b - a).cross(c - a);
            let len = cross.length();
            if !(len > 0.0 && len.is_finite()) {
                skipped += 1;
                continue;
            }
            indices.push(tri);
            face_normals.push(cross / len);
        }
        let mut bounds = Bounds::EMPTY;
        for tri in &indices {
            for &i in tri {
                bounds = bounds.union_point(positions[i as usize]);
            }
        }
        let mut flat = Vec::with_capacity(positions.len() * 3 + 1);
        for p in &positions {
            flat.extend_from_slice(&[p.x, p.y, p.z]);
        }
        flat.push(0.0);
        let vertex_normals = vertex_normals.filter(|n| n.len() == positions.len());
        TriangleMesh {
            positions: flat,
            indices,
            face_normals,
            vertex_normals,
            uvs: None,
            bounds,
            skipped_degenerate: skipped,
            contacts: OnceLock::new(),
        }
    }

    /// This mesh with per-vertex texture coordinates (one per position, OBJ convention: u to
    /// the right, v up). A list of the wrong length is dropped, as vertex normals are.
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Self {
        self.uvs = (uvs.len() == self.num_vertices()).then_some(uvs);
        self
    }

    /// The per-vertex texture coordinates, where the mesh has them.
    pub fn uvs(&self) -> Option<&[Vec2]> {
        self.uvs.as_deref()
    }

    /// The per-vertex shading normals, where the mesh has them (as given: not normalised).
    pub fn vertex_normals(&self) -> Option<&[Vec3]> {
        self.vertex_normals.as_deref()
    }

    /// Number of (non-degenerate) triangles.
    pub fn num_triangles(&self) -> usize {
        self.indices.len()
    }

    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        (self.positions.len() - 1) / 3
    }

    /// Degenerate triangles skipped at construction.
    pub fn skipped_degenerate(&self) -> usize {
        self.skipped_degenerate
    }

    /// Positions as packed `x, y, z` floats followed by one padding float.
    pub fn positions_padded(&self) -> &[f32] {
        &self.positions
    }

    /// Vertex `i`.
    pub fn vertex(&self, i: u32) -> Vec3 {
        let k = 3 * i as usize;
        Vec3::new(
            self.positions[k],
            self.positions[k + 1],
            self.positions[k + 2],
        )
    }

    /// The triangles' vertex indices.
    pub fn indices(&self) -> &[[u32; 3]] {
        &self.indices
    }

    /// The corners of triangle `t`.
    pub fn triangle(&self, t: u32) -> [Vec3; 3] {
        self.indices[t as usize].map(|i| self.vertex(i))
    }

    /// Unit geometric normal of triangle `t`, from its winding (counter-clockwise front).
    pub fn face_normal(&self, t: u32) -> Vec3 {
        self.face_normals[t as usize]
    }

    /// Whether the mesh carries per-vertex normals.
    pub fn has_vertex_normals(&self) -> bool {
        self.vertex_normals.is_some()
    }

    /// The shading normal of triangle `t` at barycentrics `(b1, b2)` (weights of corners 1 and
    /// 2): the interpolated vertex normals where present, else the face normal, always on the
    /// same side as the face normal.
    pub fn shading_normal(&self, t: u32, b1: f32, b2: f32) -> Vec3 {
        let ng = self.face_normal(t);
        let Some(normals) = &self.vertex_normals else {
            return ng;
        };
        let [i0, i1, i2] = self.indices[t as usize];
        let n = (1.0 - b1 - b2) * normals[i0 as usize]
            + b1 * normals[i1 as usize]
            + b2 * normals[i2 as usize];
        let len = n.length();
        if !(len > 0.0 && len.is_finite()) {
            return ng;
        }
        let n = n / len;
        if n.dot(ng) < 0.0 { -n } else { n }
    }

    /// Bounds of all triangles.
    pub fn bounds(&self) -> Bounds {
        self.bounds
    }

    /// The scene's spawn rule: where rays leaving its surface start.
    pub fn spawn_rule(&self) -> crate::geom::spawn::SpawnRule {
        crate::geom::spawn::SpawnRule::for_bounds(self.bounds)
    }

    /// The mesh's contact index, built on first use.
    pub fn contacts(&self) -> &ContactIndex {
        self.contacts.get_or_init(|| ContactIndex::new(self))
    }

    /// Bytes held by the mesh's buffers.
    pub fn memory_bytes(&self) -> usize {
        self.positions.len() * 4
            + self.indices.len() * 12
            + self.face_normals.len() * 12
            + self.vertex_normals.as_ref().map_or(0, |n| n.len() * 12)
            + self.uvs.as_ref().map_or(0, |t| t.len() * 8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degenerate_triangles_are_skipped_and_counted() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X * 2.0];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2], [0, 1, 3], [1, 1, 2], [0, 1, 9]], None);
        assert_eq!(mesh.num_triangles(), 1);
        assert_eq!(mesh.skipped_degenerate(), 3);
        assert_eq!(mesh.face_normal(0), Vec3::Z);
        assert_eq!(mesh.positions_padded().len(), 4 * 3 + 1);
    }

    #[test]
    fn shading_normals_face_the_geometric_side() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let n = vec![-Vec3::Z; 3];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2]], Some(n));
        assert_eq!(mesh.shading_normal(0, 0.2, 0.3), Vec3::Z);
    }
}
