//! How the obvhs build presets trade build time for trace speed, on two ~500k-triangle scenes
//! traced with ambient-occlusion rays. Ignored by default; run with
//! `cargo test --release --no-default-features --features obvhs --lib preset_trade_off --
//! --ignored --nocapture`.

use std::hint::black_box;
use std::time::Instant;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use glam::Vec3;

use super::*;
use crate::geom::{Frame, spawn_origin};

/// A bumpy UV sphere of `2 n (n - 1)` triangles (open at the poles).
fn bumpy_sphere(n: u32) -> TriangleMesh {
    let mut p = Vec::new();
    for i in 0..n {
        let theta = std::f32::consts::PI * (i as f32 + 0.5) / n as f32;
        for j in 0..n {
            let phi = std::f32::consts::TAU * j as f32 / n as f32;
            let r = 1.0 + 0.05 * (17.0 * theta).sin() * (13.0 * phi).sin();
            let (st, ct) = theta.sin_cos();
            p.push(r * Vec3::new(st * phi.cos(), st * phi.sin(), ct));
        }
    }
    let mut t = Vec::new();
    for i in 0..n - 1 {
        for j in 0..n {
            let (a, b) = (i * n + j, i * n + (j + 1) % n);
            t.push([a, b, a + n]);
            t.push([b, b + n, a + n]);
        }
    }
    TriangleMesh::new(p, t, None)
}

/// A "city": `n` boxes of log-uniform footprint and height (many long, thin triangles) on a
/// ground square of two triangles.
fn city(n: usize) -> TriangleMesh {
    const QUADS: [[u32; 4]; 6] = [
        [0, 4, 6, 2],
        [1, 3, 7, 5],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 2, 3, 1],
        [4, 5, 7, 6],
    ];
    let mut rng = StdRng::seed_from_u64(11);
    let mut p = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
    ];
    let mut t = vec![[0, 1, 2], [0, 2, 3]];
    for _ in 0..n {
        let size = Vec3::new(
            log_uniform(&mut rng, 0.002, 0.05),
            log_uniform(&mut rng, 0.002, 0.05),
            log_uniform(&mut rng, 0.002, 0.2),
        );
        let x = rng.random_range(-0.95..0.95);
        let lo = Vec3::new(x, rng.random_range(-0.95..0.95), 0.0) - 0.5 * size.with_z(0.0);
        let base = p.len() as u32;
        for k in 0..8 {
            let corner = Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, (k >> 2) as f32);
            p.push(lo + corner * size);
        }
        for [a, b, c, d] in QUADS {
            t.push([base + a, base + b, base + c]);
            t.push([base + a, base + c, base + d]);
        }
    }
    TriangleMesh::new(p, t, None)
}

/// A number between `lo` and `hi` with a uniformly distributed logarithm.
fn log_uniform(rng: &mut StdRng, lo: f32, hi: f32) -> f32 {
    lo * (hi / lo).powf(rng.random::<f32>())
}

/// AO rays, 64 per point, as a driver traces them: points on random triangles, visited in
/// mesh order, directions cosine-distributed about the face normal (flipped towards the
/// origin where `inward`).
fn ao_rays(mesh: &TriangleMesh, n: usize, inward: bool, t_max: f32) -> Vec<Ray> {
    let mut rng = StdRng::seed_from_u64(5);
    let mut tris: Vec<u32> = (0..n / 64)
        .map(|_| rng.random_range(0..mesh.num_triangles() as u32))
        .collect();
    tris.sort_unstable();
    let mut rays = Vec::with_capacity(n);
    for t in tris {
        let [a, b, c] = mesh.triangle(t);
        let (mut u, mut v) = (rng.random::<f32>(), rng.random::<f32>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let p = a + u * (b - a) + v * (c - a);
        let mut ng = mesh.face_normal(t);
        if inward && ng.dot(p) > 0.0 {
            ng = -ng;
        }
        let origin = spawn_origin(p, ng, mesh.spawn_floor());
        let frame = Frame::from_normal(ng);
        for _ in 0..64 {
            let r = rng.random::<f32>().sqrt();
            let phi = std::f32::consts::TAU * rng.random::<f32>();
            let local = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r * r).max(0.0).sqrt());
            rays.push(Ray::new(origin, frame.to_world(local).normalize(), t_max));
        }
    }
    rays
}

/// Single-threaded rays per second of `f` over `rays`, best of three passes.
fn rays_per_sec(rays: &[Ray], mut f: impl FnMut(&Ray) -> f32) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        black_box(rays.iter().map(&mut f).sum::<f32>());
        best = best.min(start.elapsed().as_secs_f64());
    }
    rays.len() as f64 / best
}

#[test]
#[ignore = "timing: run in release with --ignored --nocapture"]
fn preset_trade_off() {
    let presets = [
        ("fastest", BvhBuildParams::fastest_build()),
        ("very_fast", BvhBuildParams::very_fast_build()),
        ("fast", BvhBuildParams::fast_build()),
        ("medium", BvhBuildParams::medium_build()),
        ("slow", BvhBuildParams::slow_build()),
        ("very_slow", BvhBuildParams::very_slow_build()),
    ];
    for (scene, mesh, inward) in [
        ("sphere", bumpy_sphere(500), true),
        ("city", city(40_000), false),
    ] {
        let nearest_rays = ao_rays(&mesh, 200_000, inward, f32::INFINITY);
        let extent = mesh.bounds().diagonal();
        let occlusion_rays = ao_rays(&mesh, 200_000, inward, 0.1 * extent);
        println!("{scene}: {} triangles", mesh.num_triangles());
        for (name, params) in presets {
            let mut build_secs = Vec::new();
            let mut backend = None;
            for _ in 0..3 {
                let b = ObvhsBackend::with_params(&mesh, &BackendConfig::default(), params, 0);
                let b = b.expect("the build succeeds");
                build_secs.push(b.build_secs);
                backend = Some(b);
            }
            build_secs.sort_by(f64::total_cmp);
            let b = backend.expect("three builds ran");
            let nearest = rays_per_sec(&nearest_rays, |r| b.nearest_hit(r).map_or(0.0, |h| h.t));
            let occluded = rays_per_sec(&occlusion_rays, |r| b.occluded(r) as u32 as f32);
            println!(
                "{name:>10}: build {:.3} s (median of 3), nearest {:.3} Mrays/s, \
                 occluded {:.3} Mrays/s, {:.0} MB",
                build_secs[1],
                nearest / 1e6,
                occluded / 1e6,
                b.info().memory_bytes.unwrap_or(0) as f64 / 1e6
            );
        }
    }
}
