//! A bake's plan and what it reports: the target, the plan, the warnings, the result, and
//! the checks that need no mesh.

use std::fmt;
use std::path::PathBuf;

use super::bent::BentNormals;
use super::geometry::BakeGeometry;
use super::lightmap::{MAX_SUPERSAMPLE, MapSize};
use super::shard::ShardSpec;
use super::vertex::NormalsKind;
use super::write::check_extension;
use crate::backend::BackendInfo;
use crate::error::{Error, Result};
use crate::estimator::AdaptiveConfig;
use crate::files::FilePolicy;
use crate::jobs::adaptive::AdaptiveSummary;
use crate::jobs::{Sampling, Tracing};
use crate::output::{self, Provenance};
use crate::scene::Scene;

/// What a bake produces.
#[derive(Clone, Debug, PartialEq)]
pub enum BakeTarget {
    /// One value per vertex: a binary PLY or a GLB (by the extension) and, optionally, a CSV.
    Vertex {
        /// The PLY or GLB to write.
        ply: PathBuf,
        /// The CSV to write (not for a shard).
        csv: Option<PathBuf>,
        /// The hemisphere axis: the file's normals or the welded smooth ones.
        normals: NormalsKind,
    },
    /// A lightmap over the mesh's texture coordinates: an EXR (Y, A) and,
    /// optionally, a PNG preview beside it; or a GLB of the mesh with the map as its
    /// occlusion texture (by the extension).
    Lightmap {
        /// The EXR or GLB to write.
        out: PathBuf,
        /// Texels across and down.
        size: MapSize,
        /// Texels of padding dilated into the gutter around the UV charts.
        padding: u32,
        /// Points per texel edge (N×N points averaged per texel).
        supersample: u32,
        /// Skip triangles whose texture coordinates have zero area (an error otherwise).
        skip_degenerate_uvs: bool,
        /// The PNG preview to write beside an EXR, if any (a GLB has none).
        preview: Option<output::MapPreview>,
        /// Replace the mesh's texture coordinates by a new atlas
        /// ([`crate::scene::unwrap`]) and write the unwrapped mesh with the map: in the GLB, or
        /// beside the EXR as an OBJ ([`super::unwrapped_obj_path`]).
        unwrap: bool,
    },
}

/// A bake: the mesh, the target, and whether it is one shard of several.
#[derive(Clone, Debug)]
pub struct BakePlan<'a> {
    /// The mesh, loaded with its sidecar.
    pub scene: &'a Scene,
    /// What to write.
    pub target: BakeTarget,
    /// `Some(K/N)`: bake only part `K` of `N` into `OUT.shard-K-of-N`.
    pub shard: Option<ShardSpec>,
    /// Sampler and estimator.
    pub sampling: Sampling,
    /// Backend.
    pub tracing: Tracing,
    /// Lightmaps: also bake bent normals into this EXR.
    pub bent_normals: Option<BentNormals>,
    /// What is traced besides the mesh: occluders, self-occlusion by object, a transfer's
    /// high meshes ([`super::geometry`]).
    pub geometry: BakeGeometry,
    /// Sample each item's points adaptively: the outputs gain each item's samples and
    /// half-width (not with bent normals or a transfer).
    pub adaptive: Option<AdaptiveConfig>,
    /// Where the bake may read and write ([`crate::files`]): the outputs it derives from the
    /// named ones (previews, the unwrapped OBJ, the shard file) replace only files obscurance
    /// wrote unless it forces them.
    pub files: FilePolicy,
}

/// Something about the mesh a bake works around rather than fails on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BakeWarning {
    /// Texels inside more than one UV triangle; each takes the lowest-numbered one.
    OverlappingTexels(usize),
    /// Triangles reaching outside the unit UV square; their parts outside are not baked.
    OutsideTriangles(usize),
    /// Triangles with zero UV area, skipped as the plan asked.
    SkippedDegenerateUvs(usize),
    /// Vertices used by no triangle; they are not baked (value 0).
    UnusedVertices(usize),
    /// glTF primitives whose `COLOR_0` the GLB replaces with the obscurance.
    ReplacedColors(usize),
    /// glTF materials whose `occlusionTexture` the GLB replaces with the lightmap.
    ReplacedOcclusion(usize),
}

impl fmt::Display for BakeWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            BakeWarning::OverlappingTexels(n) => write!(
                f,
                "{n} texels lie inside more than one UV triangle (overlapping UVs); each takes the lowest-numbered triangle"
            ),
            BakeWarning::OutsideTriangles(n) => write!(
                f,
                "{n} triangles reach outside the unit UV square; their parts outside are not baked"
            ),
            BakeWarning::SkippedDegenerateUvs(n) => write!(
                f,
                "{n} triangles with degenerate texture coordinates skipped"
            ),
            BakeWarning::UnusedVertices(n) => write!(
                f,
                "{n} vertices used by no triangle are not baked (value 0)"
            ),
            BakeWarning::ReplacedColors(n) => write!(
                f,
                "{n} glTF primitive(s) have a COLOR_0; the output replaces it with the obscurance"
            ),
            BakeWarning::ReplacedOcclusion(n) => write!(
                f,
                "{n} glTF material(s) have an occlusionTexture; the output replaces it with the lightmap"
            ),
        }
    }
}

impl BakeWarning {
    /// How many vertices, texels or triangles it concerns.
    pub fn count(&self) -> usize {
        match *self {
            BakeWarning::OverlappingTexels(n)
            | BakeWarning::OutsideTriangles(n)
            | BakeWarning::SkippedDegenerateUvs(n)
            | BakeWarning::UnusedVertices(n)
            | BakeWarning::ReplacedColors(n)
            | BakeWarning::ReplacedOcclusion(n) => n,
        }
    }
}

/// A finished bake.
#[derive(Clone, Debug)]
pub struct BakeResult {
    /// The files written.
    pub written: Vec<PathBuf>,
    /// Items (vertices or texels) baked by this run.
    pub items: usize,
    /// Items of the whole bake.
    pub total: usize,
    /// Seconds spent preparing the work (normals or rasterisation).
    pub prepare_secs: f64,
    /// Seconds spent tracing, the backend's build excluded.
    pub bake_secs: f64,
    /// Obscurance rays traced.
    pub rays: f64,
    /// Where sampled adaptively: the samples the items took.
    pub adaptive: Option<AdaptiveSummary>,
    /// Items whose projection missed the high meshes (transfer bakes): value 0, A = 0.
    pub missed: usize,
    /// The backend it was traced with.
    pub backend: BackendInfo,
    /// What the outputs record.
    pub provenance: Provenance,
}

/// Checks a bake's outputs and options that need no mesh (output extensions, a CSV with a
/// shard, the supersampling), so a caller can refuse a bad plan before loading anything;
/// [`prepare_bake`](super::prepare_bake) checks them too.
pub fn check_target(target: &BakeTarget, shard: Option<ShardSpec>) -> Result<()> {
    match target {
        BakeTarget::Vertex { ply, csv, .. } => {
            check_extension("out", ply, "ply")?;
            if let (Some(_), Some(csv)) = (shard, csv) {
                let reason = "a shard writes no CSV; give the CSV to the merge";
                return Err(Error::invalid_field("csv", csv.display(), reason));
            }
        }
        BakeTarget::Lightmap {
            out, supersample, ..
        } => {
            check_extension("out", out, "exr")?;
            if *supersample == 0 || *supersample > MAX_SUPERSAMPLE {
                let reason = format!("must be between 1 and {MAX_SUPERSAMPLE}");
                return Err(Error::invalid_field("supersample", supersample, reason));
            }
        }
    }
    Ok(())
}
