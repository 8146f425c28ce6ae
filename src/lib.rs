//! Obscurances — a generalisation of ambient occlusion — computed fast on many-core CPUs.
//!
//! The obscurance of a surface point P with normal n is
//! W(P) = (1/π) ∫ ρ(d(P, ω)) cos θ dω over the hemisphere around n, where d is the distance to
//! the first hit along ω and ρ maps distance to [0, 1]. It is estimated by Monte Carlo with
//! cosine-weighted directions: W ≈ mean of ρ(d) over the samples.
//!
//! Every job the command line runs is a library call: a plan in, a result out
//! ([`jobs::render`], [`jobs::points`], [`jobs::bake`] with its shards and merge,
//! [`jobs::study`]). A small render of the bundled box, kept in memory:
//!
//! ```
//! use obscurance::estimator::{EstimatorConfig, Rho};
//! use obscurance::jobs::render::{RenderPlan, run_render};
//! use obscurance::jobs::{Sampling, Tracing};
//! use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
//! use obscurance::scene::Scene;
//!
//! # fn main() -> obscurance::Result<()> {
//! let scene = Scene::load("scenes/box.obj".as_ref())?;
//! let sampling = Sampling {
//!     sampler: SamplerConfig {
//!         kind: SamplerKind::Halton,
//!         count: SampleCount::grid(4, 4),
//!         seed: 0,
//!         cp: CpMode::Point,
//!     },
//!     // ρ = sqrt, dmax = 0.5 scene units.
//!     estimator: EstimatorConfig::new(Rho::Sqrt, 0.5)?,
//! };
//! let plan = RenderPlan {
//!     scene: &scene,
//!     camera: scene.default_camera(),
//!     width: 32,
//!     height: 24,
//!     sampling,
//!     tracing: Tracing::default(),
//!     out: None,
//!     preview: false,
//!     adaptive: None,
//!     files: Default::default(),
//! };
//! // Jobs run on the current rayon pool; `worker_pool` prepares its threads for tracing.
//! let result = obscurance::backend::worker_pool(None)?.install(|| run_render(&plan))?;
//! assert_eq!(result.film.y.len(), 32 * 24);
//! assert!(result.film.y.iter().all(|w| (0.0..=1.0).contains(w)));
//! # Ok(())
//! # }
//! ```

pub mod backend;
mod cpu;
pub mod error;
pub mod estimator;
pub mod files;
pub mod film;
pub mod geom;
pub mod hash;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod internals;
pub mod jobs;
pub mod limits;
pub mod output;
pub mod sampling;
pub mod scene;
pub mod units;

pub use error::{Error, Result};
