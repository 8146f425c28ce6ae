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
    scale: f32,
    objects: Option<Vec<u32>>,
}

/// The least magnitude of a mesh's coordinates (its largest absolute coordinate) that gives
/// the same bytes as the mesh at unit scale: 2^-28. The per-vertex bake of `scenes/box.obj`
/// scaled by 2^k gives the same values as at k = 0 for every k from -30 to 44 on Embree and
/// from -24 to 40 on obvhs (steps of 4 and 8); below, the backends' f32 products underflow.
pub const MIN_MAGNITUDE: f32 = 1.0 / (1u64 << 28) as f32;

/// The greatest magnitude of a mesh's coordinates that gives the same bytes as at unit scale:
/// 2^40 (measured as [`MIN_MAGNITUDE`] is; above 2^44 the backends' f32 products overflow).
pub const MAX_MAGNITUDE: f32 = (1u64 << 40) as f32;

/// The power of two that brings `magnitude` into [1, 2): edges multiplied by it give cross
/// products of size about 1 at any scale, and since multiplying by a power of two is exact,
/// the normals they give have the same bits at every scale (no overflow at 2^40, no underflow
/// at 2^-40) and the same bits as unscaled arithmetic wherever that neither overflows nor
/// underflows.
pub fn unit_scale(magnitude: f32) -> f32 {
    let exponent = ((magnitude.to_bits() >> 23) & 0xff) as i32 - 127;
    f32::from_bits(((127 - exponent.clamp(-126, 126)) as u32) << 23)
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
        let magnitude = positions
            .iter()
            .fold(0.0f32, |m, p| m.max(p.abs().max_element()));
        let scale = unit_scale(magnitude);
        for tri in triangles {
            if tri.iter().any(|&i| i as usize >= positions.len()) {
                skipped += 1;
                continue;
            }
            let [a, b, c] = tri.map(|i| positions[i as usize]);
            let cross = ((b - a) * scale).cross((c - a) * scale);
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
            scale,
            positions: flat,
            indices,
            face_normals,
            vertex_normals,
            uvs: None,
            bounds,
            skipped_degenerate: skipped,
            contacts: OnceLock::new(),
            objects: None,
        }
    }

    /// This mesh with per-vertex texture coordinates (one per position, OBJ convention: u to
    /// the right, v up). A list of the wrong length is dropped, as vertex normals are.
    pub fn with_uvs(mut self, uvs: Vec<Vec2>) -> Self {
        self.uvs = (uvs.len() == self.num_vertices()).then_some(uvs);
        self
    }

    /// This mesh with the object (an OBJ `o`/`g` object, a glTF node) each vertex belongs to,
    /// one id per position; a triangle belongs to its first corner's object (the loaders give
    /// each object its own vertices). A list of the wrong length is dropped.
    pub fn with_vertex_objects(mut self, objects: Vec<u32>) -> Self {
        self.objects = (objects.len() == self.num_vertices()).then(|| {
            self.indices
                .iter()
                .map(|t| objects[t[0] as usize])
                .collect()
        });
        self
    }

    /// The object of each triangle, where the loader recorded objects (else the whole mesh is
    /// one object, 0).
    pub fn triangle_objects(&self) -> Option<&[u32]> {
        self.objects.as_deref()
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

    /// Every triangle's face normal, in triangle order (see [`TriangleMesh::face_normal`]).
    pub fn face_normals(&self) -> &[Vec3] {
        &self.face_normals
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

    /// Why the mesh's coordinates are out of the range where results are scale invariant
    /// ([`MIN_MAGNITUDE`] to [`MAX_MAGNITUDE`]), if they are.
    pub fn scale_error(&self) -> Option<String> {
        let m = self.bounds.magnitude();
        (!(MIN_MAGNITUDE..=MAX_MAGNITUDE).contains(&m)).then(|| {
            format!(
                "coordinates up to {m:e} in size: obscurance needs the largest between 2^-28 \
                 ({MIN_MAGNITUDE:e}) and 2^40 ({MAX_MAGNITUDE:e}); rescale the mesh (other units)"
            )
        })
    }

    /// The power of two that brings the largest coordinate magnitude into [1, 2)
    /// ([`unit_scale`]): what edges are multiplied by before cross products.
    pub fn unit_scale(&self) -> f32 {
        self.scale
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
            + self.objects.as_ref().map_or(0, |o| o.len() * 4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_scales_are_powers_of_two_into_one_to_two() {
        for m in [1.0f32, 1.5, 3.0, 1e-9, 7e11, 0.75] {
            let s = unit_scale(m);
            assert_eq!(s.to_bits() & 0x7f_ffff, 0, "{m}");
            assert!((1.0..2.0).contains(&(m * s)), "{m}: {s}");
        }
    }

    #[test]
    fn face_normals_have_the_same_bits_at_every_scale() {
        // A thin, tilted triangle: its f32 cross product underflows at 2^-32 and its squared
        // length overflows at 2^36 without the unit scale.
        let p = [
            Vec3::new(0.1, 0.2, 0.3),
            Vec3::new(0.9, 0.25, 0.31),
            Vec3::new(0.5, 0.9, 0.1),
        ];
        let at = |k: i32| {
            let s = 2f32.powi(k);
            let mesh = TriangleMesh::new(p.iter().map(|&v| v * s).collect(), vec![[0, 1, 2]], None);
            assert_eq!(mesh.num_triangles(), 1, "2^{k}");
            mesh.face_normal(0).to_array().map(f32::to_bits)
        };
        let unit = at(0);
        for k in [-40, -32, -28, 20, 36, 44] {
            assert_eq!(at(k), unit, "2^{k}");
        }
        let tiny = TriangleMesh::new(
            p.iter().map(|&v| v * 2f32.powi(-30)).collect(),
            vec![[0, 1, 2]],
            None,
        );
        assert!(tiny.scale_error().is_some());
        let huge = TriangleMesh::new(
            p.iter().map(|&v| v * 2f32.powi(42)).collect(),
            vec![[0, 1, 2]],
            None,
        );
        assert!(huge.scale_error().is_some());
        let fine = TriangleMesh::new(p.to_vec(), vec![[0, 1, 2]], None);
        assert_eq!(fine.scale_error(), None);
    }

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
