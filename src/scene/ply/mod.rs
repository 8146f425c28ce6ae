//! PLY input: ASCII and binary (little- and big-endian), elements and properties in any order
//! and of any type.
//!
//! The `vertex` element gives positions (`x y z`), normals where it has `nx ny nz`, texture
//! coordinates where it has `s t`, `u v`, `texture_u texture_v` or `texture_s texture_t`; the
//! `face` element's `vertex_indices` (or `vertex_index`) lists give polygons, triangulated as
//! OBJ polygons are (ear clipping where concave).
//! Faces of fewer than 3 corners are skipped with a warning (as Blender skips them); every
//! other element (edges, materials, …) is skipped, in binary files by the sizes its property
//! types give. A header that declares more data than the file holds, an index out of range,
//! a non-finite coordinate or a missing `x`, `y` or `z` is refused with one line naming the
//! element and the line (ASCII) or byte offset (binary). Allocations are capped by what the
//! file's size allows, whatever its header says.

mod body;
mod header;
#[cfg(test)]
mod tests;

use std::path::Path;

use glam::{Vec2, Vec3};

use super::TriangleMesh;
use super::loaded::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat, structure_estimate};
use super::obj::triangulate::{EAR_TEST_BUDGET, triangulate};
use crate::error::{Error, Result};
use body::{Body, ReadError};
use header::{Element, Encoding, Kind};

/// The texture-coordinate property pairs a `vertex` element may have, in order of preference.
const UV_NAMES: [[&str; 2]; 4] = [
    ["s", "t"],
    ["u", "v"],
    ["texture_u", "texture_v"],
    ["texture_s", "texture_t"],
];

/// Loads a PLY file whose contents are `bytes`.
pub(super) fn load_ply(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<LoadedMesh> {
    let err = |line: usize, message: String| Error::Parse {
        path: path.to_owned(),
        line,
        message,
    };
    let header = header::parse(bytes).map_err(|(line, m)| err(line, m))?;
    let find = |name: &str| -> Result<Option<usize>> {
        let mut found = header
            .elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.name == name);
        let first = found.next().map(|(i, _)| i);
        if let Some((_, second)) = found.next() {
            return Err(err(
                second.line,
                format!("malformed PLY header: a second `{name}` element"),
            ));
        }
        Ok(first)
    };
    let vertex = find("vertex")?;
    let face = find("face")?;
    let layout = vertex
        .map(|v| VertexLayout::new(&header.elements[v]))
        .transpose()
        .map_err(|(line, m)| err(line, m))?;
    let num_vertices = vertex.map_or(0, |v| header.elements[v].count);
    if num_vertices > u32::MAX as u64 {
        return Err(err(
            vertex.map_or(0, |v| header.elements[v].line),
            format!("{num_vertices} vertices are more than a mesh can index (2^32 - 1)"),
        ));
    }
    let face_list = match face {
        Some(f) => Some(face_list(&header.elements[f]).map_err(|(line, m)| err(line, m))?),
        None => None,
    };
    // The counts are the header's, as many as the body can hold (a count it cannot is refused
    // by the reader, naming it): what the body will fill, checked before it is read.
    let room = |e: &Element| {
        let least = match header.encoding {
            Encoding::Ascii => 2 * e.properties.len(),
            Encoding::LittleEndian | Encoding::BigEndian => e.min_binary_size(),
        };
        e.count.min(bytes.len() as u64 / least.max(1) as u64)
    };
    let num_faces = face.map_or(0, |f| room(&header.elements[f]));
    let listed_vertices = vertex.map_or(0, |v| room(&header.elements[v]));
    let what = format!("{listed_vertices} PLY vertices and {num_faces} faces");
    let bytes_needed = listed_vertices
        .saturating_mul(LOAD_BYTES_PER_VERTEX)
        .saturating_add(num_faces.saturating_mul(LOAD_BYTES_PER_FACE));
    structure_estimate(bytes_needed, what).check(options.max_memory)?;

    let mut body = Body::new(bytes, header.body, header.body_line, header.encoding);
    let mut vertices = Vertices::default();
    let mut faces = Faces::default();
    for (index, element) in header.elements.iter().enumerate() {
        let read = if Some(index) == vertex {
            let layout = layout.as_ref().expect("a vertex element has a layout");
            read_vertices(&mut body, element, layout, &mut vertices)
        } else if Some(index) == face {
            let list = face_list.expect("a face element has its list");
            read_faces(&mut body, element, list, num_vertices, &mut faces)
        } else {
            skip_element(&mut body, element)
        };
        read.map_err(|(line, m)| err(line, m))?;
    }

    let format = match header.encoding {
        Encoding::Ascii => MeshFormat::PlyAscii,
        Encoding::LittleEndian => MeshFormat::PlyBinaryLittleEndian,
        Encoding::BigEndian => MeshFormat::PlyBinaryBigEndian,
    };
    let mut info = AssetInfo::new(format);
    info.warnings = header.warnings;
    if faces.short > 0 {
        info.warnings.push(format!(
            "{} PLY face(s) with fewer than 3 corners skipped",
            faces.short
        ));
    }
    let has_uvs = layout.as_ref().is_some_and(|l| l.uv.is_some());
    // Polygons give more triangles than faces: counted from their corners before the
    // triangles are allocated.
    let triangle_count = faces.corners.len().saturating_sub(2 * faces.counts.len()) as u64;
    let what = format!("{num_vertices} PLY vertices and {triangle_count} triangles");
    let bytes_needed = num_vertices
        .saturating_mul(LOAD_BYTES_PER_VERTEX)
        .saturating_add(triangle_count.saturating_mul(LOAD_BYTES_PER_TRIANGLE));
    structure_estimate(bytes_needed, what).check(options.max_memory)?;
    let triangles = faces
        .triangulate(&vertices.positions)
        .map_err(|(line, m)| err(line, m))?;
    let mut mesh = TriangleMesh::new(vertices.positions, triangles, vertices.normals);
    info.normals = mesh.has_vertex_normals();
    info.uv_sets = usize::from(has_uvs);
    if has_uvs && options.uv_set == 0 {
        mesh = mesh.with_uvs(vertices.uvs);
        info.uv_set = Some(0);
    } else if has_uvs {
        info.warnings.push(format!(
            "PLY has one texture-coordinate set (0), not set {}: no UVs loaded",
            options.uv_set
        ));
    }
    Ok(super::loaded::self_contained(mesh, info, bytes))
}

/// Bytes per vertex at a PLY load's peak: the position, normal and UV read, and the mesh's
/// padded position, normal and UV.
const LOAD_BYTES_PER_VERTEX: u64 = 2 * (12 + 12 + 8);

/// Bytes per face read (a triangle's three corners and its count), before triangulation.
const LOAD_BYTES_PER_FACE: u64 = 16;

/// Bytes per triangle once triangulated: the corners read, the triangle, and the mesh's
/// indices and face normal.
const LOAD_BYTES_PER_TRIANGLE: u64 = 16 + 12 + 12 + 12;

/// Where a `vertex` element keeps what the mesh needs: property indices.
struct VertexLayout {
    xyz: [usize; 3],
    normal: Option<[usize; 3]>,
    uv: Option<[usize; 2]>,
}

/// A header-level failure: the 1-based line (0 for none) and the message.
type Failure = (usize, String);

impl VertexLayout {
    fn new(element: &Element) -> std::result::Result<Self, Failure> {
        let scalar = |name: &str| {
            element
                .property(name)
                .filter(|&i| matches!(element.properties[i].kind, Kind::Scalar(_)))
        };
        let mut xyz = [0; 3];
        for (slot, name) in xyz.iter_mut().zip(["x", "y", "z"]) {
            *slot = scalar(name).ok_or_else(|| {
                (
                    element.line,
                    format!("PLY element `vertex` has no `{name}` property (a number)"),
                )
            })?;
        }
        let normal = match (scalar("nx"), scalar("ny"), scalar("nz")) {
            (Some(x), Some(y), Some(z)) => Some([x, y, z]),
            _ => None,
        };
        let uv = UV_NAMES
            .iter()
            .find_map(|[u, v]| Some([scalar(u)?, scalar(v)?]));
        Ok(VertexLayout { xyz, normal, uv })
    }
}

/// The index of the `face` element's corner list.
fn face_list(element: &Element) -> std::result::Result<usize, Failure> {
    let list = element
        .property("vertex_indices")
        .or_else(|| element.property("vertex_index"));
    match list {
        Some(i) if matches!(element.properties[i].kind, Kind::List { .. }) => Ok(i),
        _ => Err((
            element.line,
            "PLY element `face` has no `vertex_indices` (or `vertex_index`) list".into(),
        )),
    }
}

#[derive(Default)]
struct Vertices {
    positions: Vec<Vec3>,
    normals: Option<Vec<Vec3>>,
    uvs: Vec<Vec2>,
}

/// The faces as read: every face's corners in file order, and each face's corner count (0
/// for a face of fewer than 3 corners, skipped).
#[derive(Default)]
struct Faces {
    corners: Vec<u32>,
    counts: Vec<u32>,
    short: usize,
}

impl Faces {
    /// The triangles of every face, in file order: a triangle as it is, a polygon as the OBJ
    /// reader triangulates one (a fan where convex, ear clipping in its best-fit plane
    /// otherwise, so a concave polygon covers its own area only).
    fn triangulate(&self, positions: &[Vec3]) -> std::result::Result<Vec<[u32; 3]>, Failure> {
        let mut triangles =
            Vec::with_capacity(self.corners.len().saturating_sub(2 * self.counts.len()));
        let mut budget = EAR_TEST_BUDGET;
        let (mut points, mut polygon) = (Vec::new(), Vec::new());
        let mut start = 0;
        for (face, &n) in self.counts.iter().enumerate() {
            let corners = &self.corners[start..start + n as usize];
            start += n as usize;
            if let &[a, b, c] = corners {
                triangles.push([a, b, c]);
                continue;
            }
            points.clear();
            points.extend(corners.iter().map(|&i| positions[i as usize]));
            polygon.clear();
            triangulate(&points, &mut budget, &mut polygon).map_err(|_| {
                (
                    0,
                    format!("PLY face {face} (from 0): a polygon of {n} corners too complex to triangulate"),
                )
            })?;
            triangles.extend(polygon.iter().map(|t| t.map(|k| corners[k])));
        }
        Ok(triangles)
    }
}

/// How many items of `element` to reserve room for: its count, capped by what the rest of
/// the file can hold (an ASCII item takes at least 2 bytes a property).
fn capacity(body: &Body, element: &Element) -> usize {
    let per_item = if body.is_ascii() {
        2 * element.properties.len()
    } else {
        element.min_binary_size()
    };
    let fits = body.remaining() / per_item.max(1);
    element.count.min(fits as u64) as usize
}

/// Refuses a binary element whose declared count cannot fit in the rest of the file.
fn check_fits(body: &Body, element: &Element) -> std::result::Result<(), Failure> {
    if body.is_ascii() {
        return Ok(());
    }
    let size = element.min_binary_size() as u128;
    let needs = size * element.count as u128;
    if needs > body.remaining() as u128 {
        let (line, at) = body.here();
        return Err((
            line,
            format!(
                "{at}PLY file too short: the header (line {}) declares {} `{}` elements of at \
                 least {size} bytes each ({needs} bytes), but the file has {} bytes from here",
                element.line,
                element.count,
                element.name,
                body.remaining()
            ),
        ));
    }
    Ok(())
}

/// Reads one item of `element`: its scalars into `values` (by property index), and the items
/// of the list property `keep` into `list` (other lists are skipped).
fn read_item(
    body: &mut Body,
    element: &Element,
    item: u64,
    keep: Option<usize>,
    values: &mut [f64],
    list: &mut Vec<f64>,
) -> std::result::Result<(), Failure> {
    for (p, property) in element.properties.iter().enumerate() {
        let read = match property.kind {
            Kind::Scalar(ty) => body.value(ty).map(|v| values[p] = v),
            Kind::List { count, item: ty } => body.value(count).and_then(|n| {
                if !(n >= 0.0 && n.fract() == 0.0) {
                    return Err(ReadError::NotANumber(format!("{n} (a list count)")));
                }
                if Some(p) == keep {
                    list.clear();
                    if !body.is_ascii() && n * ty.size() as f64 > body.remaining() as f64 {
                        return Err(ReadError::End);
                    }
                    for _ in 0..n as u64 {
                        list.push(body.value(ty)?);
                    }
                    Ok(())
                } else {
                    body.skip(ty, n as u64)
                }
            }),
        };
        read.map_err(|e| {
            let (line, at) = body.here();
            let what = format!(
                "`{}` {item} (from 0), property `{}`",
                element.name, property.name
            );
            let message = match e {
                ReadError::End => format!(
                    "{at}PLY file too short: it ends inside {what}; the header (line {}) \
                     declares {} `{}` elements",
                    element.line, element.count, element.name
                ),
                ReadError::NotANumber(token) => format!("{at}PLY {what}: `{token}` is not valid"),
            };
            (line, message)
        })?;
    }
    Ok(())
}

fn read_vertices(
    body: &mut Body,
    element: &Element,
    layout: &VertexLayout,
    out: &mut Vertices,
) -> std::result::Result<(), Failure> {
    check_fits(body, element)?;
    let n = capacity(body, element);
    out.positions.reserve(n);
    if layout.normal.is_some() {
        out.normals = Some(Vec::with_capacity(n));
    }
    if layout.uv.is_some() {
        out.uvs.reserve(n);
    }
    let mut values = vec![0.0; element.properties.len()];
    let mut list = Vec::new();
    for item in 0..element.count {
        body.skip_space();
        let (line, at) = body.mark();
        read_item(body, element, item, None, &mut values, &mut list)?;
        let p = Vec3::from_array(layout.xyz.map(|i| values[i] as f32));
        let uv = layout
            .uv
            .map(|[u, v]| Vec2::new(values[u] as f32, values[v] as f32));
        if !p.is_finite() || uv.is_some_and(|t| !t.is_finite()) {
            let what = if p.is_finite() {
                "texture coordinate"
            } else {
                "coordinate"
            };
            return Err((
                line,
                format!(
                    "{}PLY vertex {item} (from 0) has a {what} that is not a finite number \
                     (in single precision)",
                    body.offset_prefix(at)
                ),
            ));
        }
        out.positions.push(p);
        if let (Some(normals), Some(idx)) = (out.normals.as_mut(), layout.normal) {
            normals.push(Vec3::from_array(idx.map(|i| values[i] as f32)));
        }
        out.uvs.extend(uv);
    }
    Ok(())
}

fn read_faces(
    body: &mut Body,
    element: &Element,
    list_property: usize,
    num_vertices: u64,
    out: &mut Faces,
) -> std::result::Result<(), Failure> {
    check_fits(body, element)?;
    let n = capacity(body, element);
    out.counts.reserve(n);
    out.corners.reserve(3 * n);
    let mut values = vec![0.0; element.properties.len()];
    let mut list = Vec::new();
    for item in 0..element.count {
        body.skip_space();
        let (line, at) = body.mark();
        read_item(
            body,
            element,
            item,
            Some(list_property),
            &mut values,
            &mut list,
        )?;
        for &v in &list {
            if !(v >= 0.0 && v < num_vertices as f64 && v.fract() == 0.0) {
                return Err((
                    line,
                    format!(
                        "{}PLY face {item} (from 0) has vertex index {v}, out of range (the \
                         file has {num_vertices} vertices)",
                        body.offset_prefix(at)
                    ),
                ));
            }
        }
        if list.len() < 3 {
            out.short += 1;
            out.counts.push(0);
            continue;
        }
        out.corners.extend(list.iter().map(|&v| v as u32));
        out.counts.push(list.len() as u32);
    }
    Ok(())
}

/// Skips every item of an element nobody reads.
fn skip_element(body: &mut Body, element: &Element) -> std::result::Result<(), Failure> {
    if element.properties.is_empty() {
        return Ok(());
    }
    check_fits(body, element)?;
    let fixed = element
        .properties
        .iter()
        .all(|p| matches!(p.kind, Kind::Scalar(_)));
    if fixed && !body.is_ascii() {
        let size = element.min_binary_size() as u64 * element.count;
        return body.skip_bytes(size).map_err(|_| {
            let (line, at) = body.here();
            (
                line,
                format!("{at}PLY file too short for element `{}`", element.name),
            )
        });
    }
    let mut values = vec![0.0; element.properties.len()];
    let mut list = Vec::new();
    for item in 0..element.count {
        read_item(body, element, item, None, &mut values, &mut list)?;
    }
    Ok(())
}
