//! The mesh from the placed nodes: every triangle primitive of every node's mesh, its
//! vertices appended in the primitive's own order and moved to world space; lines and points
//! counted and left out.

use std::collections::HashMap;
use std::path::Path;

use glam::{DMat3, Vec2, Vec3};
use gltf::Document;
use gltf::accessor::Dimensions;
use gltf::mesh::{Mode, Semantic};

use super::accessor::{read_floats, read_indices};
use super::walk::Placed;
use super::{PrimitiveInstance, refuse};
use crate::error::Result;
use crate::scene::{AssetInfo, LoadOptions, TriangleMesh};

/// The mesh and where each primitive instance sits in it.
pub(super) struct Built {
    pub mesh: TriangleMesh,
    pub instances: Vec<PrimitiveInstance>,
}

/// One primitive's data in its mesh's space, read once however many nodes draw it.
struct Decoded {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Option<Vec<Vec2>>,
    triangles: Vec<[u32; 3]>,
}

/// What the placed nodes draw, from the document alone (no buffer read yet): every triangle
/// primitive instance as (node, mesh, primitive), whether every one has normals, and the
/// texture-coordinate set loaded.
pub(super) struct DrawList {
    pub drawn: Vec<(usize, usize, usize)>,
    normals: bool,
    uv_set: Option<usize>,
}

/// Bytes per drawn vertex at the build's peak: its world position, normal, UV and object as
/// gathered, and the mesh's padded copies of them.
const BYTES_PER_DRAWN_VERTEX: u64 = 2 * (12 + 12 + 8 + 4);

/// Bytes per drawn triangle at the build's peak: the gathered triangle, the mesh's indices and
/// face normal.
const BYTES_PER_DRAWN_TRIANGLE: u64 = 12 + 12 + 12;

/// Bytes per decoded vertex of a primitive (its position, normal and UV in mesh space, read
/// once however many nodes draw it) and per index.
const BYTES_PER_DECODED_VERTEX: u64 = 12 + 12 + 8;

/// Bytes per placed node: its world transform and the maps of the node to its transform and
/// object.
const BYTES_PER_NODE: u64 = 136 + 2 * 48;

impl DrawList {
    /// The accessors the mesh is built from: each drawn primitive's POSITION, its NORMAL and
    /// texture coordinates where loaded, and its indices.
    pub fn accessors(&self, doc: &Document) -> Vec<usize> {
        let meshes: Vec<gltf::Mesh> = doc.meshes().collect();
        let mut used = Vec::new();
        for &(_, m, p) in &self.drawn {
            let Some(pr) = meshes.get(m).and_then(|mesh| mesh.primitives().nth(p)) else {
                continue;
            };
            let mut semantics = vec![Semantic::Positions];
            if self.normals {
                semantics.push(Semantic::Normals);
            }
            if let Some(set) = self.uv_set {
                semantics.push(Semantic::TexCoords(set as u32));
            }
            used.extend(
                semantics
                    .iter()
                    .filter_map(|s| pr.get(s))
                    .map(|a| a.index()),
            );
            used.extend(pr.indices().map(|a| a.index()));
        }
        used.sort_unstable();
        used.dedup();
        used
    }

    /// Bytes the build needs at its peak, from the accessors' counts (vertices and triangles
    /// drawn, not stored: a primitive drawn by a million nodes counts a million times), and
    /// what they come from in words.
    pub fn estimate(&self, doc: &Document, nodes: usize) -> (u64, String) {
        let meshes: Vec<gltf::Mesh> = doc.meshes().collect();
        let (mut vertices, mut triangles, mut decoded) = (0u64, 0u64, 0u64);
        let mut seen = std::collections::HashSet::new();
        for &(_, m, p) in &self.drawn {
            let Some(pr) = meshes.get(m).and_then(|mesh| mesh.primitives().nth(p)) else {
                continue;
            };
            let count = pr.get(&Semantic::Positions).map_or(0, |a| a.count()) as u64;
            let elements = pr.indices().map_or(count, |a| a.count() as u64);
            let tris = match pr.mode() {
                Mode::Triangles => elements / 3,
                _ => elements.saturating_sub(2),
            };
            vertices = vertices.saturating_add(count);
            triangles = triangles.saturating_add(tris);
            if seen.insert((m, p)) {
                let indices = pr.indices().map_or(0, |_| elements);
                decoded = decoded
                    .saturating_add(count.saturating_mul(BYTES_PER_DECODED_VERTEX))
                    .saturating_add(indices.saturating_mul(4))
                    .saturating_add(tris.saturating_mul(12));
            }
        }
        let bytes = vertices
            .saturating_mul(BYTES_PER_DRAWN_VERTEX)
            .saturating_add(triangles.saturating_mul(BYTES_PER_DRAWN_TRIANGLE))
            .saturating_add(decoded)
            .saturating_add((nodes as u64).saturating_mul(BYTES_PER_NODE));
        let detail = format!(
            "{} primitive instance(s) drawing {vertices} vertices and {triangles} triangles",
            self.drawn.len()
        );
        (bytes, detail)
    }
}

/// What the `placed` nodes draw ([`DrawList`]), filling in `info`'s counts and warnings.
pub(super) fn draw_list(
    doc: &Document,
    placed: &[Placed],
    options: &LoadOptions,
    info: &mut AssetInfo,
) -> DrawList {
    let meshes: Vec<gltf::Mesh> = doc.meshes().collect();
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    // The triangle primitive instances, and what every one of them has.
    let mut drawn: Vec<(usize, usize, usize)> = Vec::new();
    let (mut skinned, mut morphed) = (false, false);
    info.objects = 0;
    for p in placed {
        let node = &nodes[p.node];
        let Some(mesh) = node.mesh() else { continue };
        info.objects += 1;
        skinned |= node.skin().is_some();
        for primitive in mesh.primitives() {
            morphed |= primitive.morph_targets().len() > 0;
            let elements = match primitive.indices() {
                Some(indices) => indices.count(),
                None => primitive.get(&Semantic::Positions).map_or(0, |a| a.count()),
            };
            match primitive.mode() {
                Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan => {
                    drawn.push((p.node, mesh.index(), primitive.index()));
                }
                // Counts from the file: saturating, as a lying count must not overflow.
                Mode::Points => info.points_ignored = info.points_ignored.saturating_add(elements),
                Mode::Lines => info.lines_ignored = info.lines_ignored.saturating_add(elements / 2),
                Mode::LineStrip => {
                    info.lines_ignored = info
                        .lines_ignored
                        .saturating_add(elements.saturating_sub(1))
                }
                Mode::LineLoop => {
                    let n = if elements >= 2 { elements } else { 0 };
                    info.lines_ignored = info.lines_ignored.saturating_add(n)
                }
            }
        }
    }
    if skinned {
        info.warnings
            .push("skinned meshes are loaded in their bind pose (skins ignored)".into());
    }
    if morphed {
        info.warnings
            .push("morph targets are ignored: the base meshes are loaded".into());
    }
    let primitive = |m: usize, p: usize| meshes[m].primitives().nth(p);
    let has =
        |m: usize, p: usize, s: &Semantic| primitive(m, p).is_some_and(|pr| pr.get(s).is_some());
    let normals = !drawn.is_empty() && drawn.iter().all(|&(_, m, p)| has(m, p, &Semantic::Normals));
    let sets_of = |m: usize, p: usize| {
        (0u32..)
            .take_while(|&s| has(m, p, &Semantic::TexCoords(s)))
            .count()
    };
    info.uv_sets = drawn
        .iter()
        .map(|&(_, m, p)| sets_of(m, p))
        .min()
        .unwrap_or(0);
    let uv_set = (options.uv_set < info.uv_sets).then_some(options.uv_set);
    info.uv_set = uv_set;
    info.normals = normals;
    info.primitives = drawn.len();
    if uv_set.is_none() && !drawn.is_empty() {
        info.missing_uvs = Some(missing_uvs(options.uv_set, info.uv_sets, &drawn, &has));
    }
    DrawList {
        drawn,
        normals,
        uv_set,
    }
}

/// Builds the mesh of the `placed` nodes as `list` says from the `buffers` read.
/// `max_elements` caps accessors that no buffer bounds.
pub(super) fn build(
    path: &Path,
    doc: &Document,
    buffers: &[Vec<u8>],
    placed: &[Placed],
    list: &DrawList,
    max_elements: u64,
) -> Result<Built> {
    let meshes: Vec<gltf::Mesh> = doc.meshes().collect();
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let (drawn, normals, uv_set) = (&list.drawn, list.normals, list.uv_set);
    let primitive = |m: usize, p: usize| meshes[m].primitives().nth(p);
    let mut decoded: HashMap<(usize, usize), Decoded> = HashMap::new();
    let mut total: u64 = 0;
    for &(_, m, p) in drawn {
        if let std::collections::hash_map::Entry::Vacant(slot) = decoded.entry((m, p)) {
            let Some(pr) = primitive(m, p) else { continue };
            let d = decode(path, &pr, m, buffers, normals, uv_set, max_elements)?;
            slot.insert(d);
        }
        total += decoded.get(&(m, p)).map_or(0, |d| d.positions.len() as u64);
    }
    if total > u32::MAX as u64 {
        return Err(refuse(
            path,
            format!("the scene draws {total} vertices, more than a mesh can index (2^32)"),
        ));
    }
    let mut positions: Vec<Vec3> = Vec::with_capacity(total as usize);
    let mut all_normals: Vec<Vec3> = Vec::with_capacity(if normals { total as usize } else { 0 });
    let mut uvs: Vec<Vec2> = Vec::with_capacity(if uv_set.is_some() { total as usize } else { 0 });
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut instances = Vec::with_capacity(drawn.len());
    // Each node drawing a mesh is one object, numbered in placement order.
    let mut vertex_objects: Vec<u32> = Vec::with_capacity(total as usize);
    let object_of: HashMap<usize, u32> = placed
        .iter()
        .filter(|p| nodes[p.node].mesh().is_some())
        .enumerate()
        .map(|(i, p)| (p.node, i as u32))
        .collect();
    let worlds: HashMap<usize, glam::DMat4> = placed.iter().map(|p| (p.node, p.world)).collect();
    for &(node, m, p) in drawn {
        let (Some(d), Some(world)) = (decoded.get(&(m, p)), worlds.get(&node)) else {
            continue;
        };
        let base = positions.len() as u32;
        for &v in &d.positions {
            let w = world.transform_point3(v.as_dvec3()).as_vec3();
            if !w.is_finite() {
                return Err(refuse(
                    path,
                    format!(
                        "nodes[{node}]: its transform takes meshes[{m}].primitives[{p}] beyond the range of f32"
                    ),
                ));
            }
            positions.push(w);
        }
        let object = object_of.get(&node).copied().unwrap_or(0);
        vertex_objects.resize(positions.len(), object);
        if let Some(n) = &d.normals {
            let linear = DMat3::from_mat4(*world);
            let normal_matrix = linear.inverse().transpose();
            all_normals.extend(n.iter().map(|&v| {
                let t = (normal_matrix * v.as_dvec3()).normalize_or_zero();
                t.as_vec3()
            }));
        }
        if let Some(t) = &d.uvs {
            uvs.extend_from_slice(t);
        }
        let mirrored = DMat3::from_mat4(*world).determinant() < 0.0;
        triangles.extend(d.triangles.iter().map(|&[a, b, c]| {
            let [a, b, c] = [a + base, b + base, c + base];
            if mirrored { [a, c, b] } else { [a, b, c] }
        }));
        instances.push(PrimitiveInstance {
            node,
            mesh: m,
            primitive: p,
            first_vertex: base,
            vertex_count: d.positions.len() as u32,
        });
    }
    let mut mesh = TriangleMesh::new(positions, triangles, normals.then_some(all_normals))
        .with_vertex_objects(vertex_objects);
    if uv_set.is_some() {
        mesh = mesh.with_uvs(uvs);
    }
    Ok(Built { mesh, instances })
}

/// Why the mesh has no texture coordinates (`requested` is the set asked for, `sets` the
/// number every triangle primitive has).
fn missing_uvs(
    requested: usize,
    sets: usize,
    drawn: &[(usize, usize, usize)],
    has: &dyn Fn(usize, usize, &Semantic) -> bool,
) -> String {
    let need = "a lightmap needs texture coordinates on every triangle";
    if requested >= sets && sets > 0 {
        return format!(
            "--uv-set {requested}: TEXCOORD_{requested} is not on every triangle primitive; the sets they all have are 0 to {} (TEXCOORD_0 to TEXCOORD_{}); {need}",
            sets - 1,
            sets - 1
        );
    }
    let set = Semantic::TexCoords(requested as u32);
    let lacking = drawn.iter().find(|&&(_, m, p)| !has(m, p, &set));
    let any = drawn.iter().any(|&(_, m, p)| has(m, p, &set));
    let flag = if requested == 0 {
        String::new()
    } else {
        format!("--uv-set {requested}: ")
    };
    match (any, lacking) {
        (true, Some(&(_, m, p))) => format!(
            "{flag}meshes[{m}].primitives[{p}] has no TEXCOORD_{requested} (other primitives have it), so the mesh has none; {need}"
        ),
        _ => format!("{flag}no primitive has TEXCOORD_{requested}; {need}"),
    }
}

/// Reads one primitive's positions, triangles and (where asked) normals and texture
/// coordinates (v flipped to the mesh's OBJ convention), every index and value checked.
fn decode(
    path: &Path,
    pr: &gltf::Primitive,
    m: usize,
    buffers: &[Vec<u8>],
    normals: bool,
    uv_set: Option<usize>,
    max_elements: u64,
) -> Result<Decoded> {
    let at = format!("meshes[{m}].primitives[{}]", pr.index());
    let attribute = |name: &str| format!("{at}.attributes[\"{name}\"]");
    let read = |s: &Semantic, name: &str, dims| -> Result<Vec<f32>> {
        let Some(a) = pr.get(s) else {
            return Err(refuse(path, format!("{}: missing", attribute(name))));
        };
        read_floats(&a, buffers, dims, max_elements)
            .map_err(|e| refuse(path, format!("{}: {e}", attribute(name))))
    };
    let raw = read(&Semantic::Positions, "POSITION", Dimensions::Vec3)?;
    let positions: Vec<Vec3> = raw.chunks_exact(3).map(Vec3::from_slice).collect();
    if let Some(e) = positions.iter().position(|p| !p.is_finite()) {
        return Err(refuse(
            path,
            format!(
                "{}: element {e} is not a finite position",
                attribute("POSITION")
            ),
        ));
    }
    let count = positions.len();
    let same_count = |name: &str, n: usize| -> Result<()> {
        if n == count {
            return Ok(());
        }
        Err(refuse(
            path,
            format!(
                "{}: {n} elements, but POSITION has {count}",
                attribute(name)
            ),
        ))
    };
    let normals = match normals {
        true => {
            let raw = read(&Semantic::Normals, "NORMAL", Dimensions::Vec3)?;
            same_count("NORMAL", raw.len() / 3)?;
            Some(raw.chunks_exact(3).map(Vec3::from_slice).collect())
        }
        false => None,
    };
    let uvs = match uv_set {
        Some(set) => {
            let name = format!("TEXCOORD_{set}");
            let raw = read(&Semantic::TexCoords(set as u32), &name, Dimensions::Vec2)?;
            same_count(&name, raw.len() / 2)?;
            if let Some(e) = raw.iter().position(|v| !v.is_finite()) {
                return Err(refuse(
                    path,
                    format!(
                        "{}: element {} is not a finite texture coordinate",
                        attribute(&name),
                        e / 2
                    ),
                ));
            }
            // glTF's v runs down from the image's top; the mesh's (OBJ's) runs up.
            Some(
                raw.chunks_exact(2)
                    .map(|t| Vec2::new(t[0], 1.0 - t[1]))
                    .collect(),
            )
        }
        None => None,
    };
    let indices = match pr.indices() {
        Some(a) => {
            let list = read_indices(&a, buffers, max_elements)
                .map_err(|e| refuse(path, format!("{at}.indices: {e}")))?;
            if let Some(e) = list.iter().position(|&i| i as usize >= count) {
                return Err(refuse(
                    path,
                    format!(
                        "{at}.indices: element {e} is {}, out of range (the primitive has {count} vertices)",
                        list[e]
                    ),
                ));
            }
            list
        }
        None => (0..count as u32).collect(),
    };
    Ok(Decoded {
        positions,
        normals,
        uvs,
        triangles: triangles(pr.mode(), &indices),
    })
}

/// The triangles of a triangle list, strip or fan, with the specification's vertex orders
/// (a strip's odd triangles swap their last two vertices so that all keep one winding).
fn triangles(mode: Mode, v: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::TriangleStrip => (0..v.len().saturating_sub(2))
            .map(|i| match i % 2 {
                0 => [v[i], v[i + 1], v[i + 2]],
                _ => [v[i], v[i + 2], v[i + 1]],
            })
            .collect(),
        Mode::TriangleFan => (1..v.len().saturating_sub(1))
            .map(|i| [v[i], v[i + 1], v[0]])
            .collect(),
        _ => v.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect(),
    }
}
