//! BVH build time (criterion) and memory per million triangles (printed) for each backend on
//! the box scene and the heavy scene, building on 2 threads. See benches/README.md.

mod common;

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use obscurance::backend::{BackendConfig, RayBackend};

fn report<B: RayBackend>(scene: &common::BenchScene, backend: &B) {
    let info = backend.info();
    let mtris = scene.mesh.num_triangles() as f64 / 1e6;
    eprintln!(
        "build {}/{}: {:.4} s ({:.3} s per million triangles), {:.1} MiB ({:.1} MiB per million triangles)",
        scene.name,
        info.name,
        info.build_secs,
        info.build_secs / mtris,
        info.memory_bytes.unwrap_or(0) as f64 / f64::from(1 << 20),
        info.memory_bytes.unwrap_or(0) as f64 / f64::from(1 << 20) / mtris,
    );
}

fn all(c: &mut Criterion) {
    let pool = common::pool(2);
    let config = BackendConfig {
        threads: Some(2),
        ..BackendConfig::default()
    };
    for scene in common::scenes() {
        let mut group = c.benchmark_group(format!("build/{}", scene.name));
        group.throughput(Throughput::Elements(scene.mesh.num_triangles() as u64));
        #[cfg(feature = "embree")]
        {
            use obscurance::backend::embree::EmbreeBackend;
            let build = || pool.install(|| EmbreeBackend::new(scene.mesh.clone(), &config));
            report(&scene, &build().expect("embree build"));
            group.bench_function("embree", |b| b.iter(build));
        }
        #[cfg(feature = "obvhs")]
        {
            use obscurance::backend::obvhs::ObvhsBackend;
            let build = || pool.install(|| ObvhsBackend::new(scene.mesh.clone(), &config));
            report(&scene, &build().expect("obvhs build"));
            group.bench_function("obvhs", |b| b.iter(build));
        }
        group.finish();
    }
}

fn config() -> Criterion {
    Criterion::default()
        .sample_size(10)
        .warm_up_time(Duration::from_millis(200))
        .measurement_time(Duration::from_secs(2))
        .without_plots()
}

criterion_group! {
    name = benches;
    config = config();
    targets = all
}
criterion_main!(benches);
