//! The obscurance estimator: W(P) ≈ mean of ρ(d) over cosine-weighted directions around n.

mod falloff;

pub use falloff::Rho;

use glam::{Vec2, Vec3};

use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::geom::{Frame, Ray, spawn_origin};
use crate::sampling::warp::sample_cosine_hemisphere;
use crate::sampling::{HemisphereSampler, PointId};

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
    pub ng: Vec3,
}

/// What is estimated: ρ and dmax.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// The obscurance function.
    pub rho: Rho,
    /// dmax: hits at or beyond it count as misses.
    pub max_distance: f32,
}

impl EstimatorConfig {
    /// A checked configuration: `max_distance` must be finite and positive.
    pub fn new(rho: Rho, max_distance: f32) -> Result<Self> {
        if !(max_distance.is_finite() && max_distance > 0.0) {
            return Err(Error::InvalidConfig(format!(
                "--dmax {max_distance}: must be finite and greater than 0"
            )));
        }
        Ok(EstimatorConfig { rho, max_distance })
    }
}

/// Per-thread estimator state: a sampler copy and reusable ray buffers, over a shared backend.
pub struct Estimator<'b, B, S> {
    backend: &'b B,
    sampler: S,
    config: EstimatorConfig,
    spawn_floor: f32,
    us: Vec<Vec2>,
    rays: Vec<Ray>,
    owners: Vec<u32>,
    distances: Vec<f32>,
    occluded: Vec<bool>,
    sums: Vec<f64>,
}

impl<'b, B: RayBackend, S: HemisphereSampler> Estimator<'b, B, S> {
    /// An estimator tracing with `backend`, drawing directions from `sampler`; `spawn_floor` is
    /// the scene's spawn-offset floor ([`crate::scene::TriangleMesh::spawn_floor`]).
    pub fn new(backend: &'b B, sampler: S, config: EstimatorConfig, spawn_floor: f32) -> Self {
        Estimator {
            backend,
            sampler,
            config,
            spawn_floor,
            us: Vec::new(),
            rays: Vec::new(),
            owners: Vec::new(),
            distances: Vec::new(),
            occluded: Vec::new(),
            sums: Vec::new(),
        }
    }

    /// The obscurance of one point.
    pub fn estimate(&mut self, point: &SurfacePoint) -> f32 {
        let mut out = [0.0];
        self.estimate_batch(std::slice::from_ref(point), &mut out);
        out[0]
    }

    /// The obscurance of each point, written to `out` (same length). All the points' rays are
    /// traced as batches of up to [`MAX_BATCH_RAYS`].
    pub fn estimate_batch(&mut self, points: &[SurfacePoint], out: &mut [f32]) {
        debug_assert_eq!(points.len(), out.len());
        let spp = self.sampler.samples_per_point() as usize;
        self.sums.clear();
        self.sums.resize(points.len(), 0.0);
        self.rays.clear();
        self.owners.clear();
        for (owner, point) in points.iter().enumerate() {
            let frame = Frame::from_normal(point.n);
            let origin = spawn_origin(point.p, point.ng, self.spawn_floor);
            let mut first = 0;
            while first < spp {
                let take = (spp - first).min(MAX_BATCH_RAYS - self.rays.len());
                self.us.resize(take, Vec2::ZERO);
                self.sampler.fill_2d(point.id, first as u32, &mut self.us);
                let t_max = self.config.max_distance;
                self.rays.extend(self.us.iter().map(|&u| {
                    Ray::new(origin, frame.to_world(sample_cosine_hemisphere(u)), t_max)
                }));
                self.owners.extend(std::iter::repeat_n(owner as u32, take));
                first += take;
                if self.rays.len() == MAX_BATCH_RAYS {
                    self.flush();
                }
            }
        }
        self.flush();
        let inv = 1.0 / spp as f64;
        for (o, sum) in out.iter_mut().zip(&self.sums) {
            *o = (sum * inv) as f32;
        }
    }

    /// Traces the pending rays and adds their ρ to their points' sums.
    fn flush(&mut self) {
        let n = self.rays.len();
        if n == 0 {
            return;
        }
        if self.config.rho.is_binary() {
            self.occluded.resize(n, false);
            self.backend.occluded_batch(&self.rays, &mut self.occluded);
            for (&owner, &hit) in self.owners.iter().zip(&self.occluded) {
                if !hit {
                    self.sums[owner as usize] += 1.0;
                }
            }
        } else {
            self.distances.resize(n, 0.0);
            self.backend
                .nearest_distance_batch(&self.rays, &mut self.distances);
            let (rho, dmax) = (self.config.rho, self.config.max_distance);
            for (&owner, &d) in self.owners.iter().zip(&self.distances) {
                self.sums[owner as usize] += f64::from(rho.eval(d, dmax));
            }
        }
        self.rays.clear();
        self.owners.clear();
    }
}
