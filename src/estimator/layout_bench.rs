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

const ROUNDS: usize = 9;

/// A named, timed case.
type Case<'a> = (&'static str, Box<dyn FnMut() + 'a>);
const POINTS: usize = 100_000;

fn pool(threads: usize) -> rayon::ThreadPool {
    crate::backend::worker_pool(Some(threads)).expect("pool")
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
    let mut raw16s_one = vec![0.0f32; rays.len()];
    let e = cx.embree;
    let engine = |pool: &rayon::ThreadPool, config: EstimatorConfig, order: PointOrder| {
        pool.install(|| estimate_points_in(order, e, cx.mesh, s, config, cx.points));
    };
    let c = cx.config;
    // The bare packet loop over the stored columns, 4096 rays per work item, on `pool`.
    let packets = |pool: &rayon::ThreadPool, out: &mut [f32]| {
        pool.install(|| {
            out.par_chunks_mut(4096).enumerate().for_each(|(k, o)| {
                let start = k * 4096;
                e.nearest_distance_stream(stream.as_slice().sub(start..start + o.len()), o)
            })
        })
    };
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
            Box::new(|| packets(&two, &mut raw16s)),
        ),
    );
    cases.push((
        "raw rtcIntersect16, 1 thread",
        Box::new(|| packets(&one, &mut raw16s_one)),
    ));
    cases.insert(
        2,
        (
            "raw rtcIntersect16 AoS",
            Box::new(|| {
                two.install(|| {
                    raw16
                        .par_chunks_mut(4096)
                        .zip(rays.par_chunks(4096))
                        .for_each(|(o, r)| {
                            for (o, r) in o.iter_mut().zip(r) {
                                *o = e.nearest_distance(r);
                            }
                        })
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
    // Sorted by `median`: the first is the fastest round.
    let bests: Vec<f64> = times.iter().map(|v| v[0]).collect();
    let rate = |k: usize| rays.len() as f64 / medians[k] / 1e6;
    let best_rate = |k: usize| rays.len() as f64 / bests[k] / 1e6;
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
    let targets = |label: &str, rate: &dyn Fn(usize) -> f64| {
        let of = |name: &str| rate(find(name));
        let best_stream = ["stream point-major", "stream sample-major", "stream octant"]
            .map(of)
            .into_iter()
            .fold(0.0, f64::max);
        #[cfg(feature = "obvhs")]
        let obvhs = format!(
            ", obvhs / default {:.2}",
            of("obvhs default") / of("default")
        );
        #[cfg(not(feature = "obvhs"))]
        let obvhs = String::new();
        println!(
            "  {:>10} targets ({label}): default / raw16 {:.2}, best stream layout / raw1 {:.2}, \
             2 threads / 1 {:.2} (raw16: {:.2}), Morton / input order {:.2}{obvhs}",
            s.name(),
            of("default") / of("raw rtcIntersect16"),
            best_stream / of("raw rtcIntersect1"),
            of("default") / of("default, 1 thread"),
            of("raw rtcIntersect16") / of("raw rtcIntersect16, 1 thread"),
            of("default") / of("default, input order"),
        );
    };
    targets("medians", &rate);
    targets("best rounds", &best_rate);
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
        let order = morton_order(&points, scene.mesh.bounds());
        let sorted: Vec<SurfacePoint> = order.iter().map(|&i| points[i as usize]).collect();
        let stream: RayStream = rays_of(&s, &scene.mesh, &sorted, config.max_distance)
            .into_iter()
            .collect();
        let mut out = vec![0.0f32; stream.len()];
        let (mut engine, mut raw) = (f64::INFINITY, f64::INFINITY);
        // OBSCURANCE_ONLY=engine or raw runs one side only (for `perf`).
        let only = std::env::var("OBSCURANCE_ONLY").unwrap_or_default();
        for _ in 0..5 {
            let start = Instant::now();
            for _ in 0..if only == "raw" { 0 } else { 6 } {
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
            engine = engine.min(start.elapsed().as_secs_f64() / 6.0);
            let start = Instant::now();
            for _ in 0..if only == "engine" { 0 } else { 6 } {
                one.install(|| {
                    out.par_chunks_mut(4096).enumerate().for_each(|(k, o)| {
                        let r = stream.as_slice().sub(k * 4096..k * 4096 + o.len());
                        embree.nearest_distance_stream(r, o)
                    })
                });
            }
            raw = raw.min(start.elapsed().as_secs_f64() / 6.0);
        }
        let rate = |t: f64| stream.len() as f64 / t / 1e6;
        println!(
            "{kind}: engine {:.2}, raw rtcIntersect16 {:.2} M samples/s, 1 thread, best of 5: ratio {:.3}",
            rate(engine),
            rate(raw),
            raw / engine
        );
    });
}

/// The ray-generation pass alone (sampler, spawn rule, warp, frame), one thread: ns per point
/// of 16 samples. `cargo test --release --lib generation_alone -- --ignored --nocapture`.
#[test]
#[ignore = "timing"]
fn generation_alone() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = Scene::load(&root.join("box.obj")).expect("box");
    let points = crate::points::surface_points(&scene.mesh, 4096, 0);
    for kind in SamplerKind::ALL {
        let sampler = SamplerConfig {
            kind,
            count: SampleCount::grid(4, 4),
            seed: 0,
            cp: Default::default(),
        };
        with_sampler!(sampler, |s| {
            let mut s = s;
            let (mut us, mut rays) = (Vec::new(), RayStream::default());
            rays.resize(256 * 16);
            let mut best = f64::INFINITY;
            for _ in 0..20 {
                let start = Instant::now();
                for chunk in points.chunks(256) {
                    super::kernel::generate_rays(
                        &mut s,
                        chunk,
                        0,
                        16,
                        scene.mesh.spawn_floor(),
                        0.5,
                        &mut us,
                        &mut rays,
                    );
                }
                best = best.min(start.elapsed().as_secs_f64());
            }
            println!(
                "{kind}: {:.1} ns per point",
                best / points.len() as f64 * 1e9
            );
        });
    }
}
