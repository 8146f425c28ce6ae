//! The `points` job: obscurance at given positions and normals, traced in spatial (Morton)
//! order in parallel chunks and returned in input order.

mod job;
mod morton;

pub use job::{PointsPlan, PointsResult, check_paths, points_of_rows, run_points};
pub use morton::morton_order;

use glam::Vec2;
use rayon::prelude::*;

use crate::backend::RayBackend;
use crate::estimator::{
    AdaptiveEstimate, AdaptiveSchedule, Estimator, EstimatorConfig, SurfacePoint,
};
use crate::geom::spawn::OwnSurface;
use crate::sampling::{HemisphereSampler, hash_to_unit2, hash4};
use crate::scene::TriangleMesh;

/// Points per parallel work item.
pub const CHUNK_POINTS: usize = 256;

/// Chunks of points per parallel work item on the Morton-ordered path (so that one chunk's
/// trace hides the memory latency of gathering the next).
const CHUNKS_PER_TASK: usize = 4;

/// The order in which points are traced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PointOrder {
    /// Sorted by the Morton code of their position within the scene's bounds, so that a chunk's
    /// rays start close together and touch the same part of the BVH.
    #[default]
    Morton,
    /// As given.
    Input,
}

/// `n` points drawn on the surface (area-weighted, uniform on each triangle) in random order,
/// each with its face normal as the axis and its place in the list as its id: the inputs of
/// benchmarks and tests that want "points in any order". The draw is a pure function of
/// (`seed`, point index).
pub fn surface_points(mesh: &TriangleMesh, n: usize, seed: u64) -> Vec<SurfacePoint> {
    let mut cdf = Vec::with_capacity(mesh.num_triangles());
    let mut total = 0.0f64;
    for t in 0..mesh.num_triangles() as u32 {
        let [a, b, c] = mesh.triangle(t);
        total += f64::from((b - a).cross(c - a).length());
        cdf.push(total);
    }
    (0..n)
        .map(|i| {
            let x = (hash4(seed, i as u64, 0, 0) >> 11) as f64 / (1u64 << 53) as f64 * total;
            let t = cdf.partition_point(|&c| c <= x).min(cdf.len() - 1) as u32;
            let [a, b, c] = mesh.triangle(t);
            let mut uv = hash_to_unit2(hash4(seed, i as u64, 0, 1));
            if uv.x + uv.y > 1.0 {
                uv = Vec2::ONE - uv;
            }
            let ng = mesh.face_normal(t);
            SurfacePoint {
                id: i as u64,
                p: a + uv.x * (b - a) + uv.y * (c - a),
                n: ng,
                leave_dir: ng,
                own: OwnSurface::Triangle(t),
            }
        })
        .collect()
}

/// The obscurance at each point, in input order, tracing the points in Morton order. Each
/// point's random numbers are keyed by its `id`, so the result depends neither on threads,
/// chunking nor the order of the input.
pub fn estimate_points<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    points: &[SurfacePoint],
) -> Vec<f32> {
    estimate_points_in(
        PointOrder::default(),
        backend,
        mesh,
        sampler,
        config,
        points,
    )
}

/// [`estimate_points`], tracing the points in `order`; the values are the same for every
/// order, only the time differs.
pub fn estimate_points_in<B: RayBackend, S: HemisphereSampler + Sync>(
    order: PointOrder,
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    points: &[SurfacePoint],
) -> Vec<f32> {
    match order {
        PointOrder::Input => estimate_chunks(backend, mesh, sampler, config, points),
        PointOrder::Morton => {
            let order = morton_order(points, mesh.bounds());
            let mut out = vec![0.0; points.len()];
            let dest = Scatter(out.as_mut_ptr());
            let spawn = mesh.spawn_rule();
            mesh.contacts();
            // A work item is a run of chunks. Each chunk gathers its points into a small
            // per-thread buffer, asks for the next chunk's points to be fetched from memory
            // while its own rays are traced, and writes its values straight to their places
            // in the input order.
            order
                .par_chunks(CHUNK_POINTS * CHUNKS_PER_TASK)
                .for_each_init(
                    || {
                        let e = Estimator::new(backend, sampler, config, spawn).with_contacts(mesh);
                        (e, Vec::with_capacity(CHUNK_POINTS), vec![0.0; CHUNK_POINTS])
                    },
                    |(estimator, chunk, values), order| {
                        let mut chunks = order.chunks(CHUNK_POINTS).peekable();
                        while let Some(this) = chunks.next() {
                            chunk.clear();
                            chunk.extend(this.iter().map(|&i| points[i as usize]));
                            if let Some(next) = chunks.peek() {
                                prefetch(points, next);
                            }
                            let values = &mut values[..this.len()];
                            estimator.estimate_batch(chunk, values);
                            for (&i, &v) in this.iter().zip(values.iter()) {
                                // SAFETY: `order` is a permutation of `0..out.len()` (see
                                // `morton_order`), so every index is in bounds and written by
                                // exactly one work item; `out` outlives the parallel loop and is
                                // not read until it ends.
                                unsafe { dest.write(i as usize, v) };
                            }
                        }
                    },
                );
            out
        }
    }
}

/// The output of the Morton-ordered path, written by many work items at disjoint indices.
#[derive(Clone, Copy)]
struct Scatter(*mut f32);

// SAFETY: `Scatter` is only written through at indices that no other thread writes (see its
// use), and the buffer it points to outlives every thread that holds it.
unsafe impl Send for Scatter {}
// SAFETY: as above.
unsafe impl Sync for Scatter {}

impl Scatter {
    /// Writes `v` at index `i`.
    ///
    /// # Safety
    /// `i` must be in bounds of the buffer, and no other thread may access index `i` while
    /// the buffer is shared.
    unsafe fn write(self, i: usize, v: f32) {
        // SAFETY: the caller's contract.
        unsafe { *self.0.add(i) = v };
    }
}

fn estimate_chunks<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    points: &[SurfacePoint],
) -> Vec<f32> {
    let mut out = vec![0.0; points.len()];
    let spawn = mesh.spawn_rule();
    mesh.contacts();
    points
        .par_chunks(CHUNK_POINTS)
        .zip(out.par_chunks_mut(CHUNK_POINTS))
        .for_each_init(
            || Estimator::new(backend, sampler, config, spawn).with_contacts(mesh),
            |estimator, (points, out)| estimator.estimate_batch(points, out),
        );
    out
}

/// The adaptive estimate ([`Estimator::estimate_batch_adaptive`]) at each point, in input
/// order, traced in Morton order in chunks of [`CHUNK_POINTS`]; each point's result depends on
/// its own samples only.
pub fn estimate_points_adaptive<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    schedule: &AdaptiveSchedule,
    points: &[SurfacePoint],
) -> Vec<AdaptiveEstimate> {
    let order = morton_order(points, mesh.bounds());
    let sorted: Vec<SurfacePoint> = order.iter().map(|&i| points[i as usize]).collect();
    let mut estimates = vec![AdaptiveEstimate::default(); points.len()];
    let spawn = mesh.spawn_rule();
    mesh.contacts();
    sorted
        .par_chunks(CHUNK_POINTS)
        .zip(estimates.par_chunks_mut(CHUNK_POINTS))
        .for_each_init(
            || Estimator::new(backend, sampler, config, spawn).with_contacts(mesh),
            |estimator, (points, out)| estimator.estimate_batch_adaptive(points, schedule, out),
        );
    let mut out = vec![AdaptiveEstimate::default(); points.len()];
    for (&i, e) in order.iter().zip(estimates) {
        out[i as usize] = e;
    }
    out
}

/// Hints the CPU to bring `points[order[k]]` into its caches, so that a later gather of them
/// (the points are scattered through a list of any size in input order) does not wait on
/// memory.
fn prefetch(points: &[SurfacePoint], order: &[u32]) {
    #[cfg(target_arch = "x86_64")]
    for &i in order {
        let p: *const SurfacePoint = &points[i as usize];
        // SAFETY: a prefetch has no side effects, and `p` points into `points`.
        unsafe { std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T1 }>(p.cast()) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (points, order);
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::backend::BackendConfig;
    use crate::backend::brute::BruteForceBackend;
    use crate::estimator::Rho;
    use crate::internals::testing::random_soup;
    use crate::sampling::SystematicSampler;
    use crate::sampling::{HaltonSampler, SampleCount};

    #[test]
    fn surface_points_lie_on_the_mesh_weighted_by_area() {
        // Two triangles in z = 0, the second three times the first's area.
        let p = vec![
            Vec3::ZERO,
            Vec3::X,
            Vec3::Y,
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(5.0, 0.0, 0.0),
            Vec3::new(2.0, 2.0, 0.0),
        ];
        let mesh = TriangleMesh::new(p, vec![[0, 1, 2], [3, 4, 5]], None);
        let points = surface_points(&mesh, 20_000, 7);
        assert_eq!(points, surface_points(&mesh, 20_000, 7));
        assert_ne!(points, surface_points(&mesh, 20_000, 4));
        let mut big = 0;
        for (i, pt) in points.iter().enumerate() {
            assert_eq!((pt.id, pt.p.z, pt.n), (i as u64, 0.0, Vec3::Z));
            if pt.p.x >= 2.0 {
                assert!(pt.p.y <= 2.0 * (5.0 - pt.p.x) / 3.0 + 1e-5, "{}", pt.p);
                big += 1;
            } else {
                assert!(pt.p.x + pt.p.y <= 1.0 + 1e-6, "{}", pt.p);
            }
        }
        // 6/7 of the points on the larger triangle (area 3 against 0.5): 17,143 ± 4 standard
        // deviations (49.5 each).
        assert!((big - 17_143i32).abs() < 200, "{big}");
    }

    #[test]
    fn shuffled_input_gives_the_same_value_per_point() {
        let mesh = Arc::new(random_soup(150, 3, 1.0));
        let backend = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
        // Ids unrelated to the points' places in the list.
        let mut points = surface_points(&mesh, 700, 1);
        for (i, p) in points.iter_mut().enumerate() {
            p.id = 1000 + 3 * i as u64;
        }
        let config = EstimatorConfig::new(Rho::Sqrt, 0.6).unwrap();
        let sampler = HaltonSampler::new(16, 9, Default::default());
        let want = estimate_points_in(
            PointOrder::Input,
            &backend,
            &mesh,
            &sampler,
            config,
            &points,
        );
        assert!(
            want.iter().any(|&w| w < 0.99),
            "the soup occludes something"
        );
        let mut shuffled: Vec<(SurfacePoint, f32)> =
            points.iter().copied().zip(want.iter().copied()).collect();
        let mut state = 12345u64;
        for i in (1..shuffled.len()).rev() {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            shuffled.swap(i, (state >> 33) as usize % (i + 1));
        }
        let input: Vec<SurfacePoint> = shuffled.iter().map(|s| s.0).collect();
        let grid = SystematicSampler::new(SampleCount::grid(4, 4), 2);
        for (sampler_values, got) in [
            (
                shuffled.iter().map(|s| s.1).collect::<Vec<f32>>(),
                estimate_points(&backend, &mesh, &sampler, config, &input),
            ),
            (
                estimate_points_in(PointOrder::Input, &backend, &mesh, &grid, config, &input),
                estimate_points(&backend, &mesh, &grid, config, &input),
            ),
        ] {
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
            assert_eq!(bits(&got), bits(&sampler_values));
        }
    }
}
