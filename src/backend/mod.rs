//! Ray-casting backends: Embree 4 (feature `embree`), obvhs (feature `obvhs`), and a
//! brute-force reference for tests.
//!
//! A backend answers two queries: the distance to the nearest hit (obscurance needs ρ(d)) and
//! plain occlusion within `t_max` (ambient occlusion, ρ = step). Each comes in scalar form and
//! in batch ("stream") form: the estimator hands a backend all the rays of a point, a pixel or a
//! tile at once, and the backend traces them in whatever packet width suits it.

pub mod brute;
#[cfg(feature = "embree")]
pub mod embree;
#[cfg(feature = "obvhs")]
pub mod obvhs;

use std::sync::Arc;

use glam::Vec3;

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
pub trait RayBackend: Send + Sync {
    /// Rays per packet the backend traces natively (1 for scalar backends).
    const PACKET_WIDTH: usize;

    /// The backend's name, as the CLI spells it.
    fn name(&self) -> &'static str;

    /// Whether anything is hit in `[ray.t_min, ray.t_max]`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// The nearest hit in `[ray.t_min, ray.t_max]`.
    fn nearest_hit(&self, ray: &Ray) -> Option<Hit>;

    /// Occlusion of each ray of a batch, written to `out` (same length as `rays`).
    fn occluded_batch(&self, rays: &[Ray], out: &mut [bool]) {
        debug_assert_eq!(rays.len(), out.len());
        for (ray, o) in rays.iter().zip(out) {
            *o = self.occluded(ray);
        }
    }

    /// Nearest-hit distance of each ray of a batch, written to `out`; `f32::INFINITY` where a
    /// ray hits nothing within its `t_max`.
    fn nearest_distance_batch(&self, rays: &[Ray], out: &mut [f32]) {
        debug_assert_eq!(rays.len(), out.len());
        for (ray, o) in rays.iter().zip(out) {
            *o = self.nearest_hit(ray).map_or(f32::INFINITY, |h| h.t);
        }
    }

    /// Occlusion of each ray of a structure-of-arrays batch, written to `out`. By default the
    /// rays go to [`RayBackend::occluded_batch`] in runs of [`STREAM_RUN`].
    fn occluded_stream(&self, rays: RaySlice<'_>, out: &mut [bool]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        let mut run = Vec::with_capacity(STREAM_RUN);
        for (rays, out) in rays.chunks(STREAM_RUN).zip(out.chunks_mut(STREAM_RUN)) {
            run.clear();
            run.extend(rays.iter());
            self.occluded_batch(&run, out);
        }
    }

    /// Nearest-hit distance of each ray of a structure-of-arrays batch (`f32::INFINITY` on a
    /// miss), written to `out`. By default the rays go to
    /// [`RayBackend::nearest_distance_batch`] in runs of [`STREAM_RUN`].
    fn nearest_distance_stream(&self, rays: RaySlice<'_>, out: &mut [f32]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        let mut run = Vec::with_capacity(STREAM_RUN);
        for (rays, out) in rays.chunks(STREAM_RUN).zip(out.chunks_mut(STREAM_RUN)) {
            run.clear();
            run.extend(rays.iter());
            self.nearest_distance_batch(&run, out);
        }
    }

    /// The nearest hit of each ray of a structure-of-arrays batch, written to `out`. By
    /// default one [`RayBackend::nearest_hit`] per ray.
    fn nearest_hit_stream(&self, rays: RaySlice<'_>, out: &mut [Option<Hit>]) {
        assert_eq!(rays.len(), out.len(), "one output per ray");
        for (ray, o) in rays.iter().zip(out) {
            *o = self.nearest_hit(&ray);
        }
    }

    /// What `obscurance info` reports about the backend.
    fn info(&self) -> BackendInfo;
}

/// Rays per run the default stream methods convert to [`Ray`]s at a time (a multiple of every
/// packet width; 8 KiB of rays).
pub const STREAM_RUN: usize = 256;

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

/// Prepares the calling thread to trace rays: sets flush-to-zero and denormals-are-zero, as
/// Embree asks of every thread that calls it. Drivers call it from each worker thread's start
/// handler.
pub fn prepare_worker_thread() {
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

/// Ray-triangle intersection shared by the Rust backends: Möller–Trumbore in f32 with the
/// edge tests made inclusive, so rays through shared edges and vertices hit one of the
/// triangles. Returns `(t, b1, b2)` for a hit with `t` in `[t_min, t_max]`.
#[inline]
pub fn intersect_triangle(ray: &Ray, a: Vec3, b: Vec3, c: Vec3) -> Option<(f32, f32, f32)> {
    let e1 = b - a;
    let e2 = c - a;
    let pvec = ray.dir.cross(e2);
    let det = e1.dot(pvec);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tvec = ray.origin - a;
    let b1 = tvec.dot(pvec) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let qvec = tvec.cross(e1);
    let b2 = ray.dir.dot(qvec) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(qvec) * inv;
    (t >= ray.t_min && t <= ray.t_max).then_some((t, b1, b2))
}

/// Shorthand used by drivers: a shared mesh.
pub type SharedMesh = Arc<TriangleMesh>;
