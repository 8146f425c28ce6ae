//! Converters from a loaded mesh to OBJ and glTF (the PLY and STL writers are in
//! `assets_util`), from the mesh's arrays, never hand-edited files. Coordinates are written as
//! f32's shortest round-trip decimal in text and as raw f32 in binary, so every format
//! carries the same bits.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use obscurance::internals::gltf_build::GltfBuilder;
use serde_json::json;

use crate::assets_util::MeshData;

/// Writes `mesh` as OBJ (`v` and `f` lines, one object).
pub fn write_obj(mesh: &MeshData, path: &Path) -> PathBuf {
    let mut text = String::from("# written by the test converters\no converted\n");
    for p in &mesh.positions {
        writeln!(text, "v {} {} {}", p.x, p.y, p.z).expect("fmt");
    }
    for [a, b, c] in &mesh.triangles {
        writeln!(text, "f {} {} {}", a + 1, b + 1, c + 1).expect("fmt");
    }
    std::fs::write(path, text).expect("write OBJ");
    path.to_owned()
}

/// `mesh` as a glTF document: the triangles split over two nodes under a root, each drawing
/// one primitive of its own vertices (renumbered in first-use order), so the loader's node
/// walk and vertex offsets are exercised while the triangle order stays the mesh's.
pub fn gltf_of(mesh: &MeshData) -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let half = mesh.triangles.len() / 2;
    let mut children = Vec::new();
    for part in [&mesh.triangles[..half], &mesh.triangles[half..]] {
        let mut map = HashMap::new();
        let mut verts = Vec::new();
        let mut idx = Vec::new();
        for &i in part.iter().flatten() {
            let n = *map.entry(i).or_insert_with(|| {
                verts.push(mesh.positions[i as usize].to_array());
                verts.len() as u32 - 1
            });
            idx.push(n);
        }
        let pos = b.positions(&verts);
        let ind = b.indices(&idx);
        let m = b.mesh(vec![
            json!({"attributes": {"POSITION": pos}, "indices": ind, "mode": 4}),
        ]);
        children.push(b.node(json!({ "mesh": m })));
    }
    let root = b.node(json!({ "children": children }));
    b.scene(&[root]);
    b
}
