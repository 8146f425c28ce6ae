//! glTF test files built in code: a [`GltfBuilder`] gathers accessors (one binary buffer),
//! meshes, nodes and scenes as JSON, and writes the asset three ways (external `.bin`, data
//! URI, GLB) so that tests never depend on hand-edited binary files.

use std::path::{Path, PathBuf};

use base64::Engine;
use serde_json::{Value, json};

/// How [`GltfBuilder::json`] gives the buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BufferAt<'a> {
    /// A file beside the glTF, by this relative URI.
    File(&'a str),
    /// A base64 data URI.
    DataUri,
    /// The GLB binary chunk (no `uri`).
    Glb,
}

/// A glTF 2.0 document under construction, with its one binary buffer.
#[derive(Clone, Debug, Default)]
pub struct GltfBuilder {
    /// The buffer's bytes.
    pub bin: Vec<u8>,
    /// `bufferViews`.
    pub views: Vec<Value>,
    /// `accessors`.
    pub accessors: Vec<Value>,
    /// `meshes`.
    pub meshes: Vec<Value>,
    /// `nodes`.
    pub nodes: Vec<Value>,
    /// `scenes`; `scene` is 0 where there are any.
    pub scenes: Vec<Value>,
    /// Top-level fields added to (or replacing those of) the document.
    pub extra: serde_json::Map<String, Value>,
}

impl GltfBuilder {
    /// An empty document.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends `bytes` (4-byte aligned) as a buffer view; returns its index.
    pub fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        self.views.len() - 1
    }

    /// An accessor over a new view of `bytes`: `count` elements of `type_` (`"VEC3"`, …) and
    /// `component_type` (5126 float, 5123 u16, …); `more` is merged into it. Returns its index.
    pub fn accessor(
        &mut self,
        bytes: &[u8],
        count: usize,
        type_: &str,
        component_type: u32,
        more: Value,
    ) -> usize {
        let view = self.view(bytes);
        let mut a = json!({"bufferView": view, "count": count, "type": type_, "componentType": component_type});
        if let (Some(a), Value::Object(more)) = (a.as_object_mut(), more) {
            a.extend(more);
        }
        self.accessors.push(a);
        self.accessors.len() - 1
    }

    /// A float VEC3 POSITION accessor (with the min and max glTF requires).
    pub fn positions(&mut self, p: &[[f32; 3]]) -> usize {
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for v in p {
            for k in 0..3 {
                lo[k] = lo[k].min(v[k]);
                hi[k] = hi[k].max(v[k]);
            }
        }
        let bytes: Vec<u8> = p.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        self.accessor(&bytes, p.len(), "VEC3", 5126, json!({"min": lo, "max": hi}))
    }

    /// A float accessor of `n`-vectors (`"VEC2"`, `"VEC3"`).
    pub fn floats(&mut self, values: &[f32], type_: &str, n: usize) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|f| f.to_le_bytes()).collect();
        self.accessor(&bytes, values.len() / n, type_, 5126, json!({}))
    }

    /// A normalised unsigned-short VEC2 accessor (texture coordinates).
    pub fn uvs_u16(&mut self, t: &[[u16; 2]]) -> usize {
        let bytes: Vec<u8> = t.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, t.len(), "VEC2", 5123, json!({"normalized": true}))
    }

    /// A u32 index accessor.
    pub fn indices(&mut self, i: &[u32]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(&bytes, i.len(), "SCALAR", 5125, json!({}))
    }

    /// A mesh of these primitives (JSON objects); returns its index.
    pub fn mesh(&mut self, primitives: Vec<Value>) -> usize {
        self.meshes.push(json!({"primitives": primitives}));
        self.meshes.len() - 1
    }

    /// A node (a JSON object); returns its index.
    pub fn node(&mut self, node: Value) -> usize {
        self.nodes.push(node);
        self.nodes.len() - 1
    }

    /// A scene of these root nodes; returns its index.
    pub fn scene(&mut self, nodes: &[usize]) -> usize {
        self.scenes.push(json!({"nodes": nodes}));
        self.scenes.len() - 1
    }

    /// The document, with the buffer at `at`.
    pub fn json(&self, at: BufferAt) -> Value {
        let mut buffer = json!({"byteLength": self.bin.len()});
        match at {
            BufferAt::File(uri) => buffer["uri"] = json!(uri),
            BufferAt::DataUri => {
                let b64 = base64::engine::general_purpose::STANDARD.encode(&self.bin);
                buffer["uri"] = json!(format!("data:application/octet-stream;base64,{b64}"));
            }
            BufferAt::Glb => {}
        }
        let mut doc = json!({
            "asset": {"version": "2.0"},
            "buffers": [buffer],
            "bufferViews": self.views,
            "accessors": self.accessors,
            "meshes": self.meshes,
            "nodes": self.nodes,
        });
        if !self.scenes.is_empty() {
            doc["scenes"] = json!(self.scenes);
            doc["scene"] = json!(0);
        }
        if let Some(d) = doc.as_object_mut() {
            d.extend(self.extra.clone());
        }
        doc
    }

    /// Writes `dir/name.gltf` with its buffer in `dir/name.bin`; returns the glTF's path.
    pub fn write_external(&self, dir: &Path, name: &str) -> PathBuf {
        let bin = format!("{name}.bin");
        write(&dir.join(&bin), &self.bin);
        write_json(
            &dir.join(format!("{name}.gltf")),
            &self.json(BufferAt::File(&bin)),
        )
    }

    /// Writes `dir/name.gltf` with its buffer as a data URI; returns its path.
    pub fn write_data_uri(&self, dir: &Path, name: &str) -> PathBuf {
        write_json(
            &dir.join(format!("{name}.gltf")),
            &self.json(BufferAt::DataUri),
        )
    }

    /// Writes `dir/name.glb`; returns its path.
    pub fn write_glb(&self, dir: &Path, name: &str) -> PathBuf {
        let path = dir.join(format!("{name}.glb"));
        write(&path, &glb(&self.json(BufferAt::Glb), Some(&self.bin)));
        path
    }
}

/// A GLB of this JSON and binary chunk (each padded to 4 bytes, as the format requires).
pub fn glb(json: &Value, bin: Option<&[u8]>) -> Vec<u8> {
    let mut text = json.to_string().into_bytes();
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let mut chunks = Vec::new();
    chunks.extend_from_slice(&(text.len() as u32).to_le_bytes());
    chunks.extend_from_slice(b"JSON");
    chunks.extend_from_slice(&text);
    if let Some(bin) = bin {
        let mut bin = bin.to_vec();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        chunks.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        chunks.extend_from_slice(b"BIN\0");
        chunks.extend_from_slice(&bin);
    }
    let mut out = b"glTF".to_vec();
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(12 + chunks.len() as u32).to_le_bytes());
    out.extend_from_slice(&chunks);
    out
}

/// A unit square in z = 0 (two triangles, +z normals, UVs) as one indexed primitive of mesh 0;
/// returns the builder (no node yet).
pub fn square() -> GltfBuilder {
    let mut b = GltfBuilder::new();
    let p = b.positions(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    let n = b.floats(&[0.0, 0.0, 1.0].repeat(4), "VEC3", 3);
    let t = b.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], "VEC2", 2);
    let i = b.indices(&[0, 1, 2, 0, 2, 3]);
    b.mesh(vec![
        json!({"attributes": {"POSITION": p, "NORMAL": n, "TEXCOORD_0": t}, "indices": i}),
    ]);
    b
}

fn write(path: &Path, bytes: &[u8]) {
    std::fs::write(path, bytes).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

fn write_json(path: &Path, doc: &Value) -> PathBuf {
    write(path, doc.to_string().as_bytes());
    path.to_owned()
}
