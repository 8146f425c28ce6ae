//! The merge job: the shards of a bake joined into exactly the output one run writes, after
//! checking that they fit together and, where the mesh is read, that it is the one they were
//! baked from.

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::atlas::{unwrap_mesh, unwrapped_obj_path};
use super::bent::{BENT_VALUES_PER_ITEM, unpack, write_bent};
use super::lightmap::{MAX_LIGHTMAP_SIZE, MapSize};
use super::shard::{ADAPTIVE_VALUES_PER_ITEM, Shard, VALUES_PER_ITEM, merge, unpack_adaptive};
use super::vertex::{NormalsKind, scatter, vertex_maps, vertex_normals_as};
use super::write::{check_extension, is_glb, write_lightmap, write_vertex};
use crate::error::{Error, Result};
use crate::files::FilePolicy;
use crate::jobs::adaptive::{self, RoundRange};
use crate::limits::MemoryEstimate;
use crate::output::{PathCheck, Provenance, unescape_path};

/// The shards to merge and the outputs to write.
#[derive(Clone, Debug, PartialEq)]
pub struct MergePlan {
    /// The shard files of one bake, every part once, in any order.
    pub parts: Vec<PathBuf>,
    /// The output: a `.ply` or `.glb` for a per-vertex bake, an `.exr` or `.glb` for a
    /// lightmap.
    pub out: PathBuf,
    /// Per-vertex bakes: also write the values as CSV.
    pub csv: Option<PathBuf>,
    /// The mesh, where it is not at the path recorded in the shards (its bytes must match).
    pub mesh: Option<PathBuf>,
    /// Lightmaps: the PNG preview to write beside an EXR, if any.
    pub preview: Option<crate::output::MapPreview>,
    /// Lightmaps baked with bent normals: the EXR to write them to (required for such shards,
    /// refused for others).
    pub bent_normals: Option<PathBuf>,
    /// The most bytes the merge may need, checked before it reads the shards and before it
    /// allocates the map or the mesh's arrays; `None`: the default limit
    /// ([`crate::limits`]).
    pub max_memory: Option<u64>,
    /// Where the merge may read and write ([`crate::files`]).
    pub files: FilePolicy,
}

/// A finished merge.
#[derive(Clone, Debug, PartialEq)]
pub struct MergeResult {
    /// The files written.
    pub written: Vec<PathBuf>,
    /// Shards merged.
    pub shards: usize,
    /// Items (vertices or texels) of the bake.
    pub items: u64,
}

/// Checks a merge's files: every output (`out`, `csv`, the PNG beside an `.exr`) can be
/// written and is none of the shards (`parts`), the mesh (`mesh`, or `scene`: the one the
/// shards record, once read) or another output (see [`PathCheck`]).
fn check_paths(
    plan: &MergePlan,
    (recorded, adaptive): (Option<&Path>, bool),
    obj: Option<&Path>,
    references: &[PathBuf],
) -> Result<()> {
    let mut check = PathCheck::new().policy(&plan.files);
    for part in &plan.parts {
        check = check.input("parts", part);
    }
    if let Some(mesh) = &plan.mesh {
        check = check.input("mesh", mesh);
    }
    if let Some(scene) = recorded {
        check = check.scene("scene", scene);
    }
    for r in references {
        check = check.input("reference", r);
    }
    check = check.output("out", &plan.out);
    if let Some(csv) = &plan.csv {
        check = check.output("csv", csv);
    }
    if plan.preview.is_some() && plan.out.extension().is_some_and(|e| e == "exr") {
        let png = plan.out.with_extension("png");
        if adaptive {
            check = check.implicit("samples_png", &adaptive::samples_png_path(&png));
        }
        check = check.implicit("preview", &png);
    }
    if let Some(bent) = &plan.bent_normals {
        check = check.output("bent_normals", bent);
    }
    if let Some(obj) = obj {
        check = check.implicit("unwrapped", obj);
    }
    check.check()
}

/// Fails unless every part records the first part's scene path, or a path that resolves to the
/// same file.
fn check_scene_paths(parts: &[(PathBuf, Shard)]) -> Result<()> {
    let Some((first, shard)) = parts.first() else {
        return Ok(());
    };
    let ours = shard.param("scene").unwrap_or_default();
    // Escaped text has one spelling per name: equal texts are equal paths.
    let resolved = |text: &str| unescape_path(text).and_then(|p| p.canonicalize().ok());
    for (path, shard) in &parts[1..] {
        let theirs = shard.param("scene").unwrap_or_default();
        let same = theirs == ours
            || matches!((resolved(theirs), resolved(ours)), (Some(a), Some(b)) if a == b);
        if !same {
            return Err(Error::ShardMeshPaths {
                path: path.clone(),
                first: first.clone(),
                theirs: theirs.to_owned(),
                ours: ours.to_owned(),
            });
        }
    }
    Ok(())
}

/// Reads, checks and merges `plan.parts` and writes the bake's outputs (all or none). The
/// outputs are checked before anything is read, and again against the mesh the shards
/// record. The shards must name one mesh file: the same path, or paths that resolve to one
/// file here, unless `plan.mesh` says which file to read (its hash is checked either way).
pub fn run_merge(plan: &MergePlan) -> Result<MergeResult> {
    check_paths(plan, (None, false), None, &[])?;
    // The shards are held whole while they are merged: checked by their sizes first.
    let shard_bytes = plan
        .parts
        .iter()
        .map(|p| std::fs::metadata(p).map_or(0, |m| m.len()))
        .fold(0u64, u64::saturating_add);
    let estimate = crate::limits::MemoryEstimate {
        job: "merge",
        bytes: crate::limits::BASE_BYTES.saturating_add(shard_bytes.saturating_mul(3)),
        detail: format!(
            "{} shard(s) of {}",
            plan.parts.len(),
            crate::units::format_bytes(shard_bytes)
        ),
    };
    estimate.check(plan.max_memory)?;
    let parts = plan
        .parts
        .iter()
        .map(|p| Ok((p.clone(), Shard::read(p)?)))
        .collect::<Result<Vec<_>>>()?;
    if plan.mesh.is_none() {
        check_scene_paths(&parts)?;
    }
    let mut merged = merge(parts)?;
    let stride = merged.values_per_item().map_err(|message| Error::Shard {
        path: plan.parts.first().cloned().unwrap_or_default(),
        message,
    })?;
    // An adaptive bake's shards hold each item's samples and half-width beside its value.
    let rounds = match merged.param(adaptive::ROUNDS_KEY) {
        Some(r) => Some(RoundRange::parse(r).ok_or_else(|| Error::Shard {
            path: plan.parts.first().cloned().unwrap_or_default(),
            message: format!("bad `{}`", adaptive::ROUNDS_KEY),
        })?),
        None => None,
    };
    let bent = match (stride, &plan.bent_normals) {
        (1, None) => None,
        (ADAPTIVE_VALUES_PER_ITEM, None) if rounds.is_some() => None,
        (BENT_VALUES_PER_ITEM, Some(out)) => Some(out),
        (n, Some(out)) if n == 1 || rounds.is_some() => {
            let reason = "the shards hold no bent normals (bake them with --bent-normals)";
            return Err(Error::invalid_field("bent_normals", out.display(), reason));
        }
        (BENT_VALUES_PER_ITEM, None) => {
            let reason = "the shards hold bent normals; give the file to write them to";
            return Err(Error::invalid_field("bent_normals", "missing", reason));
        }
        (n, _) => {
            return Err(Error::Shard {
                path: plan.parts.first().cloned().unwrap_or_default(),
                message: format!("{n} values per item, not 1 or {BENT_VALUES_PER_ITEM}"),
            });
        }
    };
    if rounds.is_some() != (stride == ADAPTIVE_VALUES_PER_ITEM) {
        return Err(Error::Shard {
            path: plan.parts.first().cloned().unwrap_or_default(),
            message: match rounds {
                Some(_) => format!("an adaptive bake's shards with {stride} values per item"),
                None => format!("{stride} values per item in shards not sampled adaptively"),
            },
        });
    }
    let (values, bent_values, adaptive) = match (bent, rounds) {
        (Some(_), _) => {
            let (v, b) = unpack(&merged.values);
            (v, Some(b), None)
        }
        (None, Some(rounds)) => {
            let (v, maps) = unpack_adaptive(&merged.values);
            (v, None, Some((maps, rounds)))
        }
        (None, None) => (std::mem::take(&mut merged.values), None, None),
    };
    let merged = merged;
    let first = plan.parts.first().map_or(Path::new(""), PathBuf::as_path);
    let shard_error = |message: String| Error::Shard {
        path: first.to_owned(),
        message,
    };
    let param = |key: &str| {
        merged
            .param(key)
            .ok_or_else(|| shard_error(format!("the shards lack `{key}`")))
    };
    let prov: Provenance = merged
        .params
        .iter()
        .filter(|(k, _)| k != "mesh_hash" && k != "uv_set" && k != VALUES_PER_ITEM)
        .cloned()
        .collect();
    let hash = param("mesh_hash")?;
    let scene = unescape_path(param("scene")?)
        .ok_or_else(|| shard_error("the shards' `scene` is not escaped text".into()))?;
    // An unwrapped lightmap's atlas is made again (the same, as a pure function of the mesh,
    // the size and the padding) for the mesh written with the map.
    let unwrap = merged.param("unwrap") == Some("true");
    let obj = unwrap.then(|| unwrapped_obj_path(&plan.out)).flatten();
    check_paths(plan, (Some(&scene), rounds.is_some()), obj.as_deref(), &[])?;
    let mesh_path = plan.mesh.clone().unwrap_or(scene.clone());
    // The mesh is loaded as the bake loaded it, its images too where a GLB keeps the asset,
    // and within the limit; what its loader read is checked against the outputs before any
    // is written.
    let load = |uv_set: usize| -> Result<crate::scene::LoadedMesh> {
        let options = crate::scene::LoadOptions {
            uv_set,
            images: is_glb(&plan.out),
            max_memory: plan.max_memory,
            files: plan.files.clone(),
        };
        let loaded = crate::scene::load_mesh(&mesh_path, &options)?;
        let recorded = Some(scene.as_path());
        check_paths(
            plan,
            (recorded, rounds.is_some()),
            obj.as_deref(),
            &loaded.references,
        )?;
        Ok(loaded)
    };
    let check_mesh = |loaded: &crate::scene::LoadedMesh| -> Result<()> {
        let actual = format!("{:016x}", loaded.content_hash);
        if actual != hash {
            return Err(Error::Shard {
                path: mesh_path.clone(),
                message: format!(
                    "not the mesh the shards were baked from (hash {actual}, shards {hash})"
                ),
            });
        }
        Ok(())
    };
    let never = AtomicBool::new(false);
    let written = match param("bake")? {
        "vertex" if bent.is_some() => {
            return Err(shard_error("per-vertex shards with bent normals".into()));
        }
        "vertex" => {
            check_extension("out", &plan.out, "ply")?;
            let loaded = load(0)?;
            check_mesh(&loaded)?;
            let nv = loaded.mesh.num_vertices() as u64;
            vertex_merge_estimate(nv, merged.indices.len() as u64).check(plan.max_memory)?;
            let mesh = loaded.mesh;
            let nv = mesh.num_vertices();
            if merged.indices.last().is_some_and(|&i| i as usize >= nv) {
                return Err(Error::Shard {
                    path: mesh_path.clone(),
                    message: "the shards index past its vertices".into(),
                });
            }
            let kind = match merged.param("normals") {
                None => NormalsKind::Mesh,
                Some("smooth") => NormalsKind::Smooth,
                Some(other) => return Err(shard_error(format!("unknown normals `{other}`"))),
            };
            let normals = vertex_normals_as(&mesh, kind);
            let mut all = scatter(nv, &merged.indices, &values);
            normals.copy_values(&mut all);
            let maps = adaptive.map(|(m, _)| vertex_maps(nv, &merged.indices, &m, &normals));
            let paths = (plan.out.as_path(), plan.csv.as_deref());
            let mesh = (&mesh, loaded.gltf.as_deref());
            let values = (all.as_slice(), maps.as_ref());
            write_vertex(paths, mesh, &normals.n, values, &prov, &never)?
        }
        "lightmap" => {
            check_extension("out", &plan.out, "exr")?;
            if let Some(csv) = &plan.csv {
                let reason = "only per-vertex bakes have a CSV";
                return Err(Error::invalid_field("csv", csv.display(), reason));
            }
            let number = |key: &str| -> Result<u32> {
                param(key)?
                    .parse()
                    .map_err(|_| shard_error(format!("bad `{key}`")))
            };
            let size = match merged.param("size") {
                Some(_) => MapSize::square(number("size")?),
                None => MapSize {
                    width: number("width")?,
                    height: number("height")?,
                },
            };
            let size = MapSize {
                width: size.width.min(MAX_LIGHTMAP_SIZE),
                height: size.height.min(MAX_LIGHTMAP_SIZE),
            };
            let padding = number("padding")?;
            lightmap_merge_estimate(size, merged.indices.len() as u64).check(plan.max_memory)?;
            // A GLB or an unwrapped map carries the mesh: read it, with the UV set the bake
            // used.
            let uv_set = match merged.param("uv_set") {
                Some(n) => n.parse().map_err(|_| shard_error("bad `uv_set`".into()))?,
                None => 0,
            };
            let loaded = if is_glb(&plan.out) || unwrap || plan.mesh.is_some() {
                let loaded = load(uv_set)?;
                check_mesh(&loaded)?;
                Some((loaded, uv_set))
            } else {
                None
            };
            let loaded = loaded.filter(|_| is_glb(&plan.out) || unwrap);
            let unwrapped = match (&loaded, unwrap) {
                (Some((l, _)), true) => Some(unwrap_mesh(&l.mesh, &mesh_path, size, padding)?),
                _ => None,
            };
            let mesh = match &unwrapped {
                Some(u) => Some((&u.mesh, None, 0)),
                None => loaded
                    .as_ref()
                    .map(|(l, uv_set)| (&l.mesh, l.gltf.as_deref(), *uv_set)),
            };
            let texels = size.texels();
            if merged
                .indices
                .last()
                .is_some_and(|&i| u64::from(i) >= texels)
            {
                return Err(shard_error("texel index past the map".into()));
            }
            let extra = match (bent, &bent_values) {
                (Some(out), Some(b)) => Some(write_bent(
                    out,
                    (size, padding),
                    (&merged.indices, b),
                    &prov,
                )?),
                _ => None,
            };
            write_lightmap(
                (&plan.out, plan.preview, obj.as_deref(), None),
                (size, padding),
                (&merged.indices, &values, adaptive.as_ref()),
                mesh,
                &prov,
                extra,
                &never,
            )?
        }
        other => return Err(shard_error(format!("unknown bake kind `{other}`"))),
    };
    Ok(MergeResult {
        written,
        shards: plan.parts.len(),
        items: merged.items,
    })
}

/// A per-vertex merge's peak besides the shards: each vertex's value, normal and scratch,
/// and the merged items.
fn vertex_merge_estimate(vertices: u64, items: u64) -> MemoryEstimate {
    MemoryEstimate {
        job: "merge",
        bytes: crate::limits::BASE_BYTES
            .saturating_add(vertices.saturating_mul(96))
            .saturating_add(items.saturating_mul(16)),
        detail: format!("{vertices} vertices"),
    }
}

/// A lightmap merge's peak besides the shards: the map's film and encoded outputs per texel
/// (as a lightmap bake's write), and the merged items.
fn lightmap_merge_estimate(size: MapSize, items: u64) -> MemoryEstimate {
    MemoryEstimate {
        job: "merge",
        bytes: crate::limits::BASE_BYTES
            .saturating_add(
                size.texels()
                    .saturating_mul(crate::jobs::memory::OUTPUT_BYTES_PER_TEXEL),
            )
            .saturating_add(items.saturating_mul(16)),
        detail: format!("{} lightmap", size.dims()),
    }
}
