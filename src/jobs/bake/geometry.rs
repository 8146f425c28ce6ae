//! Which geometry a bake traces besides the mesh it bakes: occluders that shade but are not
//! baked, self-occlusion by object, and transfer bakes from high-poly meshes
//! (the `transfer` module).
//!
//! - **Occluders** are appended to the traced mesh after the baked one (the *receiver*), so
//!   the receiver's triangle ids are unchanged; they occlude every point and take part in
//!   contacts ([`crate::scene::ContactIndex`]): a vertex resting on an occluder floor is a
//!   contact.
//! - **Self-occlusion by object** ([`SelfOcclusion::Object`]): each object of the receiver
//!   (an OBJ `o`/`g` object, a glTF node; PLY and STL are one object) is traced against its
//!   own triangles and the occluders only, over a backend built for it.
//! - Without any of them the bake traces the receiver alone, exactly as before.

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use super::shard::ShardSpec;
use super::traced::{GeometrySource, Run, concat, trace};
use super::transfer::Transfer;
use super::{BakeTarget, Items, WorkList};
use crate::backend::BackendInfo;
use crate::error::{Error, Result};
use crate::jobs::Progress;
use crate::output::{self, PathCheck, Provenance};
use crate::scene::TriangleMesh;

/// Which surfaces occlude a point of the receiver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SelfOcclusion {
    /// Every triangle of the receiver occludes every point.
    #[default]
    All,
    /// Each object occludes only its own points (the occluders occlude every point).
    Object,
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
