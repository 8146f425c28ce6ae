//! The concentric warp (`--warp concentric`): the analytic cases of `analytic.rs` and
//! `directions.rs` for every sampler, and the flag on the command line (recorded, changing the
//! values, crossed with every sampler by the study's `--warps`).

use std::path::Path;
use std::process::Command;

use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::estimator::{Distribution, EstimatorConfig, Rho, SurfacePoint, WarpKind, Weight};
use obscurance::sampling::{CpMode, SampleCount, SamplerKind};

use crate::analytic::{
    RHOS, ROUNDING, estimate_over_seeds, plane_case, plane_exact, sphere_inner_point,
};
use crate::directions::step_exact;
use crate::util::{BIN, SE_TOLERANCE, each_backend, ok, read_exr, run, s, scene};

fn concentric(config: EstimatorConfig) -> EstimatorConfig {
    config.with_warp(WarpKind::Concentric)
}

#[test]
fn concentric_point_facing_a_plane_every_rho_sampler_and_backend() {
    let (h, dmax) = (0.35f32, 1.0f32);
    let (mesh, point) = plane_case(h, dmax, 1.0);
    let copy = mesh.clone();
    each_backend!(mesh, |b| {
        for rho in RHOS {
            let exact = plane_exact(rho, f64::from(h), f64::from(dmax));
            let config = concentric(EstimatorConfig::new(rho, dmax).expect("config"));
            for kind in SamplerKind::ALL {
                let count = SampleCount::grid(4, 4);
                let (mean, se) =
                    estimate_over_seeds(&b, &copy, kind, count, CpMode::Point, config, point, 400);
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
fn concentric_inside_a_sphere_every_sampler() {
    // As in analytic.rs: W = 1 − (dmax/2R)² from a point on the inner surface.
    let r = 1.0f32;
    let (mesh, point) = sphere_inner_point(r);
    let copy = mesh.clone();
    each_backend!(mesh, |b| {
        if b.name() == "brute" {
            return;
        }
        let dmax = 1.2f32;
        let exact = 1.0 - f64::from(dmax / (2.0 * r)).powi(2);
        let config = concentric(EstimatorConfig::new(Rho::Step, dmax).expect("config"));
        for kind in SamplerKind::ALL {
            let (mean, se) = estimate_over_seeds(
                &b,
                &copy,
                kind,
                SampleCount::grid(4, 4),
                CpMode::Point,
                config,
                point,
                600,
            );
            assert!(
                (mean - exact).abs() <= SE_TOLERANCE * se + 2e-3,
                "{} {kind}: {mean} ± {se}, exact {exact}",
                b.name()
            );
        }
    });
}

#[test]
fn concentric_every_distribution_weight_and_spread_every_sampler() {
    // Under the plane with a = 0.7 (directions.rs); the uniform distribution's cosine weight
    // reads the mapped point's u.y.
    let (h, dmax) = (0.7f32, 1.0f32);
    let (mesh, point) = plane_case(h, dmax, 1.0);
    let b = BruteForceBackend::new(std::sync::Arc::new(mesh.clone()), &BackendConfig::default())
        .expect("brute");
    for spread in [90.0f32, 60.0] {
        for (d, w) in [
            (Distribution::Cosine, Weight::Cosine),
            (Distribution::Uniform, Weight::Cosine),
            (Distribution::Uniform, Weight::Unweighted),
        ] {
            let exact = step_exact(f64::from(h), f64::from(dmax), 0.0, f64::from(spread), w);
            let config = EstimatorConfig::new(Rho::Step, dmax)
                .and_then(|c| c.with_distribution(d, w))
                .and_then(|c| c.with_spread(spread))
                .map(concentric)
                .expect("config");
            for kind in SamplerKind::ALL {
                let (mean, se) = estimate_over_seeds(
                    &b,
                    &mesh,
                    kind,
                    SampleCount::grid(4, 4),
                    CpMode::Point,
                    config,
                    point,
                    400,
                );
                assert!(
                    (mean - exact).abs() <= SE_TOLERANCE * se + ROUNDING,
                    "{d} {w} {spread}° {kind}: {mean} ± {se}, exact {exact}"
                );
            }
        }
    }
}

#[test]
fn the_warp_changes_a_systematic_grids_estimates() {
    // A 2x2 systematic grid under the plane: the same points warped two ways give other
    // directions, so other estimates (for most seeds).
    let (h, dmax) = (0.35f32, 1.0f32);
    let (mesh, point) = plane_case(h, dmax, 1.0);
    let b = BruteForceBackend::new(std::sync::Arc::new(mesh.clone()), &BackendConfig::default())
        .expect("brute");
    let polar = EstimatorConfig::new(Rho::Sqrt, dmax).expect("config");
    let differ = (0..20u64)
        .filter(|&seed| {
            let at = |config| {
                estimate_over_seeds(
                    &b,
                    &mesh,
                    SamplerKind::Systematic,
                    SampleCount::grid(2, 2),
                    CpMode::Point,
                    config,
                    SurfacePoint { id: seed, ..point },
                    2,
                )
                .0
            };
            at(polar) != at(concentric(polar))
        })
        .count();
    assert!(differ >= 15, "{differ} of 20 seeds differ");
}

/// Whether `needle` is in the file at `path` (an EXR's provenance is plain header text).
fn has(path: &Path, needle: &str) -> bool {
    let bytes = std::fs::read(path).expect("read");
    bytes.windows(needle.len()).any(|w| w == needle.as_bytes())
}

#[test]
fn the_warp_flag_is_recorded_only_away_from_polar_and_changes_the_image() {
    let dir = tempfile::tempdir().expect("tempdir");
    let render = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let box_obj = scene("box.obj");
        let mut args = vec!["render", &box_obj, "--width", "16", "--height", "16"];
        args.extend([
            "--sampler",
            "systematic",
            "--samples",
            "2x2",
            "--no-preview",
        ]);
        args.extend(["--out", s(&out)]);
        args.extend(extra);
        ok(&args);
        out
    };
    let plain = render("plain.exr", &[]);
    let polar = render("polar.exr", &["--warp", "polar"]);
    let conc = render("conc.exr", &["--warp", "concentric"]);
    assert_eq!(std::fs::read(&plain).ok(), std::fs::read(&polar).ok());
    assert!(!has(&plain, "warp="), "the default is not recorded");
    assert!(has(&conc, "warp=concentric"));
    assert_ne!(
        read_exr(&plain).2,
        read_exr(&conc).2,
        "the warp changes the values"
    );
    let o = run(&["render", &scene("box.obj"), "--warp", "shirley"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
}

#[test]
fn the_study_crosses_every_sampler_with_every_warp() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (out, cache) = (dir.path().join("out"), dir.path().join("cache"));
    let study = |extra: &[&str]| {
        let o = Command::new(BIN)
            .arg("study")
            .arg(scene("box.obj"))
            .arg("--out")
            .arg(&out)
            .arg("--cache")
            .arg(&cache)
            .args(["--width", "16", "--height", "12", "--runs", "2", "-q"])
            .args(["--series", "2x2", "--reference-samples", "4x4"])
            .args(["--samplers", "random,halton"])
            .args(extra)
            .output()
            .expect("runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    study(&["--warps", "polar,concentric"]);
    let summary = std::fs::read_to_string(out.join("summary.csv")).expect("summary");
    let names: Vec<&str> = summary
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).expect("sampler"))
        .collect();
    assert_eq!(
        names,
        ["random", "random+concentric", "halton", "halton+concentric"]
    );
    for name in [
        "mse_map_halton+concentric.png",
        "variance_map_random+concentric.png",
    ] {
        assert!(out.join(name).is_file(), "{name}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(report.contains("--warps polar,concentric"), "{report}");
    // --warp alone sets the sweep's warp and the reference's, which is cached apart.
    study(&["--warp", "concentric"]);
    let runs = std::fs::read_to_string(out.join("runs.csv")).expect("runs");
    assert!(
        runs.lines().skip(1).all(|l| l.contains("+concentric,")),
        "{runs}"
    );
    let cached = std::fs::read_dir(&cache).expect("cache").count();
    assert_eq!(cached, 2, "one reference per warp");
}
