//! Scenes: the triangle mesh, its OBJ loader and the optional TOML sidecar.

mod mesh;

pub use mesh::TriangleMesh;
