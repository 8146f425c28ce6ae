//! Overlap tests between 2D triangles: a uniform grid over their bounds, and the separating
//! axis test on each pair sharing a cell.

use glam::{DVec2, Vec2};

/// Twice the signed area of a 2D triangle: positive when counter-clockwise.
pub fn signed_area(q: [Vec2; 3]) -> f64 {
    signed_area_d(q.map(|p| p.as_dvec2()))
}

pub(crate) fn signed_area_d(q: [DVec2; 3]) -> f64 {
    (q[1] - q[0]).perp_dot(q[2] - q[0])
}

/// The first pair `(i, j)`, `i < j`, of triangles whose interiors overlap by more than a
/// millionth of the triangles' bounding diagonal; `None` when no two do. Triangles that only
/// touch (a shared edge or corner) do not overlap.
pub fn overlapping_pair(tris: &[[Vec2; 3]]) -> Option<(usize, usize)> {
    let tris: Vec<[DVec2; 3]> = tris.iter().map(|t| t.map(|p| p.as_dvec2())).collect();
    overlapping_pair_d(&tris)
}

pub(crate) fn overlapping_pair_d(tris: &[[DVec2; 3]]) -> Option<(usize, usize)> {
    if tris.len() < 2 {
        return None;
    }
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in tris.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let extent = (hi - lo).max(DVec2::splat(f64::MIN_POSITIVE));
    let eps = extent.length() * 1e-6;
    let cells = (tris.len() as f64).sqrt().ceil().clamp(1.0, 1024.0) as usize;
    let cell_of = |p: DVec2| {
        let c = ((p - lo) / extent * cells as f64).floor();
        (
            (c.x.max(0.0) as usize).min(cells - 1),
            (c.y.max(0.0) as usize).min(cells - 1),
        )
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); cells * cells];
    for (i, t) in tris.iter().enumerate() {
        let a = cell_of(t[0].min(t[1]).min(t[2]));
        let b = cell_of(t[0].max(t[1]).max(t[2]));
        for y in a.1..=b.1 {
            for x in a.0..=b.0 {
                grid[y * cells + x].push(i as u32);
            }
        }
    }
    let mut found: Option<(usize, usize)> = None;
    for cell in &grid {
        for (k, &i) in cell.iter().enumerate() {
            for &j in &cell[k + 1..] {
                let pair = (i as usize, j as usize);
                if found.is_some_and(|f| f <= pair) {
                    continue;
                }
                if overlap(&tris[pair.0], &tris[pair.1], eps) {
                    found = Some(pair);
                }
            }
        }
    }
    found
}

/// Whether two triangles' interiors overlap by more than `eps` along every separating axis
/// candidate (the six edge normals).
fn overlap(a: &[DVec2; 3], b: &[DVec2; 3], eps: f64) -> bool {
    for tri in [a, b] {
        for e in 0..3 {
            let d = tri[(e + 1) % 3] - tri[e];
            let axis = DVec2::new(-d.y, d.x);
            let len = axis.length();
            if len == 0.0 {
                continue;
            }
            let axis = axis / len;
            let span = |t: &[DVec2; 3]| {
                t.iter()
                    .map(|p| p.dot(axis))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                        (l.min(v), h.max(v))
                    })
            };
            let (sa, sb) = (span(a), span(b));
            if sa.1.min(sb.1) - sa.0.max(sb.0) <= eps {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn touching_triangles_do_not_overlap_and_crossing_ones_do() {
        let a = [Vec2::ZERO, Vec2::X, Vec2::Y];
        let shared_edge = [Vec2::X, Vec2::ONE, Vec2::Y];
        let corner = [Vec2::X, Vec2::new(2.0, 0.0), Vec2::new(1.0, 1.0)];
        let crossing = [Vec2::splat(0.2), Vec2::new(0.9, 0.2), Vec2::new(0.2, 0.9)];
        assert_eq!(overlapping_pair(&[a, shared_edge, corner]), None);
        assert_eq!(overlapping_pair(&[a, shared_edge, crossing]), Some((0, 2)));
        assert!(signed_area(a) > 0.0);
    }
}
