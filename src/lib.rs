//! Obscurances — a generalisation of ambient occlusion — computed fast on many-core CPUs.
//!
//! The obscurance of a surface point P with normal n is
//! W(P) = (1/π) ∫ ρ(d(P, ω)) cos θ dω over the hemisphere around n, where d is the distance to
//! the first hit along ω and ρ maps distance to [0, 1]. It is estimated by Monte Carlo with
//! cosine-weighted directions: W ≈ mean of ρ(d) over the samples.

pub mod backend;
mod cpu;
pub mod error;
pub mod estimator;
pub mod film;
pub mod geom;
pub mod hash;
#[cfg(feature = "internals")]
#[doc(hidden)]
pub mod internals;
pub mod jobs;
pub mod output;
pub mod sampling;
pub mod scene;

pub use error::{Error, Result};
