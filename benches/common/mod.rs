//! What the benchmarks share: the scenes, surface points in random order, worker pools and
//! the obvhs-against-Embree cross-check (the rays of the raw baseline are
//! `obscurance::internals::testing::estimator_rays`).

#![allow(dead_code)]

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use obscurance::sampling::{SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::{CameraSpec, Scene, TriangleMesh};

/// Points per `points` benchmark.
pub const POINTS: usize = 20_000;
/// Image size of the `render` benchmarks.
pub const IMAGE: (u32, u32) = (160, 120);
/// Samples per point (a 4×4 grid for every sampler).
pub const GRID: (u32, u32) = (4, 4);
/// Largest difference of mean obscurance allowed between obvhs and Embree on the same rays.
/// The two backends use different triangle tests, so a few rays through shared edges or
/// grazing a surface may differ; on 320k rays that moves the mean by far less than this.
pub const CROSS_CHECK_TOLERANCE: f64 = 1e-3;

/// A benchmark scene.
pub struct BenchScene {
    /// Short name used in benchmark ids.
    pub name: &'static str,
    /// The geometry.
    pub mesh: Arc<TriangleMesh>,
    /// dmax.
    pub max_distance: f32,
    /// The render camera.
    pub camera: CameraSpec,
}

/// The box scene, and the kitchen (`scenes/kitchen.obj`, written by `scenes/make_kitchen.py`)
/// where it exists, else a generated stand-in of the same size class.
pub fn scenes() -> Vec<BenchScene> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let load = |name: &'static str, file: &str| {
        let scene = Scene::load(&root.join(file)).expect("bench scene loads");
        BenchScene {
            name,
            max_distance: scene.default_max_distance(),
            camera: scene.default_camera(),
            mesh: scene.mesh,
        }
    };
    let heavy = if root.join("kitchen.obj").is_file() {
        load("kitchen", "kitchen.obj")
    } else {
        eprintln!(
            "scenes/kitchen.obj is missing (python3 scenes/make_kitchen.py writes it): using a generated stand-in"
        );
        stand_in()
    };
    eprintln!(
        "heavy scene `{}`: {} triangles",
        heavy.name,
        heavy.mesh.num_triangles()
    );
    vec![load("box", "box.obj"), heavy]
}

/// A closed room holding 64 bumpy spheres: 516k triangles, normals out of the spheres and
/// into the room.
fn stand_in() -> BenchScene {
    let mut p: Vec<Vec3> = Vec::new();
    let mut t: Vec<[u32; 3]> = Vec::new();
    let room = 8.0;
    let corner = |i: u32| Vec3::new((i & 1) as f32, (i >> 1 & 1) as f32, (i >> 2) as f32) * room;
    p.extend((0..8).map(corner));
    for q in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        for tri in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let [a, b, c] = tri.map(|i| p[i as usize]);
            let inward = (b - a).cross(c - a).dot(Vec3::splat(0.5 * room) - a) > 0.0;
            t.push(if inward {
                tri
            } else {
                [tri[0], tri[2], tri[1]]
            });
        }
    }
    let n = 64u32;
    for s in 0..64u32 {
        let centre = Vec3::new((s & 3) as f32, (s >> 2 & 3) as f32, (s >> 4) as f32) * 2.0 + 1.0;
        let base = p.len() as u32;
        for i in 0..n {
            let theta = std::f32::consts::PI * (i as f32 + 0.5) / n as f32;
            for j in 0..n {
                let phi = std::f32::consts::TAU * j as f32 / n as f32;
                let r = 0.8 + 0.05 * (9.0 * theta + s as f32).sin() * (7.0 * phi).sin();
                let (st, ct) = theta.sin_cos();
                p.push(centre + r * Vec3::new(st * phi.cos(), st * phi.sin(), ct));
            }
        }
        for i in 0..n - 1 {
            for j in 0..n {
                let (a, b) = (base + i * n + j, base + i * n + (j + 1) % n);
                t.push([a, a + n, b]);
                t.push([b, a + n, b + n]);
            }
        }
    }
    let mesh = Arc::new(TriangleMesh::new(p, t, None));
    BenchScene {
        name: "stand-in",
        max_distance: 2.0,
        camera: CameraSpec {
            eye: Vec3::new(7.5, 6.0, 7.5),
            look_at: Vec3::new(3.0, 3.0, 3.0),
            up: Vec3::Y,
            fov: 60.0,
        },
        mesh,
    }
}

/// The sampler configuration for `kind`, 4×4 samples, seed 0.
pub fn sampler_config(kind: SamplerKind) -> SamplerConfig {
    SamplerConfig {
        kind,
        count: SampleCount::grid(GRID.0, GRID.1),
        seed: 0,
        cp: Default::default(),
    }
}

/// A pool of `threads` workers prepared for tracing.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    obscurance::backend::worker_pool(Some(threads)).expect("bench thread pool")
}

/// Panics unless two backends' values for the same points have the same mean within
/// [`CROSS_CHECK_TOLERANCE`].
pub fn cross_check(what: &str, embree: &[f32], obvhs: &[f32]) {
    assert_eq!(embree.len(), obvhs.len(), "{what}: different point counts");
    let mean = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64;
    let (e, o) = (mean(embree), mean(obvhs));
    assert!(
        (e - o).abs() <= CROSS_CHECK_TOLERANCE,
        "CROSS-CHECK FAILED for {what}: mean obscurance {e} on Embree, {o} on obvhs"
    );
    eprintln!("cross-check {what}: Embree {e:.6}, obvhs {o:.6}");
}
