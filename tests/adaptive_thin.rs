//! Where adaptive stopping classically fails: a point whose first samples all miss a thin
//! occluder (a pole in front of a wall, the sky through a narrow slot) stops at its minimum
//! with a confident, wrong answer, and a dark point deep in a narrow box, whose rare bright
//! directions escape through the opening, stops too early. Each scene's points are estimated
//! adaptively, many times with independent randomisations, at two targets with every sampler,
//! and their coverage (the fraction within the target of a 65,536-sample stratified reference)
//! must hold at the confidence level, less 0.01 and 3 binomial standard errors.
//!
//! The default minimum of 16 samples holds there for every sampler but systematic, and only
//! because the interval's floor ln(1/(1 − C))/N already keeps every point from stopping
//! before about 3/ERR samples (without the floor coverage falls to 0.62–0.88). Systematic
//! sampling's grids alias with a slot (a grid's mean is either in the slit or not), so it
//! needs 256 samples before its first check and up to 4096; docs/study.md has the numbers.

use glam::Vec3;

use obscurance::backend::RayBackend;
use obscurance::estimator::{
    AdaptiveConfig, AdaptiveEstimate, AdaptiveSchedule, Estimator, EstimatorConfig, Rho,
    SurfacePoint,
};
use obscurance::sampling::{CpMode, HemisphereSampler, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::TriangleMesh;
use obscurance::with_sampler;

use crate::util::{boxes, each_backend};

/// Independent randomisations (point ids) of each scene point.
const REPEATS: u64 = 400;

/// A slab under z = 0, the wall (or floor) every scene stands on.
fn slab() -> (Vec3, Vec3) {
    (Vec3::new(-1.0, -1.0, -0.02), Vec3::new(1.0, 1.0, 0.0))
}

/// A 1 cm square pole 5 cm in front of the wall, along y; points on the wall under it, 2 cm
/// and 5 cm to its side.
fn pole() -> (TriangleMesh, Vec<Vec3>) {
    let pole = (Vec3::new(-0.005, -1.0, 0.05), Vec3::new(0.005, 1.0, 0.06));
    let points = vec![
        Vec3::ZERO,
        Vec3::new(0.02, 0.0, 0.0),
        Vec3::new(0.05, 0.0, 0.0),
    ];
    (boxes(&[slab(), pole]), points)
}

/// Two 3 cm high blocks 6 mm apart; points on the floor of the slot between them.
fn slot() -> (TriangleMesh, Vec<Vec3>) {
    let a = (Vec3::new(-0.3, -1.0, 0.0), Vec3::new(-0.003, 1.0, 0.03));
    let b = (Vec3::new(0.003, -1.0, 0.0), Vec3::new(0.3, 1.0, 0.03));
    let points = vec![Vec3::ZERO, Vec3::new(0.002, 0.0, 0.0)];
    (boxes(&[slab(), a, b]), points)
}

/// A 4 cm square well 8 cm deep, open at the top; points on its floor, at the centre and near
/// a corner.
fn well() -> (TriangleMesh, Vec<Vec3>) {
    let (h, i, o) = (0.08, 0.02, 0.03);
    let walls = [
        (Vec3::new(-o, -o, 0.0), Vec3::new(-i, o, h)),
        (Vec3::new(i, -o, 0.0), Vec3::new(o, o, h)),
        (Vec3::new(-i, -o, 0.0), Vec3::new(i, -i, h)),
        (Vec3::new(-i, i, 0.0), Vec3::new(i, o, h)),
    ];
    let points = vec![Vec3::ZERO, Vec3::new(0.015, 0.015, 0.0)];
    let mut all = vec![slab()];
    all.extend(walls);
    (boxes(&all), points)
}

/// `REPEATS` copies of each point facing +z, each copy its own id (its own randomisation).
fn surface_points(at: &[Vec3]) -> Vec<SurfacePoint> {
    at.iter()
        .enumerate()
        .flat_map(|(k, &p)| {
            (0..REPEATS).map(move |r| SurfacePoint {
                id: k as u64 * REPEATS + r,
                p,
                n: Vec3::Z,
                leave_dir: Vec3::Z,
                own: Default::default(),
            })
        })
        .collect()
}

/// The configuration each sampler is held to: the defaults, except that systematic sampling
/// takes at least 256 samples and up to 4096.
fn config_for(kind: SamplerKind, target: f32) -> AdaptiveConfig {
    let mut config = AdaptiveConfig::new(target).expect("adaptive");
    if kind == SamplerKind::Systematic {
        config.min_samples = 256;
        config.max_samples = 4096;
    }
    config
}

/// The sampler of an adaptive run: 4x4 grids per round for the grid samplers (the study's
/// default), a table of every sample a replicate can take for Halton.
fn sampler(kind: SamplerKind, config: &AdaptiveConfig) -> SamplerConfig {
    let count = if kind.needs_grid() {
        SampleCount::grid(4, 4)
    } else {
        SampleCount::grid(config.max_samples, 1)
    };
    SamplerConfig {
        kind,
        count,
        seed: 11,
        cp: CpMode::Point,
    }
}

/// Each point's value from 65,536 stratified samples.
fn reference<B: RayBackend>(
    b: &B,
    mesh: &TriangleMesh,
    config: EstimatorConfig,
    at: &[Vec3],
) -> Vec<f64> {
    let pts: Vec<SurfacePoint> = surface_points(at)
        .into_iter()
        .step_by(REPEATS as usize)
        .collect();
    let sc = SamplerConfig {
        kind: SamplerKind::Stratified,
        count: SampleCount::grid(256, 256),
        seed: 0x5eed,
        cp: CpMode::Point,
    };
    with_sampler!(sc, |s| {
        let mut e = Estimator::new(b, &s, config, mesh.spawn_rule());
        let mut out = vec![0.0f32; pts.len()];
        e.estimate_batch(&pts, &mut out);
        out.into_iter().map(f64::from).collect()
    })
}

/// Coverage of one scene with one sampler at one configuration.
#[derive(Debug)]
struct Coverage {
    /// Fraction of estimates within the target of the reference.
    within_target: f64,
    /// Fraction within their own half-width.
    within_half_width: f64,
    /// Mean samples.
    mean_samples: f64,
    /// Estimates.
    n: usize,
}

fn coverage<B: RayBackend>(
    b: &B,
    mesh: &TriangleMesh,
    config: EstimatorConfig,
    at: &[Vec3],
    exact: &[f64],
    kind: SamplerKind,
    adaptive: &AdaptiveConfig,
) -> Coverage {
    let pts = surface_points(at);
    let out = with_sampler!(sampler(kind, adaptive), |s| {
        let schedule = AdaptiveSchedule::new(adaptive, s.structure()).expect("schedule");
        let mut e = Estimator::new(b, &s, config, mesh.spawn_rule());
        let mut out = vec![AdaptiveEstimate::default(); pts.len()];
        e.estimate_batch_adaptive(&pts, &schedule, &mut out);
        out
    });
    let n = out.len();
    let err = |i: usize| (f64::from(out[i].value) - exact[i / REPEATS as usize]).abs();
    let frac = |f: &dyn Fn(usize) -> bool| (0..n).filter(|&i| f(i)).count() as f64 / n as f64;
    Coverage {
        within_target: frac(&|i| err(i) <= f64::from(adaptive.target)),
        within_half_width: frac(&|i| err(i) <= f64::from(out[i].half_width)),
        mean_samples: out.iter().map(|e| f64::from(e.samples)).sum::<f64>() / n as f64,
        n,
    }
}

/// Every sampler at targets 0.05 and 0.02 ([`config_for`]) covers the scene's points at
/// C − 0.01 − 3 standard errors: that share of the estimates lies within the target of the
/// reference. Prints the table, with the share within each estimate's own half-width
/// (`-- --nocapture`).
fn check_scene(name: &str, (mesh, at): (TriangleMesh, Vec<Vec3>)) {
    let config = EstimatorConfig::new(Rho::Sqrt, 1.0).expect("config");
    let mesh_copy = mesh.clone();
    let mut first_backend = true;
    let mut failures = Vec::new();
    each_backend!(mesh, |b| {
        // One backend prints; every backend must pass.
        let print = std::mem::take(&mut first_backend);
        let exact = reference(&b, &mesh_copy, config, &at);
        if print {
            eprintln!("{name}: reference values {exact:.4?}");
        }
        for kind in SamplerKind::ALL {
            for target in [0.05f32, 0.02] {
                let adaptive = config_for(kind, target);
                let c = coverage(&b, &mesh_copy, config, &at, &exact, kind, &adaptive);
                let conf = f64::from(adaptive.confidence);
                let floor = conf - 0.01 - 3.0 * (conf * (1.0 - conf) / c.n as f64).sqrt();
                if print {
                    eprintln!(
                        "{name} {kind} {target}: coverage {:.4}, within half-width {:.4}, mean samples {:.1}",
                        c.within_target, c.within_half_width, c.mean_samples
                    );
                }
                if c.within_target < floor {
                    failures.push(format!(
                        "{name}, {}, {kind} at {target}: {c:?} (floor {floor:.4})",
                        b.name()
                    ));
                }
            }
        }
    });
    assert!(failures.is_empty(), "{failures:#?}");
}

#[test]
fn adaptive_covers_beside_a_thin_pole() {
    check_scene("pole", pole());
}

#[test]
fn adaptive_covers_in_a_narrow_slot() {
    check_scene("slot", slot());
}

#[test]
fn adaptive_covers_deep_in_a_narrow_well() {
    check_scene("well", well());
}
