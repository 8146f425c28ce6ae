//! The SAH builder's trees: every primitive in exactly one leaf, boxes that contain what is
//! under them, obvhs's layout, bounded leaves and depth, on ordinary and degenerate inputs;
//! and the backend built with it against the brute-force reference on degenerate meshes.

use std::sync::Arc;

use glam::{Vec3, Vec3A};
use obvhs::aabb::Aabb;
use obvhs::bvh2::Bvh2;
use obvhs::bvh2::reinsertion::ReinsertionOptimizer;

use super::{MAX_LEAF, Prim, build};
use crate::backend::api::{BackendConfig, RayBackend};
use crate::backend::brute::BruteForceBackend;
use crate::backend::obvhs::ObvhsBackend;
use crate::internals::testing::{random_rays, random_soup};
use crate::scene::TriangleMesh;

/// The boxes of `mesh`'s triangles.
fn prims_of(mesh: &TriangleMesh) -> Vec<Prim> {
    (0..mesh.num_triangles() as u32)
        .map(|t| Prim::triangle(mesh.triangle(t).map(Vec3A::from)))
        .collect()
}

/// The tree over `prims`, ids their indices.
fn tree(prims: &[Prim]) -> Bvh2 {
    build(prims.to_vec(), (0..prims.len() as u32).collect())
}

fn contains(outer: &Aabb, lo: Vec3A, hi: Vec3A) -> bool {
    outer.min.cmple(lo).all() && outer.max.cmpge(hi).all()
}

/// Checks `bvh` over `prims` and returns its depth: every node reached once from the root, pairs
/// at odd indices after their parent, inner boxes containing their children, leaves of one to
/// [`MAX_LEAF`] primitives with the union of their boxes, every primitive in one leaf.
fn check(bvh: &Bvh2, prims: &[Prim]) -> usize {
    if prims.is_empty() {
        assert!(bvh.nodes.is_empty() && bvh.primitive_indices.is_empty());
        return 0;
    }
    let mut seen_node = vec![false; bvh.nodes.len()];
    let mut seen_prim = vec![0u32; prims.len()];
    let mut max_depth = 0;
    let mut stack = vec![(0usize, 0usize)];
    while let Some((i, depth)) = stack.pop() {
        assert!(!seen_node[i], "node {i} reached twice");
        seen_node[i] = true;
        max_depth = max_depth.max(depth);
        let node = &bvh.nodes[i];
        let aabb = node.aabb();
        if node.is_leaf() {
            let (first, count) = (node.first_index as usize, node.prim_count as usize);
            assert!((1..=MAX_LEAF).contains(&count), "leaf {i} holds {count}");
            let (mut lo, mut hi) = (Vec3A::INFINITY, Vec3A::NEG_INFINITY);
            for &id in &bvh.primitive_indices[first..first + count] {
                let p = prims[id as usize];
                seen_prim[id as usize] += 1;
                (lo, hi) = (lo.min(p.lo), hi.max(p.hi));
            }
            assert_eq!((aabb.min, aabb.max), (lo, hi), "leaf {i} is not its union");
        } else {
            let first = node.first_index as usize;
            assert!(first % 2 == 1 && first > i, "node {i}: children at {first}");
            for c in [first, first + 1] {
                let child = bvh.nodes[c].aabb();
                assert!(contains(aabb, child.min, child.max), "node {i}, child {c}");
                stack.push((c, depth + 1));
            }
        }
    }
    assert!(seen_node.iter().all(|&s| s), "unreachable nodes");
    assert!(
        seen_prim.iter().all(|&n| n == 1),
        "a primitive not in exactly one leaf"
    );
    assert!(max_depth <= bvh.max_depth, "max_depth below the depth");
    max_depth
}

#[test]
fn trees_over_random_soups_are_valid() {
    for n in [1, 2, 7, 8, 9, 31, 32, 33, 500, 40_000] {
        let prims = prims_of(&random_soup(n, 3, 1.0));
        let bvh = tree(&prims);
        let depth = check(&bvh, &prims);
        assert!(depth <= 64, "{n} triangles: depth {depth}");
    }
}

#[test]
fn an_empty_input_gives_an_empty_tree() {
    let bvh = tree(&[]);
    check(&bvh, &[]);
}

#[test]
fn one_triangle_is_a_root_leaf() {
    let prims = prims_of(&random_soup(1, 5, 1.0));
    let bvh = tree(&prims);
    check(&bvh, &prims);
    assert_eq!((bvh.nodes.len(), bvh.nodes[0].prim_count), (1, 1));
}

#[test]
fn small_nodes_split_only_when_it_pays() {
    // Two clusters of four far apart: one leaf each beats one leaf of eight.
    let near = |x: f32| Prim {
        lo: Vec3A::new(x, 0.0, 0.0),
        hi: Vec3A::new(x + 0.01, 0.01, 0.01),
    };
    let prims: Vec<Prim> = (0..8)
        .map(|i| near(if i < 4 { 0.0 } else { 100.0 }))
        .collect();
    let bvh = tree(&prims);
    check(&bvh, &prims);
    assert_eq!(bvh.nodes.len(), 3);
    // Eight overlapping boxes: one leaf.
    let bvh = tree(&[near(0.0); 8]);
    check(&bvh, &[near(0.0); 8]);
    assert_eq!(bvh.nodes.len(), 1);
}

#[test]
fn coincident_centroids_split_by_count() {
    // Triangles of different sizes around one centre: no plane separates them.
    for n in [9, 40, 5_000] {
        let prims: Vec<Prim> = (0..n)
            .map(|i| {
                let r = 1.0 + i as f32;
                Prim {
                    lo: Vec3A::splat(-r),
                    hi: Vec3A::splat(r),
                }
            })
            .collect();
        let bvh = tree(&prims);
        let depth = check(&bvh, &prims);
        assert!(depth <= 32, "{n} coincident: depth {depth}");
    }
}

#[test]
fn degenerate_triangles_and_extreme_scales_give_valid_trees() {
    let flat = |p: Vec3A| Prim { lo: p, hi: p };
    let mut prims: Vec<Prim> = (0..300).map(|i| flat(Vec3A::splat(i as f32))).collect();
    check(&tree(&prims), &prims);
    for scale in [1e-30, 1e30, 3e38] {
        prims = prims_of(&random_soup(2_000, 11, 1.0))
            .into_iter()
            .map(|p| Prim {
                lo: (p.lo * scale).clamp(Vec3A::splat(-f32::MAX), Vec3A::splat(f32::MAX)),
                hi: (p.hi * scale).clamp(Vec3A::splat(-f32::MAX), Vec3A::splat(f32::MAX)),
            })
            .collect();
        check(&tree(&prims), &prims);
    }
    // Sizes that halve from one primitive to the next: each split peels off one.
    prims = (0..400)
        .map(|i| {
            let x = 0.5f32.powi(i % 120);
            Prim {
                lo: Vec3A::splat(x),
                hi: Vec3A::splat(x * 1.5),
            }
        })
        .collect();
    let depth = check(&tree(&prims), &prims);
    assert!(depth <= 200, "depth {depth}");
}

#[test]
fn obvhs_reinsertion_keeps_the_tree_valid() {
    let prims = prims_of(&random_soup(3_000, 13, 1.0));
    let mut bvh = tree(&prims);
    ReinsertionOptimizer::default().run(&mut bvh, 1.0, None);
    // Reinsertion moves nodes wherever it likes: only the containment and the leaves hold.
    let mut count = vec![0u32; prims.len()];
    for node in bvh.nodes.iter().filter(|n| n.is_leaf()) {
        let first = node.first_index as usize;
        for &id in &bvh.primitive_indices[first..first + node.prim_count as usize] {
            let p = prims[id as usize];
            assert!(contains(node.aabb(), p.lo, p.hi));
            count[id as usize] += 1;
        }
    }
    assert!(count.iter().all(|&n| n == 1));
    for node in bvh.nodes.iter().filter(|n| !n.is_leaf()) {
        for c in [node.first_index as usize, node.first_index as usize + 1] {
            let child = bvh.nodes[c].aabb();
            assert!(contains(node.aabb(), child.min, child.max));
        }
    }
}

/// `mesh` traced by the obvhs backend and by brute force along `rays` gives the same hits.
fn assert_matches_brute_force(mesh: TriangleMesh, scale: f32) {
    let mesh = Arc::new(mesh);
    let config = BackendConfig::default();
    let brute = BruteForceBackend::new(mesh.clone(), &config).unwrap();
    let obvhs = ObvhsBackend::new(mesh, &config).unwrap();
    let mut hits = 0;
    for ray in random_rays(3_000, 17, scale) {
        let expected = brute.nearest_hit(&ray);
        assert_eq!(obvhs.nearest_hit(&ray), expected);
        assert_eq!(obvhs.occluded(&ray), brute.occluded(&ray));
        hits += usize::from(expected.is_some());
    }
    assert!(hits > 0, "no ray hits: the test scene misses its point");
}

#[test]
fn coincident_and_stacked_triangles_agree_with_brute_force() {
    // Copies of a few triangles, rotated about a shared centroid: the lowest id must win ties.
    let mut p = Vec::new();
    for k in 0..200 {
        let a = k as f32 * 0.37;
        let (s, c) = a.sin_cos();
        for v in [
            Vec3::new(c, s, 0.0),
            Vec3::new(-s, c, 0.1),
            Vec3::new(-c, -s, -0.1),
        ] {
            p.push(v * 0.4);
        }
    }
    let tris = (0..200u32).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
    assert_matches_brute_force(TriangleMesh::new(p, tris, None), 1.0);
}

#[test]
fn large_soups_agree_with_brute_force() {
    // Above the parallel task size, so that the tasks' trees are stitched together.
    assert_matches_brute_force(random_soup(20_000, 19, 1.0), 1.0);
}
