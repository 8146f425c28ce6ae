//! Chart projection: onto the plane of the chart's mean normal, split where the projection
//! overlaps itself, then rotated to its minimal bounding rectangle, landscape, at the origin.

use glam::{DVec2, DVec3};

use super::charts::area_vector;
use super::overlap::overlapping_pair_d;
use crate::scene::TriangleMesh;

/// A chart laid flat in world units: its triangles, their corners' UVs (counter-clockwise),
/// all within `[0, extent]`, `extent.x ≥ extent.y`.
#[derive(Clone, Debug)]
pub(crate) struct LaidChart {
    pub triangles: Vec<u32>,
    pub uvs: Vec<[DVec2; 3]>,
    pub extent: DVec2,
}

/// The pieces chart `triangles` is laid out as: one, unless its projection overlaps itself.
pub(crate) fn project_chart(mesh: &TriangleMesh, triangles: &[u32]) -> Vec<LaidChart> {
    let sum: DVec3 = triangles.iter().map(|&t| area_vector(mesh, t)).sum();
    let axis = sum.normalize_or_zero();
    let axis = if axis == DVec3::ZERO {
        mesh.face_normal(triangles[0]).as_dvec3()
    } else {
        axis
    };
    let tangent = axis.any_orthonormal_vector();
    let bitangent = axis.cross(tangent);
    let uvs: Vec<[DVec2; 3]> = triangles
        .iter()
        .map(|&t| {
            mesh.triangle(t).map(|p| {
                let p = p.as_dvec3();
                DVec2::new(p.dot(tangent), p.dot(bitangent))
            })
        })
        .collect();
    let mut out = Vec::new();
    split_until_flat(triangles.to_vec(), uvs, &mut out);
    out
}

/// Lays `triangles` out as one chart if their projections do not overlap, else splits them at
/// the median centroid along their longer extent and lays out each half.
fn split_until_flat(triangles: Vec<u32>, uvs: Vec<[DVec2; 3]>, out: &mut Vec<LaidChart>) {
    if triangles.len() == 1 || overlapping_pair_d(&uvs).is_none() {
        out.push(lay_out(triangles, uvs));
        return;
    }
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in uvs.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let along_x = hi.x - lo.x >= hi.y - lo.y;
    let key = |q: &[DVec2; 3]| {
        let c = (q[0] + q[1] + q[2]) / 3.0;
        if along_x { c.x } else { c.y }
    };
    let mut order: Vec<usize> = (0..triangles.len()).collect();
    order.sort_by(|&a, &b| key(&uvs[a]).total_cmp(&key(&uvs[b])).then(a.cmp(&b)));
    let half = order.len() / 2;
    let mut parts = [Vec::new(), Vec::new()];
    for (rank, &i) in order.iter().enumerate() {
        parts[usize::from(rank >= half)].push(i);
    }
    for mut part in parts {
        part.sort_unstable();
        let t = part.iter().map(|&i| triangles[i]).collect();
        let q = part.iter().map(|&i| uvs[i]).collect();
        split_until_flat(t, q, out);
    }
}

/// Rotates a chart to its minimal-area bounding rectangle, landscape, with its lower corner at
/// the origin.
fn lay_out(triangles: Vec<u32>, mut uvs: Vec<[DVec2; 3]>) -> LaidChart {
    let points: Vec<DVec2> = uvs.iter().flatten().copied().collect();
    let hull = convex_hull(points);
    let mut best = (f64::INFINITY, DVec2::X);
    for i in 0..hull.len() {
        let d = hull[(i + 1) % hull.len()] - hull[i];
        let len = d.length();
        if len == 0.0 {
            continue;
        }
        let dir = d / len;
        let (lo, hi) = extents(&hull, dir);
        let area = (hi - lo).x * (hi - lo).y;
        if area < best.0 {
            best = (area, dir);
        }
    }
    let mut dir = best.1;
    let (lo, hi) = extents(&hull, dir);
    if hi.y - lo.y > hi.x - lo.x {
        // A quarter turn counter-clockwise keeps the winding.
        dir = dir.perp();
    }
    let (lo, hi) = extents(&hull, dir);
    let rotate = |p: DVec2| DVec2::new(p.dot(dir), p.dot(dir.perp())) - lo;
    for q in &mut uvs {
        *q = q.map(rotate);
    }
    LaidChart {
        triangles,
        uvs,
        extent: hi - lo,
    }
}

/// The bounds of `points` in the frame whose x axis is `dir` (a rotation: y is `dir.perp()`).
fn extents(points: &[DVec2], dir: DVec2) -> (DVec2, DVec2) {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in points {
        let r = DVec2::new(p.dot(dir), p.dot(dir.perp()));
        lo = lo.min(r);
        hi = hi.max(r);
    }
    (lo, hi)
}

/// The convex hull of `points`, counter-clockwise (Andrew's monotone chain).
fn convex_hull(mut points: Vec<DVec2>) -> Vec<DVec2> {
    points.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
    points.dedup();
    if points.len() < 3 {
        return points;
    }
    let cross = |o: DVec2, a: DVec2, b: DVec2| (a - o).perp_dot(b - o);
    let mut hull: Vec<DVec2> = Vec::with_capacity(points.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &DVec2>> = match pass {
            0 => Box::new(points.iter()),
            _ => Box::new(points.iter().rev()),
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_tilted_square_is_turned_to_its_axis_aligned_box() {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let q = [
            DVec2::ZERO,
            DVec2::new(s, s),
            DVec2::new(0.0, 2.0 * s),
            DVec2::new(-s, s),
        ];
        let chart = lay_out(vec![0, 1], vec![[q[0], q[1], q[2]], [q[0], q[2], q[3]]]);
        assert!((chart.extent - DVec2::ONE).abs().max_element() < 1e-9);
        assert!(
            chart
                .uvs
                .iter()
                .all(|t| super::super::overlap::signed_area_d(*t) > 0.0)
        );
    }

    #[test]
    fn the_hull_of_a_square_with_a_centre_is_its_corners() {
        let pts = vec![
            DVec2::ZERO,
            DVec2::X,
            DVec2::ONE,
            DVec2::Y,
            DVec2::splat(0.5),
        ];
        assert_eq!(convex_hull(pts).len(), 4);
    }
}
