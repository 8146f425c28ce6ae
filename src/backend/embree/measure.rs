//! Measurements behind the backend's build choices (an ignored test; run it with
//! `cargo test --lib build_quality -- --ignored --nocapture`): build time, memory and
//! single-thread trace rates for each build quality, with and without
//! `RTC_SCENE_FLAG_ROBUST`, on two 500k-triangle meshes, and how the results differ from the
//! default build's.

use std::sync::Arc;
use std::time::Instant;

use embree_sys as sys;
use glam::Vec3;

use super::EmbreeBackend;
use super::scene::BuildOptions;
use crate::backend::{BackendConfig, RayBackend};
use crate::geom::{Frame, Ray, spawn_origin};
use crate::scene::TriangleMesh;

/// A closed, bumpy sphere: a UV sphere of `n_phi × n_theta` quads (two triangles each, fans
/// at the poles) with its radius displaced by a sum of sines, so that rays leaving its
/// surface hit it again at all distances.
fn bumpy_sphere(n_phi: u32, n_theta: u32) -> TriangleMesh {
    let mut p = Vec::with_capacity(((n_phi + 1) * (n_theta + 1)) as usize);
    for j in 0..=n_theta {
        let theta = std::f32::consts::PI * j as f32 / n_theta as f32;
        for i in 0..=n_phi {
            let phi = std::f32::consts::TAU * i as f32 / n_phi as f32;
            let r = 1.0
                + 0.08 * (7.0 * phi).sin() * (5.0 * theta).sin()
                + 0.03 * (23.0 * phi + 3.0 * theta).cos();
            p.push(
                r * Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ),
            );
        }
    }
    let at = |i: u32, j: u32| j * (n_phi + 1) + i;
    let mut tris = Vec::with_capacity((2 * n_phi * n_theta) as usize);
    for j in 0..n_theta {
        for i in 0..n_phi {
            tris.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    TriangleMesh::new(p, tris, None)
}

/// A city: an `n × n` grid of boxes (12 triangles each) of random heights on a unit
/// footprint, the long, thin triangles of architectural scenes that spatial splits help.
fn city(n: u32) -> TriangleMesh {
    let mut rng = super::tests::Lcg::new(9);
    let mut p = Vec::with_capacity((8 * n * n) as usize);
    let mut tris = Vec::with_capacity((12 * n * n) as usize);
    let faces = [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            let w = 0.8 / n as f32;
            let h = w * (0.2 + 12.0 * rng.next() * rng.next());
            let base = p.len() as u32;
            for k in 0..8 {
                let dx = if k & 1 != 0 { w } else { 0.0 };
                let dy = if k & 2 != 0 { w } else { 0.0 };
                let dz = if k & 4 != 0 { h } else { 0.0 };
                p.push(Vec3::new(x + dx, y + dy, dz));
            }
            tris.extend(faces.iter().map(|f| f.map(|v| base + v)));
        }
    }
    TriangleMesh::new(p, tris, None)
}

/// Obscurance-like rays: 16 per random surface point (as the estimator traces them),
/// cosine-distributed about the normal, half the points on each side of the surface, out to
/// a tenth of the scene's diagonal.
fn surface_rays(mesh: &TriangleMesh, n: usize) -> Vec<Ray> {
    let mut rng = super::tests::Lcg::new(42);
    let t_max = 0.1 * mesh.bounds().diagonal();
    let mut rays = Vec::with_capacity(n);
    for point in 0..n.div_ceil(16) {
        let t = ((rng.next() * mesh.num_triangles() as f32) as u32)
            .min(mesh.num_triangles() as u32 - 1);
        let [a, b, c] = mesh.triangle(t);
        let (u, v) = (rng.next(), rng.next());
        let (u, v) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        let p = a + u * (b - a) + v * (c - a);
        let n = if point % 2 == 0 {
            mesh.face_normal(t)
        } else {
            -mesh.face_normal(t)
        };
        let (frame, origin) = (
            Frame::from_normal(n),
            spawn_origin(p, n, mesh.spawn_floor()),
        );
        for _ in 0..16 {
            let (r, phi) = (rng.next().sqrt(), std::f32::consts::TAU * rng.next());
            let local = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r * r).max(0.0).sqrt());
            rays.push(Ray::new(origin, frame.to_world(local).normalize(), t_max));
        }
    }
    rays.truncate(n);
    rays
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[test]
#[ignore = "measurement; run with --ignored --nocapture"]
fn build_quality_and_robust_flag() {
    crate::backend::embree::set_flush_denormals();
    for mesh in [bumpy_sphere(724, 362), city(210)] {
        measure(Arc::new(mesh));
    }
}

fn measure(mesh: Arc<TriangleMesh>) {
    let rays = surface_rays(&mesh, 1 << 18);
    println!(
        "mesh: {} triangles; {} rays",
        mesh.num_triangles(),
        rays.len()
    );
    let config = BackendConfig::default();
    let reference = EmbreeBackend::new(mesh.clone(), &config).expect("backend");
    let mut want = vec![0.0; rays.len()];
    reference.nearest_distance_batch(&rays, &mut want);
    println!(
        "{}, {}",
        reference.info().version.unwrap_or_default(),
        reference.info().isa.unwrap_or_default()
    );
    use sys::RTCBuildQuality as Q;
    let variants = [
        ("low", Q::RTC_BUILD_QUALITY_LOW, false),
        ("medium", Q::RTC_BUILD_QUALITY_MEDIUM, false),
        ("high", Q::RTC_BUILD_QUALITY_HIGH, false),
        ("medium", Q::RTC_BUILD_QUALITY_MEDIUM, true),
        ("high", Q::RTC_BUILD_QUALITY_HIGH, true),
    ];
    for (name, quality, robust) in variants {
        let options = BuildOptions { quality, robust };
        let mut builds = Vec::new();
        let mut memory = 0;
        let mut backend = None;
        for _ in 0..5 {
            let b = EmbreeBackend::with_options(mesh.clone(), &config, options).expect("backend");
            builds.push(b.info().build_secs);
            memory = b.info().memory_bytes.unwrap_or(0);
            backend = Some(b);
        }
        let b = backend.expect("built");
        let (mut got, mut occ) = (vec![0.0; rays.len()], vec![false; rays.len()]);
        let mut best = [f64::INFINITY; 4];
        for _ in 0..5 {
            let mut time = |slot: usize, f: &mut dyn FnMut()| {
                let start = Instant::now();
                f();
                best[slot] = best[slot].min(start.elapsed().as_secs_f64());
            };
            time(0, &mut || b.nearest_distance_batch(&rays, &mut got));
            time(1, &mut || {
                for (r, d) in rays.iter().zip(got.iter_mut()) {
                    *d = b.nearest_hit(r).map_or(f32::INFINITY, |h| h.t);
                }
            });
            time(2, &mut || b.occluded_batch(&rays, &mut occ));
            time(3, &mut || {
                for (r, o) in rays.iter().zip(occ.iter_mut()) {
                    *o = b.occluded(r);
                }
            });
        }
        let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
        let hit_set_differs = got
            .iter()
            .zip(&want)
            .filter(|(a, b)| a.is_finite() != b.is_finite())
            .count();
        let mrays = |secs: f64| rays.len() as f64 / secs / 1e6;
        println!(
            "{name:6} robust={:5}: build {:.3} s (median of 5), {:.1} MiB; Mray/s on 1 \
             thread (best of 5): intersect16 {:.2}, intersect1 {:.2}, occluded16 {:.2}, \
             occluded1 {:.2}; vs default: {} distances differ, {} hit/miss differ; {:.1}% \
             occluded",
            options.robust,
            median(builds),
            memory as f64 / (1 << 20) as f64,
            mrays(best[0]),
            mrays(best[1]),
            mrays(best[2]),
            mrays(best[3]),
            differ,
            hit_set_differs,
            100.0 * occ.iter().filter(|&&o| o).count() as f64 / rays.len() as f64,
        );
    }
}
