//! Analytic tests of the direction options: distribution, weight, spread, min distance and
//! bent normals, on every backend.
//!
//! A point at the origin facing +z under the plane z = h, ρ = step with dmax: a direction at
//! c = cos θ hits at d = h/c, which occludes when D < h/c < dmax (D the min distance), that is
//! for c in (a, b) with a = h/dmax and b = h/D (b = ∞ without D). Over the cone c ∈ [c0, 1]
//! (c0 = cos of the spread), with the occluded part (lo, hi) = (max(a, c0), min(b, 1)):
//! - cosine weight: W = 1 − (hi² − lo²) / (1 − c0²)
//! - no weight:     W = 1 − (hi − lo) / (1 − c0)
//!
//! With ρ = linear and D, a hit at c in (a, b) gives ρ = h/(c·dmax) = a/c, so over the
//! hemisphere W = 1 − (b² − a²) + 2a(b − a).

use glam::{DVec3, Vec3};

use obscurance::backend::RayBackend;
use obscurance::estimator::{
    Distribution, Estimator, EstimatorConfig, QueryMode, Rho, SurfacePoint, Weight,
};
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::TriangleMesh;
use obscurance::with_sampler;

use crate::util::{SE_TOLERANCE, each_backend, quad};

/// Independent estimates at one position (points with different ids).
const POINTS: u64 = 3000;

/// The point at the origin facing +z, with id `id`.
fn point(id: u64) -> SurfacePoint {
    SurfacePoint {
        id,
        p: Vec3::ZERO,
        n: Vec3::Z,
        leave_dir: Vec3::Z,
        own: Default::default(),
    }
}

/// The mean, its standard error and the variance of one estimate, over [`POINTS`] points at
/// the origin, each with `spp` random samples.
fn stats<B: RayBackend>(
    b: &B,
    mesh: &TriangleMesh,
    config: EstimatorConfig,
    spp: u32,
) -> (f64, f64, f64) {
    let sampler = SamplerConfig {
        kind: SamplerKind::Random,
        count: SampleCount::grid(spp, 1),
        seed: 11,
        cp: CpMode::Point,
    };
    let points: Vec<SurfacePoint> = (0..POINTS).map(point).collect();
    let mut out = vec![0.0f32; points.len()];
    with_sampler!(sampler, |s| {
        let mut e = Estimator::new(b, &s, config, mesh.spawn_rule());
        e.estimate_batch(&points, &mut out);
    });
    let n = out.len() as f64;
    let mean = out.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let var = out
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0);
    (mean, (var / n).sqrt(), var)
}

/// W for ρ = step under the plane (module docs).
pub(crate) fn step_exact(
    h: f64,
    dmax: f64,
    min_distance: f64,
    spread_degrees: f64,
    weight: Weight,
) -> f64 {
    let c0 = if spread_degrees >= 90.0 {
        0.0
    } else {
        spread_degrees.to_radians().cos()
    };
    let a = h / dmax;
    let b = if min_distance > 0.0 {
        h / min_distance
    } else {
        f64::INFINITY
    };
    let (lo, hi) = (a.max(c0), b.min(1.0));
    let occluded = if hi > lo {
        match weight {
            Weight::Cosine => (hi * hi - lo * lo) / (1.0 - c0 * c0),
            Weight::Unweighted => (hi - lo) / (1.0 - c0),
        }
    } else {
        0.0
    };
    1.0 - occluded
}

fn config(rho: Rho, dmax: f32, d: Distribution, w: Weight) -> EstimatorConfig {
    EstimatorConfig::new(rho, dmax)
        .and_then(|c| c.with_distribution(d, w))
        .expect("config")
}

fn assert_near(what: &str, mean: f64, se: f64, exact: f64) {
    eprintln!("{what}: {mean:.5} ± {se:.5}, exact {exact:.5}");
    assert!(
        (mean - exact).abs() <= SE_TOLERANCE * se + 1e-5,
        "{what}: {mean} ± {se}, exact {exact}"
    );
}

#[test]
fn uniform_directions_estimate_the_cosine_weighted_value_with_their_own_variance() {
    // a = 1/2: W = a² either way; one sample's variance is a²(1 − a²) when cosine-distributed
    // and E[(2c)² 1(c<a)] − a⁴ = 4a³/3 − a⁴ when uniform with the 2 cos θ weight. The mean
    // fails without the weight (it would be a) and the variance without the uniform warp.
    let (h, dmax, spp) = (0.5f32, 1.0f32, 16u32);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax);
    let copy = mesh.clone();
    let a = f64::from(h / dmax);
    each_backend!(mesh, |b| {
        for (d, var1) in [
            (Distribution::Cosine, a * a * (1.0 - a * a)),
            (Distribution::Uniform, 4.0 * a.powi(3) / 3.0 - a.powi(4)),
        ] {
            let c = config(Rho::Step, dmax, d, Weight::Cosine);
            let (mean, se, var) = stats(&b, &copy, c, spp);
            assert_near(&format!("{} {d}", b.name()), mean, se, a * a);
            let want = var1 / f64::from(spp);
            assert!(
                (var / want - 1.0).abs() < 0.12,
                "{} {d}: variance {var}, expected {want}",
                b.name()
            );
        }
    });
}

#[test]
fn weight_none_is_the_plain_mean_over_the_hemisphere() {
    // Unweighted, the occluded fraction of solid angle is 1 − a: W = a, not a².
    let (h, dmax) = (0.5f32, 1.0f32);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax);
    let copy = mesh.clone();
    let exact = step_exact(f64::from(h), f64::from(dmax), 0.0, 90.0, Weight::Unweighted);
    assert!((exact - 0.5).abs() < 1e-12);
    each_backend!(mesh, |b| {
        let c = config(Rho::Step, dmax, Distribution::Uniform, Weight::Unweighted);
        let (mean, se, _) = stats(&b, &copy, c, 16);
        assert_near(&format!("{} none", b.name()), mean, se, exact);
    });
}

#[test]
fn spread_restricts_and_renormalises_over_the_cone() {
    // A 60° cone (c0 = 1/2) under a plane with a = 0.7: cosine W = 1 − 0.51/0.75 = 0.32 (0.49
    // over the hemisphere), unweighted W = 1 − 0.3/0.5 = 0.4 (0.7 over the hemisphere).
    let (h, dmax, spread) = (0.7f32, 1.0f32, 60.0f32);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax);
    let copy = mesh.clone();
    each_backend!(mesh, |b| {
        for (d, w) in [
            (Distribution::Cosine, Weight::Cosine),
            (Distribution::Uniform, Weight::Cosine),
            (Distribution::Uniform, Weight::Unweighted),
        ] {
            let exact = step_exact(f64::from(h), 1.0, 0.0, f64::from(spread), w);
            let c = config(Rho::Step, dmax, d, w)
                .with_spread(spread)
                .expect("spread");
            let (mean, se, _) = stats(&b, &copy, c, 16);
            assert_near(&format!("{} {d} {w} 60°", b.name()), mean, se, exact);
        }
    });
}

#[test]
fn min_distance_ignores_near_hits_in_every_query_mode() {
    // h = 0.3, D = 0.5: hits occlude for c in (0.3, 0.6). Step: W = 1 − 0.27 = 0.73 (0.09
    // without D); linear: W = 0.73 + 2·0.3·0.3 = 0.91, which needs distances measured from the
    // point, not from where the ray starts.
    let (h, dmax, near) = (0.3f32, 1.0f32, 0.5f32);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax);
    let copy = mesh.clone();
    let (a, bb) = (f64::from(h / dmax), f64::from(h / near));
    let linear = 1.0 - (bb * bb - a * a) + 2.0 * a * (bb - a);
    let step = step_exact(
        f64::from(h),
        f64::from(dmax),
        f64::from(near),
        90.0,
        Weight::Cosine,
    );
    each_backend!(mesh, |b| {
        for (rho, exact) in [(Rho::Step, step), (Rho::Linear, linear)] {
            for mode in QueryMode::ALL {
                let c = config(rho, dmax, Distribution::Cosine, Weight::Cosine)
                    .with_min_distance(near)
                    .expect("min distance")
                    .with_queries(mode);
                let (mean, se, _) = stats(&b, &copy, c, 16);
                assert_near(
                    &format!("{} {rho} {mode} D={near}", b.name()),
                    mean,
                    se,
                    exact,
                );
            }
        }
    });
}

#[test]
fn bent_normals_tilt_away_from_a_half_plane() {
    // The plane z = h over x > 0 only, ρ = step, a = h/dmax. Directions with x < 0 all escape;
    // those with x > 0 escape where c < a. ∫ρ ω cos θ dω is then
    // (−2s³/3, 0, π(1 + a³)/3) with s = √(1 − a²): the bent normal leans towards −x.
    let (h, dmax) = (0.5f32, 1.0f32);
    let l = 1.05 * dmax;
    let mesh = TriangleMesh::new(
        vec![
            Vec3::new(0.0, -l, h),
            Vec3::new(l, -l, h),
            Vec3::new(l, l, h),
            Vec3::new(0.0, l, h),
        ],
        vec![[0, 1, 2], [0, 2, 3]],
        None,
    );
    let copy = mesh.clone();
    let a = f64::from(h / dmax);
    let s = (1.0 - a * a).sqrt();
    let exact = DVec3::new(
        -2.0 * s.powi(3) / 3.0,
        0.0,
        std::f64::consts::PI * (1.0 + a * a * a) / 3.0,
    )
    .normalize();
    each_backend!(mesh, |b| {
        for d in Distribution::ALL {
            let c = config(Rho::Step, dmax, d, Weight::Cosine);
            // 512² samples: more than one batch holds, so the split path is checked too.
            let sampler = SamplerConfig {
                kind: SamplerKind::Stratified,
                count: SampleCount::grid(512, 512),
                seed: 3,
                cp: CpMode::Point,
            };
            with_sampler!(sampler, |smp| {
                let mut e = Estimator::new(&b, &smp, c, copy.spawn_rule());
                let (mut w, mut bent) = ([0.0f32], [Vec3::ZERO]);
                e.estimate_batch_bent(&[point(0)], &mut w, &mut bent);
                let got = bent[0].as_dvec3();
                eprintln!("{} {d}: bent {got}, exact {exact}", b.name());
                assert!(got.x < -0.3 && got.z > 0.9, "{} {d}: {got}", b.name());
                assert!(
                    (got - exact).length() < 5e-3,
                    "{} {d}: {got} vs {exact}",
                    b.name()
                );
                assert!((got.length() - 1.0).abs() < 1e-6);
                assert_eq!(w[0].to_bits(), e.estimate(&point(0)).to_bits());
            });
        }
    });
}

#[test]
fn bent_normals_of_a_batch_are_each_points_own_and_the_normal_when_all_is_occluded() {
    let (h, dmax) = (0.2f32, 1.0f32);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 50.0);
    let copy = mesh.clone();
    each_backend!(mesh, |b| {
        let c = config(Rho::Sqrt, dmax, Distribution::Cosine, Weight::Cosine);
        let sampler = SamplerConfig {
            kind: SamplerKind::Halton,
            count: SampleCount::grid(4, 4),
            seed: 5,
            cp: CpMode::Point,
        };
        let points: Vec<SurfacePoint> = (0..300).map(point).collect();
        with_sampler!(sampler, |smp| {
            let mut e = Estimator::new(&b, &smp, c, copy.spawn_rule());
            let (mut w, mut bent) = (vec![0.0f32; 300], vec![Vec3::ZERO; 300]);
            e.estimate_batch_bent(&points, &mut w, &mut bent);
            let mut plain = vec![0.0f32; 300];
            e.estimate_batch(&points, &mut plain);
            for (k, p) in points.iter().enumerate() {
                let (mut w1, mut b1) = ([0.0f32], [Vec3::ZERO]);
                e.estimate_batch_bent(std::slice::from_ref(p), &mut w1, &mut b1);
                assert_eq!(w[k].to_bits(), plain[k].to_bits(), "point {k}");
                assert_eq!(w1[0].to_bits(), w[k].to_bits(), "point {k}");
                assert_eq!(
                    b1[0].to_array().map(f32::to_bits),
                    bent[k].to_array().map(f32::to_bits)
                );
            }
        });
        // Step ρ under a wide plane with dmax ≫ h: every sample is occluded, W = 0, and the
        // bent normal is the shading normal.
        let c = config(Rho::Step, 100.0, Distribution::Cosine, Weight::Cosine);
        with_sampler!(sampler, |smp| {
            let mut e = Estimator::new(&b, &smp, c, copy.spawn_rule());
            let (mut w, mut bent) = ([1.0f32], [Vec3::ZERO]);
            e.estimate_batch_bent(&[point(1)], &mut w, &mut bent);
            assert_eq!((w[0], bent[0]), (0.0, Vec3::Z), "{}", b.name());
        });
    });
}

#[test]
fn checked_options_refuse_bad_values() {
    let base = EstimatorConfig::new(Rho::Step, 2.0).expect("config");
    for bad in [0.0f32, -1.0, 90.5, f32::NAN] {
        let e = base.with_spread(bad).expect_err("refused").to_string();
        assert!(e.contains("must be in (0, 90] degrees"), "{e}");
    }
    for bad in [-0.1f32, 2.0, 3.0, f32::INFINITY, f32::NAN] {
        let e = base
            .with_min_distance(bad)
            .expect_err("refused")
            .to_string();
        assert!(e.contains("less than dmax (2)"), "{e}");
    }
    let e = base
        .with_distribution(Distribution::Cosine, Weight::Unweighted)
        .expect_err("refused")
        .to_string();
    assert!(e.contains("needs the uniform distribution"), "{e}");
    assert!(base.direction_options().is_empty());
    let all = base
        .with_distribution(Distribution::Uniform, Weight::Unweighted)
        .and_then(|c| c.with_spread(45.0))
        .and_then(|c| c.with_min_distance(0.25))
        .expect("options");
    let keys: Vec<&str> = all.direction_options().iter().map(|(k, _)| *k).collect();
    assert_eq!(keys, ["distribution", "weight", "spread", "min_distance"]);
}
