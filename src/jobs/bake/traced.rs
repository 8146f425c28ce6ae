//! What every kind of bake traces with: the extra mesh files it reads ([`GeometrySource`]),
//! meshes joined for one backend ([`concat`]), and a work list traced over a backend built for
//! a mesh ([`trace`]).

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;

use super::{Items, WorkList, bake_work};
use crate::backend::{BackendInfo, RayBackend};
use crate::error::{Error, Result};
use crate::estimator::AdaptiveConfig;
use crate::jobs::dispatch::{Sampled, with_backend_job};
use crate::jobs::{Progress, SamplerJob, Sampling, Tracing};
use crate::sampling::HemisphereSampler;
use crate::scene::{LoadedMesh, TriangleMesh};

/// A mesh file a bake reads besides its own: its path and its loaded triangles.
#[derive(Clone, Debug)]
pub struct GeometrySource {
    /// The file.
    pub path: PathBuf,
    /// Its mesh.
    pub mesh: Arc<TriangleMesh>,
    /// The files its loader read besides it (a glTF's buffers and images).
    pub references: Vec<PathBuf>,
    /// The hash of every byte its geometry was read from
    /// ([`content_hash`](crate::scene::content_hash)).
    pub content_hash: u64,
}

impl GeometrySource {
    /// The source of a loaded mesh file.
    pub fn from_loaded(path: &Path, loaded: LoadedMesh) -> GeometrySource {
        GeometrySource {
            path: path.to_owned(),
            mesh: Arc::new(loaded.mesh),
            references: loaded.references,
            content_hash: loaded.content_hash,
        }
    }
}

/// The meshes in order as one mesh (positions and triangles appended, each mesh's vertex
/// normals where it has them), for tracing: triangle `t` of mesh `k` becomes triangle `t`
/// plus the triangles of the meshes before it.
pub fn concat(meshes: &[&TriangleMesh]) -> Result<TriangleMesh> {
    let nv: usize = meshes.iter().map(|m| m.num_vertices()).sum();
    let nt: usize = meshes.iter().map(|m| m.num_triangles()).sum();
    if nv > u32::MAX as usize {
        let what = format!("the traced meshes have {nv} vertices, more than a mesh can index");
        return Err(Error::InvalidConfig(what));
    }
    let mut positions = Vec::with_capacity(nv);
    let mut triangles = Vec::with_capacity(nt);
    let any_normals = meshes.iter().any(|m| m.has_vertex_normals());
    let mut normals = Vec::with_capacity(if any_normals { nv } else { 0 });
    for m in meshes {
        let base = positions.len() as u32;
        positions.extend((0..m.num_vertices() as u32).map(|i| m.vertex(i)));
        triangles.extend(m.indices().iter().map(|t| t.map(|i| i + base)));
        if any_normals {
            match m.vertex_normals() {
                Some(n) => normals.extend_from_slice(n),
                // Zero normals: the face normal where used.
                None => normals.resize(positions.len(), Vec3::ZERO),
            }
        }
    }
    let mesh = TriangleMesh::new(positions, triangles, any_normals.then_some(normals));
    if mesh.num_triangles() != nt {
        let what = format!(
            "{} of the traced meshes' {nt} triangles are degenerate at their joint scale",
            nt - mesh.num_triangles()
        );
        return Err(Error::InvalidConfig(what));
    }
    Ok(mesh)
}

/// How a bake samples and traces: the sampler and estimator, adaptive sampling if any, and
/// the backend.
pub(super) type Run<'a> = (Sampling, Option<AdaptiveConfig>, &'a Tracing);

/// The obscurance of a work list on one traced mesh: [`bake_work`] as a [`SamplerJob`].
pub(super) struct TraceJob<'a> {
    /// The traced mesh (the contacts' mesh too).
    pub mesh: &'a TriangleMesh,
    /// Sampler and estimator.
    pub sampling: Sampling,
    /// Adaptive sampling, if any.
    pub adaptive: Option<AdaptiveConfig>,
    /// The work.
    pub work: &'a WorkList,
    /// Progress, in the work list's items.
    pub progress: Progress<'a>,
    /// Cancellation.
    pub cancel: &'a std::sync::atomic::AtomicBool,
}

impl SamplerJob for TraceJob<'_> {
    type Output = Items;

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Items> {
        let (mesh, work) = (self.mesh, self.work);
        let config = self.sampling.estimator;
        let adaptive = self.adaptive.as_ref();
        bake_work(
            backend,
            mesh,
            sampler,
            config,
            adaptive,
            work,
            self.progress,
            self.cancel,
        )
    }
}

/// Traces `work` over `mesh` with a backend built for it: the values and the backend.
pub(super) fn trace(
    mesh: Arc<TriangleMesh>,
    (sampling, adaptive, tracing): Run<'_>,
    work: &WorkList,
    progress: Progress<'_>,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<(Items, BackendInfo)> {
    let job = TraceJob {
        mesh: &mesh,
        sampling,
        adaptive,
        work,
        progress,
        cancel,
    };
    let job = Sampled {
        sampler: sampling.sampler,
        job,
    };
    with_backend_job(tracing.kind, mesh.clone(), &tracing.config, job)
}

/// `info` with `other`'s build time added.
pub(super) fn add_build(mut info: BackendInfo, other: &BackendInfo) -> BackendInfo {
    info.build_secs += other.build_secs;
    info.memory_bytes = match (info.memory_bytes, other.memory_bytes) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    info
}
