//! The pure-Rust backend: obvhs 0.4 builds a binary BVH (PLOC with reinsertion, in parallel on
//! rayon), which `collapse` turns into an 8-wide BVH with structure-of-arrays child boxes and
//! triangles stored eight at a time as precomputed edges; `traverse` walks it with the
//! `kernel` tests, in AVX2 where the CPU has it (detected at run time) and in portable code
//! elsewhere.
//!
//! Triangles are intersected with the shared [`super::triangle::intersect_edges`] (or its
//! AVX2 lane version, which gives the same bits), against the caller's ray, so hits agree
//! exactly with [`super::brute::BruteForceBackend`]. The BVH only prunes: its node boxes are
//! padded by a few ulps and the distances it prunes with are widened by as much, so rounding
//! in the slab test never culls a triangle the exact test would hit. obvhs's binary BVH is
//! used rather than its compressed wide BVH, whose traversal drops nodes nearer than an
//! absolute t = 1e-4 and so fails on small-scale scenes.
//!
//! The build preset, the leaf size and the occlusion order are the defaults because of the
//! measurements in `benches/RESULTS.md` (`cargo bench --bench backend`).

mod collapse;
mod kernel;
#[cfg(test)]
mod tests;
mod traverse;

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use obvhs::triangle::Triangle;

use self::collapse::Bvh8;
use self::traverse::traversal_ray;

use super::{BackendConfig, BackendInfo, Hit, RayBackend};
use crate::Error;
use crate::geom::{Ray, RaySlice};
use crate::scene::TriangleMesh;

/// The build preset: on the bundled scenes the slower presets' reinsertion repairs the poor
/// trees PLOC alone builds over coplanar wall grids, and pays for its build time (see "obvhs
/// build preset" in `benches/RESULTS.md`).
pub(crate) const BUILD_PARAMS: BvhBuildParams = BvhBuildParams::very_slow_build();

/// Reinsertion passes over every node run after obvhs's own build (none: more gained nothing
/// measurable).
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

    /// A copy traced with the portable kernels whatever the CPU has.
    #[cfg(any(test, feature = "internals"))]
    pub(crate) fn with_portable_kernels(&self) -> Self {
        let mut portable = self.clone();
        portable.bvh.isa = traverse::Isa::Portable;
        portable
    }

    /// Builds the BVH over `mesh` with obvhs build `params` and `extra_passes` reinsertion
    /// passes over every node after obvhs's own build.
    pub(crate) fn with_params(
        mesh: &TriangleMesh,
        config: &BackendConfig,
        params: BvhBuildParams,
        extra_passes: u32,
    ) -> crate::Result<Self> {
        let start = Instant::now();
        let bvh2 = padded_bvh2(mesh, config, params, extra_passes)?;
        let mut bvh = Bvh8::from_bvh2(&bvh2, |t| mesh.triangle(t));
        if config.ignore_backfaces {
            bvh.ignore_backfaces(|t| mesh.face_normal(t));
        }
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

impl RayBackend for ObvhsBackend {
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

    fn nearest_distance(&self, ray: &Ray) -> f32 {
        self.bvh
            .with_stack(|stack| self.bvh.nearest(stack, &mut traversal_ray(ray)))
            .map_or(f32::INFINITY, |h| h.0)
    }

    fn occluded_stream(&self, rays: RaySlice<'_>, out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        self.bvh
            .stream::<true>(rays, |i, hit| out[i] = hit.is_some());
    }

    fn nearest_distance_stream(&self, rays: RaySlice<'_>, out: &mut [f32]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        self.bvh.stream::<false>(rays, |i, hit| {
            out[i] = hit.map_or(f32::INFINITY, |h| h.0);
        });
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    fn nearest_hit_stream(&self, rays: RaySlice<'_>, out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        self.bvh.stream::<false>(rays, |i, hit| {
            out[i] = hit.map(|(t, prim_id, b1, b2)| Hit { t, prim_id, b1, b2 });
        });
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
            ignore_backfaces: self.bvh.back_normals.is_some(),
        }
    }
}
