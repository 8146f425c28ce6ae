//! The lightmap bake: every triangle rasterised in UV space, each covered texel mapped back to
//! a surface point, and the gutter around the charts padded.
//!
//! - **Texels.** A `width × height` map ([`MapSize`]) over the unit UV square; texel (x, y)
//!   (rows top to bottom, as images are stored) spans u ∈ [x, x+1]/width and
//!   v ∈ [height−y−1, height−y]/height (OBJ's v points up). Its index, the key of its random
//!   numbers, is `y·width + x`.
//! - **Conservative coverage.** A triangle covers every texel whose square it overlaps
//!   (separating-axis test), so thin triangles still get texels. A texel covered by several
//!   triangles takes the one nearest its centre in UV space (distance 0 when the centre lies
//!   inside), ties going to the lower triangle index, so the result is deterministic.
//! - **Texel → surface.** The texel centre (or, with supersampling, each of N×N sub-texel
//!   points) is mapped through the triangle's barycentric coordinates to a position and an
//!   interpolated shading normal (the hemisphere axis); rays leave along the interpolated
//!   welded geometric normals of its corners (the face normal inside a flat region, leaning
//!   into the room near a concave edge, as the per-vertex bake's normal does at the edge). A
//!   point outside the triangle is first moved to the nearest point of the triangle, then
//!   1/1024 of the way towards its centroid, so it never lies exactly on an edge shared with a
//!   face at an angle.
//! - **Overlap.** Texels whose centre lies strictly inside two or more triangles are counted
//!   and reported (a warning: mirrored or stacked charts are common in assets); the texel
//!   takes the lower-numbered triangle.
//! - **Errors.** A mesh without texture coordinates, or with a triangle whose UVs have zero
//!   area, is an error (unless degenerate UV triangles are asked to be skipped).

use glam::{Vec2, Vec3};

use super::WorkList;
pub use super::map_size::MapSize;
use crate::error::{Error, Result};
use crate::estimator::SurfacePoint;
use crate::film::Film;
use crate::geom::spawn::{self, OwnSurface};
use crate::scene::TriangleMesh;

/// Largest lightmap edge accepted.
pub const MAX_LIGHTMAP_SIZE: u32 = 16384;

/// Most sub-texel points per axis.
pub const MAX_SUPERSAMPLE: u32 = 16;

/// Fraction of the way towards the centroid that points outside their triangle are moved.
const INSET: f32 = 1.0 / 1024.0;

/// Barycentric weight above which a texel centre counts as strictly inside (for overlaps).
const INSIDE_EPS: f32 = 1e-4;

/// Which triangle each texel maps to.
#[derive(Clone, Debug, PartialEq)]
pub struct Coverage {
    /// The map's texels across and down.
    pub size: MapSize,
    /// Covered texels' indices, ascending.
    pub texels: Vec<u32>,
    /// The triangle each covered texel maps to.
    pub triangles: Vec<u32>,
    /// Texels whose centre lies strictly inside more than one triangle.
    pub overlapping_texels: usize,
    /// Triangles that reach outside the unit UV square (their parts outside are not baked).
    pub outside_triangles: usize,
    /// Triangles with degenerate UVs that were skipped.
    pub skipped_degenerate_uvs: usize,
}

/// A triangle in texel coordinates, with its barycentric solve.
struct UvTriangle {
    q: [Vec2; 3],
    inv_det: f32,
}

impl UvTriangle {
    fn new(q: [Vec2; 3]) -> Option<Self> {
        let det = (q[1] - q[0]).perp_dot(q[2] - q[0]);
        (det != 0.0 && det.is_finite()).then(|| UvTriangle {
            q,
            inv_det: 1.0 / det,
        })
    }

    /// Barycentric weights (of corners 1 and 2) of `c`.
    fn bary(&self, c: Vec2) -> (f32, f32) {
        let d = c - self.q[0];
        let b1 = d.perp_dot(self.q[2] - self.q[0]) * self.inv_det;
        let b2 = (self.q[1] - self.q[0]).perp_dot(d) * self.inv_det;
        (b1, b2)
    }

    /// The point of the triangle nearest `c` and its squared distance (0 inside).
    fn nearest(&self, c: Vec2) -> (Vec2, f32) {
        let (b1, b2) = self.bary(c);
        if b1 >= 0.0 && b2 >= 0.0 && b1 + b2 <= 1.0 {
            return (c, 0.0);
        }
        let mut best = (c, f32::INFINITY);
        for k in 0..3 {
            let (a, b) = (self.q[k], self.q[(k + 1) % 3]);
            let e = b - a;
            let t = ((c - a).dot(e) / e.length_squared()).clamp(0.0, 1.0);
            let p = a + t * e;
            let d2 = (c - p).length_squared();
            if d2 < best.1 {
                best = (p, d2);
            }
        }
        best
    }

    /// Whether the texel square `[x, x+1] × [y, y+1]` overlaps the triangle (the bounding
    /// boxes are known to overlap): no edge separates them.
    fn overlaps_texel(&self, x: f32, y: f32) -> bool {
        let sign = self.inv_det.signum();
        (0..3).all(|k| {
            let (a, b) = (self.q[k], self.q[(k + 1) % 3]);
            // Inward normal of edge a→b for either winding.
            let n = sign * Vec2::new(a.y - b.y, b.x - a.x);
            let corner = Vec2::new(
                if n.x >= 0.0 { x + 1.0 } else { x },
                if n.y >= 0.0 { y + 1.0 } else { y },
            );
            n.dot(corner - a) >= 0.0
        })
    }
}

/// Rasterises every triangle of `mesh` into a map of `size` (see the module docs). `path`
/// names the mesh in errors.
pub fn rasterise(
    mesh: &TriangleMesh,
    path: &std::path::Path,
    size: impl Into<MapSize>,
    skip_degenerate: bool,
) -> Result<Coverage> {
    let size = size.into();
    let error = |message: String| Error::Uv {
        path: path.to_owned(),
        message,
    };
    let edge_ok = |e: u32| (1..=MAX_LIGHTMAP_SIZE).contains(&e);
    if !edge_ok(size.width) || !edge_ok(size.height) {
        return Err(Error::invalid_field(
            "size",
            size,
            format!("must be between 1 and {MAX_LIGHTMAP_SIZE}"),
        ));
    }
    let uvs = mesh.uvs().ok_or_else(|| {
        error(
            "the mesh has no texture coordinates (vt) for every vertex; a lightmap needs them"
                .into(),
        )
    })?;
    let (w, h) = (size.width as f32, size.height as f32);
    let to_texel = |uv: Vec2| Vec2::new(uv.x * w, (1.0 - uv.y) * h);
    let n = size.texels() as usize;
    let mut best_tri = vec![u32::MAX; n];
    let mut best_d2 = vec![f32::INFINITY; n];
    let mut inside = vec![0u8; n];
    let (mut outside, mut degenerate, mut first_degenerate) = (0, 0, None);
    for (t, tri) in mesh.indices().iter().enumerate() {
        let q = tri.map(|i| to_texel(uvs[i as usize]));
        let Some(uvt) = UvTriangle::new(q) else {
            degenerate += 1;
            first_degenerate.get_or_insert(t);
            continue;
        };
        let lo = q[0].min(q[1]).min(q[2]);
        let hi = q[0].max(q[1]).max(q[2]);
        if lo.x < 0.0 || lo.y < 0.0 || hi.x > w || hi.y > h {
            outside += 1;
        }
        let x0 = (lo.x.floor() as i64).max(0);
        let y0 = (lo.y.floor() as i64).max(0);
        let x1 = (hi.x.floor() as i64).min(i64::from(size.width) - 1);
        let y1 = (hi.y.floor() as i64).min(i64::from(size.height) - 1);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if !uvt.overlaps_texel(x as f32, y as f32) {
                    continue;
                }
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let i = y as usize * size.width as usize + x as usize;
                let (b1, b2) = uvt.bary(c);
                if b1 > INSIDE_EPS && b2 > INSIDE_EPS && b1 + b2 < 1.0 - INSIDE_EPS {
                    inside[i] = inside[i].saturating_add(1);
                }
                let (_, d2) = uvt.nearest(c);
                if d2 < best_d2[i] {
                    best_d2[i] = d2;
                    best_tri[i] = t as u32;
                }
            }
        }
    }
    if degenerate > 0 && !skip_degenerate {
        return Err(Error::DegenerateUvs {
            path: path.to_owned(),
            count: degenerate,
            first: first_degenerate.unwrap_or(0),
        });
    }
    let texels: Vec<u32> = (0..n as u32)
        .filter(|&i| best_tri[i as usize] != u32::MAX)
        .collect();
    let triangles = texels.iter().map(|&i| best_tri[i as usize]).collect();
    Ok(Coverage {
        size,
        texels,
        triangles,
        overlapping_texels: inside.iter().filter(|&&k| k > 1).count(),
        outside_triangles: outside,
        skipped_degenerate_uvs: degenerate,
    })
}

/// The lightmap bake's work: one item per covered texel, with `supersample²` points at the
/// centres of an N×N grid over the texel, point `k` of texel `i` keyed by `i·N² + k`.
pub fn lightmap_work(mesh: &TriangleMesh, coverage: &Coverage, supersample: u32) -> WorkList {
    let welded = super::vertex::vertex_normals(mesh).leave_dir;
    let uvs = mesh.uvs().unwrap_or(&[]);
    let (w, h) = (coverage.size.width as f32, coverage.size.height as f32);
    let ss = supersample.max(1);
    let k = (ss * ss) as usize;
    let mut work = WorkList {
        indices: coverage.texels.clone(),
        points: Vec::with_capacity(coverage.texels.len() * k),
        points_per_item: k,
    };
    for (&texel, &t) in coverage.texels.iter().zip(&coverage.triangles) {
        let tri = mesh.indices()[t as usize];
        let q = tri.map(|i| {
            let uv = uvs[i as usize];
            Vec2::new(uv.x * w, (1.0 - uv.y) * h)
        });
        // `rasterise` assigns only triangles it could solve, with the same arithmetic.
        let uvt = UvTriangle::new(q).expect("covered texels map to non-degenerate UV triangles");
        let [a, b, c] = mesh.triangle(t);
        let face = mesh.face_normal(t);
        let corner_ng = tri.map(|i| welded[i as usize]);
        let width = coverage.size.width;
        let (x, y) = (texel % width, texel / width);
        for j in 0..ss {
            for i in 0..ss {
                let sub = Vec2::new(
                    x as f32 + (i as f32 + 0.5) / ss as f32,
                    y as f32 + (j as f32 + 0.5) / ss as f32,
                );
                let (near, d2) = uvt.nearest(sub);
                let (mut b1, mut b2) = uvt.bary(near);
                if d2 > 0.0 {
                    b1 += (1.0 / 3.0 - b1) * INSET;
                    b2 += (1.0 / 3.0 - b2) * INSET;
                }
                let p: Vec3 = (1.0 - b1 - b2) * a + b1 * b + b2 * c;
                work.points.push(SurfacePoint {
                    id: u64::from(texel) * k as u64 + u64::from(j * ss + i),
                    p,
                    n: mesh.shading_normal(t, b1, b2),
                    leave_dir: leave_dir(face, corner_ng, b1, b2),
                    own: OwnSurface::Triangle(t),
                });
            }
        }
    }
    work
}

/// Least cosine between the leave direction and the face normal.
const MIN_SPAWN_COS: f32 = 0.25;

/// The direction rays leave a point of a triangle along: its corners' welded geometric normals
/// (see [`super::vertex`]) interpolated, which is the face normal inside a flat region and
/// leans away from a face meeting it at a concave edge (towards it at a convex one), so that
/// origins near an edge are in front of both faces; the face normal where the interpolation
/// strays too far from it.
fn leave_dir(face: Vec3, corners: [Vec3; 3], b1: f32, b2: f32) -> Vec3 {
    let n = (1.0 - b1 - b2) * corners[0] + b1 * corners[1] + b2 * corners[2];
    spawn::leave_dir(n.normalize_or_zero(), face, MIN_SPAWN_COS)
}

/// The lightmap film: each baked texel's value with coverage A = 1, then `padding` rounds of
/// dilation into the gutter (each uncovered texel next to a filled one, in its 8-neighbourhood,
/// takes the mean of those neighbours; A stays 0 there). Texels neither covered nor padded
/// stay 0.
pub fn lightmap_film(
    size: impl Into<MapSize>,
    texels: &[u32],
    values: &[f32],
    padding: u32,
) -> Film {
    let size = size.into();
    let mut film = Film::new(size.width, size.height);
    let mut filled = vec![false; film.y.len()];
    for (&i, &v) in texels.iter().zip(values) {
        film.y[i as usize] = v;
        film.a[i as usize] = 1.0;
        filled[i as usize] = true;
    }
    let (w, h) = (i64::from(size.width), i64::from(size.height));
    for _ in 0..padding {
        let mut next = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let i = (y * w + x) as usize;
                if filled[i] {
                    continue;
                }
                let (mut sum, mut count) = (0.0f32, 0u32);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let (nx, ny) = (x + dx, y + dy);
                        if (0..w).contains(&nx) && (0..h).contains(&ny) {
                            let j = (ny * w + nx) as usize;
                            if filled[j] {
                                sum += film.y[j];
                                count += 1;
                            }
                        }
                    }
                }
                if count > 0 {
                    next.push((i, sum / count as f32));
                }
            }
        }
        if next.is_empty() {
            break;
        }
        for (i, v) in next {
            film.y[i] = v;
            filled[i] = true;
        }
    }
    film
}

#[cfg(test)]
mod tests {
    use super::*;

    fn uv_mesh(p: Vec<Vec3>, uv: Vec<Vec2>, tris: Vec<[u32; 3]>) -> TriangleMesh {
        TriangleMesh::new(p, tris, None).with_uvs(uv)
    }

    #[test]
    fn thin_triangles_get_texels_and_centres_map_to_the_surface() {
        // A sliver far thinner than a texel, along the diagonal of a 16² map.
        let p = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.001),
        ];
        let uv = vec![Vec2::ZERO, Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.999)];
        let mesh = uv_mesh(p, uv, vec![[0, 1, 2]]);
        let cov = rasterise(&mesh, std::path::Path::new("t.obj"), 16, false).expect("ok");
        assert!(cov.texels.len() >= 16, "{} texels", cov.texels.len());
        let work = lightmap_work(&mesh, &cov, 1);
        for pt in &work.points {
            assert!(
                pt.p.y == 0.0 && (pt.p.x - pt.p.z).abs() < 2e-3,
                "{:?}",
                pt.p
            );
        }
    }

    #[test]
    fn degenerate_uvs_are_an_error_or_skipped() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y];
        let uv = vec![Vec2::ZERO, Vec2::splat(0.5), Vec2::ONE];
        let mesh = uv_mesh(p, uv, vec![[0, 1, 2]]);
        let path = std::path::Path::new("t.obj");
        let err = rasterise(&mesh, path, 8, false).unwrap_err().to_string();
        assert!(
            err.starts_with("t.obj: 1 triangle(s) have degenerate"),
            "{err}"
        );
        let cov = rasterise(&mesh, path, 8, true).expect("skipped");
        assert_eq!((cov.texels.len(), cov.skipped_degenerate_uvs), (0, 1));
    }

    #[test]
    fn stacked_charts_are_counted_and_shared_edges_are_not() {
        let p = vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::new(1.0, 1.0, 0.0)];
        let uv = vec![Vec2::ZERO, Vec2::X, Vec2::Y, Vec2::ONE];
        let path = std::path::Path::new("t.obj");
        // Two triangles sharing the diagonal of the unit square: full coverage, no overlap.
        let quad = uv_mesh(p.clone(), uv.clone(), vec![[0, 1, 3], [0, 3, 2]]);
        let cov = rasterise(&quad, path, 8, false).expect("ok");
        assert_eq!((cov.texels.len(), cov.overlapping_texels), (64, 0));
        // The same triangle's UVs used twice (a mirrored chart): its texels overlap, and each
        // takes the lower-numbered triangle.
        let stacked = uv_mesh(p, uv, vec![[0, 1, 3], [2, 1, 3]]);
        let stacked = stacked.with_uvs(vec![Vec2::ZERO, Vec2::X, Vec2::ZERO, Vec2::ONE]);
        let cov = rasterise(&stacked, path, 8, false).expect("ok");
        assert_eq!(cov.overlapping_texels, 28);
        assert!(cov.triangles.iter().all(|&t| t == 0));
        assert_eq!(cov.outside_triangles, 0);
    }

    #[test]
    fn padding_fills_only_the_gutter() {
        let film = lightmap_film(5, &[12], &[0.5], 1);
        assert_eq!(film.a.iter().filter(|&&a| a > 0.0).count(), 1);
        for y in 0..5 {
            for x in 0..5 {
                let i = film.index(x, y);
                let near = x.abs_diff(2) <= 1 && y.abs_diff(2) <= 1;
                assert_eq!(film.y[i], if near { 0.5 } else { 0.0 }, "({x}, {y})");
            }
        }
    }
}
