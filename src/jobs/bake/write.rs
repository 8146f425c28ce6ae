//! A bake's output set, shared by the bake and the merge: the per-vertex PLY (and CSV), or
//! the lightmap EXR (and PNG preview), written to temporaries and renamed together.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use glam::Vec3;

use super::BakeTarget;
use super::lightmap::lightmap_film;
use super::shard::{ShardSpec, shard_path};
use crate::error::{Error, Result};
use crate::output::{self, OutputSet, PathCheck, Provenance};
use crate::scene::TriangleMesh;

/// Fails with an [`Error::InvalidField`] for `field` unless `path` ends in `.ext`.
pub(crate) fn check_extension(field: &'static str, path: &Path, ext: &str) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some(ext) {
        return Err(Error::invalid_field(
            field,
            path.display(),
            format!("the output must be a .{ext} file"),
        ));
    }
    Ok(())
}

/// Checks a bake's files before the mesh is read: every output (the PLY and CSV, the EXR and
/// PNG preview, or the shard file) can be written, and none is the mesh, its sidecar or
/// another output (see [`PathCheck`]).
pub fn check_paths(mesh: &Path, target: &BakeTarget, shard: Option<ShardSpec>) -> Result<()> {
    let check = PathCheck::new().scene("mesh", mesh);
    let check = match (target, shard) {
        (BakeTarget::Vertex { ply: out, .. } | BakeTarget::Lightmap { out, .. }, Some(s)) => {
            check.output("out", &shard_path(out, s.k(), s.n()))
        }
        (BakeTarget::Vertex { ply, csv }, None) => {
            let check = check.output("out", ply);
            match csv {
                Some(csv) => check.output("csv", csv),
                None => check,
            }
        }
        (BakeTarget::Lightmap { out, preview, .. }, None) => {
            let check = check.output("out", out);
            match preview {
                true => check.output("preview", &out.with_extension("png")),
                false => check,
            }
        }
    };
    check.check()
}

/// Writes a per-vertex bake: `out` (PLY) and, with `csv`, the values as CSV.
pub(crate) fn write_vertex(
    (out, csv): (&Path, Option<&Path>),
    mesh: &TriangleMesh,
    normals: &[Vec3],
    values: &[f32],
    provenance: &Provenance,
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let mut set = OutputSet::new();
    set.push(output::write_ply(out, mesh, normals, values, provenance)?);
    if let Some(csv) = csv {
        set.push(output::write_vertex_csv(csv, mesh, normals, values)?);
    }
    set.commit(cancel)
}

/// Writes a lightmap: the `size × size` film of the baked `texels`, dilated by `padding`, to
/// `out` (EXR) and, with `preview`, the PNG beside it.
pub(crate) fn write_lightmap(
    (out, preview): (&Path, bool),
    (size, padding): (u32, u32),
    (texels, values): (&[u32], &[f32]),
    provenance: &Provenance,
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let film = lightmap_film(size, texels, values, padding);
    let mut set = OutputSet::new();
    set.push(output::write_exr(out, &film, provenance)?);
    if preview {
        let png = out.with_extension("png");
        set.push(output::write_png_preview(&png, &film, provenance)?);
    }
    set.commit(cancel)
}
