//! The ray-triangle test every Rust backend uses: Möller–Trumbore in f32 with the edge tests
//! made inclusive, so rays through shared edges and vertices hit one of the triangles. The
//! brute-force reference and the obvhs BVH's portable kernel call [`intersect_edges`]; the
//! obvhs AVX2 kernel does the same operations lane by lane, in the same order, and is tested to
//! give the same bits.

use glam::Vec3;

use crate::geom::Ray;

/// The intersection of `ray` with triangle `(a, b, c)`: `(t, b1, b2)` for a hit with `t` in
/// `[t_min, t_max]`, where `b1` and `b2` weight corners `b` and `c`.
#[inline]
pub fn intersect_triangle(ray: &Ray, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, f32, f32)> {
    let (hit, t, b1, b2) = intersect_edges(ray, a, b - a, c - a);
    hit.then_some((t, b1, b2))
}

/// [`intersect_triangle`] on a triangle given as corner `a` and edges `e1 = b - a`,
/// `e2 = c - a`, without early exits: whether the ray hits, and `t`, `b1`, `b2` (meaningful
/// only for a hit). Straight-line code, so a loop over triangle lanes vectorises.
#[inline(always)]
#[allow(clippy::manual_range_contains)] // `contains` short-circuits; `&` keeps it branch-free
pub fn intersect_edges(ray: &Ray, a: Vec3, e1: Vec3, e2: Vec3) -> (bool, f32, f32, f32) {
    let pvec = ray.dir.cross(e2);
    let det = e1.dot(pvec);
    let inv = 1.0 / det;
    let tvec = ray.origin - a;
    let b1 = tvec.dot(pvec) * inv;
    let qvec = tvec.cross(e1);
    let b2 = ray.dir.dot(qvec) * inv;
    let t = e2.dot(qvec) * inv;
    // Non-short-circuit `&` keeps the code branch-free; `abs() < ∞` is `is_finite`.
    let hit = (det != 0.0)
        & (det.abs() < f32::INFINITY)
        & (0.0 <= b1)
        & (b1 <= 1.0)
        & !((b2 < 0.0) | (b1 + b2 > 1.0))
        & (t >= ray.t_min)
        & (t <= ray.t_max);
    (hit, t, b1, b2)
}

/// Whether a ray along `dir` meets a triangle of face normal `n` (as
/// [`crate::scene::TriangleMesh::face_normal`] gives it) on its back side: `n · dir > 0`. The
/// one backface test of every backend (for [`super::api::BackendConfig::ignore_backfaces`]), in
/// the same operations, so they all decide a hit alike.
#[inline(always)]
pub fn is_back_side(n: Vec3, dir: Vec3) -> bool {
    n.x * dir.x + n.y * dir.y + n.z * dir.z > 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_inside_and_on_the_edges_misses_outside_and_past_the_interval() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let down = |x, y| Ray::new(Vec3::new(x, y, 2.0), -Vec3::Z, f32::INFINITY);
        assert_eq!(
            intersect_triangle(&down(0.25, 0.5), a, b, c),
            Some((2.0, 0.25, 0.5))
        );
        assert!(intersect_triangle(&down(0.0, 0.0), a, b, c).is_some());
        assert!(intersect_triangle(&down(0.5, 0.5), a, b, c).is_some());
        assert!(intersect_triangle(&down(0.75, 0.5), a, b, c).is_none());
        let short = Ray {
            t_max: 1.9,
            ..down(0.25, 0.5)
        };
        assert!(intersect_triangle(&short, a, b, c).is_none());
        let late = Ray {
            t_min: 2.1,
            ..down(0.25, 0.5)
        };
        assert!(intersect_triangle(&late, a, b, c).is_none());
        let grazing = Ray::new(Vec3::new(-1.0, 0.5, 0.0), Vec3::X, f32::INFINITY);
        assert!(intersect_triangle(&grazing, a, b, c).is_none());
        assert!(intersect_triangle(&down(0.1, 0.1), a, a, a).is_none());
    }
}
