//! What the fuzz targets share: the loaders read files, so each input is written to a scratch
//! file first (under `TMPDIR`, which `scripts/fuzz` points at a temporary directory).

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// This process's scratch directory, created on first use.
pub fn scratch_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("obscurance-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch directory");
        dir
    })
}

/// Writes `bytes` to the scratch file `name` and returns its path.
pub fn scratch_file(name: &str, bytes: &[u8]) -> PathBuf {
    let path = scratch_dir().join(name);
    std::fs::write(&path, bytes).expect("scratch file");
    path
}

/// Splits off the input's first byte, which selects how a target frames the rest (so that the
/// fuzzer can reach what lies behind a checksum).
pub fn mode(data: &[u8]) -> (u8, &[u8]) {
    match data.split_first() {
        Some((&m, rest)) => (m, rest),
        None => (0, data),
    }
}

/// The invariants of every loaded mesh: triangles, each indexing the mesh's vertices, finite
/// positions, one UV and one normal per vertex where there are any, finite bounds.
pub fn check_mesh(mesh: &obscurance::scene::TriangleMesh) {
    let n = mesh.num_vertices();
    assert!(mesh.num_triangles() > 0);
    assert!(mesh.indices().iter().flatten().all(|&i| (i as usize) < n));
    assert!((0..n as u32).all(|i| mesh.vertex(i).is_finite()));
    if let Some(uvs) = mesh.uvs() {
        assert_eq!(uvs.len(), n);
        assert!(uvs.iter().all(|t| t.is_finite()));
    }
    if let Some(normals) = mesh.vertex_normals() {
        assert_eq!(normals.len(), n);
    }
    assert!(mesh.bounds().diagonal().is_finite());
}
