//! Fixtures for the tests and benchmarks, once: random triangle soups, boxes, a quad and an
//! icosphere; random points and directions; ray sets (through a scene's volume, and spawned
//! off its surface as the estimator spawns them); and the backend checks that several test
//! suites share.

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use crate::backend::RayBackend;
use crate::estimator::SurfacePoint;
use crate::geom::{Frame, Ray, RayStream};
use crate::sampling::HemisphereSampler;
use crate::sampling::warp::sample_cosine_hemisphere;
use crate::scene::TriangleMesh;

/// The corner indices (bit 0: x, bit 1: y, bit 2: z) of a box's six faces, counter-clockwise
/// seen from outside.
const BOX_FACES: [[u32; 4]; 6] = [
    [0, 4, 6, 2],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 2, 3, 1],
    [4, 5, 7, 6],
];

/// A point uniformly distributed in the cube `[-1, 1]³`.
pub fn random_point(rng: &mut StdRng) -> Vec3 {
    Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
}

/// A uniformly distributed unit direction (rejection sampling in the unit ball).
pub fn random_dir(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = random_point(rng);
        let len2 = v.length_squared();
        if len2 > 1e-4 && len2 <= 1.0 {
            return v / len2.sqrt();
        }
    }
}

/// A soup of `n` random triangles of size about 0.5 with corners in `[-1.3, 1.3]³`, scaled by
/// `scale`.
pub fn random_soup(n: usize, seed: u64, scale: f32) -> TriangleMesh {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut positions = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let centre = random_point(&mut rng);
        for _ in 0..3 {
            positions.push((centre + 0.3 * random_point(&mut rng)) * scale);
        }
    }
    let triangles = (0..n as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    TriangleMesh::new(positions, triangles, None)
}

/// Axis-aligned boxes `(min, max)` as one mesh of 12 triangles per box, normals outward.
pub fn boxes(bounds: &[(Vec3, Vec3)]) -> TriangleMesh {
    let mut positions = Vec::with_capacity(8 * bounds.len());
    let mut triangles = Vec::with_capacity(12 * bounds.len());
    for &(min, max) in bounds {
        let base = positions.len() as u32;
        for k in 0..8u32 {
            let pick = |bit: u32, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
            positions.push(Vec3::new(
                pick(1, min.x, max.x),
                pick(2, min.y, max.y),
                pick(4, min.z, max.z),
            ));
        }
        for [a, b, c, d] in BOX_FACES {
            triangles.push([base + a, base + b, base + c]);
            triangles.push([base + a, base + c, base + d]);
        }
    }
    TriangleMesh::new(positions, triangles, None)
}

/// A square in the plane z = centre.z, centred at `centre`, of half-size `half`, facing -z
/// and +z alike (backends hit both sides).
pub fn quad(centre: Vec3, half: f32) -> TriangleMesh {
    let p = [
        centre + Vec3::new(-half, -half, 0.0),
        centre + Vec3::new(half, -half, 0.0),
        centre + Vec3::new(half, half, 0.0),
        centre + Vec3::new(-half, half, 0.0),
    ];
    TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]], None)
}

/// The 12 vertices of a unit icosahedron, and its 20 faces, normals outward.
fn icosahedron() -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let t = (1.0 + 5.0f32.sqrt()) / 2.0;
    let verts = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let faces = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    (verts, faces)
}

/// An icosphere of radius `r` about the origin, subdivided `level` times (20·4^level
/// triangles), vertices exactly on the sphere, normals outward.
pub fn icosphere(r: f32, level: u32) -> TriangleMesh {
    let (mut verts, mut faces) = icosahedron();
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, verts: &mut Vec<Vec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                verts.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut verts);
            let bc = mid(b, c, &mut verts);
            let ca = mid(c, a, &mut verts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = verts.into_iter().map(|v| v * r).collect();
    TriangleMesh::new(verts, faces, None)
}

/// One triangle in the plane z = 0 with corners (0,0), (1,0), (0,1).
pub fn unit_triangle() -> Arc<TriangleMesh> {
    let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
    Arc::new(TriangleMesh::new(p, vec![[0, 1, 2]], None))
}

/// Triangles 0 and 2 coincide in the plane z = 0; triangle 1 is above them at z = 1.
pub fn stacked_triangles() -> Arc<TriangleMesh> {
    let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
    let p = vec![Vec3::ZERO, x, y, z, x + z, y + z];
    let tris = vec![[0, 1, 2], [3, 4, 5], [0, 1, 2]];
    Arc::new(TriangleMesh::new(p, tris, None))
}

/// `n` rays from points in `[-1.2, 1.2]³` in random directions, all scaled by `scale`: a
/// third have a positive `t_min`, a third a finite `t_max`.
pub fn random_rays(n: usize, seed: u64, scale: f32) -> Vec<Ray> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..n)
        .map(|i| {
            let mut ray = Ray::new(
                1.2 * random_point(&mut rng) * scale,
                random_dir(&mut rng),
                f32::INFINITY,
            );
            match i % 3 {
                1 => ray.t_min = rng.random_range(0.0..0.5) * scale,
                2 => ray.t_max = rng.random_range(0.1..1.5) * scale,
                _ => {}
            }
            ray
        })
        .collect()
}

/// [`random_rays`] starting at `t = 0`, as stream rays do.
pub fn stream_rays(n: usize, seed: u64, scale: f32) -> Vec<Ray> {
    random_rays(n, seed, scale)
        .into_iter()
        .map(|r| Ray { t_min: 0.0, ..r })
        .collect()
}

/// `points × per_point` cosine-distributed rays out to `t_max`, from points uniformly
/// distributed on uniformly chosen triangles of `mesh`, point after point, each point's rays
/// leaving from the front and back of the surface in turn, spawned as the estimator spawns
/// them.
pub fn surface_rays(
    mesh: &TriangleMesh,
    points: usize,
    per_point: usize,
    t_max: f32,
    seed: u64,
) -> Vec<Ray> {
    let mut rng = StdRng::seed_from_u64(seed);
    let n = mesh.num_triangles() as u32;
    let mut rays = Vec::with_capacity(points * per_point);
    for point in 0..points {
        let t = rng.random_range(0..n);
        let [a, b, c] = mesh.triangle(t);
        let (mut u, mut v) = (rng.random::<f32>(), rng.random::<f32>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let side = if point % 2 == 0 { 1.0 } else { -1.0 };
        let leave_dir = side * mesh.face_normal(t);
        let origin = mesh
            .spawn_rule()
            .origin(a + u * (b - a) + v * (c - a), leave_dir);
        let frame = Frame::from_normal(leave_dir);
        for _ in 0..per_point {
            let u = Vec2::new(rng.random(), rng.random());
            let dir = frame.to_world(sample_cosine_hemisphere(u)).normalize();
            rays.push(Ray::new(origin, dir, t_max));
        }
    }
    rays
}

/// The rays the estimator traces for `points` with `sampler` (point-major), as plain rays:
/// origins by the spawn rule moved off contacts, as the jobs' estimators do.
pub fn estimator_rays<S: HemisphereSampler>(
    sampler: &S,
    mesh: &TriangleMesh,
    points: &[SurfacePoint],
    max_distance: f32,
) -> Vec<Ray> {
    let spp = sampler.samples_per_point() as usize;
    let mut us = vec![Vec2::ZERO; spp];
    let mut rays = Vec::with_capacity(points.len() * spp);
    let mut near = Vec::new();
    for pt in points {
        let frame = Frame::from_normal(pt.n);
        let (spawn, contacts) = (mesh.spawn_rule(), mesh.contacts());
        let origin = contacts.origin(mesh, spawn, pt.p, pt.leave_dir, pt.own, &mut near);
        sampler.fill(pt.id, 0, &mut us);
        rays.extend(us.iter().map(|&u| {
            Ray::new(
                origin,
                frame.to_world(sample_cosine_hemisphere(u)),
                max_distance,
            )
        }));
    }
    rays
}

/// On [`stacked_triangles`], the nearest hit from above is the upper triangle, and from below
/// the tie between the two coincident lower ones goes to the lower id.
pub fn assert_stacked_nearest_and_ties(b: &impl RayBackend) {
    let down = Ray::new(Vec3::new(0.2, 0.2, 3.0), -Vec3::Z, f32::INFINITY);
    assert_eq!(b.nearest_hit(&down).map(|h| h.prim_id), Some(1));
    let up = Ray::new(Vec3::new(0.2, 0.2, -3.0), Vec3::Z, f32::INFINITY);
    assert_eq!(b.nearest_hit(&up).map(|h| (h.t, h.prim_id)), Some((3.0, 0)));
}

/// Checks that `b`'s stream queries equal its scalar ones bit for bit on `rays` moved to start
/// at `t = 0` (as stream rays do), traced in streams of several lengths so that packet
/// backends see partial packets. `label` names the case in failures.
pub fn assert_streams_match_scalar(b: &impl RayBackend, rays: &[Ray], label: &str) {
    let rays: Vec<Ray> = rays.iter().map(|&r| Ray { t_min: 0.0, ..r }).collect();
    let stream: RayStream = rays.iter().copied().collect();
    let n = rays.len();
    let (mut occ, mut dist, mut hits) = (vec![false; n], vec![0.0; n], vec![None; n]);
    let mut start = 0;
    for size in [1, 3, 16, 17, 64, 100, 5].into_iter().cycle() {
        if start == n {
            break;
        }
        let end = (start + size).min(n);
        let run = stream.as_slice().sub(start..end);
        b.occluded_stream(run, &mut occ[start..end]);
        b.nearest_distance_stream(run, &mut dist[start..end]);
        b.nearest_hit_stream(run, &mut hits[start..end]);
        start = end;
    }
    for (i, ray) in rays.iter().enumerate() {
        let hit = b.nearest_hit(ray);
        assert_eq!(occ[i], b.occluded(ray), "{label}: ray {i}");
        assert_eq!(occ[i], hit.is_some(), "{label}: ray {i}");
        assert_eq!(
            dist[i].to_bits(),
            b.nearest_distance(ray).to_bits(),
            "{label}: ray {i}"
        );
        assert_eq!(
            dist[i],
            hit.map_or(f32::INFINITY, |h| h.t),
            "{label}: ray {i}"
        );
        assert_eq!(hits[i], hit, "{label}: ray {i}");
    }
}
