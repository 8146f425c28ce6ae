//! Adaptive sampling ([`obscurance::estimator::adaptive`]) on scenes with known obscurance:
//! its intervals cover, its points stop where nothing varies, and its bits depend on nothing
//! but each point's own samples.

use glam::Vec3;

use obscurance::backend::RayBackend;
use obscurance::estimator::{
    AdaptiveConfig, AdaptiveEstimate, AdaptiveSchedule, Estimator, EstimatorConfig, Rho,
    SurfacePoint,
};
use obscurance::sampling::{CpMode, HemisphereSampler, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::TriangleMesh;
use obscurance::with_sampler;

use crate::util::{each_backend, quad, random_soup};

/// `n` points at the origin facing +z, each its own id (so its own randomisation).
fn points(n: u64) -> Vec<SurfacePoint> {
    (0..n)
        .map(|id| SurfacePoint {
            id,
            p: Vec3::ZERO,
            n: Vec3::Z,
            leave_dir: Vec3::Z,
            own: Default::default(),
        })
        .collect()
}

fn sampler_config(kind: SamplerKind, seed: u64) -> SamplerConfig {
    SamplerConfig {
        kind,
        count: SampleCount::grid(2, 2),
        seed,
        cp: CpMode::Point,
    }
}

/// Every point's adaptive estimate with `kind`, in one batch.
fn adaptive<B: RayBackend>(
    b: &B,
    mesh: &TriangleMesh,
    kind: SamplerKind,
    config: EstimatorConfig,
    adaptive: &AdaptiveConfig,
    points: &[SurfacePoint],
) -> Vec<AdaptiveEstimate> {
    with_sampler!(sampler_config(kind, 3), |s| {
        let schedule = AdaptiveSchedule::new(adaptive, s.structure()).expect("schedule");
        let mut e = Estimator::new(b, &s, config, mesh.spawn_rule());
        let mut out = vec![AdaptiveEstimate::default(); points.len()];
        e.estimate_batch_adaptive(points, &schedule, &mut out);
        out
    })
}

/// A point under a plane at a = h/dmax = 0.4 with ρ = sqrt has W = a² + (4/3)(√a − a²): at
/// every target, at least 95% of 2000 independently randomised points (less 3 standard errors
/// of a binomial fraction) lie within the target of it, and within their own interval; and
/// the points stop before the maximum.
#[test]
fn intervals_cover_under_a_plane() {
    let (h, dmax) = (0.4f32, 1.0f32);
    let a = f64::from(h / dmax);
    let exact = a * a + 4.0 / 3.0 * (a.sqrt() - a * a);
    let mesh = quad(Vec3::new(0.0, 0.0, h), 1.05 * dmax);
    let config = EstimatorConfig::new(Rho::Sqrt, dmax).expect("config");
    let pts = points(2000);
    let floor = 0.95 - 3.0 * (0.95f64 * 0.05 / 2000.0).sqrt();
    let mesh_copy = mesh.clone();
    each_backend!(mesh, |b| {
        for kind in SamplerKind::ALL {
            for target in [0.05f32, 0.02] {
                let mut adaptive_config = AdaptiveConfig::new(target).expect("adaptive");
                adaptive_config.max_samples = 4096;
                let out = adaptive(&b, &mesh_copy, kind, config, &adaptive_config, &pts);
                let n = out.len() as f64;
                let err = |e: &AdaptiveEstimate| (f64::from(e.value) - exact).abs();
                let within_target =
                    out.iter().filter(|e| err(e) <= f64::from(target)).count() as f64 / n;
                let within_interval = out
                    .iter()
                    .filter(|e| err(e) <= f64::from(e.half_width))
                    .count() as f64
                    / n;
                let mean_samples = out.iter().map(|e| f64::from(e.samples)).sum::<f64>() / n;
                assert!(
                    within_target >= floor && within_interval >= floor,
                    "{kind} at {target}: {within_target} within the target, {within_interval} within the interval"
                );
                assert!(mean_samples < 4096.0, "{kind} at {target}: {mean_samples}");
                assert!(
                    out.iter()
                        .all(|e| e.half_width <= target || e.samples == 4096)
                );
            }
        }
    });
}

/// Where every ray misses (nothing within dmax), every sample is 1 and the spread is 0, so a
/// point stops at the first round whose unseen-share bound ln(1/(1 − C))/N is within the
/// target, which is where the schedule puts its first check: 16 samples would be trusted
/// otherwise.
#[test]
fn open_points_stop_at_the_unseen_share_bound() {
    let mesh = quad(Vec3::new(0.0, 0.0, -1.0), 1.0);
    let config = EstimatorConfig::new(Rho::Sqrt, 1.0).expect("config");
    let target = 0.02f32;
    let unseen = -(1.0f64 - 0.95).ln();
    let pts = points(20);
    let mesh_copy = mesh.clone();
    each_backend!(mesh, |b| {
        for kind in SamplerKind::ALL {
            let adaptive_config = AdaptiveConfig::new(target).expect("adaptive");
            let schedule = with_sampler!(sampler_config(kind, 3), |s| {
                AdaptiveSchedule::new(&adaptive_config, s.structure()).expect("schedule")
            });
            let want = schedule
                .round_samples()
                .find(|&n| unseen / f64::from(n) <= f64::from(target))
                .expect("a round meets the bound");
            assert_eq!(want, schedule.min_samples(), "{kind}");
            assert!(want >= 150, "{kind}: {want}");
            for e in adaptive(&b, &mesh_copy, kind, config, &adaptive_config, &pts) {
                assert_eq!(e.value, 1.0, "{kind}");
                assert_eq!(e.samples, want, "{kind}");
                assert!((f64::from(e.half_width) - unseen / f64::from(want)).abs() < 1e-6);
            }
        }
    });
}

/// A point's estimate is the same bits whether it is estimated alone or among others that
/// stop at other rounds, whatever the backend.
#[test]
fn estimates_depend_on_their_own_samples_only() {
    // Points along a line through a soup of triangles, so that they see more or less clutter
    // and stop at different rounds.
    let mesh = random_soup(60, 5, 1.0);
    let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
    let pts: Vec<SurfacePoint> = (0..40u64)
        .map(|id| SurfacePoint {
            id,
            p: Vec3::new(0.0, 0.0, -1.6 + id as f32 * 0.08),
            n: Vec3::Z,
            leave_dir: Vec3::Z,
            own: Default::default(),
        })
        .collect();
    let mesh_copy = mesh.clone();
    each_backend!(mesh, |b| {
        for kind in SamplerKind::ALL {
            let adaptive_config = AdaptiveConfig::new(0.04).expect("adaptive");
            let together = adaptive(&b, &mesh_copy, kind, config, &adaptive_config, &pts);
            let rounds: std::collections::HashSet<u32> =
                together.iter().map(|e| e.samples).collect();
            assert!(
                rounds.len() >= 2,
                "{kind}: every point stopped at the same round"
            );
            for (p, t) in pts.iter().zip(&together).rev() {
                let alone = adaptive(&b, &mesh_copy, kind, config, &adaptive_config, &[*p]);
                assert_eq!(alone[0], *t, "{kind}: point {}", p.id);
            }
        }
    });
}
