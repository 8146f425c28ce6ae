//! Bent normals of a lightmap bake: per texel, the ρ-weighted mean direction of its samples
//! ([`crate::estimator::Estimator::estimate_batch_bent`]; the shading normal where every
//! sample is occluded), in object space: the space of the loaded mesh's positions (for glTF,
//! after its node transforms). Written as an EXR with float channels R, G, B (x, y, z as
//! signed values in [-1, 1], no 0.5 bias) and A (the lightmap's coverage), padded into the
//! gutter as the lightmap is (each padded texel the component-wise mean of its filled
//! neighbours, so padded texels are not renormalised).

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::AtomicBool;

use glam::Vec3;

use super::BakeTarget;
use super::lightmap::{MapSize, lightmap_film};
use super::{WorkList, bake_chunks, item_means};
use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::estimator::{Estimator, EstimatorConfig};
use crate::output::{self, PendingFile, Provenance};
use crate::sampling::HemisphereSampler;
use crate::scene::TriangleMesh;

/// Values per work item in a shard of a bake with bent normals: the obscurance, then x, y, z.
pub const BENT_VALUES_PER_ITEM: usize = 4;

/// The space bent normals are written in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BentSpace {
    /// The mesh's own coordinates.
    #[default]
    Object,
    /// Each texel's tangent frame (needs tangents, which bakes do not have: refused).
    Tangent,
}

impl BentSpace {
    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            BentSpace::Object => "object",
            BentSpace::Tangent => "tangent",
        }
    }
}

impl fmt::Display for BentSpace {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for BentSpace {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        [BentSpace::Object, BentSpace::Tangent]
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| format!("unknown space `{s}` (expected object or tangent)"))
    }
}

/// A lightmap bake's bent-normal output.
#[derive(Clone, Debug, PartialEq)]
pub struct BentNormals {
    /// The EXR to write.
    pub out: PathBuf,
    /// The space of the vectors.
    pub space: BentSpace,
}

impl BentNormals {
    /// Checks the output's extension and the space: only object space is supported (tangent
    /// space needs per-texel tangent frames, which the bake does not build).
    pub fn check(&self) -> Result<()> {
        if self.out.extension().is_none_or(|e| e != "exr") {
            let reason = "the bent normals must be an .exr file";
            return Err(Error::invalid_field(
                "bent_normals",
                self.out.display(),
                reason,
            ));
        }
        if self.space == BentSpace::Tangent {
            let reason = "is not supported (bakes build no per-texel tangent frames); use object";
            return Err(Error::invalid_field("bent_space", self.space, reason));
        }
        Ok(())
    }
}

/// Checks a bake's bent-normal output ([`BentNormals::check`]): only a lightmap has one.
pub fn check_bent(target: &BakeTarget, bent: Option<&BentNormals>) -> Result<()> {
    let Some(bent) = bent else {
        return Ok(());
    };
    if let BakeTarget::Vertex { .. } = target {
        let reason = "bent normals are baked with a lightmap only";
        return Err(Error::invalid_field(
            "bent_normals",
            bent.out.display(),
            reason,
        ));
    }
    bent.check()
}

/// [`super::bake_items`] with bent normals: each item's value (the same bits) and its bent
/// normal, the normalised sum of its points' bent normals (a point's own where it has one).
pub fn bake_items_bent<B: RayBackend, S: HemisphereSampler + Sync>(
    backend: &B,
    mesh: &TriangleMesh,
    sampler: &S,
    config: EstimatorConfig,
    work: &WorkList,
    progress: crate::jobs::Progress<'_>,
    cancel: &AtomicBool,
) -> Result<(Vec<f32>, Vec<Vec3>)> {
    let k = work.points_per_item.max(1);
    let spawn = mesh.spawn_rule();
    let init = || {
        let e = Estimator::new(backend, sampler, config, spawn).with_contacts(mesh);
        (e, Vec::new(), Vec::new(), Vec::new())
    };
    let spp = sampler.samples_per_point() as usize;
    let body = |(e, values, dirs, means): &mut (_, Vec<f32>, Vec<Vec3>, Vec<f32>),
                points: &[_],
                out: &mut [(f32, Vec3)]| {
        values.resize(points.len(), 0.0);
        dirs.resize(points.len(), Vec3::ZERO);
        Estimator::estimate_batch_bent(e, points, values, dirs);
        means.resize(out.len(), 0.0);
        item_means(values, k, means);
        for ((o, &m), d) in out.iter_mut().zip(&*means).zip(dirs.chunks_exact(k)) {
            let bent = match d {
                [one] => *one,
                _ => d.iter().fold(Vec3::ZERO, |s, &d| s + d).normalize_or(d[0]),
            };
            *o = (m, bent);
        }
        (points.len() * spp) as u64
    };
    let items = bake_chunks(work, spp, mesh, (progress, cancel), init, body)?;
    Ok(items.into_iter().unzip())
}

/// Interleaves values and bent normals as a shard stores them: value, x, y, z per item.
pub fn pack(values: &[f32], bent: &[Vec3]) -> Vec<f32> {
    values
        .iter()
        .zip(bent)
        .flat_map(|(&v, b)| [v, b.x, b.y, b.z])
        .collect()
}

/// The values and bent normals of a shard's packed values ([`pack`]).
pub fn unpack(packed: &[f32]) -> (Vec<f32>, Vec<Vec3>) {
    packed
        .chunks_exact(BENT_VALUES_PER_ITEM)
        .map(|c| (c[0], Vec3::new(c[1], c[2], c[3])))
        .unzip()
}

/// The bent-normal EXR of a `size × size` lightmap: the baked `texels`' vectors, padded by
/// `padding` as the lightmap is, with its coverage as A.
pub fn write_bent(
    out: &Path,
    (size, padding): (MapSize, u32),
    (texels, bent): (&[u32], &[Vec3]),
    provenance: &Provenance,
) -> Result<PendingFile> {
    let channel = |f: fn(&Vec3) -> f32| {
        let v: Vec<f32> = bent.iter().map(f).collect();
        lightmap_film(size, texels, &v, padding)
    };
    let (x, y, z) = (channel(|b| b.x), channel(|b| b.y), channel(|b| b.z));
    output::write_exr_rgba(
        out,
        (size.width, size.height),
        [&x.y, &y.y, &z.y, &x.a],
        provenance,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packing_round_trips_and_spaces_parse() {
        let values = [0.5, 0.25];
        let bent = [Vec3::new(0.0, 0.6, 0.8), Vec3::Z];
        let packed = pack(&values, &bent);
        assert_eq!(packed, [0.5, 0.0, 0.6, 0.8, 0.25, 0.0, 0.0, 1.0]);
        assert_eq!(unpack(&packed), (values.to_vec(), bent.to_vec()));
        assert_eq!("object".parse(), Ok(BentSpace::Object));
        assert_eq!(
            "world".parse::<BentSpace>(),
            Err("unknown space `world` (expected object or tangent)".to_owned())
        );
        let tangent = BentNormals {
            out: "b.exr".into(),
            space: BentSpace::Tangent,
        };
        assert!(tangent.check().is_err());
        let png = BentNormals {
            out: "b.png".into(),
            space: BentSpace::Object,
        };
        assert!(png.check().is_err());
    }
}
