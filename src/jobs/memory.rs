//! Bounded resources: what a job's largest buffers need, estimated from its plan before they
//! are allocated, and the limit they are checked against ([`BackendConfig::max_memory`],
//! by default [`DEFAULT_MEMORY_FRACTION`] of the machine's memory). A job over its limit fails
//! with [`Error::Memory`] naming the estimate and the limit instead of aborting mid-way when
//! an allocation fails.
//!
//! The estimates count the buffers that live at a job's peak, per pixel, texel, point or
//! triangle, from the sizes of the types that fill them; the acceleration structures' build
//! peaks are measured constants. They aim at the peak resident memory within a factor of two
//! (tested against a child process's peak on a mid-size job).

use std::mem::size_of;

use crate::jobs::bake::lightmap::MapSize;
use std::path::Path;

use crate::backend::{BackendConfig, BackendKind};
use crate::error::{Error, Result};
use crate::estimator::SurfacePoint;
use crate::scene::TriangleMesh;

/// The default limit: this fraction of the memory the process may use ([`physical_memory`]).
pub const DEFAULT_MEMORY_FRACTION: f64 = 0.8;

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

/// The contact index's peak bytes per triangle while it is built after the backend
/// ([`crate::scene::ContactIndex`]: references, their boxes and codes, the tree): the peak
/// resident size of a kitchen per-vertex bake on Embree grew by 40 MiB over 512,284 triangles
/// (`/usr/bin/time -f %M obscurance bake scenes/kitchen.obj --per-vertex k.ply --samples 1
/// --dmax 0.001`, 113 MiB without the index, 153 MiB with it).
pub const CONTACT_BYTES_PER_TRIANGLE: u64 = 80;

/// Bytes a process holds before any job: the program, its libraries and thread stacks.
const BASE_BYTES: u64 = 16 << 20;

/// What a job is estimated to need at its peak.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// The job (`render`, `lightmap bake`, ...).
    pub job: &'static str,
    /// Bytes at the peak.
    pub bytes: u64,
    /// What the size comes from, in words (`16384×16384 image`).
    pub detail: String,
}

impl MemoryEstimate {
    /// Fails with [`Error::Memory`] when the estimate exceeds the limit `config` sets
    /// ([`memory_limit`]).
    pub fn check(&self, config: &BackendConfig) -> Result<()> {
        match memory_limit(config) {
            Some(limit) if self.bytes > limit => Err(Error::Memory {
                job: self.job,
                needs: self.bytes,
                detail: self.detail.clone(),
                limit,
                default: config.max_memory.is_none(),
            }),
            _ => Ok(()),
        }
    }
}

/// The limit a job runs under: `config.max_memory`, else [`DEFAULT_MEMORY_FRACTION`] of
/// [`physical_memory`] (no limit where that cannot be read).
pub fn memory_limit(config: &BackendConfig) -> Option<u64> {
    config.max_memory.or_else(default_memory_limit)
}

/// [`DEFAULT_MEMORY_FRACTION`] of [`physical_memory`].
pub fn default_memory_limit() -> Option<u64> {
    physical_memory().map(|m| (m as f64 * DEFAULT_MEMORY_FRACTION) as u64)
}

/// The memory this process may use: `MemTotal` from `/proc/meminfo`, or its cgroup's memory
/// limit where that is smaller, as in a container with a memory limit; `None` where neither
/// can be read.
pub fn physical_memory() -> Option<u64> {
    let total = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| meminfo_total(&text));
    match (total, cgroup_memory_max()) {
        (Some(t), Some(c)) => Some(t.min(c)),
        (t, c) => t.or(c),
    }
}

/// The memory limit of this process's cgroup, where one is set: `memory.max` (cgroup v2) or
/// `memory.limit_in_bytes` (v1), under the process's own cgroup or, inside a container that
/// mounts only its own, at the root.
fn cgroup_memory_max() -> Option<u64> {
    let cgroups = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let mut files = Vec::new();
    for line in cgroups.lines() {
        let mut parts = line.splitn(3, ':');
        let (_, controllers, path) = (parts.next(), parts.next()?, parts.next()?);
        let path = path.trim_end_matches('/');
        if controllers.is_empty() {
            files.push(format!("/sys/fs/cgroup{path}/memory.max"));
            files.push("/sys/fs/cgroup/memory.max".into());
        } else if controllers.split(',').any(|c| c == "memory") {
            files.push(format!("/sys/fs/cgroup/memory{path}/memory.limit_in_bytes"));
            files.push("/sys/fs/cgroup/memory/memory.limit_in_bytes".into());
        }
    }
    files
        .iter()
        .filter_map(|f| std::fs::read_to_string(f).ok()?.trim().parse::<u64>().ok())
        .min()
}

/// `MemTotal` of a `/proc/meminfo` text, in bytes.
fn meminfo_total(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// `NAME 4.0 GiB`, or for the default limit `the default NAME 18.8 GiB (80% of this
/// machine's memory)`: the limit in an error message.
pub fn describe_limit(name: &str, limit: u64, default: bool) -> String {
    let limit = format_bytes(limit);
    if default {
        let percent = DEFAULT_MEMORY_FRACTION * 100.0;
        format!("the default {name} {limit} ({percent}% of this machine's memory)")
    } else {
        format!("{name} {limit}")
    }
}

/// `bytes` for people: `7.5 GiB`, `512.0 MiB`, `12 bytes`.
pub fn format_bytes(bytes: u64) -> String {
    const UNITS: [&str; 4] = ["KiB", "MiB", "GiB", "TiB"];
    let mut value = bytes as f64;
    let mut unit = None;
    for u in UNITS {
        if value < 1024.0 {
            break;
        }
        value /= 1024.0;
        unit = Some(u);
    }
    match unit {
        Some(u) => format!("{value:.1} {u}"),
        None if bytes == 1 => "1 byte".into(),
        None => format!("{bytes} bytes"),
    }
}

/// Bytes at a mesh load's peak per byte of OBJ text: the text, the parsed elements and face
/// corners, the per-object vertex numbering, and the mesh built from them. The peak resident
/// size of a load alone (`printf '0,0,0,0,0,0\n' > zero.csv; /usr/bin/time -f %M obscurance
/// points MESH --input zero.csv --out o.csv`, which fails on the CSV after loading) is 4.4
/// times the file on the kitchen (19.6 MB, flat normals) and 2.7 times on a 320,000-triangle
/// grid with `vt` and `vn` (25.3 MB).
const OBJ_LOAD_BYTES_PER_BYTE: u64 = 5;

/// Loading the mesh file `path` ([`crate::scene::Scene::load`]), from its size, every format
/// sized as an OBJ (binary formats need less); `None` where the size cannot be read (the load
/// then reports why).
pub fn load_estimate(path: &Path) -> Option<MemoryEstimate> {
    let bytes = std::fs::metadata(path).ok()?.len();
    Some(MemoryEstimate {
        job: "loading the mesh",
        bytes: BASE_BYTES + OBJ_LOAD_BYTES_PER_BYTE * bytes,
        detail: format!("a {} mesh file", format_bytes(bytes)),
    })
}

/// The mesh's buffers, the BVH `kind` builds over it and the contact index built after it: the
/// larger of the BVH build's peak and the held BVH plus the index's build.
pub fn mesh_bytes(mesh: &TriangleMesh, kind: BackendKind) -> u64 {
    let peak = match kind {
        BackendKind::Embree => EMBREE_BYTES_PER_TRIANGLE,
        BackendKind::Obvhs => OBVHS_BYTES_PER_TRIANGLE,
    };
    let per_triangle = peak.max(held_bytes_per_triangle(kind) + CONTACT_BYTES_PER_TRIANGLE);
    BASE_BYTES + mesh.memory_bytes() as u64 + per_triangle * mesh.num_triangles() as u64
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
const OUTPUT_BYTES_PER_PIXEL: u64 = 8 + 20;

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
    let write = texels * (OUTPUT_BYTES_PER_PIXEL + 1);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_read_and_print() {
        let text = "MemTotal:       24521740 kB\nMemFree: 1 kB\n";
        assert_eq!(meminfo_total(text), Some(24_521_740 * 1024));
        assert_eq!(meminfo_total("MemFree: 1 kB\n"), None);
        assert_eq!(format_bytes(12), "12 bytes");
        assert_eq!(format_bytes(1536), "1.5 KiB");
        assert_eq!(format_bytes(15 << 29), "7.5 GiB");
    }

    #[test]
    fn a_job_over_its_limit_names_the_estimate_and_the_limit() {
        let estimate = MemoryEstimate {
            job: "render",
            bytes: 15 << 29,
            detail: "16384×16384 image".into(),
        };
        let config = |max| BackendConfig {
            max_memory: Some(max),
            ..BackendConfig::default()
        };
        assert!(estimate.check(&config(8 << 30)).is_ok());
        let err = estimate.check(&config(4 << 30)).unwrap_err().to_string();
        assert_eq!(
            err,
            "render needs about 7.5 GiB (16384×16384 image), more than the memory limit 4.0 GiB"
        );
    }
}
