//! Single-thread trace rates of the obvhs backend (its 8-wide traversal, AVX2 and portable)
//! against the 4-wide traversal it used before ([`super::bvh4`], over the same binary BVH) and,
//! where compiled in, Embree's `rtcIntersect1` and its 16-ray packets, on the same AO rays,
//! round-robin and best of five so that a shared, noisy machine still gives fair ratios.
//! Ignored by default; run with `cargo test --release --features obvhs --lib
//! traversal_against_obvhs_and_embree -- --ignored --nocapture` (uses `scenes/kitchen.obj`
//! where it exists, and `scenes/box.obj`). Before the 4-wide BVH, obvhs's own binary-BVH
//! traversal ran 0.65 Mrays/s on the box and 0.66 on the kitchen (the 4-wide one 4.5x and
//! 1.45x that).
//!
//! One run on the shared 2-core machine (AVX2), Mrays/s, 8-wide / old 4-wide / Embree batch:
//! box nearest 8.40 / 3.13 / 12.42 (2.68x the old, 0.68x Embree), occlusion 10.68 / 4.26 /
//! 16.81 (2.50x, 0.64x); kitchen nearest 2.08 / 1.11 / 2.56 (1.87x, 0.82x), occlusion 4.13 /
//! 1.60 / 5.96 (2.58x, 0.69x). The portable build of the same traversal ran 5.70, 6.61, 1.61
//! and 3.15. Through the whole engine (`render --width 1280 --height 960`, 2 threads, best of
//! three, interleaved) obvhs ÷ Embree went from 0.32 to 0.57 on the box with ρ = sqrt, 0.31
//! to 0.62 with ρ = step, and on the kitchen from 0.51 to 0.87 and 0.39 to 0.73.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use obvhs::bvh2::builder::build_bvh2_from_tris;

use super::*;
use crate::geom::{Frame, spawn_origin};
use crate::sampling::warp::sample_cosine_hemisphere;

/// `points × 16` cosine-weighted rays from random surface points, with `t_max`.
fn ao_rays(mesh: &TriangleMesh, points: usize, t_max: f32) -> Vec<Ray> {
    let mut s = 0x2545_f491_4f6c_dd1du64;
    let mut next = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut rays = Vec::new();
    for _ in 0..points {
        let t =
            ((next() * mesh.num_triangles() as f32) as u32).min(mesh.num_triangles() as u32 - 1);
        let [a, b, c] = mesh.triangle(t);
        let (mut u, mut v) = (next(), next());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let ng = mesh.face_normal(t);
        let origin = spawn_origin(a + u * (b - a) + v * (c - a), ng, mesh.spawn_floor());
        let frame = Frame::from_normal(ng);
        for _ in 0..16 {
            let dir = frame.to_world(sample_cosine_hemisphere(glam::Vec2::new(next(), next())));
            rays.push(Ray::new(origin, dir, t_max));
        }
    }
    rays
}

/// The old 4-wide traversal ([`bvh4`]) over the same padded binary BVH.
fn bvh4_of(mesh: &TriangleMesh) -> bvh4::Bvh4 {
    let bvh2 = padded_bvh2(mesh, &BackendConfig::default(), BUILD_PARAMS, 0).expect("build");
    bvh4::Bvh4::from_bvh2(&bvh2, |t| mesh.triangle(t))
}

/// Times `f` on `rays` (writing into `out`), keeping the best time in `best`.
fn time<T>(best: &mut f64, rays: &[Ray], out: &mut [T], f: impl Fn(&[Ray], &mut [T])) {
    let start = Instant::now();
    f(rays, out);
    black_box(&out);
    *best = best.min(start.elapsed().as_secs_f64());
}

/// Trace rates (Mrays/s, one thread) of the current traversal, the old 4-wide one and Embree
/// (`rtcIntersect1` one ray at a time, and the batch interface, which traces 16-ray packets),
/// nearest-hit and occlusion queries, round-robin and best of five; checks that the old and
/// new traversals agree exactly.
#[test]
#[ignore = "timing: run in release with --ignored --nocapture"]
fn traversal_against_obvhs_and_embree() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for name in ["box.obj", "kitchen.obj"] {
        let Ok(mesh) = crate::scene::load_obj(&root.join(name)) else {
            println!("{name}: not found, skipped");
            continue;
        };
        let mesh = Arc::new(mesh);
        let dmax = 0.25 * mesh.bounds().diagonal();
        let rays = ao_rays(&mesh, 20_000, dmax);
        let config = BackendConfig::default();
        let backend = ObvhsBackend::new(mesh.clone(), &config).expect("build");
        let old = bvh4_of(&mesh);
        let mut portable = backend.clone();
        portable.bvh.isa = bvh8::Isa::Portable;
        println!(
            "{name}: {} triangles, {} rays, BVH {:.1} MB (old 4-wide {:.1} MB)",
            mesh.num_triangles(),
            rays.len(),
            backend.bvh.memory_bytes() as f64 / 1e6,
            old.memory_bytes() as f64 / 1e6
        );
        #[cfg(feature = "embree")]
        let embree =
            crate::backend::embree::EmbreeBackend::new(mesh.clone(), &config).expect("embree");

        let n = rays.len();
        let (mut d_new, mut d_old) = (vec![0.0; n], vec![0.0; n]);
        let (mut o_new, mut o_old) = (vec![false; n], vec![false; n]);
        // [new, old, embree1, embree16, new portable] × [nearest, occluded]
        let mut best = [[f64::INFINITY; 2]; 5];
        for _ in 0..5 {
            time(&mut best[0][0], &rays, &mut d_new, |r, o| {
                backend.nearest_distance_batch(r, o)
            });
            time(&mut best[1][0], &rays, &mut d_old, |r, o| {
                let mut stack = old.new_stack();
                for (ray, o) in r.iter().zip(o) {
                    *o = old
                        .nearest(&mut stack, &mut traversal_ray(ray))
                        .map_or(f32::INFINITY, |h| h.0);
                }
            });
            time(&mut best[0][1], &rays, &mut o_new, |r, o| {
                backend.occluded_batch(r, o)
            });
            if portable.bvh.isa != backend.bvh.isa {
                let mut d = vec![0.0; n];
                let mut b = vec![false; n];
                time(&mut best[4][0], &rays, &mut d, |r, o| {
                    portable.nearest_distance_batch(r, o)
                });
                time(&mut best[4][1], &rays, &mut b, |r, o| {
                    portable.occluded_batch(r, o)
                });
                assert!(
                    d.iter()
                        .zip(&d_new)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
                );
                assert_eq!(b, o_new);
            }
            time(&mut best[1][1], &rays, &mut o_old, |r, o| {
                let mut stack = old.new_stack();
                for (ray, o) in r.iter().zip(o) {
                    *o = old.occluded(&mut stack, &mut traversal_ray(ray));
                }
            });
            #[cfg(feature = "embree")]
            {
                let mut d = vec![0.0; n];
                let mut b = vec![false; n];
                time(&mut best[2][0], &rays, &mut d, |r, o| {
                    for (ray, o) in r.iter().zip(o) {
                        *o = embree.nearest_hit(ray).map_or(f32::INFINITY, |h| h.t);
                    }
                });
                time(&mut best[3][0], &rays, &mut d, |r, o| {
                    embree.nearest_distance_batch(r, o)
                });
                time(&mut best[2][1], &rays, &mut b, |r, o| {
                    for (ray, o) in r.iter().zip(o) {
                        *o = embree.occluded(ray);
                    }
                });
                time(&mut best[3][1], &rays, &mut b, |r, o| {
                    embree.occluded_batch(r, o)
                });
            }
        }
        assert!(
            d_new
                .iter()
                .zip(&d_old)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(o_new, o_old);
        let rate = best.map(|q| q.map(|s| n as f64 / s / 1e6));
        for (q, query) in ["nearest", "occluded"].iter().enumerate() {
            println!(
                "{name} {query}: obvhs {:.2} Mrays/s ({}; portable {:.2}), old 4-wide {:.2}, \
                 Embree rtcIntersect1 {:.2}, batch (16-ray packets) {:.2}; new / old = {:.2}, \
                 new / Embree 1 = {:.2}, new / Embree 16 = {:.2}",
                rate[0][q],
                backend.bvh.isa.name(),
                rate[4][q],
                rate[1][q],
                rate[2][q],
                rate[3][q],
                rate[0][q] / rate[1][q],
                rate[0][q] / rate[2][q],
                rate[0][q] / rate[3][q],
            );
        }
    }
}

#[test]
#[ignore = "diagnostic"]
fn bvh_stats() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let mesh = crate::scene::load_obj(&root.join("box.obj")).unwrap();
    let tris: Vec<Triangle> = (0..mesh.num_triangles() as u32)
        .map(|t| {
            let [v0, v1, v2] = mesh.triangle(t).map(Vec3A::from);
            Triangle { v0, v1, v2 }
        })
        .collect();
    for (name, p) in [
        ("medium", BvhBuildParams::medium_build()),
        ("slow", BUILD_PARAMS),
    ] {
        let bvh2 = build_bvh2_from_tris(&tris, p, &mut Duration::default());
        let leaves: Vec<u32> = bvh2
            .nodes
            .iter()
            .filter(|n| n.is_leaf())
            .map(|n| n.prim_count)
            .collect();
        let max = leaves.iter().max().unwrap();
        let sum: u32 = leaves.iter().sum();
        println!(
            "{name}: nodes {} leaves {} prims {} max leaf {} depth {} root {:?}",
            bvh2.nodes.len(),
            leaves.len(),
            sum,
            max,
            bvh2.max_depth,
            bvh2.nodes[0].aabb()
        );
    }
}

#[test]
#[ignore = "timing: run in release with --ignored --nocapture"]
fn presets_on_the_bundled_scenes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let leaf4 = BvhBuildParams {
        max_prims_per_leaf: 4,
        ..BvhBuildParams::slow_build()
    };
    let no_split = BvhBuildParams {
        pre_split: false,
        ..BvhBuildParams::slow_build()
    };
    for name in ["box.obj", "kitchen.obj"] {
        let Ok(mesh) = crate::scene::load_obj(&root.join(name)) else {
            continue;
        };
        let rays = ao_rays(&mesh, 5_000, 0.25 * mesh.bounds().diagonal());
        for (preset, params) in [
            ("medium", BvhBuildParams::medium_build()),
            ("slow", BvhBuildParams::slow_build()),
            ("slow, leaves of 4", leaf4),
            ("slow, no pre-split", no_split),
            ("very_slow", BvhBuildParams::very_slow_build()),
            (
                "very_slow, leaves of 4",
                BvhBuildParams {
                    max_prims_per_leaf: 4,
                    ..BvhBuildParams::very_slow_build()
                },
            ),
            ("very_slow + 1 pass", BvhBuildParams::very_slow_build()),
            ("very_slow + 3 passes", BvhBuildParams::very_slow_build()),
        ] {
            let passes = preset
                .split(" + ")
                .nth(1)
                .map_or(0, |p| p[..1].parse().unwrap());
            let b = ObvhsBackend::with_params(&mesh, &BackendConfig::default(), params, passes)
                .unwrap();
            let mut best = f64::INFINITY;
            for _ in 0..3 {
                let start = Instant::now();
                black_box(rays.iter().filter(|r| b.nearest_hit(r).is_some()).count());
                best = best.min(start.elapsed().as_secs_f64());
            }
            println!(
                "{name} {preset}: build {:.3} s, {:.2} Mrays/s",
                b.build_secs,
                rays.len() as f64 / best / 1e6
            );
        }
    }
}
