//! Bounded resources: what a job's largest buffers need, estimated from its plan before they
//! are allocated, and checked against the limit [`crate::limits`] sets
//! ([`crate::backend::BackendConfig::max_memory`], by default [`DEFAULT_MEMORY_FRACTION`] of
//! the memory the process may use). A job over its limit fails with
//! [`crate::Error::Memory`] naming the estimate and the limit instead of aborting mid-way when
//! an allocation fails.
//!
//! The estimates count the buffers that live at a job's peak, per pixel, texel, point or
//! triangle, from the sizes of the types that fill them; the acceleration structures' build
//! peaks are measured constants. They aim at the peak resident memory within a factor of two
//! (tested against a child process's peak on a mid-size job).

use std::mem::size_of;

use crate::backend::BackendKind;
use crate::estimator::SurfacePoint;
use crate::jobs::bake::lightmap::MapSize;
pub use crate::limits::{
    BASE_BYTES, DEFAULT_MEMORY_FRACTION, MemoryEstimate, available_memory, default_memory_limit,
    memory_limit,
};
use crate::scene::TriangleMesh;
pub use crate::scene::load_estimate;
pub use crate::units::{describe_limit, format_bytes};

/// Embree's peak bytes per triangle while building and holding its BVH (the mesh's own
/// buffers are shared, not copied). Measured on the kitchen (512,284 triangles, 2 build
/// threads) with `cargo test --test tests memory_per_triangle -- --ignored --nocapture`:
/// 97 bytes per triangle at the build's peak, 63 held afterwards.
pub const EMBREE_BYTES_PER_TRIANGLE: u64 = 100;

/// obvhs's peak bytes per triangle while building and holding its BVH and its reordered copy
/// of the triangles, measured as [`EMBREE_BYTES_PER_TRIANGLE`] is: 337 bytes per triangle at
/// the build's peak, 83 held afterwards.
pub const OBVHS_BYTES_PER_TRIANGLE: u64 = 340;

/// Bytes per triangle a backend holds after its build: 63 for Embree, 83 for obvhs (measured
/// as [`EMBREE_BYTES_PER_TRIANGLE`] is).
fn held_bytes_per_triangle(kind: BackendKind) -> u64 {
    match kind {
        BackendKind::Embree => 63,
        BackendKind::Obvhs => 83,
    }
}

/// The contact index's peak bytes per reference while it is built after the backend
/// ([`crate::scene::ContactIndex`]: references, their boxes and codes, the tree): the peak
/// resident size of a kitchen per-vertex bake on Embree grew by 40 MiB over 512,284 triangles,
/// about one reference each (`/usr/bin/time -f %M obscurance bake scenes/kitchen.obj
/// --per-vertex k.ply --samples 1 --dmax 0.001`, 113 MiB without the index, 153 MiB with it).
pub const CONTACT_BYTES_PER_REFERENCE: u64 = 80;

/// The contact index's peak bytes for a mesh of `triangles` triangles: per reference, at the
/// most references its tree may hold ([`crate::scene::ContactIndex::max_references`]: a mesh
/// of big triangles splits them into up to about two references per triangle).
pub fn contact_bytes(triangles: usize) -> u64 {
    CONTACT_BYTES_PER_REFERENCE * crate::scene::ContactIndex::max_references(triangles) as u64
}

/// The mesh's buffers, the BVH `kind` builds over it and the contact index built after it: the
/// larger of the BVH build's peak and the held BVH plus the index's build.
pub fn mesh_bytes(mesh: &TriangleMesh, kind: BackendKind) -> u64 {
    let peak = match kind {
        BackendKind::Embree => EMBREE_BYTES_PER_TRIANGLE,
        BackendKind::Obvhs => OBVHS_BYTES_PER_TRIANGLE,
    };
    let n = mesh.num_triangles();
    let build = peak * n as u64;
    let held = held_bytes_per_triangle(kind) * n as u64 + contact_bytes(n);
    BASE_BYTES + mesh.memory_bytes() as u64 + build.max(held)
}

/// Building the backend alone (what `obscurance info` does): the mesh and its BVH.
pub fn build_estimate(mesh: &TriangleMesh, kind: BackendKind) -> MemoryEstimate {
    MemoryEstimate {
        job: "the BVH build",
        bytes: mesh_bytes(mesh, kind),
        detail: format!("{} triangles", mesh.num_triangles()),
    }
}

/// Bytes per pixel of an image's outputs at their peak: the film (`Y` and `A`, 8 bytes) and
/// the EXR encoded in memory before it is written (up to the 8 bytes of the raw channels, in a
/// buffer grown by doubling, plus its encoder's block buffers); the PNG preview's 2 bytes and
/// its encoder's copy come after the EXR's buffer is freed.
pub const OUTPUT_BYTES_PER_PIXEL: u64 = 8 + 20;

/// Bytes per texel of a lightmap's outputs at their peak: an image's
/// ([`OUTPUT_BYTES_PER_PIXEL`]) and the padding's flag.
pub const OUTPUT_BYTES_PER_TEXEL: u64 = OUTPUT_BYTES_PER_PIXEL + 1;

/// A render's peak: the tiles' results (an index and a value per covered pixel) gathered
/// into the film, then the film and its outputs; with the mesh and its BVH.
pub fn render_estimate(
    mesh: &TriangleMesh,
    kind: BackendKind,
    width: u32,
    height: u32,
) -> MemoryEstimate {
    let pixels = u64::from(width) * u64::from(height);
    let gather = pixels * (size_of::<(usize, f32)>() as u64 + 8);
    let per_pixel = gather.max(pixels * OUTPUT_BYTES_PER_PIXEL);
    MemoryEstimate {
        job: "render",
        bytes: mesh_bytes(mesh, kind) + per_pixel,
        detail: format!("{width}×{height} image"),
    }
}

/// A lightmap bake's peak over a map of `size` of which `covered` texels are baked, each
/// with `supersample²` points: the larger of the rasterisation's per-texel buffers and the
/// work list (points, indices, values) held with the film and its outputs; with the mesh and
/// its BVH.
pub fn lightmap_estimate(
    mesh: &TriangleMesh,
    kind: BackendKind,
    size: impl Into<MapSize>,
    supersample: u32,
    covered: u64,
) -> MemoryEstimate {
    let size = size.into();
    let texels = size.texels();
    let covered = covered.min(texels);
    let points = covered * u64::from(supersample).pow(2);
    // Nearest triangle, its distance and an overlap count per texel; the covered texels and
    // their triangles.
    let rasterise = texels * 9 + covered * 8;
    // The work's indices and values, its points, and the padding's flags beside the outputs.
    let work = covered * 8 + points * size_of::<SurfacePoint>() as u64;
    let write = texels * OUTPUT_BYTES_PER_TEXEL;
    MemoryEstimate {
        job: "lightmap bake",
        bytes: mesh_bytes(mesh, kind) + rasterise.max(work + write),
        detail: format!(
            "{} lightmap, {supersample}×{supersample} points per texel",
            size.dims()
        ),
    }
}

/// The texels a lightmap of `size` over `mesh` will cover, before rasterising: the UV area
/// of its triangles in texels plus a texel's border around each (conservative coverage),
/// capped at the map. `None` without texture coordinates.
pub fn lightmap_coverage_guess(mesh: &TriangleMesh, size: impl Into<MapSize>) -> Option<u64> {
    let size = size.into();
    let uvs = mesh.uvs()?;
    let s = glam::DVec2::new(f64::from(size.width), f64::from(size.height));
    let mut texels = 0.0f64;
    for tri in mesh.indices() {
        let [a, b, c] = tri.map(|i| uvs[i as usize].as_dvec2() * s);
        let area = 0.5 * (b - a).perp_dot(c - a).abs();
        let perimeter = (b - a).length() + (c - b).length() + (a - c).length();
        texels += area + perimeter + 1.0;
    }
    Some((texels.min(size.texels() as f64)) as u64)
}

/// A per-vertex bake's peak: the normals and their scratch, the work list and the values per
/// vertex; with the mesh and its BVH.
pub fn vertex_estimate(mesh: &TriangleMesh, kind: BackendKind) -> MemoryEstimate {
    let vertices = mesh.num_vertices() as u64;
    let per_vertex = 80 + size_of::<SurfacePoint>() as u64;
    MemoryEstimate {
        job: "per-vertex bake",
        bytes: mesh_bytes(mesh, kind) + vertices * per_vertex,
        detail: format!("{vertices} vertices"),
    }
}

/// Bytes per row of a points job: the row as read (six strings and its vectors), its surface
/// point, its Morton key and its value.
const POINT_ROW_BYTES: u64 = 6 * 48 + 24 + size_of::<SurfacePoint>() as u64 + 24;

/// A points job's peak over `rows` rows read from `text_bytes` of CSV: the text, the rows and
/// their work; with the mesh and its BVH. With `rows` 0 (the text not yet read), the text
/// alone.
pub fn points_estimate(
    mesh: &TriangleMesh,
    kind: BackendKind,
    text_bytes: u64,
    rows: u64,
) -> MemoryEstimate {
    MemoryEstimate {
        job: "points",
        bytes: mesh_bytes(mesh, kind) + text_bytes + rows * POINT_ROW_BYTES,
        detail: match rows {
            0 => format!("{} of CSV", format_bytes(text_bytes)),
            _ => format!("{rows} points"),
        },
    }
}
