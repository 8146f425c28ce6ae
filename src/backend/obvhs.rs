//! The pure-Rust backend: obvhs 0.4 builds a binary BVH (PLOC with reinsertion, in parallel on
//! rayon), which `bvh8` collapses into an 8-wide BVH with structure-of-arrays child boxes and
//! triangles stored eight at a time as precomputed edges, traversed nearest child first, in
//! AVX2 where the CPU has it (detected at run time) and in portable code elsewhere.
//!
//! Triangles are intersected with the same f32 operations as the shared
//! [`super::intersect_triangle`], against the caller's ray, so hits agree exactly with
//! [`super::brute::BruteForceBackend`]. The BVH only prunes: its node boxes are padded by a
//! few ulps and the distances it prunes with are widened by as much, so rounding in the slab
//! test never culls a triangle the exact test would hit. obvhs's binary BVH is used rather
//! than its compressed wide BVH, whose traversal drops nodes nearer than an absolute
//! t = 1e-4 and so fails on small-scale scenes.
//!
//! The build and traversal choices, and how to measure them, are in `trace_bench` (ignored
//! tests).

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::triangle::Triangle;

use self::bvh8::{Bvh8, TraversalRay};

use super::{BackendConfig, BackendInfo, Hit, RayBackend};
use crate::Error;
use crate::geom::Ray;
use crate::scene::TriangleMesh;

/// The build preset. On the bundled scenes (`trace_bench::presets_on_the_bundled_scenes`,
/// one thread, AO rays with dmax = 1/4 of the diagonal, on a shared 2-core machine) the
/// 4-wide traversal ran: box (9.8k triangles) `medium_build` 0.38 M nearest-hit rays/s,
/// `slow_build` 0.64 M, `very_slow_build` 3.27 M (PLOC alone builds poor trees over the box's
/// coplanar wall grids; reinsertion of every node repairs them); kitchen (484k triangles)
/// 0.73 M, 0.83 M and 1.17 M, building in 0.33, 0.79 and 2.1 s. Leaves of 4 and extra
/// reinsertion passes gained nothing measurable. `preset_bench` has older numbers on two
/// generated 500k-triangle scenes.
const BUILD_PARAMS: BvhBuildParams = BvhBuildParams::very_slow_build();

/// Reinsertion passes over every node run after obvhs's own build (none: see above).
const EXTRA_REINSERTION_PASSES: u32 = 0;

/// Relative slack (2^-20, 8 f32 ulps) by which node boxes are grown and `tmax` widened.
const SLACK_REL: f32 = 1.0 / 1_048_576.0;

/// An obvhs binary BVH with the triangles it indexes.
#[derive(Clone)]
pub struct ObvhsBackend {
    bvh: Bvh8,
    build_secs: f64,
}

impl std::fmt::Debug for ObvhsBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ObvhsBackend")
            .field("bytes", &self.bvh.memory_bytes())
            .field("build_secs", &self.build_secs)
            .finish()
    }
}

impl ObvhsBackend {
    /// Builds the BVH over `mesh`, on a pool of `config.threads` threads where given, else on
    /// the current rayon pool.
    pub fn new(mesh: Arc<TriangleMesh>, config: &BackendConfig) -> crate::Result<Self> {
        Self::with_params(&mesh, config, BUILD_PARAMS, EXTRA_REINSERTION_PASSES)
    }

    fn with_params(
        mesh: &TriangleMesh,
        config: &BackendConfig,
        params: BvhBuildParams,
        extra_passes: u32,
    ) -> crate::Result<Self> {
        let start = Instant::now();
        let bvh2 = padded_bvh2(mesh, config, params, extra_passes)?;
        let bvh = Bvh8::from_bvh2(&bvh2, |t| mesh.triangle(t));
        Ok(ObvhsBackend {
            bvh,
            build_secs: start.elapsed().as_secs_f64(),
        })
    }
}

/// obvhs's binary BVH over `mesh`, built with `params` and `extra_passes` more reinsertion
/// passes, its node boxes padded.
fn padded_bvh2(
    mesh: &TriangleMesh,
    config: &BackendConfig,
    params: BvhBuildParams,
    extra_passes: u32,
) -> crate::Result<Bvh2> {
    let tris: Vec<Triangle> = (0..mesh.num_triangles() as u32)
        .map(|t| {
            let [v0, v1, v2] = mesh.triangle(t).map(Vec3A::from);
            Triangle { v0, v1, v2 }
        })
        .collect();
    let build = || {
        if tris.is_empty() {
            return Bvh2::default();
        }
        let mut bvh = build_bvh2_from_tris(&tris, params, &mut Duration::default());
        for _ in 0..extra_passes {
            ReinsertionOptimizer::default().run(&mut bvh, 1.0, None);
        }
        bvh
    };
    let mut bvh = match config.threads {
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::InvalidConfig(format!("obvhs build thread pool: {e}")))?
            .install(build),
        None => build(),
    };
    bvh.nodes.iter_mut().for_each(pad_node);
    Ok(bvh)
}

/// Grows a node's box by [`SLACK_REL`] of its largest coordinate magnitude on every side.
/// The growth is monotone in the box, so parents still contain their children.
fn pad_node(node: &mut Bvh2Node) {
    let mut aabb = *node.aabb();
    let pad = aabb.min.abs().max(aabb.max.abs()).max_element() * SLACK_REL;
    aabb.min -= pad;
    aabb.max += pad;
    node.set_aabb(aabb);
}

/// `t` plus a few ulps of itself and `slack`: the bound handed to obvhs for pruning.
fn widen(t: f32, slack: f32) -> f32 {
    t + t.abs() * SLACK_REL + slack
}

/// `1 / d`, with zero and tiny components mapped to `±f32::MAX` rather than infinity (so the
/// slab test never computes `0 * ∞`) and without obvhs's clamp of `|d| < ε` to `1 / ε`, which
/// would shrink the slabs of nearly axis-parallel rays.
fn safe_recip(d: f32) -> f32 {
    let r = 1.0 / d;
    if r.is_finite() {
        r
    } else {
        f32::MAX.copysign(d)
    }
}

/// `ray` prepared for [`Bvh4`]: the box test accepts from a little before `t_min` to a
/// widened `t_max`, with the absolute slack for [`widen`] a few ulps of the origin's
/// coordinates, the scale of the rounding error in a computed distance.
fn traversal_ray(ray: &Ray) -> TraversalRay<'_> {
    let slack = ray.origin.abs().max_element() * SLACK_REL + f32::MIN_POSITIVE;
    TraversalRay {
        ray,
        inv: ray.dir.to_array().map(safe_recip),
        t_lo: ray.t_min - ray.t_min.abs() * SLACK_REL - slack,
        t_hi: widen(ray.t_max, slack),
        slack,
    }
}

impl RayBackend for ObvhsBackend {
    const PACKET_WIDTH: usize = 1;

    fn name(&self) -> &'static str {
        "obvhs"
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.bvh
            .with_stack(|stack| self.bvh.occluded(stack, &mut traversal_ray(ray)))
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    fn nearest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.bvh
            .with_stack(|stack| self.bvh.nearest(stack, &mut traversal_ray(ray)))
            .map(|(t, prim_id, b1, b2)| Hit { t, prim_id, b1, b2 })
    }

    fn occluded_batch(&self, rays: &[Ray], out: &mut [bool]) {
        debug_assert_eq!(rays.len(), out.len());
        self.bvh.occluded_batch(rays, out);
    }

    fn nearest_distance_batch(&self, rays: &[Ray], out: &mut [f32]) {
        debug_assert_eq!(rays.len(), out.len());
        self.bvh.nearest_batch(rays, out);
    }

    fn info(&self) -> BackendInfo {
        let memory_bytes = self.bvh.memory_bytes();
        BackendInfo {
            name: "obvhs",
            version: Some("0.4".to_owned()),
            isa: Some(self.bvh.isa.name().to_owned()),
            build_secs: self.build_secs,
            memory_bytes: Some(memory_bytes),
            robust: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::backend::brute::BruteForceBackend;
    use crate::backend::brute::tests::{
        assert_stacked_nearest_and_ties, random_rays, random_soup, stacked_triangles, unit_triangle,
    };

    #[test]
    fn single_triangle_hit_miss_and_interval() {
        let b = ObvhsBackend::new(unit_triangle(), &BackendConfig::default()).unwrap();
        let down = Ray::new(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
        let hit = b.nearest_hit(&down).unwrap();
        assert_eq!((hit.t, hit.prim_id, hit.b1, hit.b2), (2.0, 0, 0.25, 0.5));
        assert!(b.occluded(&down));
        let outside = Ray::new(Vec3::new(0.75, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
        assert!(b.nearest_hit(&outside).is_none() && !b.occluded(&outside));
        let short = Ray { t_max: 1.9, ..down };
        assert!(b.nearest_hit(&short).is_none() && !b.occluded(&short));
        let exact = Ray { t_max: 2.0, ..down };
        assert_eq!(b.nearest_hit(&exact).map(|h| h.t), Some(2.0));
        assert!(b.occluded(&exact));
        let late = Ray { t_min: 2.1, ..down };
        assert!(b.nearest_hit(&late).is_none() && !b.occluded(&late));
        let grazing = Ray::new(Vec3::new(-1.0, 0.5, 0.0), Vec3::X, f32::INFINITY);
        assert!(b.nearest_hit(&grazing).is_none());
    }

    #[test]
    fn nearest_of_stacked_triangles_and_ties_go_to_the_lowest_id() {
        let b = ObvhsBackend::new(stacked_triangles(), &BackendConfig::default()).unwrap();
        assert_stacked_nearest_and_ties(&b);
    }

    #[test]
    fn empty_mesh_misses() {
        let mesh = Arc::new(TriangleMesh::new(Vec::new(), Vec::new(), None));
        let b = ObvhsBackend::new(mesh, &BackendConfig::default()).unwrap();
        let ray = Ray::new(Vec3::ZERO, Vec3::Z, f32::INFINITY);
        assert!(b.nearest_hit(&ray).is_none() && !b.occluded(&ray));
    }

    #[test]
    fn tiny_ray_directions_are_not_culled() {
        let p = vec![
            Vec3::new(0.0, -1.0, -1.0),
            Vec3::new(0.0, 1.0, -1.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let mesh = Arc::new(TriangleMesh::new(p, vec![[0, 1, 2]], None));
        let config = BackendConfig {
            threads: Some(1),
            ..BackendConfig::default()
        };
        let brute = BruteForceBackend::new(mesh.clone(), &config).unwrap();
        let b = ObvhsBackend::new(mesh, &config).unwrap();
        let dir = Vec3::new(1.0, 1e-9, 0.0).normalize();
        let ray = Ray::new(Vec3::new(-1e8, 0.0, 0.0), dir, f32::INFINITY);
        assert!(brute.nearest_hit(&ray).is_some());
        assert_eq!(b.nearest_hit(&ray), brute.nearest_hit(&ray));
    }

    fn assert_agrees_with_brute_force(scale: f32) {
        let mesh = Arc::new(random_soup(300, 7, scale));
        let config = BackendConfig::default();
        let brute = BruteForceBackend::new(mesh.clone(), &config).unwrap();
        let detected = ObvhsBackend::new(mesh, &config).unwrap();
        let mut portable = detected.clone();
        portable.bvh.isa = bvh8::Isa::Portable;
        let rays = random_rays(2000, 8, scale);
        for bvh in [detected, portable] {
            let isa = bvh.bvh.isa;
            let mut hits = 0;
            let (mut near, mut occ) = (vec![0.0; rays.len()], vec![false; rays.len()]);
            bvh.nearest_distance_batch(&rays, &mut near);
            bvh.occluded_batch(&rays, &mut occ);
            for (i, ray) in rays.iter().enumerate() {
                let (expected, got) = (brute.nearest_hit(ray), bvh.nearest_hit(ray));
                assert_eq!(
                    brute.occluded(ray),
                    bvh.occluded(ray),
                    "ray {i} at scale {scale}, {isa:?}"
                );
                assert_eq!(
                    brute.occluded(ray),
                    occ[i],
                    "ray {i} at scale {scale}, {isa:?}"
                );
                assert_eq!(expected.map_or(f32::INFINITY, |h| h.t), near[i], "ray {i}");
                // Exact: the same f32 operations, the same tie rule.
                assert_eq!(expected, got, "ray {i} at scale {scale}, {isa:?}");
                hits += usize::from(expected.is_some());
            }
            assert!(
                (400..1600).contains(&hits),
                "{hits} hits: the test scene is degenerate"
            );
        }
    }

    #[test]
    fn agrees_with_brute_force_at_unit_scale() {
        assert_agrees_with_brute_force(1.0);
    }

    #[test]
    fn agrees_with_brute_force_at_small_scale() {
        assert_agrees_with_brute_force(1e-3);
    }

    #[test]
    fn agrees_with_brute_force_at_large_scale() {
        assert_agrees_with_brute_force(1e3);
    }

    #[test]
    fn info_reports_the_build() {
        let b = ObvhsBackend::new(
            Arc::new(random_soup(100, 3, 1.0)),
            &BackendConfig::default(),
        )
        .unwrap();
        let info = b.info();
        assert_eq!(
            (info.name, info.version.as_deref(), b.name()),
            ("obvhs", Some("0.4"), "obvhs")
        );
        assert!(info.memory_bytes.unwrap() > 100 * 36 && info.build_secs >= 0.0);
    }
}

#[cfg(test)]
mod bvh4;
mod bvh8;
#[cfg(test)]
mod preset_bench;
#[cfg(test)]
mod trace_bench;
