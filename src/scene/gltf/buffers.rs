//! The document's buffers and images: the GLB binary chunk, data URIs (base64 or
//! percent-encoded) and files relative to the glTF, each checked against the length the
//! document gives it, and every buffer view checked to lie within its buffer.

use std::io::Read;
use std::path::{Path, PathBuf};

use base64::Engine;
use gltf::Document;

use super::refuse;
use crate::error::Result;

/// The bytes of each buffer, in the document's order, each exactly `byteLength` long.
pub(super) fn read_buffers(
    path: &Path,
    doc: &Document,
    blob: Option<&[u8]>,
) -> Result<Vec<Vec<u8>>> {
    let mut buffers = Vec::with_capacity(doc.buffers().len());
    for buffer in doc.buffers() {
        let i = buffer.index();
        let length = buffer.length();
        let (mut data, origin) = match buffer.source() {
            gltf::buffer::Source::Bin => match blob {
                Some(blob) if i == 0 => (blob.to_vec(), "the GLB binary chunk".to_string()),
                Some(_) => {
                    return Err(refuse(
                        path,
                        format!(
                            "buffers[{i}] has no uri (only buffer 0 may be the GLB binary chunk)"
                        ),
                    ));
                }
                None => {
                    return Err(refuse(
                        path,
                        format!("buffers[{i}] has no uri and the file has no GLB binary chunk"),
                    ));
                }
            },
            gltf::buffer::Source::Uri(uri) => {
                let what = format!("buffers[{i}]");
                let (data, _) = read_uri(path, uri, length as u64)
                    .map_err(|e| refuse(path, format!("{what}: {e}")))?;
                (data, describe(uri))
            }
        };
        if data.len() < length {
            return Err(refuse(
                path,
                format!(
                    "buffers[{i}] is short: byteLength is {length} but {origin} has {} bytes",
                    data.len()
                ),
            ));
        }
        data.truncate(length);
        buffers.push(data);
    }
    for view in doc.views() {
        let (offset, length) = (view.offset() as u64, view.length() as u64);
        let buffer = view.buffer();
        let size = buffer.length() as u64;
        if offset + length > size {
            return Err(refuse(
                path,
                format!(
                    "bufferViews[{}]: bytes {offset}..{} lie beyond buffers[{}] ({size} bytes)",
                    view.index(),
                    offset + length,
                    buffer.index()
                ),
            ));
        }
    }
    Ok(buffers)
}

/// The bytes and MIME type of each image given by URI; `None` for images in a buffer view
/// and for images that cannot be read (a warning says which: the geometry needs no image).
pub(super) fn read_images(
    path: &Path,
    doc: &Document,
    warnings: &mut Vec<String>,
) -> Vec<Option<(Vec<u8>, String)>> {
    // Images are read whole but not trusted with more than the usual size of a texture.
    const MAX_IMAGE_BYTES: u64 = 1 << 30;
    doc.images()
        .map(|image| match image.source() {
            gltf::image::Source::View { .. } => None,
            gltf::image::Source::Uri { uri, mime_type } => {
                match read_uri(path, uri, MAX_IMAGE_BYTES) {
                    Ok((data, data_mime)) => {
                        let mime = mime_type
                            .map(str::to_owned)
                            .or(data_mime)
                            .or_else(|| mime_from_extension(uri).map(str::to_owned))
                            .unwrap_or_else(|| "application/octet-stream".into());
                        Some((data, mime))
                    }
                    Err(e) => {
                        warnings.push(format!(
                            "images[{}] ({}) is not kept: {e}",
                            image.index(),
                            describe(uri)
                        ));
                        None
                    }
                }
            }
        })
        .collect()
}

/// A URI as messages name it: a data URI by its kind only.
fn describe(uri: &str) -> String {
    if uri.starts_with("data:") {
        "a data URI".into()
    } else {
        uri.to_string()
    }
}

/// The bytes a URI names (at most `max_bytes + 1`, so that a file longer than the document
/// says is seen but never read whole), and the MIME type a data URI gives.
fn read_uri(
    gltf_path: &Path,
    uri: &str,
    max_bytes: u64,
) -> std::result::Result<(Vec<u8>, Option<String>), String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let Some((header, payload)) = rest.split_once(',') else {
            return Err("malformed data URI (no comma)".into());
        };
        let (mime, base64) = match header.strip_suffix(";base64") {
            Some(mime) => (mime, true),
            None => (header, false),
        };
        let data = if base64 {
            base64::engine::general_purpose::STANDARD
                .decode(payload.trim_end())
                .map_err(|e| format!("malformed base64 in data URI: {e}"))?
        } else {
            percent_encoding::percent_decode_str(payload).collect()
        };
        let mime = mime.split(';').next().filter(|m| !m.is_empty());
        return Ok((data, mime.map(str::to_owned)));
    }
    let file = uri_path(gltf_path, uri)?;
    let shown = file.display();
    let meta = std::fs::metadata(&file).map_err(|e| format!("cannot read {shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{shown} is not a regular file"));
    }
    let mut data = Vec::new();
    std::fs::File::open(&file)
        .and_then(|f| f.take(max_bytes.saturating_add(1)).read_to_end(&mut data))
        .map_err(|e| format!("cannot read {shown}: {e}"))?;
    Ok((data, None))
}

/// The file a relative URI names, beside the glTF file. URIs with a scheme (`http:`,
/// `file:`) are refused: the loader reads only files beside the asset and data URIs.
fn uri_path(gltf_path: &Path, uri: &str) -> std::result::Result<PathBuf, String> {
    let scheme = uri.split_once(':').map(|(s, _)| s).filter(|s| {
        s.len() > 1
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    if let Some(scheme) = scheme {
        return Err(format!(
            "the URI scheme {scheme}: is not read (only relative paths and data URIs)"
        ));
    }
    let decoded = percent_encoding::percent_decode_str(uri).decode_utf8_lossy();
    let base = gltf_path.parent().unwrap_or(Path::new(""));
    Ok(base.join(decoded.as_ref()))
}

/// The MIME type glTF allows for an image file's extension.
fn mime_from_extension(uri: &str) -> Option<&'static str> {
    let ext = uri.rsplit('.').next()?.to_ascii_lowercase();
    Some(match ext.as_str() {
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "webp" => "image/webp",
        "ktx2" => "image/ktx2",
        "dds" => "image/vnd-ms.dds",
        _ => return None,
    })
}
