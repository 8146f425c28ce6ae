//! Ray-casting backends: Embree 4 (feature `embree`), obvhs (feature `obvhs`), and a
//! brute-force reference for tests.
//!
//! A backend answers the distance to the nearest hit (obscurance needs ρ(d)), plain occlusion
//! within `t_max` (ambient occlusion, ρ = step) and the nearest hit itself. Each comes in
//! scalar form and in stream form: the estimator hands a backend all the rays of a point, a
//! pixel or a tile at once, and the backend traces them in whatever packets suit it.

pub mod brute;
#[cfg(feature = "embree")]
pub mod embree;
#[cfg(feature = "obvhs")]
pub mod obvhs;
pub mod triangle;

pub use self::triangle::{intersect_triangle, is_back_side};

use std::sync::Arc;

use crate::error::Error;
use crate::geom::{Ray, RaySlice};
use crate::scene::TriangleMesh;

/// The nearest intersection of a ray with the scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Distance along the ray.
    pub t: f32,
    /// Index of the triangle in the mesh.
    pub prim_id: u32,
    /// Barycentric weight of the triangle's corner 1.
    pub b1: f32,
    /// Barycentric weight of the triangle's corner 2.
    pub b2: f32,
}

/// A ray-casting backend over one triangle mesh. Backends are built by an inherent
/// `new(mesh: Arc<TriangleMesh>, config: &BackendConfig) -> Result<Self>`.
///
/// Every query comes in scalar form and in stream form over a structure-of-arrays
/// [`RaySlice`] (rays starting at `t = 0`); a backend traces a stream in whatever packets suit
/// it, and its stream results equal its scalar ones bit for bit.
pub trait RayBackend: Send + Sync {
    /// The backend's name, as the CLI spells it.
    fn name(&self) -> &'static str;

    /// Whether anything is hit in `[ray.t_min, ray.t_max]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// The nearest hit in `[ray.t_min, ray.t_max]`.
    fn nearest_hit(&self, ray: &Ray) -> Option<Hit>;

    /// The distance to the nearest hit in `[ray.t_min, ray.t_max]`, `f32::INFINITY` on a miss.
    fn nearest_distance(&self, ray: &Ray) -> f32 {
        self.nearest_hit(ray).map_or(f32::INFINITY, |h| h.t)
    }

    /// [`RayBackend::occluded`] of each ray of `rays`, written to `out` (same length).
    fn occluded_stream(&self, rays: RaySlice<'_>, out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        for (ray, o) in rays.iter().zip(out) {
            *o = self.occluded(&ray);
        }
    }

    /// [`RayBackend::nearest_distance`] of each ray of `rays`, written to `out`.
    fn nearest_distance_stream(&self, rays: RaySlice<'_>, out: &mut [f32]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        for (ray, o) in rays.iter().zip(out) {
            *o = self.nearest_distance(&ray);
        }
    }

    /// [`RayBackend::nearest_hit`] of each ray of `rays`, written to `out`.
    fn nearest_hit_stream(&self, rays: RaySlice<'_>, out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        for (ray, o) in rays.iter().zip(out) {
            *o = self.nearest_hit(&ray);
        }
    }

    /// What `obscurance info` reports about the backend.
    fn info(&self) -> BackendInfo;
}

/// Options for building a backend.
#[derive(Clone, Debug, Default)]
pub struct BackendConfig {
    /// Threads the backend may use to build its acceleration structure (`None`: all cores).
    pub threads: Option<usize>,
    /// Embree only: trace in robust mode (`RTC_SCENE_FLAG_ROBUST`), which closes the rare
    /// gaps Embree's fast mode leaves where rays leave exactly along a shared edge or vertex
    /// (a closed cube's flat-normal vertex bake: 46 of 3.5 million rays escaped, none in robust
    /// mode), at a cost of 25–35% of the trace rate. The Rust backends' tests are exact either way.
    pub robust: bool,
    /// Hits on a triangle's back side ([`is_back_side`]: the ray travels along its face
    /// normal) do not count: the ray passes through, as if the face were one-sided.
    pub ignore_backfaces: bool,
    /// Most bytes the job may need at its peak, checked against its estimate before its large
    /// buffers are allocated (each job's estimate, and the `limits` module's default);
    /// `None`: a fraction of the memory the process may use.
    pub max_memory: Option<u64>,
}

/// A description of a built backend.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BackendInfo {
    /// The backend's name.
    pub name: &'static str,
    /// The library's version, where it has one (Embree's as reported at run time).
    pub version: Option<String>,
    /// The instruction set the library traces with, where it reports one.
    pub isa: Option<String>,
    /// Seconds spent building the acceleration structure.
    pub build_secs: f64,
    /// Bytes held by the acceleration structure, where known.
    pub memory_bytes: Option<usize>,
    /// Whether Embree traced in robust mode (see [`BackendConfig::robust`]).
    pub robust: bool,
    /// Whether hits on back sides were ignored (see [`BackendConfig::ignore_backfaces`]).
    pub ignore_backfaces: bool,
}

/// Which backend to trace with; the values match the cargo features.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendKind {
    /// Intel Embree 4.
    Embree,
    /// The pure-Rust obvhs BVH.
    Obvhs,
}

impl BackendKind {
    /// The default: Embree where compiled in, else obvhs.
    pub const DEFAULT: BackendKind = if cfg!(feature = "embree") {
        BackendKind::Embree
    } else {
        BackendKind::Obvhs
    };

    /// The name, as the CLI and the cargo feature spell it.
    pub fn name(self) -> &'static str {
        match self {
            BackendKind::Embree => "embree",
            BackendKind::Obvhs => "obvhs",
        }
    }
}

/// Most worker threads per core a pool may have: more only adds contention (tracing is
/// compute-bound), and a mistyped count would otherwise start thousands of threads.
pub const MAX_THREADS_PER_CORE: usize = 4;

/// The most worker threads [`worker_pool`] accepts on this machine:
/// [`MAX_THREADS_PER_CORE`] times its cores.
pub fn max_threads() -> usize {
    MAX_THREADS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// A pool of `threads` workers (`None`: one per core) prepared to trace rays: each sets
/// flush-to-zero and denormals-are-zero when it starts, as Embree asks of every thread that
/// calls it (and the mode every job, bench and test traces in, whatever the backend).
/// `threads` must be between 1 and [`max_threads`].
pub fn worker_pool(threads: Option<usize>) -> crate::Result<rayon::ThreadPool> {
    if let Some(n) = threads {
        let max = max_threads();
        if n == 0 || n > max {
            return Err(Error::invalid_field(
                "threads",
                n,
                format!(
                    "must be between 1 and {max} ({MAX_THREADS_PER_CORE} per core of this machine)"
                ),
            ));
        }
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .start_handler(|_| set_flush_denormals())
        .build()
        .map_err(|e| Error::InvalidConfig(format!("worker threads: {e}")))
}

/// Sets flush-to-zero and denormals-are-zero in the calling thread (a no-op without Embree,
/// whose shim sets them, or off x86).
fn set_flush_denormals() {
    #[cfg(feature = "embree")]
    embree::set_flush_denormals();
}

/// Builds the backend `kind` over `mesh` and calls `$body` with it bound to `$b`, generically:
/// the one place where a runtime backend choice becomes a static type.
#[macro_export]
macro_rules! with_backend {
    ($kind:expr, $mesh:expr, $config:expr, |$b:ident| $body:expr) => {{
        match $kind {
            #[cfg(feature = "embree")]
            $crate::backend::BackendKind::Embree => {
                let $b = $crate::backend::embree::EmbreeBackend::new($mesh, $config)?;
                $body
            }
            #[cfg(feature = "obvhs")]
            $crate::backend::BackendKind::Obvhs => {
                let $b = $crate::backend::obvhs::ObvhsBackend::new($mesh, $config)?;
                $body
            }
            #[allow(unreachable_patterns)]
            other => return Err($crate::error::Error::BackendUnavailable(other.name()).into()),
        }
    }};
}

/// Shorthand used by drivers: a shared mesh.
pub type SharedMesh = Arc<TriangleMesh>;
