//! Brute-force reference backend: every ray is tested against every triangle with the shared
//! [`intersect_triangle`]. Linear in the triangle count, so only for small scenes: it is the
//! reference the other backends are tested against.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use super::triangle::intersect_triangle;
use super::{BackendConfig, BackendInfo, Hit, RayBackend};
use crate::geom::Ray;
use crate::scene::TriangleMesh;

/// Tests each ray against every triangle of the mesh, in mesh order.
#[derive(Clone, Debug)]
pub struct BruteForceBackend {
    triangles: Vec<[Vec3; 3]>,
    build_secs: f64,
}

impl BruteForceBackend {
    /// Copies the mesh's triangle corners. `config` is accepted for symmetry with the other
    /// backends; there is nothing to build in parallel.
    pub fn new(mesh: Arc<TriangleMesh>, config: &BackendConfig) -> crate::Result<Self> {
        let _ = config;
        let start = Instant::now();
        let triangles = (0..mesh.num_triangles() as u32)
            .map(|t| mesh.triangle(t))
            .collect();
        Ok(BruteForceBackend {
            triangles,
            build_secs: start.elapsed().as_secs_f64(),
        })
    }
}

impl RayBackend for BruteForceBackend {
    fn name(&self) -> &'static str {
        "brute"
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.triangles
            .iter()
            .any(|&[a, b, c]| intersect_triangle(ray, a, b, c).is_some())
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    fn nearest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for (prim_id, &[a, b, c]) in self.triangles.iter().enumerate() {
            if let Some((t, b1, b2)) = intersect_triangle(ray, a, b, c)
                && best.is_none_or(|h| t < h.t)
            {
                best = Some(Hit {
                    t,
                    prim_id: prim_id as u32,
                    b1,
                    b2,
                });
            }
        }
        best
    }

    fn info(&self) -> BackendInfo {
        BackendInfo {
            name: "brute",
            version: None,
            isa: None,
            build_secs: self.build_secs,
            memory_bytes: Some(self.triangles.len() * std::mem::size_of::<[Vec3; 3]>()),
            robust: false,
        }
    }
}

/// Random scenes and rays shared by the backends' unit tests.
#[cfg(test)]
pub(crate) mod tests {
    use rand::rngs::StdRng;
    use rand::{RngExt, SeedableRng};

    use super::*;
    use crate::geom::RayStream;

    /// A point uniformly distributed in the cube `[-1, 1]³`.
    fn random_point(rng: &mut StdRng) -> Vec3 {
        Vec3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
    }

    /// A random unit direction (rejection sampling in the unit ball).
    fn random_dir(rng: &mut StdRng) -> Vec3 {
        loop {
            let v = random_point(rng);
            let len2 = v.length_squared();
            if len2 > 1e-4 && len2 <= 1.0 {
                return v / len2.sqrt();
            }
        }
    }

    /// A soup of `n` random triangles of size about 0.5 in `[-1, 1]³`, scaled by `scale`.
    pub(crate) fn random_soup(n: usize, seed: u64, scale: f32) -> TriangleMesh {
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

    /// `n` rays from points in `[-1.2, 1.2]³` in random directions, all scaled by `scale`. A
    /// third have a positive `t_min`, a third a finite `t_max`.
    pub(crate) fn random_rays(n: usize, seed: u64, scale: f32) -> Vec<Ray> {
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

    /// One triangle in the plane z = 0 with corners (0,0), (1,0), (0,1).
    pub(crate) fn unit_triangle() -> Arc<TriangleMesh> {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        Arc::new(TriangleMesh::new(p, vec![[0, 1, 2]], None))
    }

    #[test]
    fn single_triangle_hit_miss_and_interval() {
        let b = BruteForceBackend::new(unit_triangle(), &BackendConfig::default()).unwrap();
        let down = Ray::new(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
        let hit = b.nearest_hit(&down).unwrap();
        assert_eq!((hit.t, hit.prim_id, hit.b1, hit.b2), (2.0, 0, 0.25, 0.5));
        assert!(b.occluded(&down));
        let outside = Ray::new(Vec3::new(0.75, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
        assert_eq!(b.nearest_hit(&outside), None);
        assert!(!b.occluded(&outside));
        let short = Ray { t_max: 1.9, ..down };
        assert!(b.nearest_hit(&short).is_none() && !b.occluded(&short));
        let exact = Ray { t_max: 2.0, ..down };
        assert!(b.occluded(&exact));
        let late = Ray { t_min: 2.1, ..down };
        assert!(b.nearest_hit(&late).is_none() && !b.occluded(&late));
    }

    /// Triangles 0 and 2 coincide in the plane z = 0; triangle 1 is above them at z = 1.
    pub(crate) fn stacked_triangles() -> Arc<TriangleMesh> {
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        let p = vec![Vec3::ZERO, x, y, z, x + z, y + z];
        let tris = vec![[0, 1, 2], [3, 4, 5], [0, 1, 2]];
        Arc::new(TriangleMesh::new(p, tris, None))
    }

    /// On [`stacked_triangles`], the nearest hit from above is the upper triangle, and from
    /// below the tie between the two coincident lower ones goes to the lower id.
    pub(crate) fn assert_stacked_nearest_and_ties(b: &impl RayBackend) {
        let down = Ray::new(Vec3::new(0.2, 0.2, 3.0), -Vec3::Z, f32::INFINITY);
        assert_eq!(b.nearest_hit(&down).unwrap().prim_id, 1);
        let up = Ray::new(Vec3::new(0.2, 0.2, -3.0), Vec3::Z, f32::INFINITY);
        let hit = b.nearest_hit(&up).unwrap();
        assert_eq!((hit.t, hit.prim_id), (3.0, 0));
    }

    #[test]
    fn nearest_of_stacked_triangles_and_ties_go_to_the_lowest_id() {
        let b = BruteForceBackend::new(stacked_triangles(), &BackendConfig::default()).unwrap();
        assert_stacked_nearest_and_ties(&b);
    }

    #[test]
    fn stream_methods_match_scalar_ones() {
        let mesh = Arc::new(random_soup(300, 1, 1.0));
        let b = BruteForceBackend::new(mesh, &BackendConfig::default()).unwrap();
        let rays = stream_rays(300, 2, 1.0);
        let hits = rays.iter().filter(|r| b.occluded(r)).count();
        assert!(
            hits > 30 && hits < 270,
            "{hits} hits: the test scene is degenerate"
        );
        assert_streams_match_scalar(&b, &rays);
    }

    /// [`random_rays`] starting at `t = 0`, as stream rays do.
    pub(crate) fn stream_rays(n: usize, seed: u64, scale: f32) -> Vec<Ray> {
        random_rays(n, seed, scale)
            .into_iter()
            .map(|r| Ray { t_min: 0.0, ..r })
            .collect()
    }

    /// Checks that `b`'s stream queries equal its scalar ones bit for bit on `rays` (which
    /// start at `t = 0`), in streams of several lengths so that packet backends see partial
    /// packets.
    pub(crate) fn assert_streams_match_scalar(b: &impl RayBackend, rays: &[Ray]) {
        let stream: RayStream = rays.iter().copied().collect();
        let n = rays.len();
        let (mut occ, mut dist, mut hits) = (vec![false; n], vec![0.0; n], vec![None; n]);
        let mut start = 0;
        for size in [1, 3, 16, 17, 64, 100, 5].into_iter().cycle() {
            let end = (start + size).min(n);
            let run = stream.as_slice().sub(start..end);
            b.occluded_stream(run, &mut occ[start..end]);
            b.nearest_distance_stream(run, &mut dist[start..end]);
            b.nearest_hit_stream(run, &mut hits[start..end]);
            start = end;
            if start == n {
                break;
            }
        }
        for (i, ray) in rays.iter().enumerate() {
            let hit = b.nearest_hit(ray);
            assert_eq!(occ[i], b.occluded(ray), "ray {i}");
            assert_eq!(occ[i], hit.is_some(), "ray {i}");
            assert_eq!(
                dist[i].to_bits(),
                b.nearest_distance(ray).to_bits(),
                "ray {i}"
            );
            assert_eq!(dist[i], hit.map_or(f32::INFINITY, |h| h.t), "ray {i}");
            assert_eq!(hits[i], hit, "ray {i}");
        }
    }
}
