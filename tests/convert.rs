//! Converters from a loaded mesh to every format the loader reads, written from the mesh's
//! arrays (never hand-edited files), for tests that one mesh gives the same results through
//! every format. Coordinates are written as f32's shortest round-trip decimal in text formats
//! and as raw f32 in binary ones, so every format carries the same bits.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use obscurance::scene::TriangleMesh;

/// A mesh's positions and triangles, the part every format carries.
pub struct Soup {
    /// Vertex positions.
    pub positions: Vec<[f32; 3]>,
    /// Triangles, as indices into `positions`.
    pub triangles: Vec<[u32; 3]>,
}

impl Soup {
    /// The positions and (non-degenerate) triangles of `mesh`.
    pub fn of(mesh: &TriangleMesh) -> Soup {
        Soup {
            positions: (0..mesh.num_vertices() as u32)
                .map(|i| mesh.vertex(i).to_array())
                .collect(),
            triangles: mesh.indices().to_vec(),
        }
    }
}

/// Writes `soup` as OBJ (`v` and `f` lines, one object).
pub fn write_obj(soup: &Soup, path: &Path) -> PathBuf {
    let mut text = String::from("# written by the test converters\no converted\n");
    for [x, y, z] in &soup.positions {
        writeln!(text, "v {x} {y} {z}").expect("fmt");
    }
    for [a, b, c] in &soup.triangles {
        writeln!(text, "f {} {} {}", a + 1, b + 1, c + 1).expect("fmt");
    }
    std::fs::write(path, text).expect("write OBJ");
    path.to_owned()
}

/// The glTF JSON for `soup` with its one buffer (positions then u32 indices) of
/// `buffer_len` bytes at `uri` (`None`: the GLB's binary chunk). The triangles are split
/// over two nodes, each with one primitive of its own vertices, so the loader's node walk
/// and vertex offsets are exercised; the triangle order is the soup's.
fn gltf_json(soup: &Soup, uri: Option<String>, buffer_len: usize) -> (serde_json::Value, Vec<u8>) {
    let half = soup.triangles.len() / 2;
    let mut bin = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut meshes = Vec::new();
    for part in [&soup.triangles[..half], &soup.triangles[half..]] {
        // Each part's vertices, renumbered in first-use order.
        let mut map = std::collections::HashMap::new();
        let mut verts: Vec<[f32; 3]> = Vec::new();
        let mut idx = Vec::new();
        for t in part {
            for &i in t {
                let n = *map.entry(i).or_insert_with(|| {
                    verts.push(soup.positions[i as usize]);
                    verts.len() as u32 - 1
                });
                idx.push(n);
            }
        }
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for v in &verts {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let pos_offset = bin.len();
        for v in &verts {
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        let idx_offset = bin.len();
        for i in &idx {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        let a = accessors.len();
        views.push(serde_json::json!({"buffer": 0, "byteOffset": pos_offset,
            "byteLength": idx_offset - pos_offset, "target": 34962}));
        views.push(serde_json::json!({"buffer": 0, "byteOffset": idx_offset,
            "byteLength": bin.len() - idx_offset, "target": 34963}));
        accessors.push(serde_json::json!({"bufferView": a, "componentType": 5126,
            "count": verts.len(), "type": "VEC3", "min": lo, "max": hi}));
        accessors.push(
            serde_json::json!({"bufferView": a + 1, "componentType": 5125,
            "count": idx.len(), "type": "SCALAR"}),
        );
        meshes.push(serde_json::json!({"primitives": [
            {"attributes": {"POSITION": a}, "indices": a + 1, "mode": 4}]}));
    }
    let mut buffer = serde_json::json!({"byteLength": buffer_len.max(bin.len())});
    if let Some(uri) = uri {
        buffer["uri"] = uri.into();
    }
    let json = serde_json::json!({
        "asset": {"version": "2.0", "generator": "obscurance test converters"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"children": [1, 2]}, {"mesh": 0}, {"mesh": 1}],
        "meshes": meshes,
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    });
    (json, bin)
}

/// Writes `soup` as glTF JSON with its buffer in `NAME.bin` beside it.
pub fn write_gltf(soup: &Soup, path: &Path) -> PathBuf {
    let bin_name = format!(
        "{}.bin",
        path.file_stem().and_then(|s| s.to_str()).expect("name")
    );
    let (json, bin) = gltf_json(soup, Some(bin_name.clone()), 0);
    std::fs::write(path.with_file_name(&bin_name), &bin).expect("write bin");
    std::fs::write(path, serde_json::to_vec_pretty(&json).expect("json")).expect("write glTF");
    path.to_owned()
}

/// Writes `soup` as a GLB (JSON chunk, binary chunk).
pub fn write_glb(soup: &Soup, path: &Path) -> PathBuf {
    let (_, bin) = gltf_json(soup, None, 0);
    let (json, _) = gltf_json(soup, None, bin.len());
    let mut json = serde_json::to_vec(&json).expect("json");
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    let mut bin = bin;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    std::fs::write(path, out).expect("write GLB");
    path.to_owned()
}
