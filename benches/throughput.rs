//! Samples per second of the `points` and `render` paths for every sampler × backend × query
//! mode, against a raw Embree baseline on the same rays, at 1 and 2
//! threads, on the box scene and a heavy scene. Before timing, each configuration's obvhs
//! result is cross-checked against Embree's. See benches/README.md.
//!
//! `cargo bench --bench throughput` (both backends: the dev-dependency on the package itself
//! turns obvhs on; without Embree, `--no-default-features --features obvhs`, the Embree rows
//! and the cross-checks are skipped, and say so).

mod common;

use std::time::Duration;

use criterion::{BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main};
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::estimator::{EstimatorConfig, QueryMode, Rho, SurfacePoint};
use obscurance::jobs::points::{PointOrder, estimate_points_in};
use obscurance::jobs::render::{Camera, render};
use obscurance::sampling::{HemisphereSampler, SamplerKind};
use obscurance::with_sampler;

use common::{BenchScene, GRID, IMAGE, POINTS};

type Group<'a> = BenchmarkGroup<'a, criterion::measurement::WallTime>;

/// What the `points` and `render` benchmarks share for one scene.
struct Setup<'a> {
    scene: &'a BenchScene,
    points: Vec<SurfacePoint>,
    camera: Camera,
    pool: rayon::ThreadPool,
    #[cfg(feature = "embree")]
    embree: obscurance::backend::embree::EmbreeBackend,
    #[cfg(feature = "obvhs")]
    obvhs: obscurance::backend::obvhs::ObvhsBackend,
}

fn estimator(scene: &BenchScene) -> EstimatorConfig {
    EstimatorConfig::new(Rho::Sqrt, scene.max_distance).expect("bench dmax")
}

/// The query modes timed for a backend.
fn configs() -> Vec<(String, EstimatorConfig)> {
    let base = EstimatorConfig::new(Rho::Sqrt, 1.0).expect("dmax");
    QueryMode::ALL
        .into_iter()
        .map(|m| (m.name().to_owned(), base.with_queries(m)))
        .collect()
}

fn with_dmax(config: EstimatorConfig, scene: &BenchScene) -> EstimatorConfig {
    EstimatorConfig {
        max_distance: scene.max_distance,
        ..config
    }
}

/// Times `backend` on the points path in every mode; returns its default-mode values after
/// checking that every mode gives the same bits.
fn time_points<B: RayBackend, S: HemisphereSampler + Sync>(
    group: &mut Group<'_>,
    setup: &Setup<'_>,
    backend: &B,
    sampler: &S,
) -> Vec<f32> {
    let (mesh, points) = (&*setup.scene.mesh, &setup.points);
    let run = |config: EstimatorConfig, order: PointOrder| {
        setup.pool.install(|| {
            estimate_points_in(
                order,
                backend,
                mesh,
                sampler,
                with_dmax(config, setup.scene),
                points,
            )
        })
    };
    let want = run(estimator(setup.scene), PointOrder::Morton);
    let mut timed = configs();
    timed.push(("stream-input-order".to_owned(), estimator(setup.scene)));
    for (label, config) in timed {
        let order = if label == "stream-input-order" {
            PointOrder::Input
        } else {
            PointOrder::Morton
        };
        assert_eq!(run(config, order), want, "{label} changes the values");
        let id = format!("{}/{}/{label}", sampler.name(), backend.name());
        group.bench_function(id, |b| b.iter(|| run(config, order)));
    }
    want
}

/// As [`time_points`], for the render path; returns the default mode's film values.
fn time_render<B: RayBackend, S: HemisphereSampler + Sync>(
    group: &mut Group<'_>,
    setup: &Setup<'_>,
    backend: &B,
    sampler: &S,
) -> Vec<f32> {
    let mesh = &*setup.scene.mesh;
    let run = |config: EstimatorConfig| {
        setup.pool.install(|| {
            let config = with_dmax(config, setup.scene);
            render(
                backend,
                mesh,
                sampler,
                config,
                None,
                &setup.camera,
                IMAGE.0,
                IMAGE.1,
            )
            .y
        })
    };
    let want = run(estimator(setup.scene));
    for (label, config) in configs() {
        assert_eq!(run(config), want, "{label} changes the image");
        let id = format!("{}/{}/{label}", sampler.name(), backend.name());
        group.bench_function(id, |b| b.iter(|| run(config)));
    }
    want
}

fn bench_points<S: HemisphereSampler + Sync>(group: &mut Group<'_>, setup: &Setup<'_>, s: &S) {
    let mut values = Vec::new();
    #[cfg(feature = "embree")]
    values.push(time_points(group, setup, &setup.embree, s));
    #[cfg(feature = "obvhs")]
    values.push(time_points(group, setup, &setup.obvhs, s));
    if let [embree, obvhs] = &values[..] {
        common::cross_check(
            &format!("points/{}/{}", setup.scene.name, s.name()),
            embree,
            obvhs,
        );
    }
}

fn bench_render<S: HemisphereSampler + Sync>(group: &mut Group<'_>, setup: &Setup<'_>, s: &S) {
    let mut values = Vec::new();
    #[cfg(feature = "embree")]
    values.push(time_render(group, setup, &setup.embree, s));
    #[cfg(feature = "obvhs")]
    values.push(time_render(group, setup, &setup.obvhs, s));
    if let [embree, obvhs] = &values[..] {
        common::cross_check(
            &format!("render/{}/{}", setup.scene.name, s.name()),
            embree,
            obvhs,
        );
    }
}

/// The raw baseline: the estimator's rays for the Morton-ordered points, traced by bare
/// `rtcIntersect1` and `rtcIntersect16` loops (no sampling, no ρ, no accumulation), 4096 rays
/// per parallel work item; the packet loop reads the rays from structure-of-arrays columns.
#[cfg(feature = "embree")]
fn bench_raw<S: HemisphereSampler + Sync>(group: &mut Group<'_>, setup: &Setup<'_>, s: &S) {
    use obscurance::geom::RayStream;
    use obscurance::jobs::points::morton_order;
    use rayon::prelude::*;

    let mesh = &*setup.scene.mesh;
    let order = morton_order(&setup.points, mesh.bounds());
    let sorted: Vec<SurfacePoint> = order.iter().map(|&i| setup.points[i as usize]).collect();
    let rays =
        obscurance::internals::testing::estimator_rays(s, mesh, &sorted, setup.scene.max_distance);
    let b = &setup.embree;
    let mut out = vec![0.0f32; rays.len()];
    group.bench_function(format!("{}/rtcIntersect1", s.name()), |bench| {
        bench.iter(|| {
            setup.pool.install(|| {
                out.par_chunks_mut(4096)
                    .zip(rays.par_chunks(4096))
                    .for_each(|(o, r)| {
                        for (o, r) in o.iter_mut().zip(r) {
                            *o = b.nearest_hit(r).map_or(f32::INFINITY, |h| h.t);
                        }
                    })
            })
        })
    });
    // The strongest packet loop: the rays stored as the columns Embree's packets are made of,
    // so loading a packet is whole-array copies.
    let stream: RayStream = rays.iter().copied().collect();
    group.bench_function(format!("{}/rtcIntersect16", s.name()), |bench| {
        bench.iter(|| {
            setup.pool.install(|| {
                out.par_chunks_mut(4096).enumerate().for_each(|(k, o)| {
                    let start = k * 4096;
                    let r = stream.as_slice().sub(start..start + o.len());
                    b.nearest_distance_stream(r, o)
                })
            })
        })
    });
}

/// The default engine (Halton, stream) and the raw packet loop at 1 and 2 threads.
fn bench_threads(group: &mut Group<'_>, setup: &Setup<'_>) {
    let s = obscurance::sampling::HaltonSampler::new(GRID.0 * GRID.1, 0, Default::default());
    let mesh = &*setup.scene.mesh;
    let config = estimator(setup.scene);
    for threads in [1, 2] {
        let pool = common::pool(threads);
        #[cfg(feature = "embree")]
        group.bench_function(format!("halton/embree/stream/{threads}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    estimate_points_in(
                        PointOrder::Morton,
                        &setup.embree,
                        mesh,
                        &s,
                        config,
                        &setup.points,
                    )
                })
            })
        });
        #[cfg(feature = "obvhs")]
        group.bench_function(format!("halton/obvhs/stream/{threads}"), |b| {
            b.iter(|| {
                pool.install(|| {
                    estimate_points_in(
                        PointOrder::Morton,
                        &setup.obvhs,
                        mesh,
                        &s,
                        config,
                        &setup.points,
                    )
                })
            })
        });
    }
}

fn all(c: &mut Criterion) {
    #[cfg(not(all(feature = "embree", feature = "obvhs")))]
    eprintln!(
        "NOTE: only one backend is compiled in, so the obvhs-against-Embree cross-checks (and \
         the other backend's rows) are skipped: run plain `cargo bench` for both"
    );
    let scenes = common::scenes();
    for scene in &scenes {
        let pool = common::pool(2);
        let config = BackendConfig {
            threads: Some(2),
            ..BackendConfig::default()
        };
        let setup = Setup {
            scene,
            points: obscurance::jobs::points::surface_points(&scene.mesh, POINTS, 0),
            camera: Camera::new(&scene.camera, IMAGE.0, IMAGE.1).expect("bench camera"),
            #[cfg(feature = "embree")]
            embree: pool
                .install(|| {
                    obscurance::backend::embree::EmbreeBackend::new(scene.mesh.clone(), &config)
                })
                .expect("embree backend"),
            #[cfg(feature = "obvhs")]
            obvhs: pool
                .install(|| {
                    obscurance::backend::obvhs::ObvhsBackend::new(scene.mesh.clone(), &config)
                })
                .expect("obvhs backend"),
            pool,
        };
        let spp = u64::from(GRID.0 * GRID.1);
        let mut group = c.benchmark_group(format!("points/{}", scene.name));
        group.throughput(Throughput::Elements(POINTS as u64 * spp));
        for kind in SamplerKind::ALL {
            with_sampler!(common::sampler_config(kind), |s| bench_points(
                &mut group, &setup, &s
            ));
        }
        #[cfg(feature = "embree")]
        {
            group.finish();
            group = c.benchmark_group(format!("raw/{}", scene.name));
            group.throughput(Throughput::Elements(POINTS as u64 * spp));
            for kind in SamplerKind::ALL {
                with_sampler!(common::sampler_config(kind), |s| bench_raw(
                    &mut group, &setup, &s
                ));
            }
        }
        group.finish();
        let mut group = c.benchmark_group(format!("threads/{}", scene.name));
        group.throughput(Throughput::Elements(POINTS as u64 * spp));
        bench_threads(&mut group, &setup);
        group.finish();
        let covered = {
            let s = obscurance::sampling::RandomSampler::new(1, 0);
            #[cfg(feature = "embree")]
            let b = &setup.embree;
            #[cfg(not(feature = "embree"))]
            let b = &setup.obvhs;
            let film = setup.pool.install(|| {
                render(
                    b,
                    &scene.mesh,
                    &s,
                    estimator(scene),
                    None,
                    &setup.camera,
                    IMAGE.0,
                    IMAGE.1,
                )
            });
            film.a.iter().filter(|&&a| a > 0.0).count() as u64
        };
        let mut group = c.benchmark_group(format!("render/{}", scene.name));
        group.throughput(Throughput::Elements(covered * spp));
        for kind in SamplerKind::ALL {
            with_sampler!(common::sampler_config(kind), |s| bench_render(
                &mut group, &setup, &s
            ));
        }
        group.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1200))
        .without_plots()
}

criterion_group! {
    name = benches;
    config = config();
    targets = all
}
criterion_main!(benches);
