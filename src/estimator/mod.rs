//! The obscurance estimator: W(P) ≈ mean of ρ(d) over cosine-weighted directions around n.

mod falloff;
mod kernel;
mod layout;
#[cfg(all(test, feature = "embree"))]
mod layout_bench;

pub use falloff::Rho;
pub use layout::{QueryMode, RayLayout};

use glam::{Vec2, Vec3};

use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::geom::{Ray, RaySlice, RayStream};
use crate::sampling::{HemisphereSampler, PointId, SamplerKind};

/// The revision of the estimator's arithmetic: bumped whenever the bits an estimate gives for
/// the same inputs change (warp, samplers, summation), so that cached results such as the
/// study's references are recomputed. 2: the polynomial sin/cos warp and the fixed-order sum.
pub const NUMERICS_REVISION: u32 = 2;

/// Most rays one batch holds (2 MiB of rays): large enough to feed a backend whole tiles,
/// small enough to stay in cache-friendly per-thread buffers whatever the sample count.
pub const MAX_BATCH_RAYS: usize = 1 << 16;

/// A point to estimate obscurance at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Which point: the key of every random number it draws.
    pub id: PointId,
    /// Position.
    pub p: Vec3,
    /// Unit hemisphere axis (the shading normal).
    pub n: Vec3,
    /// Unit normal of the side rays leave from (the geometric normal); the spawn offset goes
    /// along it.
    pub leave_dir: Vec3,
}

/// What is estimated: ρ and dmax.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// The obscurance function.
    pub rho: Rho,
    /// dmax: hits at or beyond it count as misses.
    pub max_distance: f32,
    /// How rays are submitted to the backend ([`QueryMode::Stream`] by default).
    pub queries: QueryMode,
    /// The layout of a stream; `None` takes [`RayLayout::default_for`] the sampler.
    pub layout: Option<RayLayout>,
}

impl EstimatorConfig {
    /// A checked configuration: `max_distance` must be finite and positive.
    pub fn new(rho: Rho, max_distance: f32) -> Result<Self> {
        if !(max_distance.is_finite() && max_distance > 0.0) {
            return Err(Error::invalid_field(
                "max_distance",
                max_distance,
                "must be finite and greater than 0",
            ));
        }
        Ok(EstimatorConfig {
            rho,
            max_distance,
            queries: QueryMode::default(),
            layout: None,
        })
    }

    /// The same configuration with rays submitted as `queries`.
    pub fn with_queries(self, queries: QueryMode) -> Self {
        EstimatorConfig { queries, ..self }
    }

    /// The same configuration with streams traced in `layout` (`None`: the sampler's default).
    pub fn with_layout(self, layout: Option<RayLayout>) -> Self {
        EstimatorConfig { layout, ..self }
    }
}

/// Per-thread estimator state: a sampler copy and reusable ray buffers, over a shared backend.
pub struct Estimator<'b, B, S> {
    backend: &'b B,
    sampler: S,
    config: EstimatorConfig,
    spawn_floor: f32,
    layout: RayLayout,
    us: Vec<Vec2>,
    rays: RayStream,
    scratch: Scratch,
    distances: Vec<f32>,
    occluded: Vec<bool>,
}

/// Buffers for tracing a batch in another order than it was generated in.
#[derive(Default)]
struct Scratch {
    order: Vec<u32>,
    rays: RayStream,
    distances: Vec<f32>,
    occluded: Vec<bool>,
}

impl<'b, B: RayBackend, S: HemisphereSampler> Estimator<'b, B, S> {
    /// An estimator tracing with `backend`, drawing directions from `sampler`; `spawn_floor` is
    /// the scene's spawn-offset floor ([`crate::scene::TriangleMesh::spawn_floor`]).
    pub fn new(backend: &'b B, sampler: S, config: EstimatorConfig, spawn_floor: f32) -> Self {
        let layout = config.layout.unwrap_or_else(|| {
            sampler
                .name()
                .parse::<SamplerKind>()
                .map_or(RayLayout::PointMajor, RayLayout::default_for)
        });
        Estimator {
            backend,
            sampler,
            config,
            spawn_floor,
            layout,
            us: Vec::new(),
            rays: RayStream::default(),
            scratch: Scratch::default(),
            distances: Vec::new(),
            occluded: Vec::new(),
        }
    }

    /// The obscurance of one point.
    pub fn estimate(&mut self, point: &SurfacePoint) -> f32 {
        let mut out = [0.0];
        self.estimate_batch(std::slice::from_ref(point), &mut out);
        out[0]
    }

    /// The obscurance of each point, written to `out` (same length). The points' rays are
    /// traced in batches of whole points, up to [`MAX_BATCH_RAYS`] rays (a point with more
    /// samples than that is traced alone, in several batches), submitted as the configured
    /// [`QueryMode`]. Each point's ρ values are summed in one fixed order whatever the mode.
    pub fn estimate_batch(&mut self, points: &[SurfacePoint], out: &mut [f32]) {
        debug_assert_eq!(points.len(), out.len());
        let spp = self.sampler.samples_per_point() as usize;
        let inv = 1.0 / spp as f64;
        if spp <= MAX_BATCH_RAYS {
            let group = MAX_BATCH_RAYS / spp;
            for (points, out) in points.chunks(group).zip(out.chunks_mut(group)) {
                self.generate(points, 0, spp);
                self.trace(points.len(), spp);
                kernel::point_means(&self.distances, spp, out);
            }
        } else {
            for (point, o) in points.iter().zip(out) {
                let mut sum = 0.0;
                for first in (0..spp).step_by(MAX_BATCH_RAYS) {
                    let take = (spp - first).min(MAX_BATCH_RAYS);
                    self.generate(std::slice::from_ref(point), first, take);
                    self.trace(1, take);
                    sum += kernel::sum(&self.distances);
                }
                *o = (sum * inv) as f32;
            }
        }
    }

    /// Makes the batch's rays those `first .. first + take` of each of `points`.
    fn generate(&mut self, points: &[SurfacePoint], first: usize, take: usize) {
        self.rays.resize(points.len() * take);
        kernel::generate_rays(
            &mut self.sampler,
            points,
            first as u32,
            take,
            self.spawn_floor,
            self.config.max_distance,
            &mut self.us,
            &mut self.rays,
        );
    }

    /// Traces the pending rays (`points` points of `spp` rays each, point-major) and leaves
    /// their ρ values in `self.distances`, in the same order.
    fn trace(&mut self, points: usize, spp: usize) {
        let (mode, layout, b) = (self.config.queries, self.layout, self.backend);
        if self.config.rho.is_binary() {
            run_queries(
                (mode, layout, points, spp),
                self.rays.as_slice(),
                &mut self.scratch.order,
                &mut self.scratch.rays,
                &mut self.scratch.occluded,
                &mut self.occluded,
                |r| b.occluded(r),
                |r, o| b.occluded_stream(r, o),
            );
            self.distances.clear();
            self.distances
                .extend(self.occluded.iter().map(|&hit| if hit { 0.0 } else { 1.0 }));
        } else {
            run_queries(
                (mode, layout, points, spp),
                self.rays.as_slice(),
                &mut self.scratch.order,
                &mut self.scratch.rays,
                &mut self.scratch.distances,
                &mut self.distances,
                |r| b.nearest_hit(r).map_or(f32::INFINITY, |h| h.t),
                |r, o| b.nearest_distance_stream(r, o),
            );
            kernel::rho_in_place(
                self.config.rho,
                &mut self.distances,
                self.config.max_distance,
            );
        }
    }
}

/// Answers one query per ray of the point-major `rays` into `out` (same order), submitting
/// them as `mode` says: one by one with `single`, or in batches with `batch` (per point, or
/// the whole batch permuted into `layout` through the scratch buffers).
#[allow(clippy::too_many_arguments)]
fn run_queries<T: Copy + Default>(
    (mode, layout, points, spp): (QueryMode, RayLayout, usize, usize),
    rays: RaySlice<'_>,
    order: &mut Vec<u32>,
    traced: &mut RayStream,
    traced_out: &mut Vec<T>,
    out: &mut Vec<T>,
    single: impl Fn(&Ray) -> T,
    batch: impl Fn(RaySlice<'_>, &mut [T]),
) {
    // Every element is overwritten below, so the old values may stay.
    out.resize(rays.len(), T::default());
    match mode {
        QueryMode::Single => {
            for (o, r) in out.iter_mut().zip(rays.iter()) {
                *o = single(&r);
            }
        }
        QueryMode::Packet => {
            for (o, r) in out.chunks_mut(spp).zip(rays.chunks(spp)) {
                batch(r, o);
            }
        }
        QueryMode::Stream => {
            if layout::trace_order(layout, rays, points, spp, order) {
                traced.gather(rays, order);
                traced_out.resize(rays.len(), T::default());
                batch(traced.as_slice(), traced_out);
                for (&i, &v) in order.iter().zip(traced_out.iter()) {
                    out[i as usize] = v;
                }
            } else {
                batch(rays, out);
            }
        }
    }
}
