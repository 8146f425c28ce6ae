//! The integration tests, built as one binary.

mod analytic;
mod bake;
mod bake_shards;
mod backends_agree;
mod cli;
mod shapes;
mod stability;
mod stability_geometry;
mod study_cli;
mod util;
