//! The atlas's guarantees on generated meshes: no overlap, no flip, inside the unit square,
//! padded charts, bounded stretch, the same bytes every time.

use glam::{Vec2, Vec3};

use super::*;

/// A `rings × segments` latitude-longitude sphere of radius `r(θ, φ)`, poles shared.
pub(crate) fn sphere(rings: u32, segments: u32, r: impl Fn(f32, f32) -> f32) -> TriangleMesh {
    let mut p = vec![Vec3::new(0.0, 0.0, r(0.0, 0.0))];
    for i in 1..rings {
        let th = std::f32::consts::PI * i as f32 / rings as f32;
        for j in 0..segments {
            let ph = std::f32::consts::TAU * j as f32 / segments as f32;
            let d = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
            p.push(d * r(th, ph));
        }
    }
    p.push(Vec3::new(0.0, 0.0, -r(std::f32::consts::PI, 0.0)));
    let ring = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    let last = p.len() as u32 - 1;
    let mut t = Vec::new();
    for j in 0..segments {
        t.push([0, ring(1, j), ring(1, j + 1)]);
        t.push([last, ring(rings - 1, j + 1), ring(rings - 1, j)]);
        for i in 1..rings - 1 {
            let (a, b) = (ring(i, j), ring(i, j + 1));
            let (c, d) = (ring(i + 1, j), ring(i + 1, j + 1));
            t.push([a, c, d]);
            t.push([a, d, b]);
        }
    }
    TriangleMesh::new(p, t, None)
}

/// Unit cubes at `origins`, outward winding, 8 shared corners each.
fn cubes(origins: &[Vec3]) -> TriangleMesh {
    let bounds: Vec<(Vec3, Vec3)> = origins.iter().map(|&o| (o, o + Vec3::ONE)).collect();
    crate::internals::testing::boxes(&bounds)
}

/// Asserts the atlas's guarantees for `mesh` unwrapped for `size` and `padding`; returns it.
pub(crate) fn check(mesh: &TriangleMesh, size: u32, padding: u32, max_stretch: f64) -> Unwrapped {
    let u = unwrap(mesh, size, padding).expect("unwrap");
    let uvs = u.mesh.uvs().expect("uvs");
    assert_eq!(u.mesh.num_triangles(), mesh.num_triangles());
    for t in 0..mesh.num_triangles() as u32 {
        assert_eq!(u.mesh.triangle(t), mesh.triangle(t), "triangle {t} moved");
    }
    let tris: Vec<[Vec2; 3]> = u
        .mesh
        .indices()
        .iter()
        .map(|t| t.map(|i| uvs[i as usize]))
        .collect();
    assert!(
        uvs.iter()
            .all(|q| q.cmpge(Vec2::ZERO).all() && q.cmple(Vec2::ONE).all())
    );
    for (i, t) in tris.iter().enumerate() {
        assert!(signed_area(*t) > 0.0, "triangle {i} flipped or degenerate");
    }
    assert_eq!(overlapping_pair(&tris), None);
    // Texels each chart's triangles' bounds touch, dilated by the padding: no texel may be
    // reached by two charts, so any two charts are more than 2·padding texels apart.
    let n = size as usize;
    let mut owner = vec![u32::MAX; n * n];
    let reach = padding as i64;
    for (t, q) in tris.iter().enumerate() {
        let lo = (q[0].min(q[1]).min(q[2]) * size as f32).floor().as_ivec2();
        let hi = (q[0].max(q[1]).max(q[2]) * size as f32).ceil().as_ivec2();
        let chart = u.chart_of[t];
        for y in (i64::from(lo.y) - reach).max(0)..(i64::from(hi.y) + reach).min(n as i64) {
            for x in (i64::from(lo.x) - reach).max(0)..(i64::from(hi.x) + reach).min(n as i64) {
                let o = &mut owner[y as usize * n + x as usize];
                assert!(
                    *o == u32::MAX || *o == chart,
                    "charts {} and {chart} within the gutter",
                    *o
                );
                *o = chart;
            }
        }
    }
    assert!(
        u.stats.stretch_l2 < max_stretch,
        "stretch {}",
        u.stats.stretch_l2
    );
    assert!(u.stats.uv_area > 0.0 && u.stats.uv_area <= 1.0);
    u
}

#[test]
fn a_cube_unwraps_into_six_unstretched_charts() {
    let u = check(&cubes(&[Vec3::ZERO]), 64, 2, 1.0 + 1e-9);
    assert_eq!(u.stats.charts, 6);
    assert!((u.stats.max_area_ratio - 1.0).abs() < 1e-6);
}

#[test]
fn disconnected_cubes_get_charts_of_their_own() {
    let u = check(
        &cubes(&[Vec3::ZERO, Vec3::splat(3.0), Vec3::new(-1.0, 0.5, 2.0)]),
        128,
        3,
        1.0 + 1e-9,
    );
    assert_eq!(u.stats.charts, 18);
}

#[test]
fn a_uv_sphere_unwraps_without_overlap_or_flip() {
    let u = check(&sphere(24, 48, |_, _| 1.0), 512, 4, 1.3);
    assert!(u.stats.charts < 60, "{} charts", u.stats.charts);
    assert!(u.stats.uv_area > 0.2, "uv area {}", u.stats.uv_area);
}

#[test]
fn a_bumpy_sphere_unwraps_without_overlap_or_flip() {
    let bump = |th: f32, ph: f32| 1.0 + 0.15 * (5.0 * th).sin() * (7.0 * ph).cos();
    check(&sphere(40, 80, bump), 1024, 4, 1.5);
}

#[test]
fn the_atlas_is_the_same_every_time() {
    let mesh = sphere(16, 32, |th, ph| 1.0 + 0.1 * (3.0 * th).cos() * ph.sin());
    let (a, b) = (
        unwrap(&mesh, 256, 4).expect("a"),
        unwrap(&mesh, 256, 4).expect("b"),
    );
    let bits = |u: &Unwrapped| -> Vec<u32> {
        let uvs = u.mesh.uvs().expect("uvs");
        uvs.iter()
            .flat_map(|q| [q.x.to_bits(), q.y.to_bits()])
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.mesh.indices(), b.mesh.indices());
}

#[test]
fn too_many_charts_for_the_map_is_an_error_saying_so() {
    let origins: Vec<Vec3> = (0..20)
        .map(|i| Vec3::new(3.0 * i as f32, 0.0, 0.0))
        .collect();
    let e = unwrap(&cubes(&origins), 16, 4).expect_err("120 padded charts in 16²");
    assert_eq!(
        e.to_string(),
        "the atlas's 120 charts do not fit a 16×16 lightmap with 4 texels of padding; use a larger --lightmap or a smaller --padding"
    );
}
