//! The glTF document: the GLB container split (every length checked against the file, with
//! byte offsets in the messages), the version checked (glTF 1.0 refused by name), the JSON
//! read by the `gltf` crate and validated, and the required extensions checked against what
//! the loader reads.

use std::path::Path;

use gltf::json::{self, validation::Validate};

use super::refuse;
use crate::error::{Error, Result};
use crate::scene::loaded::structure_estimate;
use crate::units::format_bytes;

/// What the crate's "index out of bounds" lacks: the index and how many there are. The
/// crate's path (`meshes[0].primitives[1].indices`) is read back from the JSON.
fn index_out_of_range(json: &serde_json::Value, path: &str) -> String {
    let pointer: String = path
        .replace("[\"", "/")
        .replace("\"]", "")
        .replace('[', "/")
        .replace(']', "")
        .split('.')
        .map(|s| format!("/{s}"))
        .collect();
    let pointer = pointer.replace("//", "/");
    let Some(index) = json.pointer(&pointer).and_then(|v| v.as_u64()) else {
        return "index out of range".into();
    };
    let field = path
        .rsplit(['.', '['])
        .next()
        .unwrap_or_default()
        .trim_matches(['"', ']']);
    let collection = match field {
        "indices" | "inverseBindMatrices" | "input" | "output" => "accessors",
        "bufferView" => "bufferViews",
        "buffer" => "buffers",
        "mesh" => "meshes",
        "skin" => "skins",
        "camera" => "cameras",
        "material" => "materials",
        "sampler" => "samplers",
        "source" => "images",
        "scene" => "scenes",
        "skeleton" | "node" => "nodes",
        _ if path.contains(".attributes[") || path.contains(".targets[") => "accessors",
        _ if path.contains(".children[")
            || path.contains(".joints[")
            || path.contains(".nodes[") =>
        {
            "nodes"
        }
        _ => return format!("index {index} out of range"),
    };
    let n = json
        .get(collection)
        .and_then(|v| v.as_array())
        .map_or(0, Vec::len);
    format!("index {index} out of range ({n} {collection})")
}

/// The GLB header and chunk type magics.
const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Required extensions the loader may ignore: they change materials, textures or lights, not
/// the geometry obscurance traces.
const GEOMETRY_FREE: [&str; 8] = [
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
    "EXT_texture_avif",
    "MSFT_texture_dds",
    "KHR_lights_punctual",
    "KHR_materials_variants",
    "EXT_lights_image_based",
];

/// Required extensions the loader reads: quantised attributes are decoded like any other
/// component type.
const READ: [&str; 1] = ["KHR_mesh_quantization"];

/// A parsed and validated document, with the JSON as read and the GLB binary chunk.
pub(super) struct Parsed<'a> {
    pub document: gltf::Document,
    pub json: serde_json::Value,
    pub blob: Option<&'a [u8]>,
    /// What the parse holds, as estimated before it ([`json_parse_bytes`]).
    pub parse_bytes: u64,
}

/// `json` with `"nodes": []` in every scene object that has no `nodes`, where there is one.
fn scenes_without_nodes(json: &serde_json::Value) -> Option<serde_json::Value> {
    let lacks = |s: &serde_json::Value| s.as_object().is_some_and(|o| !o.contains_key("nodes"));
    let scenes = json.get("scenes")?.as_array()?;
    if !scenes.iter().any(lacks) {
        return None;
    }
    let mut patched = json.clone();
    for scene in patched.get_mut("scenes")?.as_array_mut()? {
        if let Some(o) = scene.as_object_mut() {
            o.entry("nodes")
                .or_insert_with(|| serde_json::Value::Array(Vec::new()));
        }
    }
    Some(patched)
}

/// Parses `bytes` (a GLB when it starts with the GLB magic, else JSON), once the structures
/// its JSON makes ([`json_parse_bytes`]) fit `max_memory`.
pub(super) fn parse<'a>(
    path: &Path,
    bytes: &'a [u8],
    max_memory: Option<u64>,
) -> Result<Parsed<'a>> {
    let (json_bytes, blob) = if bytes.starts_with(GLB_MAGIC) {
        split_glb(path, bytes)?
    } else {
        // A UTF-8 byte-order mark, which some writers put before the JSON.
        (bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes), None)
    };
    let json_error = |e: serde_json::Error| Error::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("invalid glTF JSON: {e}"),
    };
    let parse_bytes = json_parse_bytes(json_bytes);
    let detail = format!("{} of glTF JSON", format_bytes(json_bytes.len() as u64));
    structure_estimate(parse_bytes, detail).check(max_memory)?;
    let json: serde_json::Value = serde_json::from_slice(json_bytes).map_err(json_error)?;
    check_version(path, &json)?;
    let schema_error = |e: serde_json::Error| Error::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("invalid glTF: {e}"),
    };
    let root: json::Root = match scenes_without_nodes(&json) {
        // `scenes[i].nodes` is optional in glTF 2.0 (a scene may be empty), but the `gltf`
        // crate's schema requires it: such a document is read with `nodes: []` filled in.
        Some(patched) => serde_json::from_value(patched).map_err(schema_error)?,
        None => serde_json::from_slice(json_bytes).map_err(schema_error)?,
    };
    check_extensions(path, &root)?;
    check_position_indices(path, &root)?;
    let mut errors = Vec::new();
    root.validate(
        &root,
        json::Path::new,
        &mut |p: &dyn Fn() -> json::Path, e| {
            errors.push((p(), e));
        },
    );
    let extensions_required = |p: &json::Path| p.as_str().starts_with("extensionsRequired");
    errors.retain(|(p, _)| !extensions_required(p));
    if let Some((p, e)) = errors.first() {
        let more = match errors.len() {
            1 => String::new(),
            n => format!(" (and {} more)", n - 1),
        };
        let what = match e {
            json::validation::Error::IndexOutOfBounds => &index_out_of_range(&json, p.as_str()),
            json::validation::Error::Invalid => "invalid value",
            json::validation::Error::Missing => "missing (required)",
            json::validation::Error::Oversize => "size exceeds the system's limits",
            json::validation::Error::Unsupported => "unsupported",
        };
        return Err(refuse(path, format!("invalid glTF: {p}: {what}{more}")));
    }
    Ok(Parsed {
        document: gltf::Document::from_json_without_validation(root),
        json,
        blob,
        parse_bytes,
    })
}

/// Bytes held for every JSON object once parsed, twice (the JSON tree kept for the output,
/// with its map's node, and the document's typed copy): measured on a document of 2^20 nodes
/// drawing one mesh (18.8 MB), whose load peaked at 1.3 GB before its meshes were built.
const BYTES_PER_JSON_OBJECT: u64 = 1024;

/// Bytes held for every other JSON value (a member or an array element), as
/// [`BYTES_PER_JSON_OBJECT`] was measured.
const BYTES_PER_JSON_VALUE: u64 = 64;

/// The bytes parsing the JSON `text` holds, from a scan that counts its objects (`{`) and its
/// members and elements (`:` and `,`) outside strings, without parsing it: the text itself,
/// [`BYTES_PER_JSON_OBJECT`] per object and [`BYTES_PER_JSON_VALUE`] per other value.
pub(super) fn json_parse_bytes(text: &[u8]) -> u64 {
    let (mut objects, mut values) = (0u64, 0u64);
    let (mut in_string, mut escaped) = (false, false);
    for &b in text {
        if in_string {
            match (escaped, b) {
                (true, _) => escaped = false,
                (false, b'\\') => escaped = true,
                (false, b'"') => in_string = false,
                _ => {}
            }
            continue;
        }
        match b {
            b'"' => in_string = true,
            b'{' => objects += 1,
            b':' | b',' | b'[' => values += 1,
            _ => {}
        }
    }
    (text.len() as u64)
        .saturating_add(objects.saturating_mul(BYTES_PER_JSON_OBJECT))
        .saturating_add(values.saturating_mul(BYTES_PER_JSON_VALUE))
}

/// The JSON chunk and the binary chunk (if any) of the GLB `bytes`. The chunks must lie
/// within the header's length, which must lie within the file; chunks after the binary one
/// are ignored, as the specification asks of unknown chunks.
fn split_glb<'a>(path: &Path, bytes: &'a [u8]) -> Result<(&'a [u8], Option<&'a [u8]>)> {
    let u32_at = |offset: usize| {
        bytes
            .get(offset..offset + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let truncated = |what: &str, offset: usize, need: usize| {
        refuse(
            path,
            format!(
                "truncated GLB: the {what} at byte {offset} needs {need} bytes, the file has {}",
                bytes.len()
            ),
        )
    };
    let (Some(version), Some(length)) = (u32_at(4), u32_at(8)) else {
        return Err(truncated("12-byte header", 0, 12));
    };
    match version {
        2 => {}
        1 => {
            return Err(refuse(
                path,
                "glTF 1.0 is not supported (glTF 2.0 only)".into(),
            ));
        }
        v => {
            return Err(refuse(
                path,
                format!("GLB version {v} is not supported (2 only)"),
            ));
        }
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(refuse(
            path,
            format!(
                "truncated GLB: the header gives a length of {length} bytes, the file has {}",
                bytes.len()
            ),
        ));
    }
    let bytes = &bytes[..length.max(12)];
    let chunk = |offset: usize, name: &str| -> Result<Option<(u32, &'a [u8])>> {
        if offset >= bytes.len() {
            return Ok(None);
        }
        let (Some(len), Some(ty)) = (u32_at(offset), u32_at(offset + 4)) else {
            return Err(truncated(&format!("{name} chunk header"), offset, 8));
        };
        let start = offset + 8;
        let end = start as u64 + len as u64;
        if end > bytes.len() as u64 {
            return Err(refuse(
                path,
                format!(
                    "truncated GLB: the {name} chunk at byte {offset} gives {len} bytes, beyond the GLB's {} bytes",
                    bytes.len()
                ),
            ));
        }
        Ok(Some((ty, &bytes[start..end as usize])))
    };
    let Some((ty, json)) = chunk(12, "JSON")? else {
        return Err(truncated("JSON chunk header", 12, 8));
    };
    if ty != CHUNK_JSON {
        return Err(refuse(
            path,
            format!("malformed GLB: the first chunk (byte 12) has type 0x{ty:08x}, not JSON"),
        ));
    }
    let bin_offset = (20 + json.len()).next_multiple_of(4);
    let blob = match chunk(bin_offset, "binary")? {
        Some((CHUNK_BIN, data)) => Some(data),
        _ => None,
    };
    // Some writers pad the JSON chunk with NUL bytes instead of spaces.
    let json_end = json.iter().rposition(|&b| b != 0).map_or(0, |i| i + 1);
    Ok((&json[..json_end], blob))
}

/// Refuses documents that are not glTF 2.x (glTF 1.0 by name: its objects are dictionaries).
fn check_version(path: &Path, json: &serde_json::Value) -> Result<()> {
    let version = json.pointer("/asset/version").and_then(|v| v.as_str());
    let v1 = || "glTF 1.0 is not supported (glTF 2.0 only)".to_string();
    match version {
        Some(v) if v.starts_with("2.") => Ok(()),
        Some(v) if v.starts_with("1.") => Err(refuse(path, v1())),
        Some(v) => Err(refuse(
            path,
            format!("glTF version {v} is not supported (glTF 2.0 only)"),
        )),
        None if ["meshes", "nodes", "accessors"]
            .iter()
            .any(|k| json.get(k).is_some_and(|v| v.is_object())) =>
        {
            Err(refuse(path, v1()))
        }
        // The schema check names the missing field.
        None => Ok(()),
    }
}

/// Refuses a required extension the loader can neither read nor ignore (compressed geometry
/// above all: Draco and meshopt), naming it.
fn check_extensions(path: &Path, root: &json::Root) -> Result<()> {
    for (i, name) in root.extensions_required.iter().enumerate() {
        let ignorable = name.starts_with("KHR_materials_")
            || GEOMETRY_FREE.contains(&name.as_str())
            || READ.contains(&name.as_str());
        if ignorable {
            continue;
        }
        let why = match name.as_str() {
            "KHR_draco_mesh_compression"
            | "EXT_meshopt_compression"
            | "KHR_meshopt_compression" => " (compressed geometry; decompress the file first)",
            _ => "",
        };
        return Err(refuse(
            path,
            format!("extensionsRequired[{i}]: the required extension {name} is not supported{why}"),
        ));
    }
    Ok(())
}

/// The `gltf` crate's validation looks up each primitive's POSITION accessor without checking
/// its index (a panic on a hostile file): this check comes first and names the path.
fn check_position_indices(path: &Path, root: &json::Root) -> Result<()> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let position = json::validation::Checked::Valid(json::mesh::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= root.accessors.len()
            {
                return Err(refuse(
                    path,
                    format!(
                        "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: index {} out of range ({} accessors)",
                        index.value(),
                        root.accessors.len()
                    ),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::scene::{LoadOptions, load_mesh};

    /// `scenes[i].nodes` is optional: a scene without it is empty (no triangles), and the
    /// other scenes of the document still load.
    #[test]
    fn a_scene_without_nodes_is_an_empty_scene() {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("empty.gltf");
        let doc = r#"{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{}]}"#;
        std::fs::write(&path, doc).expect("write");
        let err = load_mesh(&path, &LoadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with("empty.gltf: no usable triangles (0 degenerate skipped)"),
            "{err}"
        );

        let mut b = crate::internals::gltf_build::square();
        let node = b.node(serde_json::json!({"mesh": 0}));
        b.scene(&[node]);
        b.scenes.insert(0, serde_json::json!({}));
        let mut doc = b.json(crate::internals::gltf_build::BufferAt::DataUri);
        doc["scene"] = 1.into();
        std::fs::write(&path, serde_json::to_vec(&doc).expect("json")).expect("write");
        let mesh = load_mesh(&path, &LoadOptions::default())
            .expect("scene 1 loads")
            .mesh;
        assert_eq!(mesh.num_triangles(), 2);
    }
}
