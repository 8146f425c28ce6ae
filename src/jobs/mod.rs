//! The library's jobs: render, points, bake (vertex or lightmap, whole or one shard), merge
//! and the sampler study. Each takes a plan (the scene, how to sample, which backend, the
//! job's options) and returns its result with what a caller reports (timings, counts, the
//! backend, warnings, provenance). Jobs print nothing; progress and cancellation reach them
//! as a callback and a flag. Files are written through [`crate::output`].
//!
//! Jobs run on the current rayon pool: build it with [`crate::backend::worker_pool`], which
//! prepares every worker for tracing, as the command line does.

pub mod adaptive;
pub mod bake;
mod dispatch;
pub mod memory;
pub mod points;
pub mod render;
pub mod study;

pub use dispatch::{BackendJob, SamplerJob, with_backend_job, with_sampler_job};

use crate::backend::{BackendConfig, BackendKind};
use crate::estimator::EstimatorConfig;
use crate::sampling::SamplerConfig;

/// How a job samples: the hemisphere sampler and the estimator (ρ, dmax, query mode).
#[derive(Clone, Copy, Debug)]
pub struct Sampling {
    /// The sampler, its sample count and seed.
    pub sampler: SamplerConfig,
    /// ρ, dmax and how rays reach the backend.
    pub estimator: EstimatorConfig,
}

/// Which backend a job traces with, and how it is built.
#[derive(Clone, Debug)]
pub struct Tracing {
    /// The backend.
    pub kind: BackendKind,
    /// Its build options.
    pub config: BackendConfig,
}

/// Progress: called once with `(0, 0)` when tracing starts (the backend built, before the
/// first ray), so that a rate or an ETA counts tracing alone, then from worker threads with
/// the number of items just finished and the obscurance rays traced for them (an adaptive
/// bake's rays are known only as its items finish).
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

impl Default for Tracing {
    fn default() -> Self {
        Tracing {
            kind: BackendKind::DEFAULT,
            config: BackendConfig::default(),
        }
    }
}
