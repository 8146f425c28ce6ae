//! The one place where a [`BackendKind`] and a [`SamplerConfig`] become concrete types: every
//! job's generic body is a [`BackendJob`] or a [`SamplerJob`], run by [`with_backend_job`] and
//! [`with_sampler_job`], so no job matches on the kinds itself.

use crate::backend::{BackendConfig, BackendInfo, BackendKind, RayBackend, SharedMesh};
use crate::error::Result;
use crate::sampling::{HemisphereSampler, SamplerConfig};
use crate::{with_backend, with_sampler};

/// A job body generic over the backend.
pub trait BackendJob {
    /// What the body returns.
    type Output;
    /// Runs the body with the built backend.
    fn run<B: RayBackend>(self, backend: &B) -> Result<Self::Output>;
}

/// A job body generic over the backend and the sampler.
pub trait SamplerJob {
    /// What the body returns.
    type Output;
    /// Runs the body with the backend and the sampler.
    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Self::Output>;
}

/// Builds the backend `kind` over `mesh` and runs `job` with it; returns the job's output and
/// the backend's description.
pub fn with_backend_job<J: BackendJob>(
    kind: BackendKind,
    mesh: SharedMesh,
    config: &BackendConfig,
    job: J,
) -> Result<(J::Output, BackendInfo)> {
    with_backend!(kind, mesh, config, |b| {
        let info = b.info();
        Ok((job.run(&b)?, info))
    })
}

/// Builds the sampler `config` and runs `job` with `backend` and it.
pub fn with_sampler_job<B: RayBackend, J: SamplerJob>(
    backend: &B,
    config: SamplerConfig,
    job: &mut J,
) -> Result<J::Output> {
    with_sampler!(config, |s| job.run(backend, &s))
}

/// A [`SamplerJob`] run as a [`BackendJob`] with one sampler.
pub(crate) struct Sampled<J> {
    /// The sampler.
    pub sampler: SamplerConfig,
    /// The body.
    pub job: J,
}

impl<J: SamplerJob> BackendJob for Sampled<J> {
    type Output = J::Output;

    fn run<B: RayBackend>(mut self, backend: &B) -> Result<J::Output> {
        with_sampler_job(backend, self.sampler, &mut self.job)
    }
}
