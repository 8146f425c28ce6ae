//! Mesh builders for the tests (random triangle soups and axis-aligned boxes), the backends
//! each test runs on, and the worker pool tests trace in.

use std::sync::OnceLock;

use glam::Vec3;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

use obscurance::scene::TriangleMesh;

/// The corner indices (bit 0: x, bit 1: y, bit 2: z) of a box's six faces, counter-clockwise
/// seen from outside.
const BOX_FACES: [[u32; 4]; 6] = [
    [0, 4, 6, 2],
    [1, 3, 7, 5],
    [0, 1, 5, 4],
    [2, 6, 7, 3],
    [0, 2, 3, 1],
    [4, 5, 7, 6],
];

/// A point uniformly distributed in the cube `[-1, 1]³`.
pub fn random_point(rng: &mut StdRng) -> Vec3 {
    Vec3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    )
}

/// A uniformly distributed unit direction.
pub fn random_dir(rng: &mut StdRng) -> Vec3 {
    loop {
        let v = random_point(rng);
        let len2 = v.length_squared();
        if len2 > 1e-4 && len2 <= 1.0 {
            return v / len2.sqrt();
        }
    }
}

/// A soup of `n` random triangles of size about 0.5 with corners in `[-1.3, 1.3]³`, scaled by
/// `scale`.
pub fn random_soup(n: usize, seed: u64, scale: f32) -> TriangleMesh {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut positions = Vec::with_capacity(3 * n);
    for _ in 0..n {
        let centre = random_point(&mut rng);
        for _ in 0..3 {
            positions.push((centre + 0.3 * random_point(&mut rng)) * scale);
        }
    }
    let triangles = (0..n as u32)
        .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
        .collect();
    TriangleMesh::new(positions, triangles, None)
}

/// Axis-aligned boxes `(min, max)` as one mesh of 12 triangles per box, normals outward.
pub fn boxes(bounds: &[(Vec3, Vec3)]) -> TriangleMesh {
    let mut positions = Vec::with_capacity(8 * bounds.len());
    let mut triangles = Vec::with_capacity(12 * bounds.len());
    for &(min, max) in bounds {
        let base = positions.len() as u32;
        for k in 0..8u32 {
            let pick = |bit: u32, lo: f32, hi: f32| if k & bit == 0 { lo } else { hi };
            positions.push(Vec3::new(
                pick(1, min.x, max.x),
                pick(2, min.y, max.y),
                pick(4, min.z, max.z),
            ));
        }
        for [a, b, c, d] in BOX_FACES {
            triangles.push([base + a, base + b, base + c]);
            triangles.push([base + a, base + c, base + d]);
        }
    }
    TriangleMesh::new(positions, triangles, None)
}

/// The library's worker pool (FTZ/DAZ set in every worker, as in every job), shared by the
/// tests.
pub fn pool() -> &'static rayon::ThreadPool {
    static POOL: OnceLock<rayon::ThreadPool> = OnceLock::new();
    POOL.get_or_init(|| obscurance::backend::worker_pool(None).expect("test worker pool"))
}

/// Runs `f` on a worker of [`pool`], in the floating-point mode production traces in.
pub fn in_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    pool().install(f)
}

/// Runs `$body` with `$b` bound to each compiled-in backend (brute force, then Embree and
/// obvhs where their features are on) over `$mesh`, a `TriangleMesh` or an `Arc` of one, on a
/// worker of [`pool`].
macro_rules! each_backend {
    ($mesh:expr, |$b:ident| $body:expr) => {{
        let mesh: std::sync::Arc<obscurance::scene::TriangleMesh> = ($mesh).into();
        let config = obscurance::backend::BackendConfig::default();
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::brute::BruteForceBackend::new(mesh.clone(), &config)
                .expect("brute");
            $body
        });
        #[cfg(feature = "embree")]
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::embree::EmbreeBackend::new(mesh.clone(), &config)
                .expect("embree");
            $body
        });
        #[cfg(feature = "obvhs")]
        $crate::util::in_pool(|| {
            let $b = obscurance::backend::obvhs::ObvhsBackend::new(mesh.clone(), &config)
                .expect("obvhs");
            $body
        });
    }};
}
pub(crate) use each_backend;
