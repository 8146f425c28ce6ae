//! The glTF document: the GLB container split (every length checked against the file, with
//! byte offsets in the messages), the version checked (glTF 1.0 refused by name), the JSON
//! read by the `gltf` crate and validated, and the required extensions checked against what
//! the loader reads.

use std::path::Path;

use gltf::json::{self, validation::Validate};

use super::refuse;
use crate::error::{Error, Result};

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
}

/// Parses `bytes` (a GLB when it starts with the GLB magic, else JSON).
pub(super) fn parse<'a>(path: &Path, bytes: &'a [u8]) -> Result<Parsed<'a>> {
    let (json_bytes, blob) = if bytes.starts_with(GLB_MAGIC) {
        split_glb(path, bytes)?
    } else {
        (bytes, None)
    };
    let json_error = |e: serde_json::Error| Error::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("invalid glTF JSON: {e}"),
    };
    let json: serde_json::Value = serde_json::from_slice(json_bytes).map_err(json_error)?;
    check_version(path, &json)?;
    let root: json::Root = serde_json::from_slice(json_bytes).map_err(|e| Error::Parse {
        path: path.to_owned(),
        line: 0,
        message: format!("invalid glTF: {e}"),
    })?;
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
            json::validation::Error::IndexOutOfBounds => "index out of range",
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
    })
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
