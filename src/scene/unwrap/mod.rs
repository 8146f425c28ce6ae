//! UV unwrapping: a texture atlas for a mesh without usable texture coordinates, made for a
//! lightmap of known size and padding.
//!
//! 1. **Charts** (`charts`): triangles are grown into charts over their adjacency across
//!    edges shared by exactly two triangles, corners welded by position. A chart takes a
//!    neighbour while every face's normal stays within [`MAX_CONE_DEG`] of the chart's
//!    area-weighted mean normal, so each chart is nearly planar.
//! 2. **Projection** (`project`): each chart is projected onto the plane of its mean normal,
//!    keeping the winding (every face is in front of that plane, so no triangle flips). A
//!    projection whose triangles overlap one another is split in two and checked again.
//! 3. **Layout**: each chart is rotated to its minimal-area bounding rectangle (rotating
//!    calipers over its convex hull) and laid landscape.
//! 4. **Packing** (`pack`): charts are scaled by one texel density (texels per world unit,
//!    so every chart has the same density) and packed largest first into the map by a skyline,
//!    each in a rectangle of whole texels with `padding` free texels on every side, so any two
//!    charts' texels are at least `2·padding` texels apart and the lightmap's dilation never
//!    reaches another chart. The density is the largest of a geometric search that fits.
//!
//! Everything is sequential and ordered by triangle index: the atlas is a pure function of the
//! mesh, the map size and the padding (no hash-map order, no thread count), so every shard of
//! a bake makes the same one.

mod charts;
mod overlap;
mod pack;
mod project;
mod stats;

use std::time::Instant;

use glam::{DVec2, Vec2, Vec3};

pub use overlap::{overlapping_pair, signed_area};
pub use stats::UnwrapStats;

use crate::error::{Error, Result};
use crate::scene::TriangleMesh;

/// Greatest angle between a face's normal and its chart's mean normal, in degrees.
pub const MAX_CONE_DEG: f64 = 60.0;

/// A mesh with its new atlas: the same triangles in the same order over the same positions,
/// vertices split where charts meet, UVs in the unit square.
#[derive(Clone, Debug)]
pub struct Unwrapped {
    /// The unwrapped mesh.
    pub mesh: TriangleMesh,
    /// Which chart each triangle belongs to.
    pub chart_of: Vec<u32>,
    /// What the atlas achieves.
    pub stats: UnwrapStats,
}

/// Makes a UV atlas of `mesh` for a `size × size` lightmap with `padding` free texels around
/// every chart. Fails (an [`Error::InvalidConfig`] saying why) when the charts cannot fit the
/// map at any density, as when there are more charts than padded texel blocks.
pub fn unwrap(mesh: &TriangleMesh, size: u32, padding: u32) -> Result<Unwrapped> {
    let start = Instant::now();
    let charts = charts::grow_charts(mesh, MAX_CONE_DEG.to_radians().cos());
    let mut laid = Vec::new();
    for chart in &charts {
        for piece in project::project_chart(mesh, chart) {
            laid.push(piece);
        }
    }
    let placed = pack::pack_charts(&laid, size, padding).ok_or_else(|| {
        Error::InvalidConfig(format!(
            "the atlas's {} charts do not fit a {size}×{size} lightmap with {padding} texels of padding; use a larger --lightmap or a smaller --padding",
            laid.len()
        ))
    })?;
    let (unwrapped, chart_of) = build_mesh(mesh, &laid, &placed, size);
    let stats = stats::measure(mesh, &unwrapped, laid.len(), start.elapsed().as_secs_f64());
    Ok(Unwrapped {
        mesh: unwrapped,
        chart_of,
        stats,
    })
}

/// The unwrapped mesh: one vertex per (original vertex, chart) in order of first use by the
/// triangles, each chart's UVs moved to its place and divided by the map size.
fn build_mesh(
    mesh: &TriangleMesh,
    laid: &[project::LaidChart],
    placed: &[pack::Placement],
    size: u32,
) -> (TriangleMesh, Vec<u32>) {
    let nt = mesh.num_triangles();
    // (chart, corner UVs in texels) per triangle.
    let mut corner_uv = vec![[DVec2::ZERO; 3]; nt];
    let mut chart_of = vec![0u32; nt];
    for (c, (chart, place)) in laid.iter().zip(placed).enumerate() {
        for (&t, uv) in chart.triangles.iter().zip(&chart.uvs) {
            corner_uv[t as usize] = uv.map(|q| place.apply(q));
            chart_of[t as usize] = c as u32;
        }
    }
    let normals = mesh.vertex_normals();
    let mut keys: Vec<(u32, u32, u32)> = Vec::with_capacity(nt * 3);
    for (t, tri) in mesh.indices().iter().enumerate() {
        for &v in tri {
            keys.push((v, chart_of[t], keys.len() as u32));
        }
    }
    // New vertex ids: (vertex, chart) pairs numbered by first use.
    let mut sorted = keys.clone();
    sorted.sort_unstable();
    let mut id = vec![0u32; keys.len()];
    let mut first = vec![u32::MAX; keys.len()];
    let mut i = 0;
    while i < sorted.len() {
        let mut j = i;
        while j < sorted.len() && sorted[j].0 == sorted[i].0 && sorted[j].1 == sorted[i].1 {
            j += 1;
        }
        let lowest = sorted[i].2;
        for s in &sorted[i..j] {
            first[s.2 as usize] = lowest;
        }
        i = j;
    }
    let (mut positions, mut uvs, mut vn) = (Vec::new(), Vec::new(), Vec::new());
    let mut triangles = vec![[0u32; 3]; nt];
    let inv = 1.0 / f64::from(size);
    for (corner, &(v, _, _)) in keys.iter().enumerate() {
        let f = first[corner] as usize;
        let new = if f == corner {
            let n = positions.len() as u32;
            positions.push(mesh.vertex(v));
            let q = corner_uv[corner / 3][corner % 3] * inv;
            uvs.push(Vec2::new(q.x as f32, q.y as f32));
            if let Some(normals) = normals {
                vn.push(normals[v as usize]);
            }
            n
        } else {
            id[f]
        };
        id[corner] = new;
        triangles[corner / 3][corner % 3] = new;
    }
    let vn: Option<Vec<Vec3>> = normals.map(|_| vn);
    let out = TriangleMesh::new(positions, triangles, vn).with_uvs(uvs);
    (out, chart_of)
}

#[cfg(test)]
mod tests;
