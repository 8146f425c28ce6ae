//! The bake jobs: obscurance per vertex ([`vertex`]) and per lightmap texel ([`lightmap`]),
//! traced in parallel chunks with progress and cancellation, split into deterministic shards
//! ([`shard`]) that [`run_merge`] joins into exactly the bytes of a single run. [`run_bake`] and
//! [`run_merge`] are the whole pipelines.
//!
//! Every bake is a list of work items (a vertex or a texel), each a surface point whose random
//! numbers are keyed by a stable key (a hash of the vertex's welded position, or the texel
//! index `y·size + x`), so the values do not depend on the thread count, the chunking or the
//! sharding.

mod atlas;
pub mod bent;
pub mod geometry;
mod job;
pub mod lightmap;
mod map_size;
mod merge;
mod objects;
mod plan;
pub mod shard;
mod traced;
pub mod transfer;
pub mod vertex;
mod write;

pub use atlas::unwrapped_obj_path;
pub use bent::check_bent;
pub use geometry::{BakeGeometry, SelfOcclusion};
pub use job::{PreparedBake, prepare_bake, run_bake};
pub use merge::{MergePlan, MergeResult, run_merge};
pub use plan::{BakePlan, BakeResult, BakeTarget, BakeWarning, check_target};
pub use traced::GeometrySource;
pub use transfer::Transfer;
pub use write::check_paths;

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::estimator::{
    AdaptiveConfig, AdaptiveEstimate, AdaptiveSchedule, Estimator, EstimatorConfig, SurfacePoint,
};
use crate::film::AdaptiveMaps;
use crate::jobs::adaptive::{RoundRange, combine};
use crate::sampling::HemisphereSampler;
use crate::scene::TriangleMesh;

/// Most work items per parallel chunk, the grain of progress reports and of cancellation.
/// Items with many rays get smaller chunks, down to one, so that a chunk holds about
/// [`CHUNK_RAYS`] rays.
pub const CHUNK_ITEMS: usize = 256;

/// Rays a chunk aims at.
pub const CHUNK_RAYS: usize = 1 << 16;

/// A bake's work: items (a vertex or a texel) stored under their index, each the mean of
/// `points_per_item` consecutive surface points (one, or N×N when a texel is supersampled).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WorkList {
    /// Each item's vertex or texel index, ascending.
    pub indices: Vec<u32>,
    /// The items' points, `points_per_item` per item, in item order.
    pub points: Vec<SurfacePoint>,
    /// Points per item (at least 1).
    pub points_per_item: usize,
}

impl WorkList {
    /// Number of items.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Whether there is no item.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The items of `range` only, kept in place (no copy of the points).
    pub fn into_part(mut self, range: std::ops::Range<usize>) -> WorkList {
        let k = self.points_per_item;
        self.indices.truncate(range.end);
        self.indices.drain(..range.start);
        self.points.truncate(range.end * k);
        self.points.drain(..range.start * k);
        self
    }
}

/// The part `[start, end)` of `len` work items that shard `k` of `n` bakes: contiguous,
/// balanced (sizes differ by at most one) and a pure function of `(k, n, len)`.
pub fn shard_range(k: u32, n: u32, len: usize) -> std::ops::Range<usize> {
    debug_assert!(k < n);
    let at = |i: u32| (len as u128 * u128::from(i) / u128::from(n)) as usize;
    at(k)..at(k + 1)
}

/// The value of each work item, in order: the mean obscurance of its points. `progress` is
/// called with `(0, 0)` before the first ray, then with the items finished by each chunk and
/// their rays, from worker threads (see [`crate::jobs::Progress`]); when `cancel`
/// becomes true the remaining chunks are skipped and the bake returns
/// [`Error::Interrupted`].
pub fn bake_items<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    work: &WorkList,
    progress: crate::jobs::Progress<'_>,
    cancel: &AtomicBool,
) -> Result<Vec<f32>> {
    let k = work.points_per_item.max(1);
    let spawn = mesh.spawn_rule();
    let init = || {
        let e = Estimator::new(backend, sampler, config, spawn).with_contacts(mesh);
        (e, Vec::new())
    };
    let spp = sampler.samples_per_point() as usize;
    bake_chunks(
        work,
        spp,
        mesh,
        (progress, cancel),
        init,
        |(e, values), points, out| {
            values.resize(points.len(), 0.0);
            e.estimate_batch(points, values);
            item_means(values, k, out);
            (points.len() * spp) as u64
        },
    )
}

/// [`bake_items`] with every point sampled adaptively on `schedule`: each item's estimate
/// from its points' ([`crate::jobs::adaptive`]: the mean value, the summed samples, the
/// half-width of the mean).
#[allow(clippy::too_many_arguments)]
pub fn bake_items_adaptive<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    schedule: &AdaptiveSchedule,
    work: &WorkList,
    progress: crate::jobs::Progress<'_>,
    cancel: &AtomicBool,
) -> Result<Vec<AdaptiveEstimate>> {
    let k = work.points_per_item.max(1);
    let spawn = mesh.spawn_rule();
    let init = || {
        let e = Estimator::new(backend, sampler, config, spawn).with_contacts(mesh);
        (e, Vec::new())
    };
    // Chunks sized for the first round: the rays every point takes.
    let spp = schedule.min_samples() as usize;
    bake_chunks(
        work,
        spp,
        mesh,
        (progress, cancel),
        init,
        |(e, estimates), points, out| {
            estimates.resize(points.len(), AdaptiveEstimate::default());
            e.estimate_batch_adaptive(points, schedule, estimates);
            for (o, item) in out.iter_mut().zip(estimates.chunks_exact(k)) {
                *o = combine(item);
            }
            estimates.iter().map(|e| u64::from(e.samples)).sum()
        },
    )
}

/// [`bake_items`], or [`bake_items_adaptive`] on the schedule `adaptive` gives for `sampler`:
/// the one place a bake chooses between a fixed count and adaptive sampling.
#[allow(clippy::too_many_arguments)]
pub(crate) fn bake_work<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    adaptive: Option<&AdaptiveConfig>,
    work: &WorkList,
    progress: crate::jobs::Progress<'_>,
    cancel: &AtomicBool,
) -> Result<Items> {
    let Some(adaptive) = adaptive else {
        let v = bake_items(backend, mesh, sampler, config, work, progress, cancel)?;
        return Ok(Items::Fixed(v));
    };
    let schedule = AdaptiveSchedule::new(adaptive, sampler.structure())?;
    let e = bake_items_adaptive(
        backend, mesh, sampler, config, &schedule, work, progress, cancel,
    )?;
    Ok(Items::Adaptive(e, RoundRange::of(&schedule)))
}

/// A bake's per-item results: values alone, or adaptive estimates and the schedule's rounds.
#[derive(Clone, Debug)]
pub(crate) enum Items {
    /// One value per item.
    Fixed(Vec<f32>),
    /// One adaptive estimate per item, and the rounds' range.
    Adaptive(Vec<AdaptiveEstimate>, RoundRange),
}

impl Items {
    /// The values and, where adaptive, the samples and half-widths with the rounds.
    pub(crate) fn into_parts(self) -> (Vec<f32>, Option<(AdaptiveMaps, RoundRange)>) {
        match self {
            Items::Fixed(values) => (values, None),
            Items::Adaptive(e, rounds) => {
                let maps = AdaptiveMaps {
                    samples: e.iter().map(|e| e.samples).collect(),
                    half_width: e.iter().map(|e| e.half_width).collect(),
                };
                (e.iter().map(|e| e.value).collect(), Some((maps, rounds)))
            }
        }
    }
}

/// Runs `body` over the chunks of `work` in parallel: each chunk's points (whole items) and
/// its items' outputs, with a per-thread state from `init`; `body` returns the rays it traced.
/// The items are traced in the work list's order (vertex or texel order): tracing them in the
/// Morton order of their positions, as the `points` job traces its points, was measured no
/// faster on any mesh and 8% slower on the box's per-vertex bake (benches/RESULTS.md). Chunks
/// hold about [`CHUNK_RAYS`] rays (`spp` per point), at most [`CHUNK_ITEMS`] items. The
/// contact index of `mesh` is built first; `progress` gets `(0, 0)` when tracing starts, then
/// each chunk's items and rays; `cancel` skips the remaining chunks and gives
/// [`Error::Interrupted`].
pub(crate) fn bake_chunks<T, St>(
    work: &WorkList,
    spp: usize,
    mesh: &TriangleMesh,
    (progress, cancel): (crate::jobs::Progress<'_>, &AtomicBool),
    init: impl Fn() -> St + Sync + Send,
    body: impl Fn(&mut St, &[SurfacePoint], &mut [T]) -> u64 + Sync + Send,
) -> Result<Vec<T>>
where
    T: Clone + Default + Send,
{
    let k = work.points_per_item.max(1);
    debug_assert_eq!(work.points.len(), work.len() * k);
    let mut out = vec![T::default(); work.len()];
    mesh.contacts();
    let chunk = (CHUNK_RAYS / (k * spp).max(1)).clamp(1, CHUNK_ITEMS);
    progress(0, 0);
    work.points
        .par_chunks(chunk * k)
        .zip(out.par_chunks_mut(chunk))
        .for_each_init(init, |state, (points, out)| {
            if cancel.load(Ordering::Relaxed) {
                return;
            }
            let rays = body(state, points, out);
            progress(out.len() as u64, rays);
        });
    if cancel.load(Ordering::Relaxed) {
        return Err(Error::Interrupted);
    }
    Ok(out)
}

/// The mean of each run of `k` values (one run per item), written to `out`, summed in f64.
pub(crate) fn item_means(values: &[f32], k: usize, out: &mut [f32]) {
    for (o, v) in out.iter_mut().zip(values.chunks_exact(k)) {
        let sum: f64 = v.iter().map(|&v| f64::from(v)).sum();
        *o = (sum / k as f64) as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_ranges_tile_the_items_in_order() {
        for len in [0, 1, 7, 100, 1001] {
            for n in 1..9 {
                let mut next = 0;
                for k in 0..n {
                    let r = shard_range(k, n, len);
                    assert_eq!(r.start, next);
                    assert!(r.len() <= len / n as usize + 1);
                    next = r.end;
                }
                assert_eq!(next, len);
            }
        }
    }

    /// The report of `(0, 0)` comes first and once, before any item is finished, so the
    /// caller's clock can start with the tracing; the other reports add up to the items and
    /// their rays, fixed or adaptive.
    #[test]
    fn progress_reports_the_start_of_tracing_first() {
        use std::sync::Mutex;

        use crate::backend::BackendConfig;
        use crate::backend::brute::BruteForceBackend;
        use crate::estimator::Rho;
        use crate::sampling::HaltonSampler;

        let mesh = std::sync::Arc::new(crate::internals::testing::random_soup(20, 3, 1.0));
        let normals = vertex::vertex_normals(&mesh);
        let work = vertex::vertex_work(&mesh, &normals);
        let backend = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
        let sampler = HaltonSampler::new(4, 1, Default::default());
        let config = EstimatorConfig::new(Rho::Step, 1.0).unwrap();
        let cancel = AtomicBool::new(false);
        let adaptive = AdaptiveConfig::new(0.05).unwrap();
        let schedule = AdaptiveSchedule::new(&adaptive, sampler.structure()).unwrap();
        for adaptive in [false, true] {
            let calls = Mutex::new(Vec::new());
            let progress = |n, rays| calls.lock().unwrap().push((n, rays));
            let (m, c) = (&mesh, &cancel);
            let rays = match adaptive {
                false => {
                    bake_items(&backend, m, &sampler, config, &work, &progress, c).unwrap();
                    4 * work.len() as u64
                }
                true => {
                    let e = bake_items_adaptive(
                        &backend, m, &sampler, config, &schedule, &work, &progress, c,
                    );
                    e.unwrap().iter().map(|e| u64::from(e.samples)).sum()
                }
            };
            let calls = calls.into_inner().unwrap();
            assert_eq!(calls[0], (0, 0));
            assert!(calls[1..].iter().all(|&(n, r)| n > 0 && r > 0), "{calls:?}");
            let sum = |f: fn(&(u64, u64)) -> u64| calls.iter().map(f).sum::<u64>();
            assert_eq!(sum(|c| c.0), work.len() as u64);
            assert_eq!(sum(|c| c.1), rays, "adaptive: {adaptive}");
            assert!(
                !adaptive || rays > 16 * work.len() as u64,
                "some take more rounds"
            );
        }
    }

    /// Traced in chunks, each item still has the value its own points give traced alone,
    /// whatever the order of the list.
    #[test]
    fn items_keep_their_values_in_any_order() {
        use crate::backend::BackendConfig;
        use crate::backend::brute::BruteForceBackend;
        use crate::estimator::Rho;
        use crate::sampling::HaltonSampler;

        let mesh = std::sync::Arc::new(crate::internals::testing::random_soup(300, 5, 1.0));
        let points = vertex::vertex_work(&mesh, &vertex::vertex_normals(&mesh)).points;
        let backend = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
        let sampler = HaltonSampler::new(16, 2, Default::default());
        let config = EstimatorConfig::new(Rho::Sqrt, 0.8).unwrap();
        let spawn = mesh.spawn_rule();
        let mut alone = Estimator::new(&backend, &sampler, config, spawn).with_contacts(&mesh);
        let cancel = AtomicBool::new(false);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
        for k in [1, 3] {
            let n = points.len() / k;
            let work = WorkList {
                indices: (0..n as u32).collect(),
                points: points[..n * k].to_vec(),
                points_per_item: k,
            };
            let reversed = WorkList {
                indices: work.indices.iter().rev().copied().collect(),
                points: work.points.chunks(k).rev().flatten().copied().collect(),
                points_per_item: k,
            };
            let bake = |w| bake_items(&backend, &mesh, &sampler, config, w, &|_, _| {}, &cancel);
            let values = bake(&work).unwrap();
            let mut back = bake(&reversed).unwrap();
            back.reverse();
            assert_eq!(bits(&values), bits(&back), "{k} points per item");
            for (item, &v) in work.points.chunks(k).zip(&values) {
                let mut own = vec![0.0; k];
                alone.estimate_batch(item, &mut own);
                let mut mean = [0.0];
                item_means(&own, k, &mut mean);
                assert_eq!(v.to_bits(), mean[0].to_bits(), "{k} points per item");
            }
            assert!(values.iter().any(|&v| v < 0.99), "the soup occludes");
        }
    }

    #[test]
    fn a_part_keeps_its_items_points() {
        let point = |id| SurfacePoint {
            id,
            p: glam::Vec3::ZERO,
            n: glam::Vec3::Z,
            leave_dir: glam::Vec3::Z,
            own: Default::default(),
        };
        let work = WorkList {
            indices: vec![3, 5, 8],
            points: (0..6).map(point).collect(),
            points_per_item: 2,
        };
        let part = work.into_part(1..2);
        assert_eq!(part.indices, vec![5]);
        assert_eq!(part.points, vec![point(2), point(3)]);
    }
}
