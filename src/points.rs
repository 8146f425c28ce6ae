//! The `points` driver: obscurance at given positions and normals, in parallel chunks.

use rayon::prelude::*;

use crate::backend::RayBackend;
use crate::estimator::{Estimator, EstimatorConfig, SurfacePoint};
use crate::sampling::HemisphereSampler;
use crate::scene::TriangleMesh;

/// Points per parallel work item.
pub const CHUNK_POINTS: usize = 256;

/// The obscurance at each point, in input order. Each point's random numbers are keyed by its
/// `id`, so the result does not depend on threads or chunking.
pub fn estimate_points<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    points: &[SurfacePoint],
) -> Vec<f32> {
    let mut out = vec![0.0; points.len()];
    let spawn_floor = mesh.spawn_floor();
    points
        .par_chunks(CHUNK_POINTS)
        .zip(out.par_chunks_mut(CHUNK_POINTS))
        .for_each_init(
            || Estimator::new(backend, sampler.clone(), config, spawn_floor),
            |estimator, (points, out)| estimator.estimate_batch(points, out),
        );
    out
}
