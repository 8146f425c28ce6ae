//! Scenes: the triangle mesh, its OBJ loader, the optional TOML sidecar, and the contact index
//! (the surfaces a point lies on besides its own).

mod contact;
mod mesh;
mod obj;
mod sidecar;

pub use contact::{CONTACT_MIN_ANGLE_DEG, ContactIndex};
pub use mesh::{MAX_MAGNITUDE, MIN_MAGNITUDE, TriangleMesh, unit_scale};
pub use obj::load_obj;
pub use sidecar::{
    CameraDefaults, CameraSpec, DEFAULT_DMAX_FRACTION, ImageDefaults, Scene, SceneDefaults,
    sidecar_path,
};
