//! Seams and smooth normals: the copies of a position get the same value bit for bit, and a
//! mesh exported flat, baked with smooth normals, gives the smooth mesh's values.

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use glam::{Vec2, Vec3};

use super::*;
use crate::backend::BackendConfig;
use crate::backend::brute::BruteForceBackend;
use crate::estimator::{EstimatorConfig, Rho};
use crate::jobs::bake::bake_items;
use crate::sampling::HaltonSampler;

/// The corners of each face of the unit cube (lifted 0.1 above the floor), outward winding.
const FACES: [[usize; 4]; 6] = [
    [0, 2, 3, 1],
    [4, 5, 7, 6],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 4, 6, 2],
    [1, 3, 7, 5],
];

fn corner(i: usize) -> Vec3 {
    Vec3::new(
        (i & 1) as f32,
        (i >> 1 & 1) as f32,
        (i >> 2 & 1) as f32 + 0.1,
    )
}

/// A floor quad under the cube, with its vertex index base `at`.
fn floor(at: u32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let p = [(-2.0, -2.0), (3.0, -2.0), (3.0, 3.0), (-2.0, 3.0)]
        .map(|(x, y)| Vec3::new(x, y, 0.0))
        .to_vec();
    (p, vec![[at, at + 1, at + 2], [at, at + 2, at + 3]])
}

fn quads(q: [u32; 4]) -> [[u32; 3]; 2] {
    [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
}

/// The cube with one vertex per corner, no normals, on the floor.
fn smooth_cube() -> TriangleMesh {
    let mut p: Vec<Vec3> = (0..8).map(corner).collect();
    let mut tris: Vec<[u32; 3]> = FACES
        .iter()
        .flat_map(|f| quads(f.map(|i| i as u32)))
        .collect();
    let (fp, ft) = floor(8);
    p.extend(fp);
    tris.extend(ft);
    TriangleMesh::new(p, tris, None)
}

/// The cube with four vertices per face, listed last face first: with each face's own UVs
/// (a seam along every edge) or with the face normal on each copy (exported flat).
fn split_cube(flat: bool) -> TriangleMesh {
    let (mut p, mut n, mut uv, mut tris) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for (f, face) in FACES.iter().enumerate().rev() {
        let at = p.len() as u32;
        let c = face.map(corner);
        let normal = (c[1] - c[0]).cross(c[2] - c[0]).normalize();
        for (k, &q) in c.iter().enumerate() {
            p.push(q);
            n.push(normal);
            uv.push(Vec2::new(
                (f as f32 + [0.0, 1.0, 1.0, 0.0][k]) / 6.0,
                [0.0, 0.0, 1.0, 1.0][k],
            ));
        }
        tris.extend(quads([at, at + 1, at + 2, at + 3]));
    }
    let (fp, ft) = floor(p.len() as u32);
    n.extend([Vec3::Z; 4]);
    uv.extend([Vec2::ZERO, Vec2::X, Vec2::ONE, Vec2::Y]);
    p.extend(fp);
    tris.extend(ft);
    let mesh = TriangleMesh::new(p, tris, flat.then_some(n));
    if flat { mesh } else { mesh.with_uvs(uv) }
}

/// Every vertex's value and the number of items traced.
fn bake(mesh: TriangleMesh, kind: NormalsKind) -> (Vec<f32>, usize) {
    let mesh = Arc::new(mesh);
    let normals = vertex_normals_as(&mesh, kind);
    let work = vertex_work(&mesh, &normals);
    let backend = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
    let sampler = HaltonSampler::new(16, 3, Default::default());
    let config = EstimatorConfig::new(Rho::Step, 1.5).unwrap();
    let cancel = AtomicBool::new(false);
    let quiet = |_, _| {};
    let values = bake_items(&backend, &mesh, &sampler, config, &work, &quiet, &cancel).unwrap();
    let mut all = scatter(mesh.num_vertices(), &work.indices, &values);
    normals.copy_values(&mut all);
    (all, work.len())
}

/// Each position's value (bits), checking that every copy of it has the same bits.
fn by_position(mesh: &TriangleMesh, values: &[f32]) -> HashMap<[u32; 3], u32> {
    let mut seen = HashMap::new();
    for (i, v) in values.iter().enumerate() {
        let key = mesh.vertex(i as u32).to_array().map(f32::to_bits);
        let first = *seen.entry(key).or_insert(v.to_bits());
        assert_eq!(first, v.to_bits(), "vertex {i}: a copy of {key:?} differs");
    }
    seen
}

#[test]
fn copies_along_uv_seams_are_bit_identical_and_traced_once() {
    let (values, items) = bake(split_cube(false), NormalsKind::Mesh);
    assert_eq!(items, 12, "8 corners and 4 floor vertices");
    let seams = by_position(&split_cube(false), &values);
    assert!(
        values.iter().any(|&v| v < 0.99),
        "the floor occludes: {values:?}"
    );
    // Seeded by position, the seamed cube has the values of the cube without seams.
    let (smooth, _) = bake(smooth_cube(), NormalsKind::Mesh);
    assert_eq!(seams, by_position(&smooth_cube(), &smooth));
}

#[test]
fn flat_normals_keep_their_axes_and_smooth_gives_the_smooth_meshs_values() {
    let mesh = split_cube(true);
    let normals = vertex_normals_as(&mesh, NormalsKind::Mesh);
    // A hard edge: every copy traced along its own face's normal, with its position's seed.
    assert_eq!(vertex_work(&mesh, &normals).len(), 28);
    let seeds = vertex_normals_as(&smooth_cube(), NormalsKind::Mesh).seed;
    for (i, s) in normals.seed.iter().enumerate() {
        let p = mesh.vertex(i as u32);
        let j = (0..12).find(|&j| smooth_cube().vertex(j) == p).unwrap();
        assert_eq!(*s, seeds[j as usize], "vertex {i}");
    }
    let (flat, items) = bake(split_cube(true), NormalsKind::Smooth);
    assert_eq!(items, 12);
    let (smooth, _) = bake(smooth_cube(), NormalsKind::Mesh);
    assert_eq!(
        by_position(&split_cube(true), &flat),
        by_position(&smooth_cube(), &smooth)
    );
}
