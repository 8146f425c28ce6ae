//! The `points` driver: obscurance at given positions and normals, traced in spatial (Morton)
//! order in parallel chunks and returned in input order.

use glam::Vec2;
use rayon::prelude::*;

use crate::backend::RayBackend;
use crate::estimator::{Estimator, EstimatorConfig, SurfacePoint};
use crate::geom::Bounds;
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
                ng,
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
            let spawn_floor = mesh.spawn_floor();
            // A work item is a run of chunks. Each chunk gathers its points into a small
            // per-thread buffer, asks for the next chunk's points to be fetched from memory
            // while its own rays are traced, and writes its values straight to their places
            // in the input order.
            order
                .par_chunks(CHUNK_POINTS * CHUNKS_PER_TASK)
                .for_each_init(
                    || {
                        let e = Estimator::new(backend, sampler, config, spawn_floor);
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
    let spawn_floor = mesh.spawn_floor();
    points
        .par_chunks(CHUNK_POINTS)
        .zip(out.par_chunks_mut(CHUNK_POINTS))
        .for_each_init(
            || Estimator::new(backend, sampler, config, spawn_floor),
            |estimator, (points, out)| estimator.estimate_batch(points, out),
        );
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

/// Bits per axis of the Morton codes points are sorted by: 1024 cells per axis of the scene's
/// bounds (a billion cells), far finer than a chunk of points spans.
const MORTON_BITS: u32 = 10;

/// The indices of `points` sorted by the Morton code of their positions, quantised to
/// 2^[`MORTON_BITS`] cells per axis of `bounds` (positions outside are clamped); ties keep
/// input order. A stable radix sort of 30-bit codes (three passes of 10 bits) over codes packed
/// with their indices. In a 1-thread profile of the `points` path on the box, the comparison
/// sort of 63-bit codes it replaced took 2.5% of the samples, this sort 0.4%.
pub fn morton_order(points: &[SurfacePoint], bounds: Bounds) -> Vec<u32> {
    let extent = (bounds.max - bounds.min).max(glam::Vec3::splat(f32::MIN_POSITIVE));
    let scale = ((1u32 << MORTON_BITS) - 1) as f32;
    let to_cells = scale / extent;
    let mut keyed: Vec<u64> = points
        .par_iter()
        .enumerate()
        .map(|(i, pt)| {
            let q =
                ((pt.p - bounds.min) * to_cells).clamp(glam::Vec3::ZERO, glam::Vec3::splat(scale));
            let code = SPREAD[cell(q.x)] | SPREAD[cell(q.y)] << 1 | SPREAD[cell(q.z)] << 2;
            u64::from(code) << 32 | i as u64
        })
        .collect();
    let mut spare = vec![0u64; keyed.len()];
    for pass in 0..3 {
        let digit = |k: u64| ((k >> (32 + MORTON_BITS * pass)) & 0x3ff) as usize;
        let mut start = [0usize; 1 << MORTON_BITS];
        for &k in &keyed {
            start[digit(k)] += 1;
        }
        let mut total = 0;
        for s in &mut start {
            (*s, total) = (total, total + *s);
        }
        for &k in &keyed {
            let d = digit(k);
            spare[start[d]] = k;
            start[d] += 1;
        }
        std::mem::swap(&mut keyed, &mut spare);
    }
    keyed.into_iter().map(|k| k as u32).collect()
}

/// The cell of a coordinate already scaled and clamped to `[0, 1023]`: the nearest integer,
/// read from the low mantissa bits after adding 2^23 (one add, where a saturating float to
/// integer cast takes several instructions). A NaN lands in cell 0.
#[inline]
fn cell(q: f32) -> usize {
    const MAGIC: f32 = 8_388_608.0; // 2^23: the integers' exponent
    let bits = (q + MAGIC).to_bits();
    if q.is_nan() {
        0
    } else {
        (bits & 0x3ff) as usize
    }
}

/// [`spread_bits`] of every 10-bit value.
static SPREAD: std::sync::LazyLock<[u32; 1 << MORTON_BITS]> =
    std::sync::LazyLock::new(|| std::array::from_fn(|v| spread_bits(v as u32)));

/// The low 10 bits of `v`, spread to every third bit of a 30-bit word.
fn spread_bits(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    x = (x | x << 2) & 0x0924_9249;
    x
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::backend::BackendConfig;
    use crate::backend::brute::BruteForceBackend;
    use crate::backend::brute::tests::random_soup;
    use crate::estimator::Rho;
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
    fn cells_are_the_nearest_integer_and_nan_is_cell_0() {
        for (q, want) in [(0.0, 0), (0.49, 0), (0.51, 1), (511.7, 512), (1023.0, 1023)] {
            assert_eq!(cell(q), want, "{q}");
        }
        assert_eq!(cell(f32::NAN), 0);
        assert!(
            SPREAD
                .iter()
                .enumerate()
                .all(|(v, &s)| s == spread_bits(v as u32))
        );
    }

    #[test]
    fn spread_bits_interleaves() {
        assert_eq!(spread_bits(0b1011), 0b001_000_001_001);
        assert_eq!(spread_bits(0x3ff), 0x0924_9249);
        for v in [1u32, 77, 345, 0x3ff] {
            let s = spread_bits(v);
            let back = (0..10).fold(0, |acc, b| acc | ((s >> (3 * b)) & 1) << b);
            assert_eq!(back, v);
        }
    }

    #[test]
    fn morton_order_sorts_by_code_and_keeps_ties_in_input_order() {
        let bounds = Bounds {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
        let points: Vec<SurfacePoint> = (0..5000u64)
            .map(|i| {
                let u = crate::sampling::hash_to_unit2(crate::sampling::hash4(3, i, 0, 0));
                SurfacePoint {
                    id: i,
                    // Coarse positions, so that many points share a cell.
                    p: Vec3::new((u.x * 9.0).floor() / 8.0, (u.y * 5.0).floor() / 4.0, 0.5),
                    n: Vec3::Z,
                    ng: Vec3::Z,
                }
            })
            .collect();
        let order = morton_order(&points, bounds);
        let code = |p: Vec3| {
            let q = (p * 1023.0).clamp(Vec3::ZERO, Vec3::splat(1023.0));
            let c = |v: f32| v.round() as u32;
            spread_bits(c(q.x)) | spread_bits(c(q.y)) << 1 | spread_bits(c(q.z)) << 2
        };
        let mut want: Vec<u32> = (0..points.len() as u32).collect();
        want.sort_by_key(|&i| (code(points[i as usize].p), i));
        assert_eq!(order, want);
    }

    #[test]
    fn morton_order_is_a_permutation_along_the_curve() {
        let bounds = Bounds {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
        let corner = |x: f32, y: f32, z: f32, id: u64| SurfacePoint {
            id,
            p: Vec3::new(x, y, z),
            n: Vec3::Z,
            ng: Vec3::Z,
        };
        let points = [
            corner(1.0, 1.0, 1.0, 0),
            corner(0.0, 0.0, 0.0, 1),
            corner(1.0, 0.0, 0.0, 2),
            corner(0.0, 1.0, 0.0, 3),
            corner(0.0, 0.0, 1.0, 4),
            corner(-5.0, f32::NAN, 0.0, 5),
        ];
        assert_eq!(morton_order(&points, bounds), [1, 5, 2, 3, 4, 0]);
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
