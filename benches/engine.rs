//! The engine against bare Embree loops over the same rays: for each scene and sampler, the
//! `points` path in every query mode, with points in Morton and in input order, at 2 threads
//! and 1, and obvhs; the bare `rtcIntersect1` and `rtcIntersect16` loops over the engine's
//! rays for the Morton-ordered points; and the ray-generation pass alone. Cases are timed
//! round-robin (one run of each per round), so the load of a shared machine hits all alike;
//! the tables give medians per case, the ratios ratios of medians and of best rounds.
//!
//! ```sh
//! cargo bench --bench engine                                     # 50,000 points, 5 rounds
//! cargo bench --bench engine -- --points 100000 --rounds 9       # the full tables
//! cargo bench --bench engine -- --scene box --sampler halton 'default, 1 thread'
//! ```
//!
//! Options: `--points N`, `--rounds N`, `--scene NAME` and `--sampler NAME` (repeatable;
//! default every sampler on `scenes/box.obj` and `scenes/kitchen.obj`, which
//! `python3 scenes/make_kitchen.py` writes), `--test` (one round of 2,000 points, a smoke
//! run); any other word keeps only the cases whose name contains it (a target for `perf`).
//! Needs Embree (the bare loops call it): `required-features = ["embree"]`.

mod common;

use std::path::Path;
use std::time::Instant;

use obscurance::backend::embree::EmbreeBackend;
use obscurance::backend::obvhs::ObvhsBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::estimator::{EstimatorConfig, QueryMode, Rho, SurfacePoint};
use obscurance::geom::RayStream;
use obscurance::internals::estimator::generate_rays;
use obscurance::jobs::points::{PointOrder, estimate_points_in, morton_order, surface_points};
use obscurance::sampling::{HemisphereSampler, SamplerKind};
use obscurance::scene::{Scene, TriangleMesh};
use obscurance::with_sampler;
use rayon::prelude::*;

/// Rays per parallel work item of the bare loops.
const WORK_ITEM: usize = 4096;
/// Points per call of the generation pass.
const GENERATE_CHUNK: usize = 256;

/// What to run, from the command line.
struct Options {
    points: usize,
    rounds: usize,
    scenes: Vec<String>,
    samplers: Vec<SamplerKind>,
    filters: Vec<String>,
}

impl Options {
    fn parse() -> Options {
        let mut o = Options {
            points: 50_000,
            rounds: 5,
            scenes: Vec::new(),
            samplers: Vec::new(),
            filters: Vec::new(),
        };
        let mut args = std::env::args().skip(1);
        let number = |v: Option<String>, flag: &str| -> usize {
            v.and_then(|v| v.parse().ok())
                .unwrap_or_else(|| panic!("{flag} needs a number"))
        };
        while let Some(a) = args.next() {
            match a.as_str() {
                "--points" => o.points = number(args.next(), "--points"),
                "--rounds" => o.rounds = number(args.next(), "--rounds").max(1),
                "--scene" => o.scenes.extend(args.next()),
                "--sampler" => o.samplers.push(
                    args.next()
                        .and_then(|s| s.parse().ok())
                        .expect("--sampler needs a sampler name"),
                ),
                "--test" => (o.points, o.rounds) = (2_000, 1),
                // `cargo bench` passes `--bench`; other harness flags mean nothing here.
                a if a.starts_with("--") => {}
                _ => o.filters.push(a),
            }
        }
        if o.scenes.is_empty() {
            o.scenes = vec!["box".into(), "kitchen".into()];
        }
        if o.samplers.is_empty() {
            o.samplers = SamplerKind::ALL.to_vec();
        }
        o
    }
}

/// What every case of one scene shares.
struct Ctx<'a> {
    mesh: &'a TriangleMesh,
    points: &'a [SurfacePoint],
    config: EstimatorConfig,
    embree: &'a EmbreeBackend,
    obvhs: &'a ObvhsBackend,
    two: &'a rayon::ThreadPool,
    one: &'a rayon::ThreadPool,
    options: &'a Options,
}

/// A named, timed case.
type Case<'a> = (&'static str, Box<dyn FnMut() + 'a>);

/// The bare packet loop: `rays` traced as `rtcIntersect16` packets read from the stored
/// columns, [`WORK_ITEM`] rays per parallel work item, on `pool`.
fn packets(pool: &rayon::ThreadPool, b: &EmbreeBackend, rays: &RayStream, out: &mut [f32]) {
    pool.install(|| {
        out.par_chunks_mut(WORK_ITEM)
            .enumerate()
            .for_each(|(k, o)| {
                let start = k * WORK_ITEM;
                b.nearest_distance_stream(rays.as_slice().sub(start..start + o.len()), o)
            })
    })
}

/// The `points` path on `pool`: `backend` estimating every point of `cx` in `order`.
fn estimate_on<B: RayBackend, S: HemisphereSampler>(
    pool: &rayon::ThreadPool,
    backend: &B,
    cx: &Ctx<'_>,
    s: &S,
    config: EstimatorConfig,
    order: PointOrder,
) {
    pool.install(|| estimate_points_in(order, backend, cx.mesh, s, config, cx.points));
}

fn run_sampler<S: HemisphereSampler>(cx: &Ctx<'_>, s: &S) {
    let (mesh, points, config) = (cx.mesh, cx.points, cx.config);
    let order = morton_order(points, mesh.bounds());
    let sorted: Vec<SurfacePoint> = order.iter().map(|&i| points[i as usize]).collect();
    let rays =
        obscurance::internals::testing::estimator_rays(s, mesh, &sorted, config.max_distance);
    let stream: RayStream = rays.iter().copied().collect();
    // The generation case times the ray kernel alone, from the origins the estimator finds.
    let per_point = s.samples_per_point() as usize;
    let origins: Vec<glam::Vec3> = rays.chunks(per_point).map(|r| r[0].origin).collect();
    let (mut out1, mut out16, mut out16_one) = (
        vec![0.0f32; rays.len()],
        vec![0.0f32; rays.len()],
        vec![0.0f32; rays.len()],
    );
    let (e, two, one) = (cx.embree, cx.two, cx.one);
    let (single, packet) = (
        config.with_queries(QueryMode::Single),
        config.with_queries(QueryMode::Packet),
    );
    let morton = PointOrder::Morton;
    let spp = s.samples_per_point() as usize;
    let (mut us, mut generated) = (Vec::new(), RayStream::default());
    generated.resize(GENERATE_CHUNK * spp);
    let cases: Vec<Case<'_>> = vec![
        (
            "raw rtcIntersect1",
            Box::new(|| {
                two.install(|| {
                    out1.par_chunks_mut(WORK_ITEM)
                        .zip(rays.par_chunks(WORK_ITEM))
                        .for_each(|(o, r)| {
                            for (o, r) in o.iter_mut().zip(r) {
                                *o = e.nearest_hit(r).map_or(f32::INFINITY, |h| h.t);
                            }
                        })
                })
            }),
        ),
        (
            "raw rtcIntersect16",
            Box::new(|| packets(two, e, &stream, &mut out16)),
        ),
        (
            "single",
            Box::new(|| estimate_on(two, e, cx, s, single, morton)),
        ),
        (
            "packet",
            Box::new(|| estimate_on(two, e, cx, s, packet, morton)),
        ),
        (
            "stream (default)",
            Box::new(|| estimate_on(two, e, cx, s, config, morton)),
        ),
        (
            "default, input order",
            Box::new(|| estimate_on(two, e, cx, s, config, PointOrder::Input)),
        ),
        (
            "default, 1 thread",
            Box::new(|| estimate_on(one, e, cx, s, config, morton)),
        ),
        (
            "raw rtcIntersect16, 1 thread",
            Box::new(|| packets(one, e, &stream, &mut out16_one)),
        ),
        (
            "obvhs default",
            Box::new(|| estimate_on(two, cx.obvhs, cx, s, config, morton)),
        ),
        (
            "generation alone, 1 thread",
            Box::new(|| {
                for (chunk, origins) in sorted
                    .chunks(GENERATE_CHUNK)
                    .zip(origins.chunks(GENERATE_CHUNK))
                {
                    generated.resize(chunk.len() * spp);
                    generate_rays(
                        s,
                        chunk,
                        origins,
                        0,
                        spp,
                        config.max_distance,
                        &mut us,
                        &mut generated,
                    );
                }
            }),
        ),
    ];
    let mut cases: Vec<Case<'_>> = cases
        .into_iter()
        .filter(|(name, _)| {
            let f = &cx.options.filters;
            f.is_empty() || f.iter().any(|f| name.contains(f.as_str()))
        })
        .collect();
    let mut times = vec![Vec::new(); cases.len()];
    for _ in 0..cx.options.rounds {
        for (k, (_, f)) in cases.iter_mut().enumerate() {
            let start = Instant::now();
            f();
            times[k].push(start.elapsed().as_secs_f64());
        }
    }
    for t in &mut times {
        t.sort_by(f64::total_cmp);
    }
    // Rates in M samples/s of each case's median and of its best round.
    let median: Vec<f64> = times
        .iter()
        .map(|t| rays.len() as f64 / t[t.len() / 2] / 1e6)
        .collect();
    let best: Vec<f64> = times
        .iter()
        .map(|t| rays.len() as f64 / t[0] / 1e6)
        .collect();
    let find = |name: &str| cases.iter().position(|c| c.0 == name);
    let rate_of = |rates: &[f64], name: &str| find(name).map(|k| rates[k]);
    let (r1, r16) = (
        rate_of(&median, "raw rtcIntersect1"),
        rate_of(&median, "raw rtcIntersect16"),
    );
    let per =
        |r: Option<f64>, k: usize| r.map_or("–".to_owned(), |r| format!("{:.2}", median[k] / r));
    for (k, (name, _)) in cases.iter().enumerate() {
        let extra = if name.starts_with("generation") {
            let secs = times[k][times[k].len() / 2];
            format!(", {:.1} ns per point", secs / points.len() as f64 * 1e9)
        } else {
            String::new()
        };
        println!(
            "  {:>10} {name:>28}: {:6.2} M samples/s, {}x raw rtcIntersect1, {}x raw rtcIntersect16{extra}",
            s.name(),
            median[k],
            per(r1, k),
            per(r16, k),
        );
    }
    for (label, rates) in [("medians", &median), ("best rounds", &best)] {
        let of = |name: &str| rate_of(rates, name);
        let ratio = |a: Option<f64>, b: Option<f64>| match (a, b) {
            (Some(a), Some(b)) => format!("{:.2}", a / b),
            _ => "–".to_owned(),
        };
        let best_mode = ["packet", "stream (default)"]
            .map(of)
            .into_iter()
            .flatten()
            .reduce(f64::max);
        println!(
            "  {:>10} ratios ({label}): default / raw16 {}, best mode / raw1 {}, \
             2 threads / 1 {} (raw16: {}), Morton / input order {}, obvhs / default {}",
            s.name(),
            ratio(of("stream (default)"), of("raw rtcIntersect16")),
            ratio(best_mode, of("raw rtcIntersect1")),
            ratio(of("stream (default)"), of("default, 1 thread")),
            ratio(of("raw rtcIntersect16"), of("raw rtcIntersect16, 1 thread")),
            ratio(of("stream (default)"), of("default, input order")),
            ratio(of("obvhs default"), of("stream (default)")),
        );
    }
}

fn main() {
    let options = Options::parse();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let (two, one) = (common::pool(2), common::pool(1));
    for name in &options.scenes {
        let file = root.join(format!("{name}.obj"));
        let Ok(scene) = Scene::load(&file) else {
            println!("{}: not found, skipped", file.display());
            continue;
        };
        let backend = BackendConfig {
            threads: Some(2),
            ..BackendConfig::default()
        };
        let embree = two
            .install(|| EmbreeBackend::new(scene.mesh.clone(), &backend))
            .expect("embree backend");
        let obvhs = two
            .install(|| ObvhsBackend::new(scene.mesh.clone(), &backend))
            .expect("obvhs backend");
        let points = surface_points(&scene.mesh, options.points, 0);
        let cx = Ctx {
            mesh: &scene.mesh,
            points: &points,
            config: EstimatorConfig::new(Rho::Sqrt, scene.default_max_distance())
                .expect("scene dmax"),
            embree: &embree,
            obvhs: &obvhs,
            two: &two,
            one: &one,
            options: &options,
        };
        println!(
            "{name}: {} triangles, {} points x 16 samples in random order, ρ = sqrt, 2 threads \
             unless said, medians of {} round-robin rounds",
            scene.mesh.num_triangles(),
            options.points,
            options.rounds,
        );
        for &kind in &options.samplers {
            with_sampler!(common::sampler_config(kind), |s| run_sampler(&cx, &s));
        }
    }
}
