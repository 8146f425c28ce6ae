//! Ray-casting backends: Embree 4 (feature `embree`), obvhs (feature `obvhs`), and a
//! brute-force reference for tests.
//!
//! A backend answers the distance to the nearest hit (obscurance needs ρ(d)), plain occlusion
//! within `t_max` (ambient occlusion, ρ = step) and the nearest hit itself. Each comes in
//! scalar form and in stream form: the estimator hands a backend all the rays of a point, a
//! pixel or a tile at once, and the backend traces them in whatever packets suit it.

mod api;
pub mod brute;
#[cfg(feature = "embree")]
pub mod embree;
#[cfg(feature = "obvhs")]
pub mod obvhs;
pub mod triangle;

pub use self::api::{BackendConfig, BackendInfo, BackendKind, Hit, RayBackend};
pub use self::triangle::{intersect_triangle, is_back_side};

use std::sync::Arc;

use crate::error::Error;
use crate::scene::TriangleMesh;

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
