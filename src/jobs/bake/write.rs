//! A bake's output set, shared by the bake and the merge: the per-vertex PLY or GLB (and CSV),
//! or the lightmap EXR (and PNG preview) or GLB, written to temporaries and renamed together.
//! The output's extension picks the format.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use glam::Vec3;

pub(crate) use crate::output::is_glb;

use super::BakeTarget;
use super::atlas::unwrapped_obj_path;
use super::lightmap::{MapSize, lightmap_film};
use super::shard::{ShardSpec, shard_path};
use super::vertex::vertex_normals;
use crate::error::{Error, Result};
use crate::files::FilePolicy;
use crate::film::AdaptiveMaps;
use crate::jobs::adaptive::{self, RoundRange};
use crate::output::{self, GltfBake, MapPreview, OutputSet, PathCheck, PendingFile, Provenance};
use crate::scene::TriangleMesh;
use crate::scene::gltf::GltfSource;

/// Fails with an [`Error::InvalidField`] for `field` unless `path` ends in `.ext` or `.glb`.
pub(crate) fn check_extension(field: &'static str, path: &Path, ext: &str) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some(ext) && !is_glb(path) {
        return Err(Error::invalid_field(
            field,
            path.display(),
            format!("the output must be a .{ext} or .glb file"),
        ));
    }
    Ok(())
}

/// Checks a bake's files before the mesh is read: `files` lets it read the mesh, and every
/// output (the PLY and CSV, the EXR and PNG preview, with `adaptive` the samples PNG beside
/// it, and the bent normals `bent`, or the shard file) can be written, and none is the mesh,
/// its sidecar or another output (see [`PathCheck`]); the outputs the user did not name (the
/// previews, the unwrapped OBJ, the shard file) replace only files obscurance wrote.
pub fn check_paths(
    mesh: &Path,
    target: &BakeTarget,
    (shard, bent): (Option<ShardSpec>, Option<&Path>),
    adaptive: bool,
    files: &FilePolicy,
) -> Result<()> {
    let inputs = PathCheck::new().policy(files).scene("mesh", mesh);
    path_check(inputs, target, shard, bent, adaptive).check()
}

/// `check` with a bake's outputs added (see [`check_paths`]), not yet run, for a caller to
/// add its own files to.
pub(crate) fn path_check(
    check: PathCheck,
    target: &BakeTarget,
    shard: Option<ShardSpec>,
    bent: Option<&Path>,
    adaptive: bool,
) -> PathCheck {
    let check = match (bent, shard) {
        (Some(bent), None) => check.output("bent_normals", bent),
        _ => check,
    };
    match (target, shard) {
        (BakeTarget::Vertex { ply: out, .. } | BakeTarget::Lightmap { out, .. }, Some(s)) => {
            check.implicit("shard", &shard_path(out, s.k(), s.n()))
        }
        (BakeTarget::Vertex { ply, csv, .. }, None) => {
            let check = check.output("out", ply);
            match csv {
                Some(csv) => check.output("csv", csv),
                None => check,
            }
        }
        (
            BakeTarget::Lightmap {
                out,
                preview,
                unwrap,
                ..
            },
            None,
        ) => {
            let mut check = check.output("out", out);
            if preview.is_some() && !is_glb(out) {
                let png = out.with_extension("png");
                if adaptive {
                    check = check.implicit("samples_png", &adaptive::samples_png_path(&png));
                }
                check = check.implicit("preview", &png);
            }
            match unwrapped_obj_path(out) {
                Some(obj) if *unwrap => check.implicit("unwrapped", &obj),
                _ => check,
            }
        }
    }
}

/// Writes a per-vertex bake: `out` (PLY, or GLB keeping the glTF `source` where the mesh was
/// one) and, with `csv`, the values as CSV; where sampled adaptively (`adaptive`, per
/// vertex) the PLY and the CSV also carry each vertex's samples and half-width (a GLB does
/// not).
pub(crate) fn write_vertex(
    (out, csv): (&Path, Option<&Path>),
    (mesh, source): (&TriangleMesh, Option<&GltfSource>),
    normals: &[Vec3],
    (values, adaptive): (&[f32], Option<&AdaptiveMaps>),
    provenance: &Provenance,
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let mut set = OutputSet::new();
    if is_glb(out) {
        let bake = GltfBake::Vertex(values);
        set.push(output::write_gltf(
            out,
            (mesh, normals),
            source,
            bake,
            provenance,
        )?);
    } else {
        let ply = output::write_ply_with(out, mesh, normals, (values, adaptive), provenance);
        set.push(ply?);
    }
    if let Some(csv) = csv {
        let values: Vec<f32> = values.iter().map(|&v| unmissed(v)).collect();
        let values = (values.as_slice(), adaptive);
        set.push(output::write_vertex_csv_with(csv, mesh, normals, values)?);
    }
    set.commit(cancel)
}

/// The mesh a lightmap GLB carries: the mesh, the glTF it was loaded from, and the UV set
/// baked.
pub(crate) type LightmapMesh<'a> = (&'a TriangleMesh, Option<&'a GltfSource>, usize);

/// A transfer bake's miss (NaN) as the value written: 0.
fn unmissed(v: f32) -> f32 {
    if v.is_nan() { 0.0 } else { v }
}

/// Writes a lightmap: the film of `size` of the baked `texels`, dilated by `padding`, to
/// `out`: an EXR and, with `preview`, the PNG beside it in that format, and with `obj`, `mesh`
/// as that OBJ; or a GLB of `mesh` with the map bound as its occlusion texture. A GLB or OBJ
/// needs `mesh`.
/// `extra` (the bent normals) is committed with them. Where sampled adaptively (`adaptive`,
/// per texel, and the rounds), the EXR gains channels `N` and `E`, padded as the values, and
/// the preview a samples PNG beside it (a GLB carries neither). Texels whose value is NaN (a transfer
/// bake's misses) are 0 with A = 0, padding included; with `miss_map`, a PNG marks them
/// (red) among the baked texels (grey, their value) and the rest (black).
pub(crate) fn write_lightmap(
    (out, preview, obj, miss_map): (&Path, Option<MapPreview>, Option<&Path>, Option<&Path>),
    (size, padding): (MapSize, u32),
    (texels, values, adaptive): (&[u32], &[f32], Option<&(AdaptiveMaps, RoundRange)>),
    mesh: Option<LightmapMesh<'_>>,
    provenance: &Provenance,
    extra: Option<PendingFile>,
    cancel: &AtomicBool,
) -> Result<Vec<PathBuf>> {
    let film = if values.iter().any(|v| v.is_nan()) {
        let hit = |k: &usize| !values[*k].is_nan();
        let t: Vec<u32> = (0..texels.len()).filter(hit).map(|k| texels[k]).collect();
        let v: Vec<f32> = (0..texels.len()).filter(hit).map(|k| values[k]).collect();
        let mut film = lightmap_film(size, &t, &v, padding);
        for (&i, _) in texels.iter().zip(values).filter(|(_, v)| v.is_nan()) {
            film.y[i as usize] = 0.0;
            film.a[i as usize] = 0.0;
        }
        film
    } else {
        lightmap_film(size, texels, values, padding)
    };
    let mut set = OutputSet::new();
    if let Some(extra) = extra {
        set.push(extra);
    }
    if let Some(path) = miss_map {
        let mut rgb = vec![0u8; film.y.len() * 3];
        for (&i, &v) in texels.iter().zip(values) {
            let px = &mut rgb[i as usize * 3..i as usize * 3 + 3];
            match v.is_nan() {
                true => px.copy_from_slice(&[255, 0, 0]),
                false => px.fill(output::to_u8(v)),
            }
        }
        let dims = (size.width, size.height);
        let png = output::write_png(path, dims, output::PngColor::Rgb, &rgb, provenance)?;
        set.push(png);
    }
    if is_glb(out) {
        let Some((mesh, source, tex_coord)) = mesh else {
            let what = format!("{}: a lightmap GLB needs the mesh", out.display());
            return Err(Error::InvalidConfig(what));
        };
        let normals = vertex_normals(mesh).n;
        let bake = GltfBake::Lightmap {
            film: &film,
            tex_coord,
        };
        set.push(output::write_gltf(
            out,
            (mesh, &normals),
            source,
            bake,
            provenance,
        )?);
        return set.commit(cancel);
    }
    let maps = adaptive.map(|(maps, rounds)| {
        let samples: Vec<f32> = maps.samples.iter().map(|&n| n as f32).collect();
        let n = lightmap_film(size, texels, &samples, padding).y;
        let e = lightmap_film(size, texels, &maps.half_width, padding).y;
        (n, e, *rounds)
    });
    match &maps {
        Some((n, e, _)) => set.push(output::write_exr_adaptive(out, &film, (n, e), provenance)?),
        None => set.push(output::write_exr(out, &film, provenance)?),
    }
    if let Some(format) = preview {
        let png = out.with_extension("png");
        set.push(output::write_map_preview(&png, &film, format, provenance)?);
        if let Some((n, _, rounds)) = &maps {
            let path = adaptive::samples_png_path(&png);
            let dims = (size.width, size.height);
            let png = adaptive::write_samples_png(&path, dims, (n, &film.a), *rounds, provenance);
            set.push(png?);
        }
    }
    if let Some(obj) = obj {
        let Some((mesh, ..)) = mesh else {
            let what = format!("{}: an unwrapped lightmap needs the mesh", obj.display());
            return Err(Error::InvalidConfig(what));
        };
        let normals = vertex_normals(mesh).n;
        set.push(output::write_obj(obj, mesh, &normals, provenance)?);
    }
    set.commit(cancel)
}
