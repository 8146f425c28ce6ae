//! The obscurance estimator: W(P) ≈ mean of ρ(d) over cosine-weighted directions around n
//! (or another distribution, weight, cone and near limit: [`directions`]).

pub mod adaptive;
mod bent;
pub mod directions;
pub(crate) mod kernel;
mod options;
mod query;
mod rho;

pub use adaptive::{AdaptiveConfig, AdaptiveEstimate, AdaptiveSchedule};
pub use directions::{Distribution, WarpKind, Weight};
pub use query::QueryMode;
pub use rho::Rho;

use glam::{Vec2, Vec3};

use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::geom::spawn::{OwnSurface, SpawnRule};
use crate::geom::{Ray, RaySlice, RayStream};
use crate::sampling::{HemisphereSampler, PointId};
use crate::scene::TriangleMesh;

/// The revision of the estimator's arithmetic: bumped whenever the bits an estimate gives for
/// the same inputs change (warp, samplers, summation), so that cached results such as the
/// study's references are recomputed. 2: the polynomial sin/cos warp and the fixed-order sum;
/// 3: origins moved off contacts ([`crate::scene::ContactIndex`]); 4: contact offsets at
/// least their triangles' rounding near the coordinate origin, and floors wound downwards
/// under a bottom face turned to their free side.
pub const NUMERICS_REVISION: u32 = 4;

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
    /// The point's own surface, which never counts as a contact
    /// ([`crate::scene::ContactIndex`]).
    pub own: OwnSurface,
}

/// What is estimated: ρ, dmax and the directions ([`directions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// The obscurance function.
    pub rho: Rho,
    /// dmax: hits at or beyond it count as misses.
    pub max_distance: f32,
    /// How rays are submitted to the backend ([`QueryMode::Stream`] by default).
    pub queries: QueryMode,
    /// How sample directions are distributed (cosine by default).
    pub distribution: Distribution,
    /// How each direction's ρ is weighted (cosine by default).
    pub weight: Weight,
    /// Half-angle in degrees of the cone around the normal directions are drawn from, in
    /// (0, 90] (90, the hemisphere, by default).
    pub spread_degrees: f32,
    /// Hits nearer than this do not count: every ray starts this far along its direction
    /// from its origin (0 by default).
    pub min_distance: f32,
    /// How the sampler's points reach the polar warps (as they are, [`WarpKind::Polar`], by
    /// default).
    pub warp: WarpKind,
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
            distribution: Distribution::default(),
            weight: Weight::default(),
            spread_degrees: Self::HEMISPHERE_DEGREES,
            min_distance: 0.0,
            warp: WarpKind::default(),
        })
    }

    /// The default spread: the whole hemisphere.
    pub const HEMISPHERE_DEGREES: f32 = 90.0;

    /// The same configuration with rays submitted as `queries`.
    pub fn with_queries(self, queries: QueryMode) -> Self {
        EstimatorConfig { queries, ..self }
    }
}

/// Per-thread estimator state: reusable ray buffers, over a shared backend and sampler.
pub struct Estimator<'a, B, S> {
    backend: &'a B,
    sampler: &'a S,
    config: EstimatorConfig,
    warp: directions::Warp,
    spawn: SpawnRule,
    contacts: Option<&'a TriangleMesh>,
    near: Vec<u32>,
    origins: Vec<Vec3>,
    us: Vec<Vec2>,
    rays: RayStream,
    distances: Vec<f32>,
    occluded: Vec<bool>,
    weights: Vec<f32>,
}

impl<'a, B: RayBackend, S: HemisphereSampler> Estimator<'a, B, S> {
    /// An estimator tracing with `backend`, drawing directions from `sampler`; rays leaving
    /// their points by the scene's `spawn` rule ([`crate::scene::TriangleMesh::spawn_rule`]).
    pub fn new(backend: &'a B, sampler: &'a S, config: EstimatorConfig, spawn: SpawnRule) -> Self {
        Estimator {
            backend,
            sampler,
            config,
            warp: config.kernel_warp(),
            spawn,
            contacts: None,
            near: Vec::new(),
            origins: Vec::new(),
            us: Vec::new(),
            rays: RayStream::default(),
            distances: Vec::new(),
            occluded: Vec::new(),
            weights: Vec::new(),
        }
    }

    /// The same estimator with origins moved off each point's contacts on `mesh` (the scene the
    /// backend traces; [`crate::scene::ContactIndex`]); without it, origins follow the spawn
    /// rule alone.
    pub fn with_contacts(self, mesh: &'a TriangleMesh) -> Self {
        Estimator {
            contacts: Some(mesh),
            ..self
        }
    }

    /// The origin of `point`'s rays: the spawn rule, moved off its contacts where the
    /// estimator has a contact index.
    pub fn origin(&mut self, point: &SurfacePoint) -> Vec3 {
        match self.contacts {
            Some(mesh) => mesh.contacts().origin(
                mesh,
                self.spawn,
                point.p,
                point.leave_dir,
                point.own,
                &mut self.near,
            ),
            None => self.spawn.origin(point.p, point.leave_dir),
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
        self.run::<false>(points, out, &mut []);
    }

    /// [`Self::estimate_batch`], and with `BENT` each point's bent normal written to `bent`
    /// (same length; [`bent`]). Without it the bent-normal code is compiled out.
    fn run<const BENT: bool>(
        &mut self,
        points: &[SurfacePoint],
        out: &mut [f32],
        bent: &mut [Vec3],
    ) {
        debug_assert_eq!(points.len(), out.len());
        debug_assert!(!BENT || points.len() == bent.len());
        let spp = self.sampler.samples_per_point() as usize;
        let inv = 1.0 / spp as f64;
        if spp <= MAX_BATCH_RAYS {
            let group = MAX_BATCH_RAYS / spp;
            for (k, (points, out)) in points.chunks(group).zip(out.chunks_mut(group)).enumerate() {
                self.generate(points, 0, spp);
                self.trace(spp);
                kernel::point_means(&self.distances, spp, out);
                if BENT {
                    let bent = &mut bent[k * group..k * group + points.len()];
                    for (j, (b, p)) in bent.iter_mut().zip(points).enumerate() {
                        let sum = bent::sum(&self.rays, &self.distances, j * spp..(j + 1) * spp);
                        *b = bent::finish(sum, p.n);
                    }
                }
            }
        } else {
            for (i, (point, o)) in points.iter().zip(out).enumerate() {
                let mut sum = 0.0;
                let mut dir = glam::DVec3::ZERO;
                for first in (0..spp).step_by(MAX_BATCH_RAYS) {
                    let take = (spp - first).min(MAX_BATCH_RAYS);
                    self.generate(std::slice::from_ref(point), first, take);
                    self.trace(take);
                    sum += kernel::sum(&self.distances);
                    if BENT {
                        dir += bent::sum(&self.rays, &self.distances, 0..take);
                    }
                }
                *o = (sum * inv) as f32;
                if BENT {
                    bent[i] = bent::finish(dir, point.n);
                }
            }
        }
    }

    /// Makes the batch's rays those `first .. first + take` of each of `points`, starting
    /// `min_distance` along their directions.
    fn generate(&mut self, points: &[SurfacePoint], first: usize, take: usize) {
        let mut origins = std::mem::take(&mut self.origins);
        origins.clear();
        origins.extend(points.iter().map(|p| self.origin(p)));
        self.generate_with(points, &origins, &[], first, take);
        self.origins = origins;
    }

    /// [`Self::generate`] from the points' `origins`, each point's rays those of its replicate
    /// in `replicates` (replicate 0 for all where it is empty).
    fn generate_with(
        &mut self,
        points: &[SurfacePoint],
        origins: &[Vec3],
        replicates: &[u32],
        first: usize,
        take: usize,
    ) {
        self.rays.resize(points.len() * take);
        let near = self.config.min_distance;
        kernel::generate_rays(
            self.sampler,
            points,
            origins,
            replicates,
            first as u32,
            take,
            self.config.max_distance - near,
            self.warp,
            self.config.warp,
            &mut self.us,
            &mut self.rays,
            &mut self.weights,
        );
        if near > 0.0 {
            kernel::advance_origins(&mut self.rays, near);
        }
    }

    /// Traces the pending rays (whole points of `spp` rays each, point-major) and leaves their
    /// weighted ρ values in `self.distances`, in the same order.
    fn trace(&mut self, spp: usize) {
        let (mode, b) = (self.config.queries, self.backend);
        let rays = self.rays.as_slice();
        if self.config.rho.is_binary() {
            run_queries(
                mode,
                spp,
                rays,
                &mut self.occluded,
                |r| b.occluded(r),
                |r, o| b.occluded_stream(r, o),
            );
            self.distances.clear();
            self.distances
                .extend(self.occluded.iter().map(|&hit| if hit { 0.0 } else { 1.0 }));
        } else {
            run_queries(
                mode,
                spp,
                rays,
                &mut self.distances,
                |r| b.nearest_hit(r).map_or(f32::INFINITY, |h| h.t),
                |r, o| b.nearest_distance_stream(r, o),
            );
            if self.config.min_distance > 0.0 {
                kernel::add_in_place(&mut self.distances, self.config.min_distance);
            }
            kernel::rho_in_place(
                self.config.rho,
                &mut self.distances,
                self.config.max_distance,
            );
        }
        if let directions::Warp::UniformCosine { .. } = self.warp {
            kernel::multiply_in_place(&mut self.distances, &self.weights);
        }
    }
}

/// Answers one query per ray of `rays` (whole points of `spp` rays each) into `out`, in the
/// same order, submitting them as `mode` says: one by one with `single`, or with `batch` per
/// point or for the whole slice.
fn run_queries<T: Copy + Default>(
    mode: QueryMode,
    spp: usize,
    rays: RaySlice<'_>,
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
        QueryMode::Stream => batch(rays, out),
    }
}
