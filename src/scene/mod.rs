//! Scenes: the triangle mesh, its loaders (OBJ, glTF, PLY, STL, chosen by content), the
//! optional TOML sidecar, the contact index (the surfaces a point lies on besides its own) and
//! the UV unwrapper.

mod asset;
mod contact;
pub mod gltf;
mod mesh;
mod obj;
mod ply;
mod sidecar;
mod stl;
pub mod unwrap;

pub use asset::{
    AssetInfo, LoadOptions, LoadedMesh, MeshFormat, SUPPORTED_FORMATS, content_hash, detect_format,
    load_estimate, load_mesh,
};
pub use contact::{CONTACT_MIN_ANGLE_DEG, ContactIndex};
pub use mesh::{MAX_MAGNITUDE, MIN_MAGNITUDE, TriangleMesh, unit_scale};
pub use sidecar::{
    CameraDefaults, CameraSpec, DEFAULT_DMAX_FRACTION, ImageDefaults, Scene, SceneDefaults,
    sidecar_path,
};
