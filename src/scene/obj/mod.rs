//! Loading triangle meshes from Wavefront OBJ: a reader of the file's bytes (names and
//! comments need not be UTF-8), with the vertex numbering, object splits and triangles that
//! OBJ readers with per-object single-index output have always given, and ear clipping for
//! concave polygons.

mod parse;
pub(super) mod triangulate;

use std::collections::HashMap;
use std::path::Path;

use glam::{Vec2, Vec3};

use super::TriangleMesh;
use super::loaded::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat};
use crate::error::{Error, Result};
use parse::{MISSING, Parsed};

/// Loads every object of an OBJ file into one mesh.
///
/// - Vertices: each object (`o` or `g` group with faces) numbers its own, one per distinct
///   `v/vt/vn` corner in first-use order.
/// - Polygons: convex ones become the fan from their first corner, concave ones are ear
///   clipped in their best-fit plane ([`triangulate`]); degenerate triangles are skipped and
///   counted by the mesh.
/// - Normals are kept where every vertex of every object has one (else the mesh is flat
///   shaded), texture coordinates likewise.
/// - Ignored and counted in [`AssetInfo`]: `l` segments, `p` points, free-form curves and
///   surfaces (one warning). Materials are not needed: no `mtllib` file is opened, looked up
///   or named in a message, so whether one exists makes no difference to the output (a
///   message that did would tell whoever supplied the OBJ which paths exist on this host).
/// - Refused with the line: a malformed number or corner, a non-finite vertex or texture
///   coordinate, a face of fewer than 3 corners, an index of 0 or out of range.
pub(super) fn load_obj_bytes(
    path: &Path,
    bytes: &[u8],
    _options: &LoadOptions,
) -> Result<LoadedMesh> {
    let located = |(line, message): (usize, String)| Error::Parse {
        path: path.to_owned(),
        line,
        message,
    };
    let parsed = parse::parse(bytes).map_err(located)?;
    let built = build(&parsed).map_err(located)?;
    let mut mesh = TriangleMesh::new(built.positions, built.triangles, built.normals)
        .with_vertex_objects(built.vertex_objects);
    let has_uvs = built.uvs.is_some();
    if let Some(uvs) = built.uvs {
        mesh = mesh.with_uvs(uvs);
    }
    let mut info = AssetInfo::new(MeshFormat::Obj);
    info.objects = built.objects;
    info.primitives = built.objects;
    info.normals = mesh.has_vertex_normals();
    info.uv_sets = usize::from(has_uvs);
    info.uv_set = has_uvs.then_some(0);
    info.lines_ignored = parsed.lines_ignored;
    info.points_ignored = parsed.points_ignored;
    if parsed.free_form_ignored > 0 {
        info.warnings.push(format!(
            "{} free-form curve or surface element(s) (curv, curv2, surf) ignored",
            parsed.free_form_ignored
        ));
    }
    if let (n @ 1.., line) = parsed.short_faces {
        info.warnings.push(format!(
            "{n} face(s) of fewer than 3 corners skipped (the first on line {line})"
        ));
    }
    Ok(super::loaded::self_contained(mesh, info, bytes))
}

/// The mesh arrays built from the parsed elements.
struct Built {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    triangles: Vec<[u32; 3]>,
    objects: usize,
    /// The object (0-based, in file order) of each vertex.
    vertex_objects: Vec<u32>,
}

/// Numbers the vertices object by object, triangulates the faces and checks their indices
/// against the file's element counts.
fn build(parsed: &Parsed) -> std::result::Result<Built, (usize, String)> {
    let counts = [
        parsed.positions.len(),
        parsed.texcoords.len(),
        parsed.normals.len(),
    ];
    const KINDS: [&str; 3] = ["vertices", "texture coordinates", "normals"];
    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut uvs = Vec::new();
    let (mut all_normals, mut all_uvs) = (true, true);
    let mut triangles = Vec::new();
    let mut vertex_objects = Vec::new();
    let mut objects = 0;
    let mut current = None;
    let mut numbering: HashMap<[u32; 3], u32> = HashMap::new();
    let mut local: Vec<u32> = Vec::new();
    let mut points: Vec<Vec3> = Vec::new();
    let mut polygon: Vec<[usize; 3]> = Vec::new();
    let mut budget = triangulate::EAR_TEST_BUDGET;
    for face in &parsed.faces {
        if current != Some(face.object) {
            current = Some(face.object);
            objects += 1;
            numbering.clear();
        }
        let corners = &parsed.corners[face.start..face.start + face.len];
        local.clear();
        points.clear();
        for corner in corners {
            for (k, (&i, &count)) in corner.iter().zip(&counts).enumerate() {
                if i != MISSING && i as usize >= count {
                    return Err((
                        face.line,
                        format!(
                            "malformed OBJ: face index {} is out of range ({count} {})",
                            u64::from(i) + 1,
                            KINDS[k]
                        ),
                    ));
                }
            }
            let next = u32::try_from(positions.len()).map_err(|_| {
                (
                    face.line,
                    "malformed OBJ: more vertices than a mesh can hold".into(),
                )
            })?;
            let index = *numbering.entry(*corner).or_insert_with(|| {
                let [v, vt, vn] = corner.map(|i| i as usize);
                positions.push(parsed.positions[v]);
                vertex_objects.push((objects - 1) as u32);
                match parsed.normals.get(vn) {
                    Some(&n) => normals.push(n),
                    None => all_normals = false,
                }
                match parsed.texcoords.get(vt) {
                    Some(&t) => uvs.push(t),
                    None => all_uvs = false,
                }
                next
            });
            local.push(index);
            points.push(parsed.positions[corner[0] as usize]);
        }
        if let Some(period) = repeated_period(corners) {
            // The same corners gone round several times: the polygon once, as Blender makes it.
            local = period.iter().map(|&k| local[k]).collect();
            points = period.iter().map(|&k| points[k]).collect();
        }
        polygon.clear();
        triangulate::triangulate(&points, &mut budget, &mut polygon).map_err(|_| {
            (
                face.line,
                format!(
                    "polygon of {} corners is too complex to triangulate",
                    face.len
                ),
            )
        })?;
        triangles.extend(polygon.iter().map(|t| t.map(|k| local[k])));
    }
    let any = objects > 0;
    Ok(Built {
        positions,
        normals: (all_normals && any).then_some(normals),
        uvs: (all_uvs && any).then_some(uvs),
        triangles,
        objects,
        vertex_objects,
    })
}

/// Where the polygon `corners` is one cycle of vertices gone round more than once (after
/// dropping corners that repeat the one before, the sequence of vertex indices is a shorter
/// one repeated), the corners of one round; else None.
fn repeated_period(corners: &[[u32; 3]]) -> Option<Vec<usize>> {
    let n = corners.len();
    if n < 6 {
        return None;
    }
    let mut kept: Vec<usize> = (0..n)
        .filter(|&k| k == 0 || corners[k][0] != corners[k - 1][0])
        .collect();
    while kept.len() > 1 && corners[kept[kept.len() - 1]][0] == corners[kept[0]][0] {
        kept.pop();
    }
    let m = kept.len();
    let v = |i: usize| corners[kept[i]][0];
    let period = (3..=m / 2).find(|&p| m.is_multiple_of(p) && (p..m).all(|i| v(i) == v(i % p)))?;
    kept.truncate(period);
    Some(kept)
}

#[cfg(test)]
mod compare;
#[cfg(test)]
mod tests;
