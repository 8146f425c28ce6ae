//! Every compiled-in backend against the brute-force reference, on random rays through random
//! triangle soups, boxes and a closed sphere, at scales 1, 1e-3 and 1e3, through the scalar and
//! the batch methods.
//!
//! obvhs intersects with the same Möller–Trumbore test as the reference, so it must agree
//! exactly. Embree's watertight test may decide rays that graze an edge, or hit within rounding
//! of `t_min` or `t_max`, the other way: such rays may disagree, up to 0.1% of them; every
//! other ray must give the same occlusion, the same triangle and the same distance.

use std::sync::Arc;

use glam::Vec3;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, Hit, RayBackend};
use obscurance::geom::{Frame, Ray, RayStream};
use obscurance::scene::TriangleMesh;

use crate::shapes::icosphere;
use crate::util::{self, boxes, random_dir, random_point, random_soup};

const SCALES: [f32; 3] = [1.0, 1e-3, 1e3];

/// Distance tolerance for backends with their own triangle test, relative to the distance...
const T_TOL: f32 = 1e-5;

/// ... plus this much of the origin's coordinate magnitude, the scale of the rounding error
/// in a short hit's distance.
const ORIGIN_TOL: f32 = 1e-6;

/// A hit this close to an edge (smallest barycentric weight) may be decided either way.
const EDGE_EPS: f32 = 1e-4;

/// Largest fraction of rays on which a watertight backend may disagree.
const MAX_GRAZING_FRACTION: f64 = 1e-3;

/// The test scenes at `scale`: a soup, a room of boxes, a closed sphere.
fn scenes(scale: f32) -> Vec<(&'static str, TriangleMesh)> {
    let mut rng = StdRng::seed_from_u64(21);
    let mut bounds = vec![(Vec3::splat(-1.5 * scale), Vec3::splat(1.5 * scale))];
    for _ in 0..20 {
        let centre = random_point(&mut rng);
        let half = Vec3::new(
            rng.random_range(0.05..0.3),
            rng.random_range(0.05..0.3),
            rng.random_range(0.05..0.3),
        );
        bounds.push(((centre - half) * scale, (centre + half) * scale));
    }
    vec![
        ("soup", random_soup(300, 7, scale)),
        ("boxes", boxes(&bounds)),
        ("sphere", icosphere(scale, 3)),
    ]
}

/// Rays through the scene's volume (a third with a positive `t_min`, a third with a finite
/// `t_max`), then rays spawned off the surface on either side, as the estimator spawns them.
fn rays(mesh: &TriangleMesh, scale: f32, seed: u64) -> Vec<Ray> {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut rays = Vec::new();
    for i in 0..2000 {
        let mut ray = Ray::new(
            1.2 * scale * random_point(&mut rng),
            random_dir(&mut rng),
            f32::INFINITY,
        );
        match i % 3 {
            1 => ray.t_min = rng.random_range(0.0..0.5) * scale,
            2 => ray.t_max = rng.random_range(0.1..1.5) * scale,
            _ => {}
        }
        rays.push(ray);
    }
    for i in 0..1000 {
        let t = rng.random_range(0..mesh.num_triangles() as u32);
        let [a, b, c] = mesh.triangle(t);
        let (mut u, mut v) = (rng.random::<f32>(), rng.random::<f32>());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let p = a + u * (b - a) + v * (c - a);
        let n = mesh.face_normal(t) * if i % 2 == 0 { 1.0 } else { -1.0 };
        let r = rng.random::<f32>().sqrt();
        let phi = std::f32::consts::TAU * rng.random::<f32>();
        let local = Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - r * r).max(0.0).sqrt());
        let dir = Frame::from_normal(n).to_world(local).normalize();
        let t_max = if i % 4 < 2 {
            f32::INFINITY
        } else {
            0.5 * scale
        };
        rays.push(Ray::new(mesh.spawn_rule().origin(p, n), dir, t_max));
    }
    rays
}

/// Whether a watertight test may decide `hit` differently: it lies within rounding of an
/// edge or of the ends of the ray's interval.
fn grazes(ray: &Ray, hit: Option<Hit>) -> bool {
    hit.is_some_and(|h| {
        let near_end = |end: f32| (h.t - end).abs() <= 1e-4 * h.t.abs();
        (1.0 - h.b1 - h.b2).min(h.b1).min(h.b2) < EDGE_EPS
            || near_end(ray.t_min)
            || near_end(ray.t_max)
    })
}

/// Checks that `backend`'s stream queries equal its scalar ones bit for bit on `rays` moved to
/// start at `t = 0` (as stream rays do), traced in streams of varying lengths so that packet
/// backends see partial packets.
fn assert_streams_match_scalar<B: RayBackend>(backend: &B, rays: &[Ray], label: &str) {
    let rays: Vec<Ray> = rays.iter().map(|&r| Ray { t_min: 0.0, ..r }).collect();
    let stream: RayStream = rays.iter().copied().collect();
    let n = rays.len();
    let (mut dist, mut occ, mut hits) = (vec![0.0; n], vec![false; n], vec![None; n]);
    let mut start = 0;
    for size in [1, 3, 16, 17, 64, 100, 5].into_iter().cycle() {
        let end = (start + size).min(n);
        let run = stream.as_slice().sub(start..end);
        backend.nearest_distance_stream(run, &mut dist[start..end]);
        backend.occluded_stream(run, &mut occ[start..end]);
        backend.nearest_hit_stream(run, &mut hits[start..end]);
        start = end;
        if start == n {
            break;
        }
    }
    for (i, ray) in rays.iter().enumerate() {
        let what = format!("{label}, stream ray {i} {ray:?}");
        assert_eq!(
            dist[i].to_bits(),
            backend.nearest_distance(ray).to_bits(),
            "{what}"
        );
        assert_eq!(occ[i], backend.occluded(ray), "{what}");
        assert_eq!(hits[i], backend.nearest_hit(ray), "{what}");
    }
}

/// Compares `backend` with the reference on `rays`; returns the number of grazing rays on
/// which they disagree, and panics on any other disagreement (on any at all where `exact`).
fn compare<B: RayBackend>(
    backend: &B,
    reference: &BruteForceBackend,
    rays: &[Ray],
    exact: bool,
    label: &str,
) -> usize {
    let close = |ray: &Ray, e: f32, g: f32| {
        let tol = T_TOL * e.abs() + ORIGIN_TOL * ray.origin.abs().max_element();
        e == g || (!exact && e.is_finite() && (e - g).abs() <= tol)
    };
    assert_streams_match_scalar(backend, rays, label);
    let mut grazing = 0;
    for (i, ray) in rays.iter().enumerate() {
        let expected = reference.nearest_hit(ray);
        let got = backend.nearest_hit(ray);
        let expected_t = expected.map_or(f32::INFINITY, |h| h.t);
        let nearest_agrees = match (expected, got) {
            (None, None) => true,
            (Some(e), Some(g)) => e.prim_id == g.prim_id && close(ray, e.t, g.t),
            _ => false,
        };
        let agrees = nearest_agrees
            && close(ray, expected_t, backend.nearest_distance(ray))
            && backend.occluded(ray) == expected.is_some()
            && reference.occluded(ray) == expected.is_some();
        if agrees {
            continue;
        }
        let detail = format!(
            "{label}, ray {i} {ray:?}: reference {expected:?}, {} {got:?}, distance {}, \
             occluded {}",
            backend.name(),
            backend.nearest_distance(ray),
            backend.occluded(ray),
        );
        assert!(
            !exact && (grazes(ray, expected) || grazes(ray, got)),
            "{detail}"
        );
        eprintln!("grazing: {detail}");
        grazing += 1;
    }
    grazing
}

/// Runs [`compare`] for the backend built by `build` on every scene and scale, and checks the
/// grazing disagreements stay below [`MAX_GRAZING_FRACTION`].
fn agree_everywhere<B: RayBackend>(
    build: impl Fn(Arc<TriangleMesh>, &BackendConfig) -> obscurance::Result<B>,
    exact: bool,
) {
    let config = BackendConfig::default();
    let (mut total, mut grazing) = (0, 0);
    for (k, scale) in SCALES.into_iter().enumerate() {
        for (name, mesh) in scenes(scale) {
            let mesh = Arc::new(mesh);
            let rays = rays(&mesh, scale, 100 + k as u64);
            let reference = BruteForceBackend::new(mesh.clone(), &config).expect("brute force");
            let backend = build(mesh, &config).expect("the backend builds");
            let hits = rays.iter().filter(|r| reference.occluded(r)).count();
            assert!(hits > rays.len() / 5, "{name}: only {hits} hits");
            let label = format!("{} on {name} at scale {scale}", backend.name());
            let n = compare(&backend, &reference, &rays, exact, &label);
            eprintln!(
                "{label}: {n} of {} rays disagree on grazing hits",
                rays.len()
            );
            total += rays.len();
            grazing += n;
        }
    }
    let allowed = (total as f64 * MAX_GRAZING_FRACTION) as usize;
    assert!(
        grazing <= allowed,
        "{grazing} of {total} rays disagree (at most {allowed})"
    );
}

#[cfg(feature = "obvhs")]
#[test]
fn obvhs_agrees_with_brute_force_exactly() {
    util::in_pool(|| agree_everywhere(obscurance::backend::obvhs::ObvhsBackend::new, true));
}

#[cfg(feature = "embree")]
#[test]
fn embree_agrees_with_brute_force() {
    util::in_pool(|| agree_everywhere(obscurance::backend::embree::EmbreeBackend::new, false));
}

#[test]
fn brute_force_streams_match_its_scalar_queries() {
    let mesh = Arc::new(random_soup(100, 3, 1.0));
    let reference = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).unwrap();
    assert_eq!(
        compare(&reference, &reference, &rays(&mesh, 1.0, 4), true, "brute"),
        0
    );
}
