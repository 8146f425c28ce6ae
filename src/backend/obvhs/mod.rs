//! The pure-Rust backend: a binned SAH builder (`sah`, in parallel on rayon) builds obvhs
//! 0.4's binary BVH, obvhs's reinsertion pass moves the worst-placed of its largest nodes, and
//! `collapse` turns it into an 8-wide BVH with structure-of-arrays child boxes and triangles
//! stored eight at a time as precomputed edges; `traverse` walks it with the `kernel` tests,
//! in AVX2 where the CPU has it (detected at run time) and in portable code elsewhere.
//!
//! Triangles are intersected with the shared [`super::triangle::intersect_edges`] (or its
//! AVX2 lane version, which gives the same bits), against the caller's ray, so hits agree
//! exactly with [`super::brute::BruteForceBackend`]. The BVH only prunes: its node boxes are
//! padded by a few ulps and the distances it prunes with are widened by as much, so rounding
//! in the slab test never culls a triangle the exact test would hit. obvhs's binary BVH is
//! used rather than its compressed wide BVH, whose traversal drops nodes nearer than an
//! absolute t = 1e-4 and so fails on small-scale scenes.
//!
//! The builder, the reinsertion share, the leaf size and the occlusion order are the defaults
//! because of the measurements in `benches/RESULTS.md` (`cargo bench --bench backend` and
//! `cargo bench --bench build`); obvhs's own builders stay available to the benches for
//! comparison.

mod collapse;
mod isa;
mod kernel;
mod sah;
#[cfg(test)]
mod tests;
mod traverse;

use std::sync::Arc;
use std::time::Instant;

use glam::Vec3A;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;
use rayon::prelude::*;

use self::collapse::Bvh8;
use self::traverse::{SLACK_REL, traversal_ray};

use super::api::{BackendConfig, BackendInfo, Hit, RayBackend};
use crate::Error;
use crate::geom::{Ray, RaySlice};
use crate::scene::TriangleMesh;

/// The share of the SAH tree's nodes, largest first, that obvhs's reinsertion tries to move
/// (see "BVH build" in `benches/RESULTS.md`).
pub(crate) const REINSERTION_RATIO: f32 = 0.1;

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
        Self::with_sah(&mesh, config, REINSERTION_RATIO)
    }

    /// Builds the BVH over `mesh` with the SAH builder and obvhs's reinsertion over a
    /// `reinsertion` share of the nodes.
    pub(crate) fn with_sah(
        mesh: &TriangleMesh,
        config: &BackendConfig,
        reinsertion: f32,
    ) -> crate::Result<Self> {
        let start = Instant::now();
        let bvh2 = on_pool(config, || {
            let prims = (0..mesh.num_triangles() as u32)
                .into_par_iter()
                .map(|t| sah::Prim::triangle(mesh.triangle(t).map(Vec3A::from)))
                .collect();
            let ids = (0..mesh.num_triangles() as u32).collect();
            let mut bvh = sah::build(prims, ids);
            ReinsertionOptimizer::default().run(&mut bvh, reinsertion, None);
            bvh
        })?;
        Ok(Self::collapsed(bvh2, mesh, config, start))
    }

    /// A copy traced with the portable kernels whatever the CPU has.
    #[cfg(any(test, feature = "internals"))]
    pub(crate) fn with_portable_kernels(&self) -> Self {
        let mut portable = self.clone();
        portable.bvh.isa = isa::Isa::Portable;
        portable
    }

    /// Builds the BVH over `mesh` with obvhs's own builder and build `params`, and
    /// `extra_passes` reinsertion passes over every node after it.
    #[cfg(any(test, feature = "internals"))]
    pub(crate) fn with_params(
        mesh: &TriangleMesh,
        config: &BackendConfig,
        params: obvhs::BvhBuildParams,
        extra_passes: u32,
    ) -> crate::Result<Self> {
        use obvhs::bvh2::builder::build_bvh2_from_tris;
        use obvhs::triangle::Triangle;
        let start = Instant::now();
        let tris: Vec<Triangle> = (0..mesh.num_triangles() as u32)
            .map(|t| {
                let [v0, v1, v2] = mesh.triangle(t).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        let bvh2 = on_pool(config, || {
            if tris.is_empty() {
                return Bvh2::default();
            }
            let mut bvh = build_bvh2_from_tris(&tris, params, &mut Default::default());
            for _ in 0..extra_passes {
                ReinsertionOptimizer::default().run(&mut bvh, 1.0, None);
            }
            bvh
        })?;
        Ok(Self::collapsed(bvh2, mesh, config, start))
    }

    /// The backend over `bvh2`, a binary BVH over `mesh` whose build began at `start`: its
    /// node boxes padded, then collapsed.
    fn collapsed(
        mut bvh2: Bvh2,
        mesh: &TriangleMesh,
        config: &BackendConfig,
        start: Instant,
    ) -> Self {
        bvh2.nodes.iter_mut().for_each(pad_node);
        let mut bvh = Bvh8::from_bvh2(&bvh2, |t| mesh.triangle(t));
        if config.ignore_backfaces {
            bvh.ignore_backfaces(|t| mesh.face_normal(t));
        }
        ObvhsBackend {
            bvh,
            build_secs: start.elapsed().as_secs_f64(),
        }
    }
}

/// Runs `build` on a pool of `config.threads` threads where given, else on the current pool.
fn on_pool<T: Send>(config: &BackendConfig, build: impl FnOnce() -> T + Send) -> crate::Result<T> {
    Ok(match config.threads {
        Some(threads) => rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| Error::InvalidConfig(format!("obvhs build thread pool: {e}")))?
            .install(build),
        None => build(),
    })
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
