//! Single-thread trace rates of the obvhs backend (4-wide traversal, its build preset) against
//! obvhs's own binary-BVH traversal over a `slow_build` BVH (what the backend used before)
//! and, where compiled in, Embree's `rtcIntersect1`, on the same AO rays, interleaved and best of five so that a shared,
//! noisy machine still gives fair ratios. Ignored by default; run with
//! `cargo test --release --features obvhs --lib traversal_against_obvhs_and_embree --
//! --ignored --nocapture` (uses `scenes/kitchen.obj` where it exists, and `scenes/box.obj`).

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use glam::Vec3;
use obvhs::bvh2::builder::build_bvh2_from_tris;
use obvhs::ray::RayHit;

use super::*;
use crate::backend::intersect_triangle;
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

/// The nearest hit through obvhs's own traversal, as the backend did before the 4-wide BVH.
fn obvhs_nearest(bvh: &Bvh2, tris: &[[Vec3; 3]], ray: &Ray) -> f32 {
    let slack = ray.origin.abs().max_element() * SLACK_REL + f32::MIN_POSITIVE;
    let dir = Vec3A::from(ray.dir);
    let obvhs_ray = obvhs::ray::Ray {
        origin: Vec3A::from(ray.origin),
        direction: dir,
        inv_direction: Vec3A::new(safe_recip(dir.x), safe_recip(dir.y), safe_recip(dir.z)),
        tmin: ray.t_min,
        tmax: widen(ray.t_max, slack),
    };
    let mut best = f32::INFINITY;
    bvh.ray_traverse(obvhs_ray, &mut RayHit::none(), |_, i| {
        let [a, b, c] = tris[i];
        match intersect_triangle(ray, a, b, c) {
            Some((t, _, _)) if t < best => {
                best = t;
                widen(t, slack)
            }
            _ => f32::INFINITY,
        }
    });
    best
}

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
        let tris: Vec<Triangle> = (0..mesh.num_triangles() as u32)
            .map(|t| {
                let [v0, v1, v2] = mesh.triangle(t).map(Vec3A::from);
                Triangle { v0, v1, v2 }
            })
            .collect();
        let mut bvh2 = build_bvh2_from_tris(
            &tris,
            BvhBuildParams::slow_build(),
            &mut Duration::default(),
        );
        bvh2.nodes.iter_mut().for_each(pad_node);
        let ordered: Vec<[Vec3; 3]> = bvh2
            .primitive_indices
            .iter()
            .map(|&i| mesh.triangle(i))
            .collect();
        #[cfg(feature = "embree")]
        let embree =
            crate::backend::embree::EmbreeBackend::new(mesh.clone(), &config).expect("embree");

        let mut best = [f64::INFINITY; 3];
        for _ in 0..5 {
            let mut time = |k: usize, f: &dyn Fn(&Ray) -> f32| {
                let start = Instant::now();
                black_box(rays.iter().map(f).filter(|t| t.is_finite()).count());
                best[k] = best[k].min(start.elapsed().as_secs_f64());
            };
            time(0, &|r| {
                backend.nearest_hit(r).map_or(f32::INFINITY, |h| h.t)
            });
            time(1, &|r| obvhs_nearest(&bvh2, &ordered, r));
            #[cfg(feature = "embree")]
            time(2, &|r| embree.nearest_hit(r).map_or(f32::INFINITY, |h| h.t));
        }
        let rate = best.map(|s| rays.len() as f64 / s / 1e6);
        println!(
            "{name}: {} triangles, {} rays: 4-wide {:.2} Mrays/s, obvhs Bvh2 traversal {:.2}, \
             Embree rtcIntersect1 {:.2}; 4-wide / Bvh2 = {:.2}, 4-wide / Embree = {:.2}",
            mesh.num_triangles(),
            rays.len(),
            rate[0],
            rate[1],
            rate[2],
            rate[0] / rate[1],
            rate[0] / rate[2],
        );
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
