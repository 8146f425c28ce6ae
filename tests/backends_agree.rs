//! Every compiled-in backend against the brute-force reference, on random rays through random
//! triangle soups, boxes and a closed sphere, at scales 1, 1e-3 and 1e3, through the scalar and
//! the batch methods, with back sides hit or ignored.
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
use obscurance::geom::Ray;
use obscurance::scene::TriangleMesh;

use crate::util::{
    self, assert_streams_match_scalar, boxes, icosphere, random_point, random_rays, random_soup,
    surface_rays,
};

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
/// `t_max`), then rays spawned off the surface on either side, as the estimator spawns them,
/// half of them out to `0.5 * scale`.
fn rays(mesh: &TriangleMesh, scale: f32, seed: u64) -> Vec<Ray> {
    let mut rays = random_rays(2000, seed, scale);
    let surface = surface_rays(mesh, 1000, 1, f32::INFINITY, seed + 1);
    rays.extend(surface.into_iter().enumerate().map(|(i, r)| Ray {
        t_max: if i % 4 < 2 { r.t_max } else { 0.5 * scale },
        ..r
    }));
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

/// Runs [`compare`] for the backend built by `build` on every scene and scale, with back
/// sides hit and ignored, and checks the grazing disagreements stay below
/// [`MAX_GRAZING_FRACTION`].
fn agree_everywhere<B: RayBackend>(
    build: impl Fn(Arc<TriangleMesh>, &BackendConfig) -> obscurance::Result<B>,
    exact: bool,
) {
    for ignore_backfaces in [false, true] {
        let config = BackendConfig {
            ignore_backfaces,
            ..BackendConfig::default()
        };
        agree_with(&build, &config, exact);
    }
}

/// [`agree_everywhere`] with one `config`.
fn agree_with<B: RayBackend>(
    build: impl Fn(Arc<TriangleMesh>, &BackendConfig) -> obscurance::Result<B>,
    config: &BackendConfig,
    exact: bool,
) {
    let (mut total, mut grazing) = (0, 0);
    for (k, scale) in SCALES.into_iter().enumerate() {
        for (name, mesh) in scenes(scale) {
            let mesh = Arc::new(mesh);
            let rays = rays(&mesh, scale, 100 + k as u64);
            let reference = BruteForceBackend::new(mesh.clone(), config).expect("brute force");
            let hits = rays.iter().filter(|r| reference.occluded(r)).count();
            // Ignoring back sides loses half the hits, and most inside the closed sphere.
            let least = rays.len() / if config.ignore_backfaces { 20 } else { 5 };
            assert!(hits > least, "{name}: only {hits} hits");
            if config.ignore_backfaces {
                // Some rays must hit only back sides, or the test would not test ignoring them.
                let both = BruteForceBackend::new(mesh.clone(), &BackendConfig::default())
                    .expect("brute force");
                let through = rays
                    .iter()
                    .filter(|r| both.occluded(r) && !reference.occluded(r))
                    .count();
                assert!(
                    through > rays.len() / 20,
                    "{name}: {through} rays pass through"
                );
            }
            let backend = build(mesh, config).expect("the backend builds");
            let label = format!(
                "{} on {name} at scale {scale}{}",
                backend.name(),
                if config.ignore_backfaces {
                    " ignoring backfaces"
                } else {
                    ""
                }
            );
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
