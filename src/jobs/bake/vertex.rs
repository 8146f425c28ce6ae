//! The per-vertex bake's points: every vertex of the mesh that a triangle uses, with its smooth
//! normal.
//!
//! "Per vertex" means per vertex of the loaded mesh. The OBJ loader (one vertex per distinct
//! `v/vt/vn` corner of each object) splits an OBJ vertex wherever its corners carry different
//! normals or texture coordinates, so one OBJ position can be several mesh vertices; they are
//! *welded by position* (identical coordinates, −0 counted as +0), so the copies along a UV
//! seam get the same smooth normal and the same value, bit for bit, and the seam does not
//! show.
//!
//! - The **geometric normal** of a vertex is the area-weighted average of the normals of all
//!   triangles around its position (the sum of their unnormalised cross products).
//! - **Both sides of a sheet.** Where a triangle at the position faces opposite to the
//!   position's first triangle (to within about 0.08°: a double-sided card modelled as a face
//!   and its reversed copy), the position has two sides: the triangles facing the first one's way
//!   and those facing away. A vertex takes the side of its own first triangle and averages
//!   that side's triangles only, so each copy of a card gets its own hemisphere however the two
//!   copies are triangulated, and a vertex both sides share gets its first triangle's side.
//! - Where a sum cancels all the same, the vertex's own triangles are used, and where those
//!   cancel too, its first triangle's normal.
//! - The **hemisphere axis** ([`NormalsKind`]) is the mesh file's normal where it has them,
//!   else the geometric normal; with [`NormalsKind::Smooth`] always the geometric normal (for
//!   meshes exported with flat normals).
//! - **Rays leave** along the geometric normal (offset by [`spawn::SpawnRule::origin`]): at a
//!   concave corner it points into the corner, so the origin lies in front of every adjacent
//!   face and no ray can pass through one of them; offsetting along one face's normal instead
//!   would put the origin on the plane of the neighbouring faces. Where the file's normal faces
//!   away from the geometric one, rays leave along the file's normal.
//! - **Random numbers** are keyed by the welded position (a hash of its bits at the mesh's unit
//!   scale), not the vertex index, so every copy of a position, and the same position in a
//!   mesh exported another way (flat, or with its vertices in another order) or scaled by a
//!   power of two, gets the same numbers.
//! - **Each copy is traced once**: copies with the same position, axis and leave direction
//!   (bit for bit) are one work item, stored under the lowest of their indices, whose value
//!   [`VertexNormals::copy_values`] gives every copy. Copies whose axes differ (a hard edge in
//!   the file's normals) are items of their own, with the same random numbers.
//! - Vertices that no triangle uses are not baked: they get value 0 and are counted.

use glam::Vec3;

use super::WorkList;
use crate::estimator::SurfacePoint;
use crate::film::AdaptiveMaps;
use crate::geom::spawn::{self, OwnSurface};
use crate::hash::fnv1a64;
use crate::scene::TriangleMesh;

/// Which normal a per-vertex bake takes as the hemisphere axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum NormalsKind {
    /// The mesh file's vertex normals where it has them, else the welded geometric normal.
    #[default]
    Mesh,
    /// The welded geometric normal (area-weighted over every triangle at the position), the
    /// file's normals ignored: for meshes exported with flat (per-face) normals.
    Smooth,
}

impl NormalsKind {
    /// The name, as the command line and the provenance spell it.
    pub fn name(self) -> &'static str {
        match self {
            NormalsKind::Mesh => "mesh",
            NormalsKind::Smooth => "smooth",
        }
    }
}

/// The normals of a per-vertex bake.
#[derive(Clone, Debug, PartialEq)]
pub struct VertexNormals {
    /// The hemisphere axis of each vertex (zero for unused vertices).
    pub n: Vec<Vec3>,
    /// The direction rays leave each vertex along (zero for unused vertices).
    pub leave_dir: Vec<Vec3>,
    /// The key of each vertex's random numbers: a hash of its welded position.
    pub seed: Vec<u64>,
    /// The vertex whose value each vertex takes: the lowest index with the same position, axis
    /// and leave direction (the vertex itself where it is the first).
    pub copy_of: Vec<u32>,
    /// Vertices that no triangle uses.
    pub unused: usize,
}

impl VertexNormals {
    /// Gives every vertex the value of the one it copies ([`VertexNormals::copy_of`]), in a
    /// `values` where only the baked vertices hold theirs (see [`scatter`]).
    pub fn copy_values<T: Copy>(&self, values: &mut [T]) {
        for (i, &from) in self.copy_of.iter().enumerate() {
            // `from <= i`, and `from` copies itself, so one ascending pass is enough.
            if from as usize != i {
                values[i] = values[from as usize];
            }
        }
    }
}

/// Below this fraction of the summed face-normal lengths, a welded normal sum counts as
/// cancelled.
const CANCELLED_FRACTION: f32 = 1e-3;

/// Two triangles at one position face opposite ways, as the two sides of one sheet do, where
/// their unit normals' dot product is at most `-BACK_TO_BACK_COS`: within about 0.08° of
/// opposite, well above the rounding of a reversed copy's normal and below any fold a mesh
/// models (a sum of two normals that close cancels by [`CANCELLED_FRACTION`]).
const BACK_TO_BACK_COS: f32 = 1.0 - 1e-6;

/// The normals of every vertex of `mesh` with the file's normals as the axis where it has them
/// ([`NormalsKind::Mesh`]).
pub fn vertex_normals(mesh: &TriangleMesh) -> VertexNormals {
    vertex_normals_as(mesh, NormalsKind::Mesh)
}

/// The normals of every vertex of `mesh`, the axis chosen by `kind` (see the module docs).
pub fn vertex_normals_as(mesh: &TriangleMesh, kind: NormalsKind) -> VertexNormals {
    let nv = mesh.num_vertices();
    let mut own = vec![Vec3::ZERO; nv];
    let mut own_len = vec![0.0f32; nv];
    // The first triangle using each vertex (`u32::MAX` for unused vertices).
    let mut first = vec![u32::MAX; nv];
    for (t, tri) in mesh.indices().iter().enumerate() {
        let (cross, len) = area_normal(mesh, *tri);
        for &i in tri {
            own[i as usize] += cross;
            own_len[i as usize] += len;
            first[i as usize] = first[i as usize].min(t as u32);
        }
    }
    let key = |i: u32| {
        let p = mesh.vertex(i) + Vec3::ZERO;
        (p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), i)
    };
    let mut order: Vec<u32> = (0..nv as u32).collect();
    order.sort_unstable_by_key(|&i| key(i));
    let scale = mesh.unit_scale();
    let mut ng = vec![Vec3::ZERO; nv];
    let mut seed = vec![0u64; nv];
    // The welded groups: runs of `order` with one position, each in ascending index.
    let mut groups = Vec::new();
    let mut start = 0;
    while start < order.len() {
        let p = mesh.vertex(order[start]) + Vec3::ZERO;
        let mut end = start + 1;
        while end < order.len() && mesh.vertex(order[end]) + Vec3::ZERO == p {
            end += 1;
        }
        let group = &order[start..end];
        // At unit scale (a power of two), so a mesh scaled by one gets the same keys.
        let mut bytes = [0u8; 12];
        for (b, c) in bytes.chunks_exact_mut(4).zip((p * scale).to_array()) {
            b.copy_from_slice(&c.to_le_bytes());
        }
        let position_hash = fnv1a64(&bytes);
        let sum: Vec3 = group.iter().map(|&i| own[i as usize]).sum();
        let total: f32 = group.iter().map(|&i| own_len[i as usize]).sum();
        for &i in group {
            let i = i as usize;
            seed[i] = position_hash;
            ng[i] = if not_cancelled(sum, total) {
                sum.normalize()
            } else if not_cancelled(own[i], own_len[i]) {
                own[i].normalize()
            } else if first[i] != u32::MAX {
                mesh.face_normal(first[i])
            } else {
                Vec3::ZERO
            };
        }
        groups.push(start..end);
        start = end;
    }
    split_sheets(mesh, &order, &groups, &first, &mut ng);
    let mut n = ng.clone();
    let given = mesh.vertex_normals().filter(|_| kind == NormalsKind::Mesh);
    if let Some(given) = given {
        for ((n, ng), g) in n.iter_mut().zip(ng.iter_mut()).zip(given) {
            let len = g.length();
            if *ng != Vec3::ZERO && len > 0.0 && len.is_finite() {
                *n = *g / len;
                *ng = spawn::leave_dir(*ng, *n, spawn::ANY_FRONT);
            }
        }
    }
    let unused = ng.iter().filter(|&&g| g == Vec3::ZERO).count();
    // A copy: a lower index of the same welded group with the same axis and leave direction.
    let bits = |v: Vec3| v.to_array().map(f32::to_bits);
    let mut copy_of: Vec<u32> = (0..nv as u32).collect();
    let mut keyed = Vec::new();
    for group in groups.into_iter().filter(|g| g.len() > 1) {
        keyed.clear();
        keyed.extend(order[group].iter().map(|&i| {
            let k = i as usize;
            (bits(n[k]), bits(ng[k]), i)
        }));
        keyed.sort_unstable();
        for pair in keyed.windows(2) {
            if (pair[0].0, pair[0].1) == (pair[1].0, pair[1].1) {
                copy_of[pair[1].2 as usize] = copy_of[pair[0].2 as usize];
            }
        }
    }
    VertexNormals {
        n,
        leave_dir: ng,
        seed,
        copy_of,
        unused,
    }
}

/// Twice the area of triangle `tri` times its unit normal (the cross product of its edges at
/// the mesh's unit scale, so sums neither overflow nor underflow at any scale), and its length.
fn area_normal(mesh: &TriangleMesh, tri: [u32; 3]) -> (Vec3, f32) {
    let scale = mesh.unit_scale();
    let [a, b, c] = tri.map(|i| mesh.vertex(i));
    let cross = ((b - a) * scale).cross((c - a) * scale);
    (cross, cross.length())
}

/// Whether a normal `sum` of face normals whose lengths add up to `total` does not cancel.
fn not_cancelled(sum: Vec3, total: f32) -> bool {
    total > 0.0 && sum.length() > CANCELLED_FRACTION * total
}

/// Gives the vertices at the positions where a sheet's two sides meet (a triangle facing
/// opposite to the position's first triangle, [`BACK_TO_BACK_COS`]) the normal of their own
/// side: the sum over the position's triangles facing the way the vertex's first triangle
/// faces, relative to the position's first triangle (see the module docs). `groups` are the
/// welded positions as runs of `order`; `first` is each vertex's first triangle. Other
/// positions keep `ng` to the bit.
fn split_sheets(
    mesh: &TriangleMesh,
    order: &[u32],
    groups: &[std::ops::Range<usize>],
    first: &[u32],
    ng: &mut [Vec3],
) {
    let mut group_of = vec![u32::MAX; ng.len()];
    let mut reference = Vec::with_capacity(groups.len());
    for (g, range) in groups.iter().enumerate() {
        let members = &order[range.clone()];
        for &i in members {
            group_of[i as usize] = g as u32;
        }
        let t = members.iter().map(|&i| first[i as usize]).min();
        reference.push(t.filter(|&t| t != u32::MAX).map(|t| mesh.face_normal(t)));
    }
    // Each corner of triangle `t`: its vertex, the vertex's position and the cosine of the
    // triangle's normal with the position's first triangle's.
    let faces = |t: usize| {
        let n = mesh.face_normal(t as u32);
        mesh.indices()[t].map(|i| {
            let g = group_of[i as usize] as usize;
            (i as usize, g, reference[g].map_or(0.0, |r| n.dot(r)))
        })
    };
    let mut sheet = vec![false; groups.len()];
    for t in 0..mesh.num_triangles() {
        for (_, g, cos) in faces(t) {
            sheet[g] |= cos <= -BACK_TO_BACK_COS;
        }
    }
    if !sheet.contains(&true) {
        return;
    }
    // Per vertex of a sheet position: the sums of its triangles facing the reference's way
    // (front) and away (back), and their lengths; a triangle across the reference is on both.
    let mut sides = vec![[(Vec3::ZERO, 0.0f32); 2]; ng.len()];
    for t in 0..mesh.num_triangles() {
        let (cross, len) = area_normal(mesh, mesh.indices()[t]);
        for (i, g, cos) in faces(t) {
            if !sheet[g] {
                continue;
            }
            for (side, on) in sides[i].iter_mut().zip([cos >= 0.0, cos <= 0.0]) {
                if on {
                    side.0 += cross;
                    side.1 += len;
                }
            }
        }
    }
    for (g, range) in groups.iter().enumerate().filter(|&(g, _)| sheet[g]) {
        let members = &order[range.clone()];
        let r = reference[g].expect("a sheet position has a first triangle");
        let sums = [0, 1].map(|side| {
            members.iter().fold((Vec3::ZERO, 0.0), |(s, l), &j| {
                let (sj, lj) = sides[j as usize][side];
                (s + sj, l + lj)
            })
        });
        for &i in members.iter().filter(|&&i| first[i as usize] != u32::MAX) {
            let own_first = mesh.face_normal(first[i as usize]);
            let (sum, total) = sums[usize::from(own_first.dot(r) < 0.0)];
            ng[i as usize] = if not_cancelled(sum, total) {
                sum.normalize()
            } else {
                own_first
            };
        }
    }
}

/// The per-vertex bake's work: one item per used vertex that copies no other (see
/// [`VertexNormals::copy_of`]), stored under the vertex index, its point keyed by its welded
/// position.
pub fn vertex_work(mesh: &TriangleMesh, normals: &VertexNormals) -> WorkList {
    let mut work = WorkList {
        points_per_item: 1,
        ..WorkList::default()
    };
    for (i, (&n, &ng)) in normals.n.iter().zip(&normals.leave_dir).enumerate() {
        if ng == Vec3::ZERO || normals.copy_of[i] as usize != i {
            continue;
        }
        work.indices.push(i as u32);
        work.points.push(SurfacePoint {
            id: normals.seed[i],
            p: mesh.vertex(i as u32),
            n,
            leave_dir: ng,
            own: OwnSurface::Corners,
        });
    }
    work
}

/// The value of every vertex from the baked items' values (0 for vertices not baked).
pub fn scatter<T: Copy + Default>(num_vertices: usize, indices: &[u32], values: &[T]) -> Vec<T> {
    let mut out = vec![T::default(); num_vertices];
    for (&i, &v) in indices.iter().zip(values) {
        out[i as usize] = v;
    }
    out
}

/// Every vertex's samples and half-width from the baked vertices' `maps` (in `indices`' order),
/// as [`scatter`] and [`VertexNormals::copy_values`] give the values.
pub fn vertex_maps(
    num_vertices: usize,
    indices: &[u32],
    maps: &AdaptiveMaps,
    normals: &VertexNormals,
) -> AdaptiveMaps {
    let mut samples = scatter(num_vertices, indices, &maps.samples);
    let mut half_width = scatter(num_vertices, indices, &maps.half_width);
    normals.copy_values(&mut samples);
    normals.copy_values(&mut half_width);
    AdaptiveMaps {
        samples,
        half_width,
    }
}

#[cfg(test)]
#[path = "vertex_tests.rs"]
mod seam_tests;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welded_corner_normals_average_the_faces_by_area() {
        // Two triangles meeting at the origin, in the planes z = 0 (area 2) and x = 0 (area
        // 0.5), with the origin duplicated as a seam would duplicate it.
        let p = vec![
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::ZERO,
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2], [3, 4, 5]], None);
        let normals = vertex_normals(&mesh);
        let expected = Vec3::new(0.5, 0.0, 2.0).normalize();
        assert!((normals.leave_dir[0] - expected).length() < 1e-6);
        assert_eq!(normals.leave_dir[0], normals.leave_dir[3]);
        assert_eq!(normals.n[1], Vec3::Z);
        assert_eq!(normals.unused, 0);
    }

    #[test]
    fn each_side_of_a_double_sided_sheet_gets_its_own_normal() {
        let corners = [
            Vec3::new(-1.0, 0.0, -1.0),
            Vec3::new(-1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, -1.0),
        ];
        // A quad facing +y on its diagonal 0-2, and its reversed copy on the diagonal 1-3 (the
        // corners listed backwards and fanned), on a copy of the vertices: the back side has
        // twice the front's area at corners 1 and 3, which the welded sum followed.
        let mesh = TriangleMesh::new(
            [corners, corners].concat(),
            vec![[0, 1, 2], [0, 2, 3], [7, 6, 5], [7, 5, 4]],
            None,
        );
        let normals = vertex_normals(&mesh);
        assert_eq!(normals.leave_dir[..4], [Vec3::Y; 4]);
        assert_eq!(normals.leave_dir[4..], [Vec3::NEG_Y; 4]);
        assert_eq!(normals.n, normals.leave_dir);
        // On shared vertices the sides cancel at every corner: each vertex takes its first
        // triangle's side, and none is left out.
        let mesh = TriangleMesh::new(
            corners.to_vec(),
            vec![[0, 1, 2], [0, 2, 3], [0, 2, 1], [0, 3, 2]],
            None,
        );
        let normals = vertex_normals(&mesh);
        assert_eq!(normals.leave_dir, [Vec3::Y; 4]);
        assert_eq!(normals.unused, 0);
    }

    #[test]
    fn obj_normals_are_the_axis_and_unused_vertices_are_skipped() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ONE];
        let given = vec![
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(0.0, 0.6, 0.8),
            Vec3::Z,
            Vec3::Z,
        ];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2]], Some(given));
        let normals = vertex_normals(&mesh);
        assert_eq!(normals.n[0], Vec3::Z);
        assert_eq!(normals.n[1], Vec3::new(0.0, 0.6, 0.8));
        assert_eq!(normals.leave_dir[1], Vec3::Z);
        assert_eq!(normals.unused, 1);
        let work = vertex_work(&mesh, &normals);
        assert_eq!(work.indices, vec![0, 1, 2]);
        assert_eq!(
            scatter(4, &work.indices, &[0.5, 0.25, 1.0]),
            vec![0.5, 0.25, 1.0, 0.0]
        );
    }
}
