//! The integration tests, built as one binary.

mod analytic;
mod assets_util;
mod backends_agree;
mod bake;
mod bake_maps;
mod bake_shards;
mod cli;
mod contact;
mod convert;
mod corpus;
mod formats;
mod gltf_input;
mod gltf_keep;
mod gltf_loaded;
mod gltf_output;
mod limits;
mod messages;
mod obj_input;
mod outputs;
mod outputs_special;
mod ply_stl_input;
mod roundtrip;
mod stability;
mod stability_geometry;
mod study_cli;
mod util;
