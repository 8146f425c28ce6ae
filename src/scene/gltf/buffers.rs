//! The document's buffers and images: the GLB binary chunk, data URIs (base64 or
//! percent-encoded) and files beside the glTF, each checked against the length the document
//! gives it, and every buffer view checked to lie within its buffer. A URI is read only where
//! it resolves inside the asset's folder ([`FilePolicy::reference`]), only from a regular file,
//! and only where the load needs it.

use std::io::Read;
use std::path::{Path, PathBuf};

use base64::Engine;
use gltf::Document;

use super::refuse;
use crate::error::Result;
use crate::files::FilePolicy;

/// The buffers read: each one's bytes (exactly `byteLength`; empty for one not read), and the
/// files they came from.
pub(super) struct Buffers {
    pub data: Vec<Vec<u8>>,
    /// The external file each buffer was read from, where it was one.
    pub files: Vec<Option<PathBuf>>,
}

/// Checks every buffer view against its buffer's length, then reads the buffers `read` flags
/// (one per buffer), in the document's order.
pub(super) fn read_buffers(
    path: &Path,
    doc: &Document,
    blob: Option<&[u8]>,
    read: &[bool],
    policy: &FilePolicy,
) -> Result<Buffers> {
    for view in doc.views() {
        let (offset, length) = (view.offset() as u64, view.length() as u64);
        let buffer = view.buffer();
        let size = buffer.length() as u64;
        if offset.saturating_add(length) > size {
            return Err(refuse(
                path,
                format!(
                    "bufferViews[{}]: bytes {offset}..{} lie beyond buffers[{}] ({size} bytes)",
                    view.index(),
                    offset.saturating_add(length),
                    buffer.index()
                ),
            ));
        }
    }
    let mut buffers = Buffers {
        data: Vec::with_capacity(doc.buffers().len()),
        files: Vec::with_capacity(doc.buffers().len()),
    };
    for buffer in doc.buffers() {
        let i = buffer.index();
        if !read.get(i).copied().unwrap_or(false) {
            buffers.data.push(Vec::new());
            buffers.files.push(None);
            continue;
        }
        let length = buffer.length();
        let mut file = None;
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
                let (data, _, from) = read_uri(path, uri, length as u64, policy)
                    .map_err(|e| refuse(path, format!("buffers[{i}]: {e}")))?;
                file = from;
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
        buffers.data.push(data);
        buffers.files.push(file);
    }
    Ok(buffers)
}

/// Images are read whole but not trusted with more than the usual size of a texture.
pub(super) const MAX_IMAGE_BYTES: u64 = 1 << 30;

/// The images read: each one's bytes and MIME type where it is a URI the load read (`None`
/// for an image in a buffer view, one not read, and one that could not be read: a warning
/// says why, since the geometry needs no image), and the files they came from.
pub(super) struct Images {
    pub data: Vec<Option<(Vec<u8>, String)>>,
    pub files: Vec<PathBuf>,
}

/// Reads the images `read` flags (one per image). An image URI that leaves the asset's folder
/// is refused like a buffer's; one that cannot be read is a warning.
pub(super) fn read_images(
    path: &Path,
    doc: &Document,
    read: &[bool],
    policy: &FilePolicy,
    warnings: &mut Vec<String>,
) -> Result<Images> {
    let mut files = Vec::new();
    for image in doc.images() {
        if let gltf::image::Source::Uri { uri, .. } = image.source()
            && read.get(image.index()).copied().unwrap_or(false)
            && !uri.starts_with("data:")
        {
            uri_path(path, uri, policy)
                .map_err(|e| refuse(path, format!("images[{}]: {e}", image.index())))?;
        }
    }
    let data = doc
        .images()
        .map(|image| match image.source() {
            _ if !read.get(image.index()).copied().unwrap_or(false) => None,
            gltf::image::Source::View { .. } => None,
            gltf::image::Source::Uri { uri, mime_type } => {
                match read_uri(path, uri, MAX_IMAGE_BYTES, policy) {
                    Ok((data, data_mime, from)) => {
                        files.extend(from);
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
        .collect();
    Ok(Images { data, files })
}

/// The bytes an image given by URI will take where it is read: a data URI's payload as
/// written (base64 decodes to less), a file's size; 0 for what cannot be read (it will not
/// be). For the load's memory estimate, before anything is read.
pub(super) fn uri_bytes(gltf_path: &Path, uri: &str, policy: &FilePolicy) -> u64 {
    if uri.starts_with("data:") {
        return uri.len() as u64;
    }
    uri_path(gltf_path, uri, policy)
        .ok()
        .and_then(|file| std::fs::metadata(file).ok())
        .filter(std::fs::Metadata::is_file)
        .map_or(0, |m| m.len().min(MAX_IMAGE_BYTES))
}

/// A URI as messages name it: a data URI by its kind only, any other escaped onto one line.
pub(super) fn describe(uri: &str) -> String {
    if uri.starts_with("data:") {
        "a data URI".into()
    } else {
        uri.escape_debug().to_string()
    }
}

/// What a URI gave: its bytes, the MIME type a data URI names, and the file it was read from
/// where it was one.
type UriData = (Vec<u8>, Option<String>, Option<PathBuf>);

/// The bytes a URI names (at most `max_bytes + 1`, so that a file longer than the document
/// says is seen but never read whole), the MIME type a data URI gives, and the file read.
fn read_uri(
    gltf_path: &Path,
    uri: &str,
    max_bytes: u64,
    policy: &FilePolicy,
) -> std::result::Result<UriData, String> {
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
        return Ok((data, mime.map(str::to_owned), None));
    }
    let file = uri_path(gltf_path, uri, policy)?;
    let shown = file.display();
    let (f, _) = crate::files::open_input(&file).map_err(|e| match e {
        crate::Error::Io { source, .. } => format!("cannot read {shown}: {source}"),
        crate::Error::Parse { message, .. } => format!("{shown} {message}"),
        e => e.to_string(),
    })?;
    let mut data = Vec::new();
    f.take(max_bytes.saturating_add(1))
        .read_to_end(&mut data)
        .map_err(|e| format!("cannot read {shown}: {e}"))?;
    Ok((data, None, Some(file)))
}

/// The file a relative URI names, inside the asset's folder ([`FilePolicy::reference`]: no
/// absolute path, no `..` or symlink that leaves it). URIs with a scheme (`http:`, `file:`)
/// are refused: the loader reads only files beside the asset and data URIs.
fn uri_path(
    gltf_path: &Path,
    uri: &str,
    policy: &FilePolicy,
) -> std::result::Result<PathBuf, String> {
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
    policy
        .reference(gltf_path, Path::new(decoded.as_ref()))
        .map_err(|e| format!("{}: {e}", describe(uri)))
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
