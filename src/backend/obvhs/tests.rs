//! The obvhs backend against the brute-force reference, bit for bit, on every code path.

use std::sync::Arc;

use glam::Vec3;
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;

use super::collapse::{Bvh8, P, Packet};
use super::isa::Isa;
use super::kernel::intersect;
use super::traverse::traversal_ray;
use super::{ObvhsBackend, pad_node};
use crate::backend::api::{BackendConfig, RayBackend};
use crate::backend::brute::BruteForceBackend;
use crate::geom::Ray;
use crate::internals::testing::{
    assert_stacked_nearest_and_ties, assert_streams_match_scalar, random_rays, random_soup,
    stacked_triangles, stream_rays, unit_triangle,
};
use crate::scene::TriangleMesh;

#[test]
fn single_triangle_hit_miss_and_interval() {
    let b = ObvhsBackend::new(unit_triangle(), &BackendConfig::default()).unwrap();
    let down = Ray::new(Vec3::new(0.25, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
    let hit = b.nearest_hit(&down).unwrap();
    assert_eq!((hit.t, hit.prim_id, hit.b1, hit.b2), (2.0, 0, 0.25, 0.5));
    assert!(b.occluded(&down));
    let outside = Ray::new(Vec3::new(0.75, 0.5, 2.0), -Vec3::Z, f32::INFINITY);
    assert!(b.nearest_hit(&outside).is_none() && !b.occluded(&outside));
    let short = Ray { t_max: 1.9, ..down };
    assert!(b.nearest_hit(&short).is_none() && !b.occluded(&short));
    let exact = Ray { t_max: 2.0, ..down };
    assert_eq!(b.nearest_hit(&exact).map(|h| h.t), Some(2.0));
    assert!(b.occluded(&exact));
    let late = Ray { t_min: 2.1, ..down };
    assert!(b.nearest_hit(&late).is_none() && !b.occluded(&late));
    let grazing = Ray::new(Vec3::new(-1.0, 0.5, 0.0), Vec3::X, f32::INFINITY);
    assert!(b.nearest_hit(&grazing).is_none());
}

#[test]
fn nearest_of_stacked_triangles_and_ties_go_to_the_lowest_id() {
    let b = ObvhsBackend::new(stacked_triangles(), &BackendConfig::default()).unwrap();
    assert_stacked_nearest_and_ties(&b);
}

#[test]
fn empty_mesh_misses() {
    let mesh = Arc::new(TriangleMesh::new(Vec::new(), Vec::new(), None));
    let b = ObvhsBackend::new(mesh, &BackendConfig::default()).unwrap();
    let ray = Ray::new(Vec3::ZERO, Vec3::Z, f32::INFINITY);
    assert!(b.nearest_hit(&ray).is_none() && !b.occluded(&ray));
}

#[test]
fn tiny_ray_directions_are_not_culled() {
    let p = vec![
        Vec3::new(0.0, -1.0, -1.0),
        Vec3::new(0.0, 1.0, -1.0),
        Vec3::new(0.0, 0.0, 1.0),
    ];
    let mesh = Arc::new(TriangleMesh::new(p, vec![[0, 1, 2]], None));
    let config = BackendConfig {
        threads: Some(1),
        ..BackendConfig::default()
    };
    let brute = BruteForceBackend::new(mesh.clone(), &config).unwrap();
    let b = ObvhsBackend::new(mesh, &config).unwrap();
    let dir = Vec3::new(1.0, 1e-9, 0.0).normalize();
    let ray = Ray::new(Vec3::new(-1e8, 0.0, 0.0), dir, f32::INFINITY);
    assert!(brute.nearest_hit(&ray).is_some());
    assert_eq!(b.nearest_hit(&ray), brute.nearest_hit(&ray));
}

fn assert_agrees_with_brute_force(scale: f32) {
    let mesh = Arc::new(random_soup(300, 7, scale));
    let config = BackendConfig::default();
    let brute = BruteForceBackend::new(mesh.clone(), &config).unwrap();
    let built = ObvhsBackend::new(mesh, &config).unwrap();
    let rays = random_rays(2000, 8, scale);
    for isa in Isa::supported() {
        let mut bvh = built.clone();
        bvh.bvh.isa = isa;
        let mut hits = 0;
        assert_streams_match_scalar(&bvh, &stream_rays(500, 9, scale), &format!("{isa:?}"));
        for (i, ray) in rays.iter().enumerate() {
            let (expected, got) = (brute.nearest_hit(ray), bvh.nearest_hit(ray));
            assert_eq!(
                brute.occluded(ray),
                bvh.occluded(ray),
                "ray {i} at scale {scale}, {isa:?}"
            );
            assert_eq!(
                expected.map_or(f32::INFINITY, |h| h.t),
                bvh.nearest_distance(ray),
                "ray {i}"
            );
            // Exact: the same f32 operations, the same tie rule.
            assert_eq!(expected, got, "ray {i} at scale {scale}, {isa:?}");
            hits += usize::from(expected.is_some());
        }
        // The soup fills its cube sparsely: a fifth to four fifths of the 2000 rays hit, or
        // the scene would not exercise both answers.
        assert!(
            (400..1600).contains(&hits),
            "{hits} hits: the test scene is degenerate"
        );
    }
}

#[test]
fn agrees_with_brute_force_at_unit_scale() {
    assert_agrees_with_brute_force(1.0);
}

#[test]
fn agrees_with_brute_force_at_small_scale() {
    assert_agrees_with_brute_force(1e-3);
}

#[test]
fn agrees_with_brute_force_at_large_scale() {
    assert_agrees_with_brute_force(1e3);
}

/// The obvhs version Cargo.lock resolved, e.g. `0.4.1`.
fn locked_obvhs_version() -> String {
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock"))
        .expect("Cargo.lock");
    let mut lines = lock.lines().skip_while(|l| *l != "name = \"obvhs\"");
    let version = lines.nth(1).and_then(|l| l.strip_prefix("version = \""));
    version
        .expect("obvhs in Cargo.lock")
        .trim_end_matches('"')
        .to_owned()
}

#[test]
fn info_reports_the_build() {
    let b = ObvhsBackend::new(
        Arc::new(random_soup(100, 3, 1.0)),
        &BackendConfig::default(),
    )
    .unwrap();
    let info = b.info();
    assert_eq!((info.name, b.name()), ("obvhs", "obvhs"));
    // The reported version is the minor series of the obvhs that is linked in.
    let version = info.version.expect("a version");
    let locked = locked_obvhs_version();
    assert!(
        locked.starts_with(&format!("{version}.")),
        "info says obvhs {version}, Cargo.lock has {locked}"
    );
    // At least the reordered triangles themselves: 100 of 3 corners × 12 bytes.
    assert!(info.memory_bytes.unwrap() > 100 * 36);
}

/// An obvhs leaf of 300 triangles, too many for one leaf reference, becomes a node of
/// leaves, and every instruction set still agrees with brute force.
#[test]
fn an_oversized_leaf_is_split_and_agrees_with_brute_force() {
    let mesh = random_soup(300, 11, 1.0);
    let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for t in 0..300 {
        for p in mesh.triangle(t) {
            (min, max) = (min.min(p), max.max(p));
        }
    }
    let mut node = Bvh2Node::new(
        Aabb {
            min: min.into(),
            max: max.into(),
        },
        300,
        0,
    );
    pad_node(&mut node);
    let bvh2 = Bvh2 {
        nodes: vec![node],
        primitive_indices: (0..300).collect(),
        ..Bvh2::default()
    };
    let mut bvh = Bvh8::from_bvh2(&bvh2, |t| mesh.triangle(t));
    assert_eq!((bvh.nodes.len(), bvh.depth), (1, 1));
    let mesh = Arc::new(mesh);
    let brute = BruteForceBackend::new(mesh, &BackendConfig::default()).unwrap();
    let rays = random_rays(1000, 3, 1.0);
    for isa in Isa::supported() {
        bvh.isa = isa;
        let mut hits = 0;
        for (i, ray) in rays.iter().enumerate() {
            let expected = brute.nearest_hit(ray);
            let got = bvh.with_stack(|s| bvh.nearest(s, &mut traversal_ray(ray)));
            let occluded = bvh.with_stack(|s| bvh.occluded(s, &mut traversal_ray(ray)));
            assert_eq!(
                expected.map(|h| (h.t, h.prim_id, h.b1, h.b2)),
                got,
                "ray {i}, {isa:?}"
            );
            assert_eq!(brute.occluded(ray), occluded, "ray {i}, {isa:?}");
            hits += usize::from(expected.is_some());
        }
        // As above, at least a tenth of the 1000 rays must hit for the leaf to be exercised.
        assert!(hits > 100, "{hits} hits");
    }
}

/// The AVX2 triangle test gives the portable (shared) test's bits on every lane: its hit
/// mask, and `t`, `b1` and `b2` where a lane hits, on random triangles and on padding lanes.
#[cfg(target_arch = "x86_64")]
#[test]
fn avx2_triangle_test_matches_the_shared_one_bit_for_bit() {
    if !Isa::supported().contains(&Isa::Avx2) {
        eprintln!("no AVX2 on this CPU: nothing to compare");
        return;
    }
    let mesh = random_soup(8 * 64, 21, 1.0);
    let rays = random_rays(400, 22, 1.0);
    let mut hits = 0;
    for chunk in (0..mesh.num_triangles() as u32)
        .collect::<Vec<_>>()
        .chunks(P - 1)
    {
        // Seven triangles and a padding lane of zero edges.
        let mut p = Packet {
            a: [[0.0; P]; 3],
            e1: [[0.0; P]; 3],
            e2: [[0.0; P]; 3],
            prim: [u32::MAX; P],
        };
        for (lane, &t) in chunk.iter().enumerate() {
            let [a, b, c] = mesh.triangle(t);
            for axis in 0..3 {
                p.a[axis][lane] = a[axis];
                p.e1[axis][lane] = (b - a)[axis];
                p.e2[axis][lane] = (c - a)[axis];
            }
        }
        for ray in &rays {
            let (mask, t, b1, b2) = intersect(ray, &p);
            // SAFETY: the CPU has AVX2 (checked above).
            let (mask2, t2, b12, b22) = unsafe { super::kernel::avx2_intersect(ray, &p) };
            assert_eq!(mask, mask2, "{ray:?}");
            for l in (0..P).filter(|l| mask >> l & 1 != 0) {
                let bits = |v: [f32; P]| v[l].to_bits();
                assert_eq!(
                    (bits(t), bits(b1), bits(b2)),
                    (bits(t2), bits(b12), bits(b22))
                );
                hits += 1;
            }
        }
    }
    // Each ray crosses about one of the 512 small triangles.
    assert!(hits > 200, "{hits} hits: the test scene is degenerate");
}
