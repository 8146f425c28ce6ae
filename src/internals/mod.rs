//! What the benchmarks need from inside the crate, behind the `internals` feature: not part of
//! the public API, and free to change with any release.

pub mod backend;
pub mod estimator;
