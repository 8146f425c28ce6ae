//! Stability where sampling methods fail: structured error, plain Halton's pattern and bias,
//! extreme and non-square counts, scale invariance (awkward geometry is in
//! `stability_geometry.rs`). Each test asserts the behaviour expected of a correct engine, so a
//! regression makes it fail. (Plane closed forms at three scales, 1x1 and odd counts, and a wall
//! 1e-3 away are in `analytic.rs`.)

use std::sync::Arc;

use glam::Vec3;

use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::estimator::{Estimator, EstimatorConfig, Rho, SurfacePoint};
use obscurance::film::Film;
use obscurance::jobs::render::{Camera, render};
use obscurance::jobs::study::metrics::lag1_autocorrelation;
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::{CameraSpec, TriangleMesh};
use obscurance::with_sampler;

use crate::util::quad;
use crate::util::{SE_TOLERANCE, boxes, each_backend};

pub(crate) fn sampler(
    kind: SamplerKind,
    count: SampleCount,
    seed: u64,
    cp: CpMode,
) -> SamplerConfig {
    SamplerConfig {
        kind,
        count,
        seed,
        cp,
    }
}

/// The estimate at each of `points` with one sampler configuration.
pub(crate) fn estimate<B: RayBackend>(
    b: &B,
    mesh: &TriangleMesh,
    sc: SamplerConfig,
    config: EstimatorConfig,
    points: &[SurfacePoint],
) -> Vec<f64> {
    let mut out = vec![0.0f32; points.len()];
    with_sampler!(sc, |s| {
        Estimator::new(b, &s, config, mesh.spawn_rule()).estimate_batch(points, &mut out)
    });
    out.into_iter().map(f64::from).collect()
}

/// `n` copies of the point (p, n): the estimator keys every random number on the point id, so
/// copies with ids `first..first + n` are independent replicates.
pub(crate) fn replicates(p: Vec3, n: Vec3, first: u64, count: u64) -> Vec<SurfacePoint> {
    (first..first + count)
        .map(|id| SurfacePoint {
            id,
            p,
            n,
            leave_dir: n,
            own: Default::default(),
        })
        .collect()
}

pub(crate) fn mean_se(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Floor y = 0 (x, z in [-2, 2]), a wall x = 0 standing on it, a block on the floor.
fn floor_wall_block() -> TriangleMesh {
    boxes(&[
        (Vec3::new(-2.0, -0.1, -2.0), Vec3::new(2.0, 0.0, 2.0)),
        (Vec3::new(-0.1, 0.0, -2.0), Vec3::new(0.0, 1.5, 2.0)),
        (Vec3::new(0.5, 0.0, -0.3), Vec3::new(0.8, 0.3, 0.0)),
    ])
}

/// A small top-down image of [`floor_wall_block`].
fn render_floor(sc: SamplerConfig, size: (u32, u32)) -> Film {
    let mesh = Arc::new(floor_wall_block());
    let b = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).expect("brute");
    let spec = CameraSpec {
        eye: Vec3::new(0.6, 2.0, 1.2),
        look_at: Vec3::new(0.5, 0.0, 0.0),
        up: Vec3::Y,
        fov: 45.0,
    };
    let camera = Camera::new(&spec, size.0, size.1).expect("camera");
    let config = EstimatorConfig::new(Rho::Sqrt, 0.6).expect("config");
    with_sampler!(sc, |s| render(
        &b, &mesh, &s, config, None, &camera, size.0, size.1
    ))
}

/// Lag-1 autocorrelation of `film − reference` over the covered pixels.
fn error_autocorrelation(film: &Film, reference: &Film) -> f64 {
    let err: Vec<f64> = film
        .y
        .iter()
        .zip(&reference.y)
        .map(|(a, b)| f64::from(*a) - f64::from(*b))
        .collect();
    let mask: Vec<bool> = reference.a.iter().map(|&a| a > 0.0).collect();
    lag1_autocorrelation(&err, &mask, film.width as usize).expect("spread")
}

#[test]
fn plain_halton_errors_are_shared_by_neighbours_and_rotated_ones_are_not() {
    // Without a rotation every pixel gets the same directions, so neighbours (nearly the same
    // geometry) make nearly the same error: a pattern. With one offset or scramble per pixel
    // (Halton, systematic, stratified, Sobol alike) neighbouring errors are independent.
    let size = (48, 36);
    let count = SampleCount::grid(4, 4);
    let reference = render_floor(
        sampler(
            SamplerKind::Stratified,
            SampleCount::grid(24, 24),
            99,
            CpMode::Point,
        ),
        size,
    );
    let norot = render_floor(sampler(SamplerKind::Halton, count, 1, CpMode::None), size);
    let r = error_autocorrelation(&norot, &reference);
    assert!(
        r > 0.5,
        "halton-norot: lag-1 autocorrelation {r}, expected a pattern"
    );
    for kind in [
        SamplerKind::Halton,
        SamplerKind::Systematic,
        SamplerKind::Stratified,
        SamplerKind::Sobol,
    ] {
        let film = render_floor(sampler(kind, count, 1, CpMode::Point), size);
        let r = error_autocorrelation(&film, &reference);
        // Uncorrelated errors give r ≈ 0 with a standard error of 1/√pairs; the 48×36 film
        // has about 1700 neighbour pairs, so 0.15 is about 6 standard errors.
        assert!(
            r.abs() < 0.15,
            "{kind}: lag-1 autocorrelation {r}, expected about 0"
        );
    }
}

#[test]
fn plain_halton_is_biased_and_rotated_halton_is_not() {
    // A point 0.5 under a plane, dmax 1, ρ = step: W = (h/dmax)² = 0.25 exactly. Plain Halton's
    // four directions all have cos θ > 0.5, so every seed gives W = 0; with rotations the mean
    // over seeds is within 4 standard errors of 0.25.
    let (h, dmax) = (0.5f32, 1.0f32);
    let mesh = Arc::new(quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax));
    let b = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).expect("brute");
    let config = EstimatorConfig::new(Rho::Step, dmax).expect("config");
    let exact = 0.25;
    let points = replicates(Vec3::ZERO, Vec3::Z, 0, 4000);
    for count in [SampleCount::grid(2, 2), SampleCount::grid(4, 4)] {
        let plain = estimate(
            &b,
            &mesh,
            sampler(SamplerKind::Halton, count, 7, CpMode::None),
            config,
            &points,
        );
        let (mean, se) = mean_se(&plain);
        assert!(se < 1e-12, "plain Halton varies across points ({se})");
        assert!(
            (mean - exact).abs() > 0.03,
            "plain Halton {count}: {mean}, expected a bias"
        );
        for cp in [CpMode::Point, CpMode::Global] {
            let v: Vec<f64> = if cp == CpMode::Point {
                estimate(
                    &b,
                    &mesh,
                    sampler(SamplerKind::Halton, count, 7, cp),
                    config,
                    &points,
                )
            } else {
                // One offset per image: replicate over seeds instead of points.
                (0..1000)
                    .map(|seed| {
                        estimate(
                            &b,
                            &mesh,
                            sampler(SamplerKind::Halton, count, seed, cp),
                            config,
                            &points[..1],
                        )[0]
                    })
                    .collect()
            };
            let (mean, se) = mean_se(&v);
            assert!(
                // 1e-6: the f32 rounding left where the standard error is 0.
                (mean - exact).abs() <= SE_TOLERANCE * se + 1e-6,
                "halton {count} {cp:?}: {mean} ± {se}"
            );
        }
    }
}

#[test]
fn systematic_error_swings_with_geometry_stratified_is_even() {
    // Points on a floor at distances x from a tall wall, ρ = step, dmax = 1. A systematic
    // estimate counts the points of one shifted lattice inside the occluded region, so its
    // variance swings with the region's shape as x moves: the error is structured by the
    // geometry (the paper's figure 3). Stratified sampling spreads the same error evenly.
    // Measured by the spread (standard deviation over mean) of the variance profile; about
    // 0.8 for systematic and 0.3 for stratified here.
    let mesh = Arc::new(boxes(&[(
        Vec3::new(-0.1, 0.0, -3.0),
        Vec3::new(0.0, 3.0, 3.0),
    )]));
    let b = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).expect("brute");
    let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
    let count = SampleCount::grid(4, 4);
    let reps = 1500u64;
    let spread = |kind: SamplerKind| -> f64 {
        let profile: Vec<f64> = (0..60)
            .map(|k| {
                let x = 0.1 + 0.012 * k as f32;
                let pts = replicates(Vec3::new(x, 0.0, 0.0), Vec3::Y, k * reps, reps);
                let v = estimate(
                    &b,
                    &mesh,
                    sampler(kind, count, 3, CpMode::Point),
                    config,
                    &pts,
                );
                let (_, se) = mean_se(&v);
                se * se * reps as f64
            })
            .collect();
        let (mean, se) = mean_se(&profile);
        se * (profile.len() as f64).sqrt() / mean
    };
    let (sys, strat) = (
        spread(SamplerKind::Systematic),
        spread(SamplerKind::Stratified),
    );
    eprintln!("variance-profile spread: systematic {sys:.2}, stratified {strat:.2}");
    // Measured about 0.8 against 0.3 (above): 1.8× leaves room for the seeds' noise while
    // failing if systematic sampling loses its structure.
    assert!(sys > 1.8 * strat, "systematic {sys} vs stratified {strat}");
}

#[test]
fn extreme_counts_one_sample_non_square_and_huge() {
    // A point 0.5 under a plane, dmax 1, ρ = step: W = 0.25.
    let mesh = Arc::new(quad(Vec3::new(0.0, 0.0, 0.5), 1.1));
    let mesh_ref = mesh.clone();
    let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
    let exact = 0.25;
    let pts = replicates(Vec3::ZERO, Vec3::Z, 0, 3000);
    each_backend!(mesh, |b| {
        // Non-square grids for every kind, and plain counts for random, Halton and Sobol:
        // unbiased.
        for (kind, count) in [
            (SamplerKind::Random, SampleCount::grid(2, 7)),
            (SamplerKind::Halton, SampleCount::grid(7, 2)),
            (SamplerKind::Random, "5".parse().expect("count")),
            (SamplerKind::Halton, "13".parse().expect("count")),
            (SamplerKind::Sobol, "13".parse().expect("count")),
            (SamplerKind::Systematic, SampleCount::grid(5, 2)),
            (SamplerKind::Stratified, SampleCount::grid(1, 6)),
        ] {
            let v = estimate(
                &b,
                &mesh_ref,
                sampler(kind, count, 11, CpMode::Point),
                config,
                &pts,
            );
            let (mean, se) = mean_se(&v);
            assert!(
                // 1e-6: the f32 rounding left where the standard error is 0.
                (mean - exact).abs() <= SE_TOLERANCE * se + 1e-6,
                "{} {kind} {count}: {mean} ± {se}",
                b.name()
            );
        }
        // 256x256 = 65,536 samples at one point: within 4 binomial standard errors for random,
        // and far closer for the others.
        let one = &pts[..1];
        for kind in SamplerKind::ALL {
            let w = estimate(
                &b,
                &mesh_ref,
                sampler(kind, SampleCount::grid(256, 256), 1, CpMode::Point),
                config,
                one,
            )[0];
            let tol = if kind == SamplerKind::Random {
                4.0 * (exact * (1.0 - exact) / 65536.0f64).sqrt()
            } else {
                2e-3
            };
            assert!((w - exact).abs() <= tol, "{} {kind} 256x256: {w}", b.name());
        }
    });
}

#[test]
fn scaling_scene_and_dmax_together_leaves_w_unchanged() {
    // The floor-wall-block scene at 1e-3, 1 and 1e3, with the same seeds and point ids: the
    // directions are the same, so W differs only where a ray grazes an edge.
    let base = floor_wall_block();
    let points: Vec<SurfacePoint> = (0..200u64)
        .map(|i| {
            let (u, v) = ((i % 20) as f32 / 20.0, (i / 20) as f32 / 10.0);
            SurfacePoint {
                id: i,
                p: Vec3::new(0.02 + 1.2 * u, 0.0, -1.0 + 1.5 * v),
                n: Vec3::Y,
                leave_dir: Vec3::Y,
                own: Default::default(),
            }
        })
        .collect();
    let sc = sampler(
        SamplerKind::Stratified,
        SampleCount::grid(8, 8),
        4,
        CpMode::Point,
    );
    let at = |scale: f32| -> Vec<Vec<f64>> {
        let positions: Vec<Vec3> = (0..base.num_vertices() as u32)
            .map(|i| base.vertex(i) * scale)
            .collect();
        let mesh = Arc::new(TriangleMesh::new(positions, base.indices().to_vec(), None));
        let mesh_ref = mesh.clone();
        let pts: Vec<SurfacePoint> = points
            .iter()
            .map(|p| SurfacePoint {
                p: p.p * scale,
                ..*p
            })
            .collect();
        let config = EstimatorConfig::new(Rho::Sqrt, 0.6 * scale).expect("config");
        let mut out = Vec::new();
        each_backend!(mesh, |b| out
            .push(estimate(&b, &mesh_ref, sc, config, &pts)));
        out
    };
    let unit = at(1.0);
    for scale in [1e-3f32, 1e3] {
        for (k, (a, b)) in unit.iter().zip(at(scale)).enumerate() {
            let mean_diff =
                a.iter().zip(&b).map(|(x, y)| (x - y).abs()).sum::<f64>() / a.len() as f64;
            assert!(
                mean_diff < 1e-3,
                "backend {k} scale {scale}: mean |ΔW| = {mean_diff}"
            );
        }
    }
}
