//! The measurements behind the default query mode and layouts (an ignored test): for each
//! scene and sampler, every mode and stream layout, the raw Embree loops on the same rays,
//! obvhs, and one thread, timed round-robin (one run of each per round, seven rounds) so that
//! the load of a shared machine hits all alike; medians per case, ratios of medians. Run with
//! `cargo test --release --lib modes_and_layouts -- --ignored --nocapture`.

use std::path::Path;
use std::time::Instant;

use glam::Vec2;
use rayon::prelude::*;

use super::{EstimatorConfig, QueryMode, RayLayout, Rho, SurfacePoint};
use crate::backend::embree::EmbreeBackend;
use crate::backend::{BackendConfig, RayBackend};
use crate::geom::{Frame, Ray, RayStream, spawn_origin};
use crate::points::{PointOrder, estimate_points_in, morton_order};
use crate::sampling::warp::sample_cosine_hemisphere;
use crate::sampling::{HemisphereSampler, SampleCount, SamplerConfig, SamplerKind};
use crate::scene::{Scene, TriangleMesh};
use crate::with_sampler;

const ROUNDS: usize = 7;

/// A named, timed case.
type Case<'a> = (&'static str, Box<dyn FnMut() + 'a>);
const POINTS: usize = 20_000;

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .start_handler(|_| crate::backend::prepare_worker_thread())
        .build()
        .expect("pool")
}

/// The estimator's rays for `points`, point-major.
fn rays_of<S: HemisphereSampler>(
    s: &S,
    mesh: &TriangleMesh,
    points: &[SurfacePoint],
    dmax: f32,
) -> Vec<Ray> {
    let mut s = s.clone();
    let mut us = vec![Vec2::ZERO; s.samples_per_point() as usize];
    let mut rays = Vec::new();
    for pt in points {
        let frame = Frame::from_normal(pt.n);
        let origin = spawn_origin(pt.p, pt.ng, mesh.spawn_floor());
        s.fill_2d(pt.id, 0, &mut us);
        rays.extend(
            us.iter()
                .map(|&u| Ray::new(origin, frame.to_world(sample_cosine_hemisphere(u)), dmax)),
        );
    }
    rays
}

struct Ctx<'a> {
    mesh: &'a TriangleMesh,
    points: &'a [SurfacePoint],
    config: EstimatorConfig,
    embree: &'a EmbreeBackend,
    #[cfg(feature = "obvhs")]
    obvhs: &'a crate::backend::obvhs::ObvhsBackend,
}

fn run_sampler<S: HemisphereSampler + Sync>(cx: &Ctx<'_>, s: &S) {
    let (two, one) = (pool(2), pool(1));
    let order = morton_order(cx.points, cx.mesh.bounds());
    let sorted: Vec<SurfacePoint> = order.iter().map(|&i| cx.points[i as usize]).collect();
    let rays = rays_of(s, cx.mesh, &sorted, cx.config.max_distance);
    let mut out = vec![0.0f32; rays.len()];
    let mut raw16 = vec![0.0f32; rays.len()];
    let stream: RayStream = rays.iter().copied().collect();
    let mut raw16s = vec![0.0f32; rays.len()];
    let e = cx.embree;
    let engine = |pool: &rayon::ThreadPool, config: EstimatorConfig, order: PointOrder| {
        pool.install(|| estimate_points_in(order, e, cx.mesh, s, config, cx.points));
    };
    let c = cx.config;
    let mut cases: Vec<Case<'_>> = vec![
        (
            "raw rtcIntersect1",
            Box::new(|| {
                two.install(|| {
                    out.par_chunks_mut(4096)
                        .zip(rays.par_chunks(4096))
                        .for_each(|(o, r)| {
                            for (o, r) in o.iter_mut().zip(r) {
                                *o = e.nearest_hit(r).map_or(f32::INFINITY, |h| h.t);
                            }
                        })
                })
            }),
        ),
        (
            "single",
            Box::new(|| engine(&two, c.with_queries(QueryMode::Single), PointOrder::Morton)),
        ),
        (
            "packet",
            Box::new(|| engine(&two, c.with_queries(QueryMode::Packet), PointOrder::Morton)),
        ),
        (
            "stream point-major",
            Box::new(|| {
                engine(
                    &two,
                    c.with_layout(Some(RayLayout::PointMajor)),
                    PointOrder::Morton,
                )
            }),
        ),
        (
            "stream sample-major",
            Box::new(|| {
                engine(
                    &two,
                    c.with_layout(Some(RayLayout::SampleMajor)),
                    PointOrder::Morton,
                )
            }),
        ),
        (
            "stream octant",
            Box::new(|| {
                engine(
                    &two,
                    c.with_layout(Some(RayLayout::Octant)),
                    PointOrder::Morton,
                )
            }),
        ),
        ("default", Box::new(|| engine(&two, c, PointOrder::Morton))),
        (
            "default, input order",
            Box::new(|| engine(&two, c, PointOrder::Input)),
        ),
        (
            "default, 1 thread",
            Box::new(|| engine(&one, c, PointOrder::Morton)),
        ),
    ];
    cases.insert(
        1,
        (
            "raw rtcIntersect16",
            Box::new(|| {
                two.install(|| {
                    raw16s
                        .par_chunks_mut(4096)
                        .zip(
                            (0..stream.len())
                                .into_par_iter()
                                .step_by(4096)
                                .map(|s| stream.as_slice().sub(s..(s + 4096).min(stream.len()))),
                        )
                        .for_each(|(o, r)| e.nearest_distance_stream(r, o))
                })
            }),
        ),
    );
    cases.insert(
        2,
        (
            "raw rtcIntersect16 AoS",
            Box::new(|| {
                two.install(|| {
                    raw16
                        .par_chunks_mut(4096)
                        .zip(rays.par_chunks(4096))
                        .for_each(|(o, r)| e.nearest_distance_batch(r, o))
                })
            }),
        ),
    );
    #[cfg(feature = "obvhs")]
    cases.push((
        "obvhs default",
        Box::new(|| {
            two.install(|| {
                estimate_points_in(PointOrder::Morton, cx.obvhs, cx.mesh, s, c, cx.points)
            });
        }),
    ));
    let mut times = vec![Vec::new(); cases.len()];
    for _ in 0..ROUNDS {
        for (k, (_, f)) in cases.iter_mut().enumerate() {
            let start = Instant::now();
            f();
            times[k].push(start.elapsed().as_secs_f64());
        }
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let medians: Vec<f64> = times.iter_mut().map(median).collect();
    let rate = |k: usize| rays.len() as f64 / medians[k] / 1e6;
    let find = |name: &str| cases.iter().position(|c| c.0 == name).expect("case");
    let (r1, r16) = (
        rate(find("raw rtcIntersect1")),
        rate(find("raw rtcIntersect16")),
    );
    for (k, (name, _)) in cases.iter().enumerate() {
        println!(
            "  {:>10} {name:>22}: {:6.2} M samples/s, {:.2}x raw rtcIntersect1, {:.2}x raw rtcIntersect16",
            s.name(),
            rate(k),
            rate(k) / r1,
            rate(k) / r16
        );
    }
}

#[test]
#[ignore = "timing: run in release with --ignored --nocapture"]
fn modes_and_layouts_interleaved() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    for name in ["box.obj", "kitchen.obj"] {
        let Ok(scene) = Scene::load(&root.join(name)) else {
            println!("{name}: not found, skipped");
            continue;
        };
        let mesh = &*scene.mesh;
        let config = BackendConfig {
            threads: Some(2),
            ..BackendConfig::default()
        };
        let embree = EmbreeBackend::new(scene.mesh.clone(), &config).expect("embree");
        #[cfg(feature = "obvhs")]
        let obvhs =
            crate::backend::obvhs::ObvhsBackend::new(scene.mesh.clone(), &config).expect("obvhs");
        let points = crate::points::surface_points(mesh, POINTS, 0);
        let cx = Ctx {
            mesh,
            points: &points,
            config: EstimatorConfig::new(Rho::Sqrt, scene.default_max_distance()).expect("dmax"),
            embree: &embree,
            #[cfg(feature = "obvhs")]
            obvhs: &obvhs,
        };
        println!(
            "{name}: {} triangles, {POINTS} points x 16 samples, 2 threads unless said, medians of {ROUNDS} rounds",
            mesh.num_triangles()
        );
        for kind in SamplerKind::ALL {
            let sampler = SamplerConfig {
                kind,
                count: SampleCount::grid(4, 4),
                seed: 0,
                cp: Default::default(),
            };
            with_sampler!(sampler, |s| run_sampler(&cx, &s));
        }
    }
}

/// The default engine alone, one thread, many rounds: a target for `perf record` (run with
/// `cargo test --release --lib engine_alone -- --ignored`; `OBSCURANCE_SAMPLER` picks the
/// sampler, halton by default).
#[test]
#[ignore = "profiling target"]
fn engine_alone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = Scene::load(&root.join("box.obj")).expect("box");
    let embree = EmbreeBackend::new(scene.mesh.clone(), &BackendConfig::default()).expect("embree");
    let points = crate::points::surface_points(&scene.mesh, POINTS, 0);
    let config = EstimatorConfig::new(Rho::Sqrt, scene.default_max_distance()).expect("dmax");
    let kind = std::env::var("OBSCURANCE_SAMPLER")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SamplerKind::Halton);
    let sampler = SamplerConfig {
        kind,
        count: SampleCount::grid(4, 4),
        seed: 0,
        cp: Default::default(),
    };
    let one = pool(1);
    with_sampler!(sampler, |s| {
        let start = Instant::now();
        for _ in 0..60 {
            one.install(|| {
                estimate_points_in(
                    PointOrder::Morton,
                    &embree,
                    &scene.mesh,
                    &s,
                    config,
                    &points,
                )
            });
        }
        let rate = 60.0 * (POINTS * 16) as f64 / start.elapsed().as_secs_f64() / 1e6;
        println!("{kind}: {rate:.2} M samples/s, 1 thread");
    });
}
