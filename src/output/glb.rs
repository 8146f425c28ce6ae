//! The GLB container (glTF 2.0 binary): a 12-byte header, the JSON chunk (padded with spaces)
//! and one BIN chunk (padded with zeros), and [`Bin`], the binary buffer the glTF writers fill
//! with buffer views and accessors.

use std::io::Write;
use std::path::Path;

use serde_json::{Value, json};

use super::atomic::PendingFile;
use super::io::write_error;
use crate::error::{Error, Result};

/// glTF's `ARRAY_BUFFER` buffer-view target (vertex attributes).
pub(crate) const ARRAY_BUFFER: u32 = 34962;
/// glTF's `ELEMENT_ARRAY_BUFFER` buffer-view target (indices).
pub(crate) const ELEMENT_ARRAY_BUFFER: u32 = 34963;
/// glTF's component type `FLOAT`.
pub(crate) const FLOAT: u32 = 5126;
/// glTF's component type `UNSIGNED_INT`.
pub(crate) const UNSIGNED_INT: u32 = 5125;

/// The GLB's binary buffer, built as buffer views are added, and the views and accessors that
/// describe it (appended to a document's `bufferViews` and `accessors`).
#[derive(Debug, Default)]
pub(crate) struct Bin {
    /// The buffer's bytes.
    pub data: Vec<u8>,
    /// The buffer views (all in buffer 0), in order.
    pub views: Vec<Value>,
    /// The accessors, in order.
    pub accessors: Vec<Value>,
    /// Index of the first new view in the document (views before it are the document's own).
    pub view_base: usize,
    /// Index of the first new accessor in the document.
    pub accessor_base: usize,
}

impl Bin {
    /// An empty buffer whose views and accessors come after `views` and `accessors` existing
    /// ones.
    pub fn after(views: usize, accessors: usize) -> Bin {
        Bin {
            view_base: views,
            accessor_base: accessors,
            ..Bin::default()
        }
    }

    /// Appends `bytes` at the next 4-byte boundary (every accessor's component fits it) and
    /// returns that offset.
    pub fn append(&mut self, bytes: &[u8]) -> usize {
        self.data.resize(self.data.len().next_multiple_of(4), 0);
        let at = self.data.len();
        self.data.extend_from_slice(bytes);
        at
    }

    /// Appends `bytes` as a buffer view (with `target` where given) and returns its index in
    /// the document.
    pub fn view(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        let offset = self.append(bytes);
        let mut view = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
        if let Some(t) = target {
            view["target"] = json!(t);
        }
        self.views.push(view);
        self.view_base + self.views.len() - 1
    }

    /// Appends float vertex data, `width` floats per vertex, as a view and an accessor of
    /// `kind` (`SCALAR`, `VEC2`, …); POSITION gets its `min` and `max` (`bounds`). Returns the
    /// accessor's index.
    pub fn floats(&mut self, data: &[f32], width: usize, kind: &str, bounds: bool) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.view(&bytes, Some(ARRAY_BUFFER));
        let count = data.len() / width.max(1);
        let mut accessor = json!({
            "bufferView": view, "componentType": FLOAT, "count": count, "type": kind
        });
        if bounds && count > 0 {
            let mut min = vec![f32::INFINITY; width];
            let mut max = vec![f32::NEG_INFINITY; width];
            for v in data.chunks_exact(width) {
                for (k, &x) in v.iter().enumerate() {
                    min[k] = min[k].min(x);
                    max[k] = max[k].max(x);
                }
            }
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        self.accessors.push(accessor);
        self.accessor_base + self.accessors.len() - 1
    }

    /// Appends triangle indices as a view and a `SCALAR` `UNSIGNED_INT` accessor; returns the
    /// accessor's index.
    pub fn indices(&mut self, tris: &[[u32; 3]]) -> usize {
        let bytes: Vec<u8> = tris
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let view = self.view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.accessors.push(json!({
            "bufferView": view, "componentType": UNSIGNED_INT, "count": tris.len() * 3,
            "type": "SCALAR"
        }));
        self.accessor_base + self.accessors.len() - 1
    }

    /// Appends the views and accessors to `doc`'s arrays and sets its one buffer's length.
    pub fn finish(self, doc: &mut Value) -> Vec<u8> {
        extend(doc, "bufferViews", self.views);
        extend(doc, "accessors", self.accessors);
        if !self.data.is_empty() {
            doc["buffers"] = json!([{ "byteLength": self.data.len() }]);
        } else if let Some(map) = doc.as_object_mut() {
            map.remove("buffers");
        }
        self.data
    }
}

/// Appends `items` to the array `doc[key]` (created where missing), leaving no empty array.
pub(crate) fn extend(doc: &mut Value, key: &str, items: Vec<Value>) {
    if items.is_empty() {
        return;
    }
    match doc.get_mut(key).and_then(Value::as_array_mut) {
        Some(array) => array.extend(items),
        None => doc[key] = Value::Array(items),
    }
}

/// The GLB file of `doc` with `bin` as its BIN chunk (none when empty).
pub(crate) fn glb_bytes(path: &Path, doc: &Value, bin: &[u8]) -> Result<Vec<u8>> {
    let mut text = serde_json::to_vec(doc)
        .map_err(|e| Error::InvalidConfig(format!("{}: {e}", path.display())))?;
    text.resize(text.len().next_multiple_of(4), b' ');
    let padded = bin.len().next_multiple_of(4);
    let chunks = 8 + text.len() + if bin.is_empty() { 0 } else { 8 + padded };
    let total = u32::try_from(12 + chunks).map_err(|_| {
        Error::InvalidConfig(format!("{}: the GLB would exceed 4 GiB", path.display()))
    })?;
    let mut out = Vec::with_capacity(total as usize);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&total.to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    if !bin.is_empty() {
        out.extend_from_slice(&(padded as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(bin);
        out.resize(total as usize, 0);
    }
    Ok(out)
}

/// Writes `doc` and `bin` as a GLB to a temporary for `path`; returns the pending file.
pub(crate) fn write_glb_file(path: &Path, doc: &Value, bin: &[u8]) -> Result<PendingFile> {
    let bytes = glb_bytes(path, doc, bin)?;
    PendingFile::write(path, |w| w.write_all(&bytes).map_err(write_error(path)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_are_aligned_and_lengths_add_up() {
        let mut bin = Bin::after(0, 0);
        let a = bin.floats(&[1.0, 2.0, 3.0], 3, "VEC3", true);
        bin.append(&[7]);
        let b = bin.indices(&[[0, 0, 0]]);
        assert_eq!((a, b), (0, 1));
        assert_eq!(bin.views[1]["byteOffset"], 16);
        let mut doc = json!({ "asset": { "version": "2.0" } });
        let data = bin.finish(&mut doc);
        assert_eq!(doc["accessors"][0]["max"], json!([1.0, 2.0, 3.0]));
        let glb = glb_bytes(Path::new("t.glb"), &doc, &data).expect("glb");
        assert_eq!(glb.len() % 4, 0);
        assert_eq!(
            u32::from_le_bytes([glb[8], glb[9], glb[10], glb[11]]) as usize,
            glb.len()
        );
        let json_len = u32::from_le_bytes([glb[12], glb[13], glb[14], glb[15]]) as usize;
        assert_eq!(&glb[20 + json_len + 4..20 + json_len + 8], b"BIN\0");
    }
}
