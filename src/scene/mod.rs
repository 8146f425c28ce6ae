//! Scenes: the triangle mesh, its OBJ loader and the optional TOML sidecar.

mod mesh;
mod obj;
mod sidecar;

pub use mesh::TriangleMesh;
pub use obj::load_obj;
pub use sidecar::{
    CameraDefaults, CameraSpec, DEFAULT_DMAX_FRACTION, ImageDefaults, Scene, SceneDefaults,
};
