//! Stability on awkward geometry: grazing normals, concave corners, shared edges, dmax → 0 and
//! dmax far beyond the scene, on every backend and sampler.

use std::sync::Arc;

use glam::Vec3;

use obscurance::backend::RayBackend;
use obscurance::estimator::{EstimatorConfig, Rho, SurfacePoint};
use obscurance::sampling::{CpMode, SampleCount, SamplerKind};
use obscurance::scene::TriangleMesh;

use crate::stability::{estimate, mean_se, replicates, sampler};
use crate::util::boxes;
use crate::util::quad;
use crate::util::{SE_TOLERANCE, each_backend};
use crate::util::{last_column, run, s, scene, stderr, write};

/// W at `point` (replicated `reps` times) for every sampler, on every backend; checks each
/// mean against `exact` within 4 standard errors plus `tol`.
fn check_all(
    mesh: TriangleMesh,
    point: (Vec3, Vec3),
    config: EstimatorConfig,
    exact: f64,
    tol: f64,
    what: &str,
) {
    let mesh_copy = Arc::new(mesh);
    let mesh_ref = mesh_copy.clone();
    let pts = replicates(point.0, point.1, 0, 600);
    each_backend!(mesh_copy, |b| {
        for kind in SamplerKind::ALL {
            let v = estimate(
                &b,
                &mesh_ref,
                sampler(kind, SampleCount::grid(4, 4), 5, CpMode::Point),
                config,
                &pts,
            );
            let (mean, se) = mean_se(&v);
            assert!(
                v.iter().all(|w| w.is_finite() && (0.0..=1.0).contains(w)),
                "{what}: {kind} out of [0, 1]"
            );
            assert!(
                (mean - exact).abs() <= SE_TOLERANCE * se + tol,
                "{what} ({}, {kind}): {mean} ± {se}, expected {exact}",
                b.name()
            );
        }
    });
}

#[test]
fn grazing_normals_on_an_open_plane_see_the_tilted_horizon() {
    // A hemisphere tilted by α from an open plane's normal: the directions below the plane hit
    // it at once (ρ = 0), the rest escape, so W = (1 + cos α)/2 — 1/2 at α = 90°.
    for alpha_deg in [60.0f32, 89.0, 89.99, 90.0] {
        let a = alpha_deg.to_radians();
        let mesh = quad(Vec3::ZERO, 3.0);
        let n = Vec3::new(a.sin(), 0.0, a.cos());
        let exact = (1.0 + f64::from(a.cos())) / 2.0;
        let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
        let pts = replicates(Vec3::ZERO, n, 0, 600);
        let mesh = Arc::new(mesh);
        let mesh_ref = mesh.clone();
        each_backend!(mesh, |b| {
            for kind in SamplerKind::ALL {
                let sc = sampler(kind, SampleCount::grid(4, 4), 5, CpMode::Point);
                let ps: Vec<SurfacePoint> = pts
                    .iter()
                    .map(|p| SurfacePoint {
                        leave_dir: Vec3::Z,
                        ..*p
                    })
                    .collect();
                let v = estimate(&b, &mesh_ref, sc, config, &ps);
                let (mean, se) = mean_se(&v);
                assert!(
                    (mean - exact).abs() <= SE_TOLERANCE * se + 2e-3,
                    "α {alpha_deg} ({}, {kind}): {mean} ± {se}, expected {exact}",
                    b.name()
                );
            }
        });
    }
}

#[test]
fn concave_corners_see_exactly_their_open_fraction() {
    // On a floor against one tall wall, half the cosine-weighted hemisphere looks into the
    // wall; in the corner of two walls, three quarters. With ρ = step and the walls' hits
    // well inside dmax (the point 1e-4 from them), W = 1/2 and 1/4 up to O(1e-4).
    let config = EstimatorConfig::new(Rho::Step, 1.0).expect("config");
    let wall_x = (Vec3::new(-0.1, -0.1, -5.0), Vec3::new(0.0, 5.0, 5.0));
    let wall_z = (Vec3::new(-5.0, -0.1, -0.1), Vec3::new(5.0, 5.0, 0.0));
    let floor = (Vec3::new(-5.0, -0.1, -5.0), Vec3::new(5.0, 0.0, 5.0));
    let p = (Vec3::new(1e-4, 0.0, 1e-4), Vec3::Y);
    check_all(boxes(&[floor, wall_x]), p, config, 0.5, 2e-3, "one wall");
    check_all(
        boxes(&[floor, wall_x, wall_z]),
        p,
        config,
        0.25,
        2e-3,
        "two walls",
    );
}

#[test]
fn shared_edges_and_closed_corners_do_not_leak() {
    // Inside a closed cube of 12 triangles, with dmax beyond its diagonal, every ray hits, so
    // W(step) is exactly 0 — also at a point on the floor's shared diagonal edge, under the
    // ceiling's, and in a corner. A ray slipping between two triangles would show as W > 0.
    // The backends hit both sides, so the cube's outward winding does not matter.
    let mesh = Arc::new(boxes(&[(Vec3::ZERO, Vec3::ONE)]));
    let mesh_ref = mesh.clone();
    let config = EstimatorConfig::new(Rho::Step, 2.0).expect("config");
    let points = [
        (Vec3::new(0.5, 0.0, 0.5), Vec3::Y),
        (Vec3::new(0.25, 0.0, 0.25), Vec3::Y),
        (Vec3::new(0.7, 0.0, 0.3), Vec3::Y),
        (Vec3::new(1e-4, 1e-4, 1e-4), Vec3::ONE.normalize()),
        (Vec3::new(0.5, 1.0, 0.5), -Vec3::Y),
    ];
    each_backend!(mesh, |b| {
        for (p, n) in points {
            let pts = replicates(p, n, 0, 50);
            for kind in SamplerKind::ALL {
                let v = estimate(
                    &b,
                    &mesh_ref,
                    sampler(kind, SampleCount::grid(16, 16), 2, CpMode::Point),
                    config,
                    &pts,
                );
                let worst = v.iter().copied().fold(0.0f64, f64::max);
                assert!(
                    worst == 0.0,
                    "{} {kind} at {p}: W = {worst}, light leaks",
                    b.name()
                );
            }
        }
    });
}

#[test]
fn dmax_to_zero_gives_one_and_dmax_beyond_the_scene_sees_everything() {
    let cube = Arc::new(boxes(&[(Vec3::ZERO, Vec3::ONE)]));
    let cube_ref = cube.clone();
    let centre = replicates(Vec3::new(0.3, 0.0, 0.6), Vec3::Y, 0, 40);
    let corner = replicates(Vec3::new(1e-3, 0.0, 1e-3), Vec3::Y, 100, 40);
    each_backend!(cube, |b| {
        for kind in SamplerKind::ALL {
            let sc = sampler(kind, SampleCount::grid(4, 4), 1, CpMode::Point);
            // dmax → 0: nothing is near enough to count, W → 1 for every ρ.
            for rho in [Rho::Step, Rho::Sqrt, Rho::Linear] {
                let tiny = EstimatorConfig::new(rho, 1e-6).expect("config");
                for pts in [&centre, &corner] {
                    let v = estimate(&b, &cube_ref, sc, tiny, pts);
                    assert!(
                        v.iter().all(|&w| w == 1.0),
                        "{} {kind} {rho} dmax 1e-6: {v:?}",
                        b.name()
                    );
                }
            }
            // dmax ≫ the scene: inside the closed cube, step sees every hit (W = 0) and
            // sqrt(d/dmax) ≤ sqrt(√3/dmax).
            let huge = EstimatorConfig::new(Rho::Step, 1e7).expect("config");
            assert!(
                estimate(&b, &cube_ref, sc, huge, &centre)
                    .iter()
                    .all(|&w| w == 0.0)
            );
            let huge = EstimatorConfig::new(Rho::Sqrt, 1e7).expect("config");
            let bound = (3f64.sqrt() / 1e7).sqrt() * 1.01;
            let v = estimate(&b, &cube_ref, sc, huge, &centre);
            assert!(
                v.iter().all(|&w| w > 0.0 && w <= bound),
                "{} {kind}: {v:?} vs {bound}",
                b.name()
            );
        }
    });
    // On an open plane nothing is ever hit, however large dmax is.
    let plane = Arc::new(quad(Vec3::ZERO, 1.0));
    let plane_ref = plane.clone();
    let huge = EstimatorConfig::new(Rho::Sqrt, 1e7).expect("config");
    each_backend!(plane, |b| {
        let v = estimate(
            &b,
            &plane_ref,
            sampler(
                SamplerKind::Halton,
                SampleCount::grid(8, 8),
                1,
                CpMode::Point,
            ),
            huge,
            &replicates(Vec3::ZERO, Vec3::Z, 0, 10),
        );
        assert!(v.iter().all(|&w| w == 1.0), "{}: {v:?}", b.name());
    });
}

#[test]
fn a_scaled_box_bakes_to_the_same_values_over_the_supported_range() {
    // Before the unit scale: at 2^36 the welded normals' lengths overflowed (mean 0.171
    // against 0.818, with thousands of vertices called unused), at 2^-32 a fifth of the
    // triangles were called degenerate.
    let dir = tempfile::tempdir().expect("tempdir");
    let text = std::fs::read_to_string(scene("box.obj")).expect("box.obj");
    let bake = |k: i32, extra: &[&str]| {
        let f = 2f64.powi(k);
        let scaled: String = text
            .lines()
            .map(|l| match l.strip_prefix("v ") {
                Some(v) => {
                    let c: Vec<f64> = v
                        .split(' ')
                        .map(|x| x.parse::<f64>().expect("v") * f)
                        .collect();
                    format!("v {:e} {:e} {:e}\n", c[0], c[1], c[2])
                }
                None => format!("{l}\n"),
            })
            .collect();
        let mesh = write(dir.path(), "scaled.obj", &scaled);
        let (ply, csv) = (dir.path().join("s.ply"), dir.path().join("s.csv"));
        let dmax = format!("{:e}", 0.5 * f);
        let args = [
            "bake",
            s(&mesh),
            "--per-vertex",
            s(&ply),
            "--csv",
            s(&csv),
            "--samples",
            "2x2",
            "--dmax",
            &dmax,
            "-q",
        ];
        let o = run(&[&args[..], extra].concat());
        o.status
            .success()
            .then(|| last_column(&csv))
            .ok_or_else(|| stderr(&o))
    };
    for extra in [&[][..], &["--backend", "obvhs"][..]] {
        let unit = bake(0, extra).expect("unit scale");
        for k in [-28, -16, 16, 36, 40] {
            let got = bake(k, extra).unwrap_or_else(|e| panic!("2^{k}: {e}"));
            let same = got
                .iter()
                .zip(&unit)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "2^{k} {extra:?}: values differ");
        }
        for k in [-30, 42] {
            let e = bake(k, extra).expect_err("refused");
            assert!(e.contains("rescale the mesh"), "2^{k}: {e}");
        }
    }
}
