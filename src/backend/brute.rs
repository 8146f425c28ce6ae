//! Brute-force reference backend: every ray is tested against every triangle with the shared
//! [`intersect_triangle`]. Linear in the triangle count, so only for small scenes: it is the
//! reference the other backends are tested against.

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use super::api::{BackendConfig, BackendInfo, Hit, RayBackend};
use super::triangle::{intersect_triangle, is_back_side};
use crate::geom::Ray;
use crate::scene::TriangleMesh;

/// Tests each ray against every triangle of the mesh, in mesh order.
#[derive(Clone, Debug)]
pub struct BruteForceBackend {
    triangles: Vec<[Vec3; 3]>,
    /// Each triangle's face normal where back sides are ignored, else empty.
    back_normals: Vec<Vec3>,
    build_secs: f64,
}

impl BruteForceBackend {
    /// Copies the mesh's triangle corners (and face normals, where `config` ignores back
    /// sides); there is nothing to build in parallel.
    pub fn new(mesh: Arc<TriangleMesh>, config: &BackendConfig) -> crate::Result<Self> {
        let start = Instant::now();
        let triangles = (0..mesh.num_triangles() as u32)
            .map(|t| mesh.triangle(t))
            .collect();
        let back_normals = match config.ignore_backfaces {
            true => mesh.face_normals().to_vec(),
            false => Vec::new(),
        };
        Ok(BruteForceBackend {
            triangles,
            back_normals,
            build_secs: start.elapsed().as_secs_f64(),
        })
    }

    /// Whether a hit on triangle `prim` counts for `ray`.
    fn counts(&self, ray: &Ray, prim: usize) -> bool {
        self.back_normals
            .get(prim)
            .is_none_or(|&n| !is_back_side(n, ray.dir))
    }
}

impl RayBackend for BruteForceBackend {
    fn name(&self) -> &'static str {
        "brute"
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.triangles.iter().enumerate().any(|(prim, &[a, b, c])| {
            intersect_triangle(ray, a, b, c).is_some() && self.counts(ray, prim)
        })
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    fn nearest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut best: Option<Hit> = None;
        for (prim_id, &[a, b, c]) in self.triangles.iter().enumerate() {
            if let Some((t, b1, b2)) = intersect_triangle(ray, a, b, c)
                && best.is_none_or(|h| t < h.t)
                && self.counts(ray, prim_id)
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
            ignore_backfaces: !self.back_normals.is_empty(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::internals::testing::{
        assert_stacked_nearest_and_ties, assert_streams_match_scalar, random_soup,
        stacked_triangles, stream_rays, unit_triangle,
    };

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
        // A scene every ray hits, or none does, would not exercise both answers: the soup
        // fills the rays' cube sparsely, so somewhere near half the rays hit.
        assert!(
            hits > 30 && hits < 270,
            "{hits} hits: the test scene is degenerate"
        );
        assert_streams_match_scalar(&b, &rays, "brute");
    }
}
