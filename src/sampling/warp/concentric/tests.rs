//! The concentric map: area, inverses, boundary, the compactness of its strata, and Malley's
//! projection.

use glam::Vec2;

use super::*;
use crate::sampling::warp::sample_cosine_hemisphere;
use crate::sampling::{hash_to_unit2, hash4};

fn uniform(n: u64) -> impl Iterator<Item = Vec2> {
    (0..n).map(|k| hash_to_unit2(hash4(17, k, 0, 0)))
}

fn grid(n: u32) -> impl Iterator<Item = Vec2> {
    (0..n * n).map(move |k| {
        Vec2::new(
            ((k % n) as f32 + 0.5) / n as f32,
            ((k / n) as f32 + 0.5) / n as f32,
        )
    })
}

/// χ² of `points` over a `cells` × `cells` grid of the unit square against uniform counts.
fn chi_squared(points: impl Iterator<Item = Vec2>, cells: usize) -> f64 {
    let mut counts = vec![0u64; cells * cells];
    let mut n = 0u64;
    for p in points {
        let cell = |x: f32| ((x * cells as f32) as usize).min(cells - 1);
        counts[cell(p.y) * cells + cell(p.x)] += 1;
        n += 1;
    }
    let expected = n as f64 / counts.len() as f64;
    counts
        .iter()
        .map(|&c| (c as f64 - expected).powi(2) / expected)
        .sum()
}

#[test]
fn the_map_preserves_area() {
    // 16 × 16 cells of (φ/2π, r²): 255 degrees of freedom, standard deviation √510 ≈ 22.6.
    let n = 256_000;
    let chi2 = chi_squared(uniform(n).map(concentric_square), 16);
    assert!(chi2 < 255.0 + 6.0 * 22.6, "χ² {chi2}");
    // Over (φ/2π, r) instead of r² the mapped points are far from uniform: the test can tell.
    let by_radius = uniform(n).map(|u| {
        let v = concentric_square(u);
        Vec2::new(v.x, v.y.sqrt())
    });
    let chi2 = chi_squared(by_radius, 16);
    assert!(chi2 > 10_000.0, "χ² over (φ, r) {chi2}");
    assert_eq!(concentric_square_pdf(), 1.0);
    assert!((concentric_disk_pdf() * std::f32::consts::PI - 1.0).abs() < 1e-7);
}

#[test]
fn the_map_stays_in_the_unit_square_and_inverts() {
    let mut worst = 0.0f32;
    for u in grid(64).chain(uniform(20_000)) {
        let v = concentric_square(u);
        assert!(
            (0.0..1.0).contains(&v.x) && (0.0..1.0).contains(&v.y),
            "{u} -> {v}"
        );
        let back = invert_concentric_square(v);
        worst = worst.max((back - u).abs().max_element());
        let p = sample_concentric_disk(u);
        let back = invert_concentric_disk(p);
        assert!(
            (back - u).abs().max_element() < 2e-4,
            "disk {u} -> {p} -> {back}"
        );
    }
    assert!(worst < 2e-6, "worst square round trip {worst:e}");
    // And the other way round, the turn modulo 1.
    for v in grid(64) {
        let w = concentric_square(invert_concentric_square(v));
        let dt = (w.x - v.x).abs();
        assert!(
            dt.min(1.0 - dt) < 2e-6 && (w.y - v.y).abs() < 2e-6,
            "{v} -> {w}"
        );
    }
    assert_eq!(concentric_square(Vec2::splat(0.5)).y, 0.0, "the centre");
}

#[test]
fn the_squares_boundary_is_the_disks() {
    // Walk the boundary, m points per side: every point lands on the unit circle, and each
    // side covers a quarter turn evenly, so the turns have no gap wider than 1/4m.
    let m = 256;
    let mut turns = Vec::new();
    for k in 0..m {
        let s = k as f32 / m as f32;
        for u in [
            Vec2::new(s, 0.0),
            Vec2::new(1.0, s),
            Vec2::new(1.0 - s, 1.0),
            Vec2::new(0.0, 1.0 - s),
        ] {
            let p = sample_concentric_disk(u);
            assert!(
                (p.length() - 1.0).abs() < 1e-6,
                "{u} -> |{p}| = {}",
                p.length()
            );
            turns.push(concentric_square(u).x);
        }
    }
    turns.sort_by(f32::total_cmp);
    let gaps = turns.windows(2).map(|w| w[1] - w[0]);
    let widest = gaps
        .chain([1.0 + turns[0] - turns[turns.len() - 1]])
        .fold(0.0, f32::max);
    assert!(widest < 1.001 / (4 * m) as f32, "widest gap {widest}");
    // Inside the square is inside the disk.
    for u in grid(32) {
        assert!(concentric_square(u).y < 0.95, "{u}");
    }
}

/// The diameter of the image on the disk of cell (i, j) of an n × n grid, from 8 points per
/// side of its boundary.
fn cell_diameter(n: u32, (i, j): (u32, u32), disk: &impl Fn(Vec2) -> Vec2) -> f64 {
    let m = 8;
    let corner = Vec2::new(i as f32, j as f32);
    let mut pts = Vec::new();
    for k in 0..m {
        let s = k as f32 / m as f32;
        for e in [
            Vec2::new(s, 0.0),
            Vec2::new(1.0, s),
            Vec2::new(1.0 - s, 1.0),
            Vec2::new(0.0, 1.0 - s),
        ] {
            pts.push(disk((corner + e) / n as f32).as_dvec2());
        }
    }
    pts.iter()
        .flat_map(|p| pts.iter().map(move |q| p.distance(*q)))
        .fold(0.0, f64::max)
}

/// Over the cells of an n × n grid, the largest diameter of a cell's image on the disk (times
/// n) and the largest diameter² / area (2 for a square, large for long thin cells; every cell
/// has area π/n² under both maps).
fn worst_cells(n: u32, disk: impl Fn(Vec2) -> Vec2) -> (f64, f64) {
    let area = std::f64::consts::PI / f64::from(n * n);
    let d = (0..n)
        .flat_map(|i| (0..n).map(move |j| (i, j)))
        .map(|cell| cell_diameter(n, cell, &disk))
        .fold(0.0, f64::max);
    (d * f64::from(n), d * d / area)
}

#[test]
fn concentric_strata_stay_compact_where_polar_strata_do_not() {
    // Concentric: the worst cells sit on the rim at the square's diagonals, where the map
    // shears a cell of side 2/n into one of diameter (2/n)·√(1 + π²/4) ≈ 3.72/n. Polar: a rim
    // cell is an arc 2π/n long and 1/2n wide, and the cell at the pole a wedge of radius √(1/n).
    let polar = |u: Vec2| sample_cosine_hemisphere(u).truncate();
    for n in [4u32, 8, 16, 32, 64] {
        let (cd, ct) = worst_cells(n, sample_concentric_disk);
        let (pd, pt) = worst_cells(n, polar);
        eprintln!(
            "n {n}: diameter·n concentric {cd:.2} polar {pd:.2}; diameter²/area concentric {ct:.2} polar {pt:.2}"
        );
        assert!(cd < 3.8 && ct < 4.7, "concentric n {n}: {cd} {ct}");
        assert!(pd > 1.5 * cd && pt > 2.4 * ct, "polar n {n}: {pd} {pt}");
    }
    let pole = |n: u32| cell_diameter(n, (0, 0), &polar) * f64::from(n);
    let centre = |n: u32| cell_diameter(n, (n / 2, n / 2), &sample_concentric_disk) * f64::from(n);
    eprintln!(
        "pole cell diameter·n: 8: {:.2}, 64: {:.2}",
        pole(8),
        pole(64)
    );
    assert!(
        pole(64) > 2.5 * pole(8),
        "the polar pole cell shrinks as 1/√n"
    );
    assert!(
        centre(64) < 1.1 * centre(8),
        "the concentric centre cell shrinks as 1/n"
    );
}

#[test]
fn malleys_projection_of_the_disk_point_is_the_polar_cosine_warp() {
    for u in grid(64).chain(uniform(4096)) {
        let p = sample_concentric_disk(u);
        let w = sample_cosine_hemisphere(concentric_square(u));
        assert_eq!(
            [p.x.to_bits(), p.y.to_bits()],
            [w.x.to_bits(), w.y.to_bits()],
            "{u}"
        );
        let z2 = 1.0 - p.length_squared();
        assert!((w.z * w.z - z2).abs() < 1e-6, "{u}: {} vs √{z2}", w.z);
    }
}
