//! Scenes: the triangle mesh, its loaders (OBJ, glTF, PLY, STL, chosen by content), the
//! optional TOML sidecar, the contact index (the surfaces a point lies on besides its own) and
//! the UV unwrapper.

mod asset;
mod contact;
pub mod gltf;
mod loaded;
mod mesh;
mod obj;
mod ply;
mod sidecar;
mod stl;
pub mod unwrap;

pub use asset::{SUPPORTED_FORMATS, detect_format, load_estimate, load_mesh};
pub use contact::{CONTACT_MIN_ANGLE_DEG, ContactIndex};
pub use loaded::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat, content_hash};
pub use mesh::{MAX_MAGNITUDE, MIN_MAGNITUDE, TriangleMesh, unit_scale};
pub use sidecar::{
    CameraDefaults, CameraSpec, DEFAULT_DMAX_FRACTION, ImageDefaults, Scene, SceneDefaults,
    sidecar_path,
};
