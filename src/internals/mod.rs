//! What the benchmarks need from inside the crate, and the fixtures the tests and benchmarks
//! share ([`testing`], [`gltf_build`]), behind the `internals` feature: not part of the public API, and free
//! to change with any release.

pub mod backend;
pub mod estimator;
pub mod gltf_build;
pub mod testing;
