//! Which geometry a bake traces besides the mesh it bakes: occluders that shade but are not
//! baked, self-occlusion by object, and transfer bakes from high-poly meshes
//! ([`super::transfer`]).
//!
//! - **Occluders** are appended to the traced mesh after the baked one (the *receiver*), so
//!   the receiver's triangle ids are unchanged; they occlude every point and take part in
//!   contacts ([`crate::scene::ContactIndex`]): a vertex resting on an occluder floor is a
//!   contact.
//! - **Self-occlusion by object** ([`SelfOcclusion::Object`]): each object of the receiver
//!   (an OBJ `o`/`g` object, a glTF node; PLY and STL are one object) is traced against its
//!   own triangles and the occluders only, over a backend built for it.
//! - Without any of them the bake traces the receiver alone, exactly as before.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;

use super::shard::ShardSpec;
use super::{BakeTarget, Items, WorkList, bake_work};
use crate::backend::{BackendInfo, RayBackend};
use crate::error::{Error, Result};
use crate::estimator::AdaptiveConfig;
use crate::jobs::dispatch::{Sampled, with_backend_job};
use crate::jobs::{Progress, SamplerJob, Sampling, Tracing};
use crate::output::{self, PathCheck, Provenance};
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

/// Which surfaces occlude a point of the receiver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelfOcclusion {
    /// Every triangle of the receiver occludes every point.
    #[default]
    All,
    /// Each object occludes only its own points (the occluders occlude every point).
    Object,
}

/// A transfer bake: the values of the high-poly meshes' surface, projected onto the
/// receiver's points (see [`super::transfer`]).
#[derive(Clone, Debug)]
pub struct Transfer {
    /// The high-poly meshes, traced as one.
    pub from: Vec<GeometrySource>,
    /// A cage with the receiver's topology: rays start at its points instead of at the
    /// extruded receiver.
    pub cage: Option<GeometrySource>,
    /// How far along its normal a receiver point is pushed out before the projection ray is
    /// cast back (without a cage).
    pub extrusion: f32,
    /// How far past the receiver's surface the projection ray reaches.
    pub max_ray_distance: f32,
    /// The receiver occludes too (after the high meshes, before the occluders).
    pub occlude_with_low: bool,
    /// A lightmap's miss map: a PNG of the texels whose projection missed.
    pub miss_map: Option<PathBuf>,
}

/// The geometry a bake traces besides its receiver; the default is none.
#[derive(Clone, Debug, Default)]
pub struct BakeGeometry {
    /// A transfer bake.
    pub transfer: Option<Transfer>,
    /// Geometry that occludes every point but is not baked.
    pub occluders: Vec<GeometrySource>,
    /// Which of the receiver's triangles occlude which points.
    pub self_occlusion: SelfOcclusion,
}

impl BakeGeometry {
    /// Whether the bake traces its receiver alone.
    pub fn is_plain(&self) -> bool {
        self.transfer.is_none()
            && self.occluders.is_empty()
            && self.self_occlusion == SelfOcclusion::All
    }

    /// Every extra mesh, under its plan field.
    fn sources(&self) -> Vec<(&'static str, &GeometrySource)> {
        let mut files = Vec::new();
        if let Some(t) = &self.transfer {
            files.extend(t.from.iter().map(|s| ("from", s)));
            files.extend(t.cage.iter().map(|s| ("cage", s)));
        }
        files.extend(self.occluders.iter().map(|s| ("occluders", s)));
        files
    }

    /// Bytes the extra meshes hold with the BVH `kind` builds over them, for the bake's
    /// memory estimate.
    pub fn memory_bytes(&self, kind: crate::backend::BackendKind) -> u64 {
        self.sources()
            .iter()
            .map(|(_, s)| crate::jobs::memory::mesh_bytes(&s.mesh, kind))
            .sum()
    }

    /// Checks the plan against the receiver: a transfer bake's options and its cage's
    /// topology, the combinations that do not apply, and, with the bake's own files in
    /// `check`, that no output is one of the extra files or what their loaders read (or
    /// another output).
    pub fn check(
        &self,
        check: PathCheck,
        receiver: (&Path, &TriangleMesh),
        target: &BakeTarget,
        shard: Option<ShardSpec>,
    ) -> Result<()> {
        if let Some(t) = &self.transfer {
            super::transfer::check(t, receiver, target, shard)?;
            if self.self_occlusion == SelfOcclusion::Object {
                let reason = "a transfer bake traces the high meshes, not the mesh's objects";
                return Err(Error::invalid_field("self_occlusion", "object", reason));
            }
        }
        let mut check = check;
        for (field, source) in self.sources() {
            check = check.input(field, &source.path);
            for r in &source.references {
                check = check.input("reference", r);
            }
        }
        if let Some(miss_map) = self.transfer.as_ref().and_then(|t| t.miss_map.as_ref()) {
            check = check.output("miss_map", miss_map);
        }
        check.check()
    }

    /// Records the extra files (path and hash) and the options in `prov`, so that the outputs
    /// say what they were traced against and shards of different plans do not merge.
    pub fn record(&self, prov: &mut Provenance) -> Result<()> {
        if self.is_plain() {
            return Ok(());
        }
        for (i, (field, source)) in self.sources().into_iter().enumerate() {
            let hash = source.content_hash;
            output::push(prov, &format!("{field}.{i}"), source.path.display());
            output::push(prov, &format!("{field}.{i}.hash"), format!("{hash:016x}"));
        }
        if let Some(t) = &self.transfer {
            if t.cage.is_none() {
                output::push(prov, "extrusion", t.extrusion);
            }
            output::push(prov, "max_ray_distance", t.max_ray_distance);
            output::push(prov, "occlude_with_low", t.occlude_with_low);
        }
        let mode = match self.self_occlusion {
            SelfOcclusion::All => "all",
            SelfOcclusion::Object => "object",
        };
        output::push(prov, "self_occlusion", mode);
        Ok(())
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

/// The values of `part` (the receiver's work) traced with `geometry`: NaN for an item whose
/// projection missed (transfer bakes, which are not sampled adaptively). Returns the values, the tracing seconds (builds
/// excluded) and the backend, its build seconds summed over every backend built.
pub(super) fn bake_with(
    geometry: &BakeGeometry,
    receiver: &Arc<TriangleMesh>,
    run: Run<'_>,
    part: &WorkList,
    progress: Progress<'_>,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<(Items, f64, BackendInfo)> {
    let start = Instant::now();
    let occluders: Vec<&TriangleMesh> = geometry.occluders.iter().map(|s| &*s.mesh).collect();
    let (values, info) = if let Some(t) = &geometry.transfer {
        let run = (run.0, run.2);
        let (v, info) =
            super::transfer::bake(t, receiver, &occluders, run, part, progress, cancel)?;
        (Items::Fixed(v), info)
    } else if geometry.self_occlusion == SelfOcclusion::Object {
        let occluders = concat(&occluders)?;
        super::objects::by_object(receiver, &occluders, run, part, progress, cancel)?
    } else {
        let meshes: Vec<&TriangleMesh> = std::iter::once(&**receiver).chain(occluders).collect();
        trace(Arc::new(concat(&meshes)?), run, part, progress, cancel)?
    };
    let secs = (start.elapsed().as_secs_f64() - info.build_secs).max(0.0);
    Ok((values, secs, info))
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
