//! Analytic scenes with closed-form obscurance, against every sampler and backend.
//!
//! A point at height h below an infinite plane, facing it, with a = h/dmax < 1 (for a ≥ 1,
//! W = 1). With cosine-weighted directions, c = cos θ has density 2c on [0, 1] and the hit is
//! at d = h/c, beyond dmax exactly when c < a, so W = a² + ∫_a^1 f(a/c) 2c dc with f the shape
//! of ρ on [0, 1):
//! - step:   W = a²
//! - linear: W = a² + 2a(1 − a) = 2a − a²
//! - sqrt:   W = a² + (4/3)(√a − a²)
//! - exp:K:  W = a² + (1 − a² − I)/(1 − e^(−K)), I = ∫_a^1 2c e^(−b/c) dc with b = Ka;
//!   integrating by parts twice, I = e^(−b) − a² e^(−K) − b J1, J1 = e^(−b) − a e^(−K) − b J0,
//!   J0 = E1(b) − E1(K) (E1 the exponential integral).
//!
//! The plane need only reach the distance sqrt(dmax² − h²) from the foot of the point, so a
//! square of half-size dmax is, for obscurance, an infinite plane.

use glam::Vec3;

use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::estimator::{Estimator, EstimatorConfig, Rho, SurfacePoint};
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::TriangleMesh;
use obscurance::with_sampler;

use crate::util::{SE_TOLERANCE, each_backend};
use crate::util::{icosphere, quad};

/// What an f32 estimate may differ from the exact value beyond its standard errors: the
/// rounding of the per-sample values and their sum (a few ulps of 1 over hundreds of
/// samples), which is all that is left where every ray agrees and the standard error is 0.
pub(crate) const ROUNDING: f64 = 1e-5;

/// The exponential integral E1(x) for x > 0 (series; accurate to ~1e-12 for x ≤ 10).
fn e1(x: f64) -> f64 {
    const EULER_GAMMA: f64 = 0.577_215_664_901_532_9;
    let mut sum = 0.0;
    let mut term = 1.0;
    for n in 1..200 {
        term *= -x / n as f64;
        sum += term / n as f64;
    }
    -EULER_GAMMA - x.ln() - sum
}

/// W for a point facing a parallel plane at height h.
pub(crate) fn plane_exact(rho: Rho, h: f64, dmax: f64) -> f64 {
    let a = h / dmax;
    if a >= 1.0 {
        return 1.0;
    }
    match rho {
        Rho::Step => a * a,
        Rho::Linear => 2.0 * a - a * a,
        Rho::Sqrt => a * a + 4.0 / 3.0 * (a.sqrt() - a * a),
        Rho::Exp { k } => {
            let k = f64::from(k);
            let b = k * a;
            let j0 = e1(b) - e1(k);
            let j1 = (-b).exp() - a * (-k).exp() - b * j0;
            let i = (-b).exp() - a * a * (-k).exp() - b * j1;
            a * a + (1.0 - a * a - i) / (1.0 - (-k).exp())
        }
    }
}

/// The same integral by Simpson's rule in c, split at the kink c = a, as a check of the
/// closed forms.
fn plane_quadrature(rho: Rho, h: f64, dmax: f64) -> f64 {
    let f = |c: f64| {
        let d = if c > 0.0 { h / c } else { f64::INFINITY };
        f64::from(rho.eval(d as f32, dmax as f32)) * 2.0 * c
    };
    let simpson = |lo: f64, hi: f64| {
        let n = 100_000;
        let step = (hi - lo) / n as f64;
        let mut s = f(lo) + f(hi - 1e-12 * step);
        for i in 1..n {
            s += f(lo + i as f64 * step) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * step / 3.0
    };
    let a = (h / dmax).min(1.0);
    simpson(0.0, a)
        + if a < 1.0 {
            simpson(a * (1.0 + 1e-6), 1.0)
        } else {
            0.0
        }
}

/// Mean and standard error of the estimate at `point` over `runs` seeds.
#[allow(clippy::too_many_arguments)]
pub(crate) fn estimate_over_seeds<B: RayBackend>(
    backend: &B,
    mesh: &TriangleMesh,
    kind: SamplerKind,
    count: SampleCount,
    cp: CpMode,
    config: EstimatorConfig,
    point: SurfacePoint,
    runs: u64,
) -> (f64, f64) {
    let values: Vec<f64> = (0..runs)
        .map(|seed| {
            let sampler = SamplerConfig {
                kind,
                count,
                seed,
                cp,
            };
            with_sampler!(sampler, |s| {
                let mut e = Estimator::new(backend, &s, config, mesh.spawn_rule());
                f64::from(e.estimate(&point))
            })
        })
        .collect();
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

pub(crate) const RHOS: [Rho; 4] = [Rho::Step, Rho::Linear, Rho::Sqrt, Rho::Exp { k: 3.0 }];

#[test]
fn closed_forms_match_quadrature() {
    for rho in RHOS {
        for (h, dmax) in [(0.3, 1.0), (0.05, 1.0), (0.9, 1.0), (1.0, 0.7)] {
            let exact = plane_exact(rho, h, dmax);
            let quad = plane_quadrature(rho, h, dmax);
            assert!(
                (exact - quad).abs() < 2e-6,
                "{rho} h={h}: {exact} vs {quad}"
            );
        }
    }
}

/// A point at height h under a plane (the plane at z = h, the point at the origin facing +z),
/// scaled by `scale`.
pub(crate) fn plane_case(h: f32, dmax: f32, scale: f32) -> (TriangleMesh, SurfacePoint) {
    let mesh = quad(Vec3::new(0.0, 0.0, h) * scale, 1.05 * dmax * scale);
    let point = SurfacePoint {
        id: 0,
        p: Vec3::ZERO,
        n: Vec3::Z,
        leave_dir: Vec3::Z,
        own: Default::default(),
    };
    (mesh, point)
}

#[test]
fn point_facing_a_plane_every_rho_sampler_and_backend() {
    let (h, dmax) = (0.35f32, 1.0f32);
    let (mesh, point) = plane_case(h, dmax, 1.0);
    let mesh_copy = mesh.clone();
    each_backend!(mesh, |b| {
        for rho in RHOS {
            let exact = plane_exact(rho, f64::from(h), f64::from(dmax));
            let config = EstimatorConfig::new(rho, dmax).expect("config");
            for kind in SamplerKind::ALL {
                let count = SampleCount::grid(4, 4);
                let (mean, se) = estimate_over_seeds(
                    &b,
                    &mesh_copy,
                    kind,
                    count,
                    CpMode::Point,
                    config,
                    point,
                    400,
                );
                eprintln!(
                    "plane h={h} dmax={dmax} {:6} {rho:8} {kind:10} mean {mean:.6} se {se:.6} exact {exact:.6} z {:+.2}",
                    b.name(),
                    (mean - exact) / se.max(1e-12)
                );
                assert!(
                    (mean - exact).abs() <= SE_TOLERANCE * se + ROUNDING,
                    "{} {rho} {kind}: {mean} ± {se}, exact {exact}",
                    b.name()
                );
            }
        }
    });
}

#[test]
fn estimates_are_unbiased_over_many_seeds_at_1x1_and_odd_counts() {
    // One sample per point and counts that are not squares: the estimator stays unbiased.
    let (h, dmax) = (0.5f32, 1.0f32);
    let (mesh, point) = plane_case(h, dmax, 1.0);
    let b = BruteForceBackend::new(std::sync::Arc::new(mesh.clone()), &BackendConfig::default())
        .expect("brute");
    let config = EstimatorConfig::new(Rho::Linear, dmax).expect("config");
    let exact = plane_exact(Rho::Linear, f64::from(h), f64::from(dmax));
    for (kind, count) in [
        (SamplerKind::Random, SampleCount::grid(1, 1)),
        (SamplerKind::Halton, SampleCount::grid(1, 1)),
        (SamplerKind::Systematic, SampleCount::grid(1, 1)),
        (SamplerKind::Stratified, SampleCount::grid(3, 2)),
        (SamplerKind::Random, "7".parse().expect("count")),
        (SamplerKind::Halton, "7".parse().expect("count")),
        (SamplerKind::Sobol, SampleCount::grid(1, 1)),
        (SamplerKind::Sobol, "7".parse().expect("count")),
    ] {
        for cp in [CpMode::Point, CpMode::Global] {
            let (mean, se) = estimate_over_seeds(&b, &mesh, kind, count, cp, config, point, 2000);
            assert!(
                (mean - exact).abs() <= SE_TOLERANCE * se + ROUNDING,
                "{kind} {count} {cp:?}: {mean} ± {se}, exact {exact}"
            );
        }
    }
}

#[test]
fn plane_result_is_scale_invariant() {
    let (h, dmax) = (0.35f32, 1.0f32);
    let exact = plane_exact(Rho::Sqrt, f64::from(h), f64::from(dmax));
    for scale in [1e-3f32, 1.0, 1e3] {
        let (mesh, point) = plane_case(h, dmax, scale);
        let mesh_copy = mesh.clone();
        let config = EstimatorConfig::new(Rho::Sqrt, dmax * scale).expect("config");
        each_backend!(mesh, |b| {
            let (mean, se) = estimate_over_seeds(
                &b,
                &mesh_copy,
                SamplerKind::Stratified,
                SampleCount::grid(4, 4),
                CpMode::Point,
                config,
                point,
                300,
            );
            assert!(
                (mean - exact).abs() <= SE_TOLERANCE * se + ROUNDING,
                "{} scale {scale}: {mean} ± {se}, exact {exact}",
                b.name()
            );
        });
    }
}

#[test]
fn point_on_an_open_plane_sees_nothing() {
    // The point lies on the plane itself, facing away from nothing: every ray escapes.
    let mesh = quad(Vec3::ZERO, 2.0);
    let mesh_copy = mesh.clone();
    let point = SurfacePoint {
        id: 3,
        p: Vec3::new(0.1, -0.2, 0.0),
        n: Vec3::Z,
        leave_dir: Vec3::Z,
        own: Default::default(),
    };
    each_backend!(mesh, |b| {
        for kind in SamplerKind::ALL {
            for rho in RHOS {
                let config = EstimatorConfig::new(rho, 10.0).expect("config");
                let (mean, _) = estimate_over_seeds(
                    &b,
                    &mesh_copy,
                    kind,
                    SampleCount::grid(6, 6),
                    CpMode::Point,
                    config,
                    point,
                    5,
                );
                assert_eq!(mean, 1.0, "{} {kind} {rho}", b.name());
            }
        }
    });
}

#[test]
fn centre_of_a_closed_sphere_sees_rho_of_r() {
    // Every ray hits the tessellated sphere at a distance between its inradius (the nearest
    // facet plane) and R, so W lies in [ρ(r_in), ρ(R)] exactly, whatever the sampler.
    let r = 2.0f32;
    let mesh = icosphere(r, 4);
    let r_in = (0..mesh.num_triangles() as u32)
        .map(|t| mesh.face_normal(t).dot(mesh.triangle(t)[0]).abs())
        .fold(f32::INFINITY, f32::min);
    // Level 4 has facets about 4° across, so the inradius is about 0.9992 R; 0.99 R checks
    // that the mesh is the fine sphere.
    assert!(r_in > 0.99 * r);
    let mesh_copy = mesh.clone();
    let point = SurfacePoint {
        id: 0,
        p: Vec3::ZERO,
        n: Vec3::new(0.3, -0.5, 0.8).normalize(),
        leave_dir: Vec3::new(0.3, -0.5, 0.8).normalize(),
        own: Default::default(),
    };
    each_backend!(mesh, |b| {
        for rho in [Rho::Linear, Rho::Sqrt, Rho::Exp { k: 3.0 }] {
            let dmax = 3.0;
            let config = EstimatorConfig::new(rho, dmax).expect("config");
            let (lo, hi) = (rho.eval(r_in, dmax) - 1e-6, rho.eval(r, dmax) + 1e-6);
            for kind in SamplerKind::ALL {
                let (mean, _) = estimate_over_seeds(
                    &b,
                    &mesh_copy,
                    kind,
                    SampleCount::grid(5, 5),
                    CpMode::Point,
                    config,
                    point,
                    4,
                );
                let mean = mean as f32;
                assert!(
                    lo <= mean && mean <= hi,
                    "{} {rho} {kind}: {mean} not in [{lo}, {hi}]",
                    b.name()
                );
            }
        }
    });
}

/// An icosphere of radius `r` and the point at the centroid of its facet 0, facing the centre.
pub(crate) fn sphere_inner_point(r: f32) -> (TriangleMesh, SurfacePoint) {
    let mesh = icosphere(r, 5);
    let [a, b, c] = mesh.triangle(0);
    let p = (a + b + c) / 3.0;
    let n = -mesh.face_normal(0) * mesh.face_normal(0).dot(p).signum();
    let point = SurfacePoint {
        id: 0,
        p,
        n,
        leave_dir: n,
        own: Default::default(),
    };
    (mesh, point)
}

#[test]
fn inside_a_sphere_ambient_occlusion_is_one_minus_dmax_over_2r_squared() {
    // From a point on the inner surface facing the centre, the chord at angle θ is 2R cos θ:
    // the ray escapes ρ = step exactly when cos θ ≥ dmax / 2R, which has probability
    // 1 − (dmax/2R)² under cosine sampling.
    let r = 1.0f32;
    let (mesh, point) = sphere_inner_point(r);
    let mesh_copy = mesh.clone();
    each_backend!(mesh, |b| {
        if b.name() == "brute" {
            return;
        }
        for dmax in [0.5f32, 1.2, 1.9] {
            let exact = 1.0 - f64::from(dmax / (2.0 * r)).powi(2);
            let config = EstimatorConfig::new(Rho::Step, dmax).expect("config");
            for kind in SamplerKind::ALL {
                let (mean, se) = estimate_over_seeds(
                    &b,
                    &mesh_copy,
                    kind,
                    SampleCount::grid(4, 4),
                    CpMode::Point,
                    config,
                    point,
                    600,
                );
                // The tessellation moves chord ends by at most the facets' sag (~1e-3 R).
                assert!(
                    (mean - exact).abs() <= SE_TOLERANCE * se + 2e-3,
                    "{} dmax {dmax} {kind}: {mean} ± {se}, exact {exact}",
                    b.name()
                );
            }
        }
    });
}

#[test]
fn a_wall_a_thousandth_away_is_seen() {
    // The spawn offset scales with the coordinates, so a point 1e-3 below a plane still sees
    // it: W(step) = (h/dmax)² = 1e-6 for h = 1e-3, dmax = 1 — that is, almost fully occluded,
    // even when the whole setup sits far from the origin.
    for offset in [Vec3::ZERO, Vec3::new(40.0, -30.0, 20.0)] {
        let h = 1e-3f32;
        let mesh = quad(offset + Vec3::new(0.0, 0.0, h), 1.05);
        let mesh_copy = mesh.clone();
        let point = SurfacePoint {
            id: 0,
            p: offset,
            n: Vec3::Z,
            leave_dir: Vec3::Z,
            own: Default::default(),
        };
        each_backend!(mesh, |b| {
            let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
            let (mean, _) = estimate_over_seeds(
                &b,
                &mesh_copy,
                SamplerKind::Stratified,
                SampleCount::grid(8, 8),
                CpMode::Point,
                config,
                point,
                20,
            );
            // The exact W is 1e-6: 0.01 fails when more than 1% of the 8×8×20 rays slip
            // through the wall.
            assert!(mean < 0.01, "{} at {offset}: {mean}", b.name());
        });
    }
}
