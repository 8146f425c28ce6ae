//! Triangulation tests: fans for convex polygons, ear clipping that keeps notches and holes
//! open, and hostile polygons ending within the budget.

use super::*;

fn tris(points: &[Vec3]) -> Vec<[usize; 3]> {
    let mut out = Vec::new();
    triangulate(points, &mut EAR_TEST_BUDGET.clone(), &mut out).expect("triangulates");
    out
}

fn area(points: &[Vec3], t: &[[usize; 3]]) -> f32 {
    t.iter()
        .map(|&[a, b, c]| {
            (points[b] - points[a])
                .cross(points[c] - points[a])
                .dot(Vec3::Z)
                / 2.0
        })
        .sum()
}

fn xy(p: &[(f32, f32)]) -> Vec<Vec3> {
    p.iter().map(|&(x, y)| Vec3::new(x, y, 0.0)).collect()
}

#[test]
fn convex_polygons_keep_the_fan() {
    let hexagon: Vec<Vec3> = (0..6)
        .map(|k| {
            let t = k as f32 * std::f32::consts::TAU / 6.0;
            Vec3::new(t.cos(), 0.0, t.sin())
        })
        .collect();
    assert_eq!(tris(&hexagon), [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]);
    let quad = xy(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]);
    assert_eq!(tris(&quad), [[0, 1, 2], [0, 2, 3]]);
    // A quad with a collinear corner, and a flat one, are fanned too.
    let flat = xy(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)]);
    assert_eq!(tris(&flat), [[0, 1, 2], [0, 2, 3]]);
}

#[test]
fn concave_polygons_are_ear_clipped() {
    // An L shape whose fan from corner 0 would cover the notch.
    let l = xy(&[
        (1.0, 1.0),
        (2.0, 1.0),
        (2.0, 2.0),
        (0.0, 2.0),
        (0.0, 0.0),
        (1.0, 0.0),
    ]);
    let t = tris(&l);
    assert_eq!(t.len(), 4);
    assert!((area(&l, &t) - 3.0).abs() < 1e-6, "{t:?}");
    for &[a, b, c] in &t {
        let centre = (l[a] + l[b] + l[c]) / 3.0;
        assert!(
            !(centre.x > 1.0 && centre.y < 1.0),
            "covers the notch: {t:?}"
        );
    }
    // A pentagram (every corner turns left, twice round) is not fanned.
    let star: Vec<(f32, f32)> = (0..5)
        .map(|k| {
            let t = (k * 2) as f32 * std::f32::consts::TAU / 5.0;
            (t.cos(), t.sin())
        })
        .collect();
    assert!(!is_convex(&project(&xy(&star)).expect("plane")));
}

#[test]
fn hostile_polygons_end_within_the_budget() {
    // Every corner at one place; a zigzag of spikes.
    let same = vec![Vec3::ONE; 50];
    assert_eq!(tris(&same).len(), 48);
    let zigzag: Vec<(f32, f32)> = (0..200)
        .map(|k| (k as f32, if k % 2 == 0 { 0.0 } else { 1.0e6 }))
        .chain([(100.0, -1.0)])
        .collect();
    assert_eq!(tris(&xy(&zigzag)).len(), 199);
    let mut none = 0;
    let mut out = Vec::new();
    let spiral: Vec<Vec3> = (0..400)
        .map(|k| {
            let t = k as f32 * 0.1;
            Vec3::new(t * t.cos(), t * t.sin(), 0.0)
        })
        .collect();
    assert_eq!(triangulate(&spiral, &mut none, &mut out), Err(TooComplex));
}

/// Sum of the triangles' unsigned areas and whether any covers the point `(x, y)`.
fn cover(points: &[Vec3], t: &[[usize; 3]], x: f32, y: f32) -> (f32, bool) {
    let mut total = 0.0;
    let mut covers = false;
    for &[a, b, c] in t {
        let (pa, pb, pc) = (points[a], points[b], points[c]);
        total += (pb - pa).cross(pc - pa).length() / 2.0;
        let p = Vec3::new(x, y, 0.0);
        let s = [(pa, pb), (pb, pc), (pc, pa)].map(|(u, v)| (v - u).cross(p - u).z);
        covers |= s.iter().all(|&v| v > 0.0) || s.iter().all(|&v| v < 0.0);
    }
    (total, covers)
}

#[test]
fn self_touching_and_collinear_polygons_cover_only_themselves() {
    // Two unit squares touching at (1, 1), as one polygon through that corner twice.
    let pinch = xy(&[
        (0.0, 0.0),
        (1.0, 0.0),
        (1.0, 1.0),
        (2.0, 1.0),
        (2.0, 2.0),
        (1.0, 2.0),
        (1.0, 1.0),
        (0.0, 1.0),
    ]);
    let t = tris(&pinch);
    assert_eq!(t.len(), 6);
    let (total, _) = cover(&pinch, &t, 0.0, 0.0);
    assert!((total - 2.0).abs() < 1e-6, "{total} {t:?}");
    assert!(
        !cover(&pinch, &t, 1.5, 0.5).1 && !cover(&pinch, &t, 0.5, 1.5).1,
        "{t:?}"
    );
    // A U shape with collinear corners along its sides and a doubled corner.
    let u = xy(&[
        (0.0, 0.0),
        (1.0, 0.0),
        (2.0, 0.0),
        (3.0, 0.0),
        (3.0, 1.5),
        (3.0, 3.0),
        (2.0, 3.0),
        (2.0, 1.0),
        (2.0, 1.0),
        (1.0, 1.0),
        (1.0, 3.0),
        (0.0, 3.0),
        (0.0, 1.5),
    ]);
    let t = tris(&u);
    assert_eq!(t.len(), 11);
    let (total, notch) = cover(&u, &t, 1.5, 2.0);
    assert!((total - 7.0).abs() < 1e-5 && !notch, "{total} {t:?}");
}

#[test]
fn a_tilted_ring_with_a_bridge_keeps_its_hole() {
    let frame = glam::Mat3::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7);
    // The bridge joins the outer and inner corners at angle 5 × 18°.
    let ring: Vec<(f32, f32)> = (5..25)
        .map(|k| (3.0, k))
        .chain([(3.0, 5), (1.0, 5)])
        .chain((6..25).rev().map(|k| (1.0, k)).chain([(1.0, 5)]))
        .map(|(r, k)| {
            let t = k as f32 * std::f32::consts::TAU / 20.0;
            (r * t.cos(), r * t.sin())
        })
        .collect();
    let flat = xy(&ring);
    let tilted: Vec<Vec3> = flat.iter().map(|&p| frame * p + Vec3::splat(5.0)).collect();
    let t = tris(&tilted);
    assert_eq!(t.len(), ring.len() - 2);
    let (total, hole) = cover(&flat, &t, 0.1, -0.2);
    let expected = 10.0 * (9.0 - 1.0) * (std::f32::consts::TAU / 20.0).sin();
    assert!(
        (total - expected).abs() < 1e-4 && !hole,
        "{total} vs {expected}"
    );
}

proptest::proptest! {
    /// Star-shaped polygons (simple, mostly concave) of random radii: n − 2 triangles, all
    /// in the polygon's winding, covering its area exactly once.
    #[test]
    fn star_polygons_are_covered_once(
        radii in proptest::collection::vec(0.2f32..3.0, 4..40),
    ) {
        let n = radii.len();
        let poly: Vec<Vec3> = radii
            .iter()
            .enumerate()
            .map(|(k, r)| {
                let t = k as f32 * std::f32::consts::TAU / n as f32;
                Vec3::new(r * t.cos(), r * t.sin(), 0.0)
            })
            .collect();
        let t = tris(&poly);
        proptest::prop_assert_eq!(t.len(), n - 2);
        let shoelace: f32 = (0..n)
            .map(|i| poly[i].cross(poly[(i + 1) % n]).z / 2.0)
            .sum();
        let (total, _) = cover(&poly, &t, 0.0, 0.0);
        proptest::prop_assert!((total - shoelace).abs() < 1e-4 * shoelace, "{} vs {}", total, shoelace);
        proptest::prop_assert!((area(&poly, &t) - shoelace).abs() < 1e-4 * shoelace);
    }
}
