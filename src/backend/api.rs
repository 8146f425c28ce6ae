//! What every backend is and says: the [`RayBackend`] trait, its [`Hit`], its configuration
//! ([`BackendConfig`]), what it reports ([`BackendInfo`]) and which one to use
//! ([`BackendKind`]).

use crate::geom::{Ray, RaySlice};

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
    /// Hits on a triangle's back side (`triangle::is_back_side`: the ray travels along its
    /// face normal) do not count: the ray passes through, as if the face were one-sided.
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
