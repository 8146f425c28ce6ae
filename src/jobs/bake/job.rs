//! The bake pipeline: the work list (rasterised texels or used vertices), the part a shard
//! bakes, the values, the provenance and the output set.

use std::sync::atomic::AtomicBool;
use std::time::Instant;

use super::atlas::unwrap_mesh;
use super::bent::{bake_items_bent, check_bent};
use super::geometry::bake_with;
use super::lightmap::{lightmap_work, rasterise};
use super::plan::{BakePlan, BakeResult, BakeTarget, BakeWarning, check_target};
use super::vertex::{NormalsKind, VertexNormals, vertex_normals_as, vertex_work};
use super::write::{is_glb, path_check};
use super::{Items, WorkList, bake_work};
use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::estimator::AdaptiveConfig;
use crate::film::AdaptiveMaps;
use crate::jobs::adaptive::{self, AdaptiveSummary, RoundRange};
use crate::jobs::dispatch::{Sampled, with_backend_job};
use crate::jobs::{Progress, SamplerJob, Sampling, memory};
use crate::output::{self, PathCheck};
use crate::sampling::HemisphereSampler;
use crate::scene::TriangleMesh;
use crate::scene::unwrap::{UnwrapStats, Unwrapped};

#[path = "job_write.rs"]
mod job_write;

/// A bake with its work prepared: what it will trace, before any ray is cast.
#[derive(Debug)]
pub struct PreparedBake<'a> {
    plan: BakePlan<'a>,
    part: WorkList,
    total: usize,
    normals: Option<VertexNormals>,
    mesh_hash: u64,
    prepare_secs: f64,
    warnings: Vec<BakeWarning>,
    unwrapped: Option<Unwrapped>,
}

/// Checks `plan` (its target and its files, [`check_paths`](super::check_paths), against every
/// file the mesh's loader read too) and prepares its work: rasterises the lightmap or computes the vertex normals, and keeps the part the
/// shard bakes.
pub fn prepare_bake(plan: BakePlan<'_>) -> Result<PreparedBake<'_>> {
    check_target(&plan.target, plan.shard)?;
    check_bent(&plan.target, plan.bent_normals.as_ref())?;
    if let Some(a) = &plan.adaptive {
        let what = match (&plan.bent_normals, &plan.geometry.transfer) {
            (Some(_), _) => Some("bent normals are not baked adaptively yet"),
            (_, Some(_)) => Some("a transfer bake (--from) is not sampled adaptively yet"),
            _ => None,
        };
        if let Some(reason) = what {
            return Err(Error::invalid_field("target", a.target, reason));
        }
    }
    if plan.bent_normals.is_some() && !plan.geometry.is_plain() {
        let reason = "bent normals are baked from the mesh's own geometry only (no --from, --occluders or --self-occlusion object)";
        return Err(Error::invalid_field("bent_normals", "given", reason));
    }
    let bent = plan.bent_normals.as_ref().map(|b| b.out.as_path());
    let adaptive = plan.adaptive.is_some();
    let inputs = PathCheck::new()
        .policy(&plan.files)
        .loaded("mesh", plan.scene);
    let check = path_check(inputs, &plan.target, plan.shard, bent, adaptive);
    let receiver = (plan.scene.path.as_path(), &*plan.scene.mesh);
    plan.geometry
        .check(check, receiver, &plan.target, plan.shard)?;
    let mesh_path = &plan.scene.path;
    let mesh_hash = plan.scene.content_hash;
    let (kind, config) = (plan.tracing.kind, &plan.tracing.config);
    let prepare = Instant::now();
    let mut warnings = Vec::new();
    let mut unwrapped = None;
    let (work, normals) = match &plan.target {
        BakeTarget::Lightmap {
            size,
            padding,
            supersample,
            skip_degenerate_uvs,
            unwrap,
            ..
        } => {
            // The atlas keeps the triangles and their order: the work differs only in UVs.
            if *unwrap {
                let scene = &plan.scene;
                unwrapped = Some(unwrap_mesh(&scene.mesh, mesh_path, *size, *padding)?);
            }
            let mesh = unwrapped.as_ref().map_or(&*plan.scene.mesh, |u| &u.mesh);
            // Checked before rasterising with the coverage the UV area implies, then with
            // the texels actually covered before the work list is built.
            let extra = plan.geometry.memory_bytes(kind);
            let estimate = |covered| {
                let mut e = memory::lightmap_estimate(mesh, kind, *size, *supersample, covered);
                e.bytes = e.bytes.saturating_add(extra);
                e
            };
            if let Some(guess) = memory::lightmap_coverage_guess(mesh, *size) {
                estimate(guess).check(config.max_memory)?;
            }
            if mesh.uvs().is_none() {
                // The loader knows more than that the mesh has none (glTF: which set).
                let why = plan.scene.asset.missing_uvs.as_deref();
                let why =
                    why.unwrap_or("the mesh has no texture coordinates (vt) for every vertex");
                return Err(Error::Uv {
                    path: mesh_path.clone(),
                    message: format!(
                        "{why}; a lightmap needs them: pass --unwrap to make a UV atlas"
                    ),
                });
            }
            let cov = rasterise(mesh, mesh_path, *size, *skip_degenerate_uvs)?;
            if cov.texels.is_empty() {
                // An output of no texel is no bake: refused rather than written.
                return Err(Error::Uv {
                    path: mesh_path.clone(),
                    message: format!(
                        "no texel of the {} lightmap is covered ({} triangle(s) skipped for degenerate texture coordinates, {} reaching outside the unit UV square): nothing to bake",
                        size.dims(),
                        cov.skipped_degenerate_uvs,
                        cov.outside_triangles
                    ),
                });
            }
            estimate(cov.texels.len() as u64).check(config.max_memory)?;
            warnings.extend(
                [
                    BakeWarning::OverlappingTexels(cov.overlapping_texels),
                    BakeWarning::OutsideTriangles(cov.outside_triangles),
                    BakeWarning::SkippedDegenerateUvs(cov.skipped_degenerate_uvs),
                ]
                .into_iter()
                .filter(|w| w.count() > 0),
            );
            (lightmap_work(mesh, &cov, *supersample), None)
        }
        BakeTarget::Vertex { normals, .. } => {
            let mesh = &plan.scene.mesh;
            let mut estimate = memory::vertex_estimate(mesh, kind);
            estimate.bytes = estimate
                .bytes
                .saturating_add(plan.geometry.memory_bytes(kind));
            estimate.check(config.max_memory)?;
            let normals = vertex_normals_as(mesh, *normals);
            if normals.unused > 0 {
                warnings.push(BakeWarning::UnusedVertices(normals.unused));
            }
            (vertex_work(mesh, &normals), Some(normals))
        }
    };
    let glb = match &plan.target {
        BakeTarget::Vertex { ply: out, .. } | BakeTarget::Lightmap { out, .. } => is_glb(out),
    };
    if let (true, Some(source)) = (
        glb && plan.shard.is_none() && unwrapped.is_none(),
        &plan.scene.gltf,
    ) {
        let lightmap = matches!(plan.target, BakeTarget::Lightmap { .. });
        let n = output::gltf_replaced(source, lightmap);
        if n > 0 {
            warnings.push(match lightmap {
                true => BakeWarning::ReplacedOcclusion(n),
                false => BakeWarning::ReplacedColors(n),
            });
        }
    }
    let total = work.len();
    let prepare_secs = prepare.elapsed().as_secs_f64();
    let range = plan.shard.map_or(0..total, |shard| shard.range(total));
    Ok(PreparedBake {
        part: work.into_part(range),
        plan,
        total,
        normals,
        mesh_hash,
        prepare_secs,
        warnings,
        unwrapped,
    })
}

/// What a bake writes: the values, the bent normals and the adaptive maps where it has them.
type Written = (
    Vec<f32>,
    Option<Vec<glam::Vec3>>,
    Option<(AdaptiveMaps, RoundRange)>,
);

struct BakeBody<'a> {
    mesh: &'a TriangleMesh,
    sampling: Sampling,
    part: &'a WorkList,
    progress: Progress<'a>,
    cancel: &'a AtomicBool,
    bent: bool,
    adaptive: Option<AdaptiveConfig>,
}

/// A bake's items, its bent normals where asked for, and the seconds it traced.
type Baked = (Items, Option<Vec<glam::Vec3>>, f64);

impl SamplerJob for BakeBody<'_> {
    type Output = Baked;

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Baked> {
        let start = Instant::now();
        let estimator = self.sampling.estimator;
        let (mesh, part, progress, cancel) = (self.mesh, self.part, self.progress, self.cancel);
        let (values, bent) = if self.bent {
            let (v, b) =
                bake_items_bent(backend, mesh, sampler, estimator, part, progress, cancel)?;
            (Items::Fixed(v), Some(b))
        } else {
            let adaptive = self.adaptive.as_ref();
            let items = bake_work(
                backend, mesh, sampler, estimator, adaptive, part, progress, cancel,
            )?;
            (items, None)
        };
        Ok((values, bent, start.elapsed().as_secs_f64()))
    }
}

impl PreparedBake<'_> {
    /// Items (vertices or texels) this run bakes.
    pub fn items(&self) -> usize {
        self.part.len()
    }

    /// Items of the whole bake.
    pub fn total(&self) -> usize {
        self.total
    }

    /// The surface points this run traces, item by item: what a benchmark feeds the `points`
    /// job to compare the two on the same points.
    #[cfg(feature = "internals")]
    #[doc(hidden)]
    pub fn work(&self) -> &WorkList {
        &self.part
    }

    /// Rays per item: points per item times samples per point.
    pub fn rays_per_item(&self) -> f64 {
        let spp = u64::from(self.plan.sampling.sampler.count.total());
        (self.part.points_per_item as u64 * spp) as f64
    }

    /// The new atlas's measures, where the bake makes one.
    pub fn unwrap_stats(&self) -> Option<UnwrapStats> {
        self.unwrapped.as_ref().map(|u| u.stats)
    }

    /// What the preparation found to warn about.
    pub fn warnings(&self) -> &[BakeWarning] {
        &self.warnings
    }

    /// Bakes the prepared part and writes the outputs (all or none). `progress` sees the
    /// items finished; when `cancel` becomes true the bake stops, writes nothing and returns
    /// [`Error::Interrupted`].
    pub fn run(self, progress: Progress<'_>, cancel: &AtomicBool) -> Result<BakeResult> {
        let plan = &self.plan;
        let mesh = plan.scene.mesh.clone();
        let body = BakeBody {
            mesh: &mesh,
            sampling: plan.sampling,
            part: &self.part,
            progress,
            cancel,
            bent: plan.bent_normals.is_some(),
            adaptive: plan.adaptive,
        };
        let sampler = plan.sampling.sampler;
        let ((values, bent, bake_secs), backend) = if plan.geometry.is_plain() {
            let job = Sampled { sampler, job: body };
            with_backend_job(plan.tracing.kind, mesh.clone(), &plan.tracing.config, job)?
        } else {
            // Bent normals need plain geometry (checked by prepare_bake).
            let run = (plan.sampling, plan.adaptive, &plan.tracing);
            let (v, secs, info) =
                bake_with(&plan.geometry, &mesh, run, &self.part, progress, cancel)?;
            ((v, None, secs), info)
        };
        let (values, adaptive) = values.into_parts();
        let missed = values.iter().filter(|v| v.is_nan()).count();
        let estimator = &plan.sampling.estimator;
        let mut prov = output::provenance(&plan.scene.path, &sampler, estimator, &backend);
        plan.geometry.record(&mut prov)?;
        if let (Some(config), Some((_, rounds))) = (&plan.adaptive, &adaptive) {
            adaptive::record(&mut prov, config, *rounds);
        }
        let out = match &plan.target {
            BakeTarget::Lightmap {
                out,
                size,
                padding,
                supersample,
                skip_degenerate_uvs,
                ..
            } => {
                output::push(&mut prov, "bake", "lightmap");
                // A square map records its edge; another its width and height.
                if size.is_square() {
                    output::push(&mut prov, "size", size.width);
                } else {
                    output::push(&mut prov, "width", size.width);
                    output::push(&mut prov, "height", size.height);
                }
                output::push(&mut prov, "padding", padding);
                output::push(&mut prov, "supersample", supersample);
                output::push(&mut prov, "skip_degenerate_uvs", skip_degenerate_uvs);
                if let Some(b) = &plan.bent_normals {
                    output::push(&mut prov, "bent_normals", b.space);
                }
                if self.unwrapped.is_some() {
                    output::push(&mut prov, "unwrap", true);
                }
                out
            }
            BakeTarget::Vertex { ply, normals, .. } => {
                output::push(&mut prov, "bake", "vertex");
                // Recorded only where not the default; the merge reads its absence as `mesh`.
                if *normals != NormalsKind::Mesh {
                    output::push(&mut prov, "normals", normals.name());
                }
                ply
            }
        };
        let summary = adaptive.as_ref().map(|(m, r)| {
            let cap = r.max * self.part.points_per_item.max(1) as u32;
            AdaptiveSummary::of(m.samples.iter().copied(), cap)
        });
        let rays = match &summary {
            Some(s) => s.mean_samples * s.items as f64,
            None => self.part.len() as f64 * self.rays_per_item(),
        };
        let written = self.write(out, (values, bent, adaptive), &prov, cancel)?;
        Ok(BakeResult {
            written,
            items: self.part.len(),
            total: self.total,
            prepare_secs: self.prepare_secs,
            bake_secs,
            rays,
            adaptive: summary,
            missed,
            backend,
            provenance: prov,
        })
    }
}

/// Prepares and runs `plan` in one call; see [`prepare_bake`] and [`PreparedBake::run`].
pub fn run_bake(
    plan: BakePlan<'_>,
    progress: Progress<'_>,
    cancel: &AtomicBool,
) -> Result<(BakeResult, Vec<BakeWarning>)> {
    let prepared = prepare_bake(plan)?;
    let warnings = prepared.warnings.clone();
    Ok((prepared.run(progress, cancel)?, warnings))
}
