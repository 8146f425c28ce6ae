//! One mesh loader for every supported format, chosen by the file's content (the extension
//! only breaks ties), and what the loader learnt about the asset.

use std::io::Read;
use std::path::Path;

use super::loaded::{LoadOptions, LoadedMesh, MeshFormat};
use crate::error::{Error, Result};
use crate::files::open_input;
use crate::limits::{BASE_BYTES, MemoryEstimate};
use crate::units::format_bytes;

/// The formats [`load_mesh`] reads, as the one-line refusal of anything else lists them.
pub const SUPPORTED_FORMATS: &str =
    "OBJ, glTF 2.0 (.gltf, .glb), PLY (ASCII or binary), STL (ASCII or binary)";

/// Bytes of a mesh file read before its format is decided: its format is told from them,
/// and the rest is read only once the format's estimate fits the memory limit.
const HEAD_BYTES: usize = 64 << 10;

/// Bytes at a text mesh load's peak per byte of the file: the text, the parsed elements and
/// face corners, the per-object vertex numbering, and the mesh built from them. The peak
/// resident size of a load alone (`printf '0,0,0,0,0,0\n' > zero.csv; /usr/bin/time -f %M
/// obscurance points MESH --input zero.csv --out o.csv`, which fails on the CSV after loading)
/// is 4.4 times the file on the kitchen OBJ (19.6 MB, flat normals) and 2.7 times on a
/// 320,000-triangle grid with `vt` and `vn` (25.3 MB).
pub(crate) const TEXT_LOAD_BYTES_PER_BYTE: u64 = 5;

/// Reads the rest of `file` (of `len` bytes when opened) after its `head`: at most `len`
/// bytes in all, so a file that grows while it is read is refused rather than read on.
fn read_rest(path: &Path, mut file: std::fs::File, mut head: Vec<u8>, len: u64) -> Result<Vec<u8>> {
    let want = usize::try_from(len).unwrap_or(usize::MAX);
    head.reserve_exact(want.saturating_sub(head.len()));
    (&mut file)
        .take((len + 1).saturating_sub(head.len() as u64))
        .read_to_end(&mut head)
        .map_err(|e| Error::io(path, e))?;
    if head.len() as u64 != len {
        return Err(Error::Parse {
            path: path.to_owned(),
            line: 0,
            message: format!(
                "changed size while it was read ({len} bytes when opened, {} read)",
                head.len()
            ),
        });
    }
    Ok(head)
}

/// What loading the file `path` of `len` bytes in `format` needs before its own structure is
/// known: the file, and for text formats what parsing it builds ([`TEXT_LOAD_BYTES_PER_BYTE`]);
/// binary PLY, STL and GLB check their counts once their headers are read.
fn file_estimate(format: MeshFormat, len: u64) -> MemoryEstimate {
    let per_byte = match format {
        MeshFormat::Obj | MeshFormat::StlAscii | MeshFormat::PlyAscii => TEXT_LOAD_BYTES_PER_BYTE,
        MeshFormat::Gltf
        | MeshFormat::Glb
        | MeshFormat::PlyBinaryLittleEndian
        | MeshFormat::PlyBinaryBigEndian
        | MeshFormat::StlBinary => 1,
    };
    MemoryEstimate {
        job: "loading the mesh",
        bytes: BASE_BYTES + per_byte * len,
        detail: format!("a {} {} file", format_bytes(len), format.name()),
    }
}

/// The estimate of loading the mesh file `path` from its size and format alone (what
/// [`load_mesh`] checks before reading past the file's first bytes); `None` where the file
/// cannot be opened or its format is not one the loader reads (the load then says why).
pub fn load_estimate(path: &Path) -> Option<MemoryEstimate> {
    let (mut file, len) = open_input(path).ok()?;
    let mut head = Vec::new();
    (&mut file)
        .take(HEAD_BYTES as u64)
        .read_to_end(&mut head)
        .ok()?;
    let format = detect_format(path, &head, len).ok()?;
    Some(file_estimate(format, len))
}

/// Loads the mesh file `path`, whatever its supported format: a regular file only
/// ([`open_input`]), its format told from its first bytes ([`detect_format`]), its size and
/// then its own structure checked against `options.max_memory` before the rest is read or
/// allocated, then read by that format's reader. Every error names the file (and line, JSON
/// path or byte offset where known).
pub fn load_mesh(path: &Path, options: &LoadOptions) -> Result<LoadedMesh> {
    options.files.check_read("mesh", path)?;
    let (mut file, len) = open_input(path)?;
    let mut head = Vec::new();
    (&mut file)
        .take(HEAD_BYTES as u64)
        .read_to_end(&mut head)
        .map_err(|e| Error::io(path, e))?;
    let format = detect_format(path, &head, len)?;
    file_estimate(format, len).check(options.max_memory)?;
    let bytes = read_rest(path, file, head, len)?;
    let loaded = match format {
        MeshFormat::Obj => super::obj::load_obj_bytes(path, &bytes, options)?,
        MeshFormat::Gltf | MeshFormat::Glb => super::gltf::load_gltf(path, bytes, options)?,
        MeshFormat::PlyAscii
        | MeshFormat::PlyBinaryLittleEndian
        | MeshFormat::PlyBinaryBigEndian => super::ply::load_ply(path, &bytes, options)?,
        MeshFormat::StlAscii | MeshFormat::StlBinary => {
            super::stl::load_stl(path, &bytes, options)?
        }
    };
    finish(path, loaded)
}

/// The checks every format shares: at least one usable triangle, coordinates within the
/// range that gives scale-independent bytes.
fn finish(path: &Path, loaded: LoadedMesh) -> Result<LoadedMesh> {
    if loaded.mesh.num_triangles() == 0 {
        return Err(Error::EmptyScene {
            path: path.to_owned(),
            skipped: loaded.mesh.skipped_degenerate(),
        });
    }
    if let Some(message) = loaded.mesh.scale_error() {
        return Err(Error::Parse {
            path: path.to_owned(),
            line: 0,
            message,
        });
    }
    Ok(loaded)
}

/// The format of the mesh file `path` of `len` bytes whose first bytes are `bytes` (the whole
/// file, or at least its first 64 KiB), from the content: GLB's magic, a JSON object, PLY's
/// `ply` line and its `format` line, a binary STL's size (80-byte header, count, 50 bytes a
/// triangle: a binary STL may begin with `solid` too), an ASCII STL's `solid … facet`, OBJ's
/// keywords. A file in a format the loader does not read (FBX, 3DS, OFF, COLLADA, …) is
/// refused naming that format; an empty or unrecognised one likewise.
pub fn detect_format(path: &Path, bytes: &[u8], len: u64) -> Result<MeshFormat> {
    let refuse = |what: String| Error::UnsupportedFormat {
        path: path.to_owned(),
        message: format!("{what} (supported: {SUPPORTED_FORMATS})"),
    };
    // Only whole lines of a head cut short: its last one may be cut inside its first word.
    let bytes = match (bytes.len() as u64) < len {
        true => match bytes.iter().rposition(|&b| b == b'\n') {
            Some(end) => &bytes[..=end],
            None => bytes,
        },
        false => bytes,
    };
    if len == 0 {
        return Err(refuse("empty file (0 bytes), not a mesh".into()));
    }
    if bytes.starts_with(b"glTF") {
        return Ok(MeshFormat::Glb);
    }
    let text = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let trimmed = text.trim_ascii_start();
    if trimmed.starts_with(b"{") {
        return Ok(MeshFormat::Gltf);
    }
    if let Some(format) = ply_format(bytes) {
        return format.map_err(|m| Error::Parse {
            path: path.to_owned(),
            line: 2,
            message: m,
        });
    }
    if binary_stl_size_matches(bytes, len) {
        return Ok(MeshFormat::StlBinary);
    }
    if starts_with_word(trimmed, b"solid") {
        return Ok(MeshFormat::StlAscii);
    }
    if let Some(name) = foreign_format(bytes, trimmed, len) {
        return Err(refuse(format!("{name} is not a supported mesh format")));
    }
    if looks_like_obj(bytes) {
        return Ok(MeshFormat::Obj);
    }
    if len >= 84 && has_extension(path, "stl") {
        // A binary STL whose size does not match its count: the reader says how.
        return Ok(MeshFormat::StlBinary);
    }
    Err(refuse("not a mesh format obscurance recognises".into()))
}

fn has_extension(path: &Path, ext: &str) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}

fn starts_with_word(bytes: &[u8], word: &[u8]) -> bool {
    bytes.starts_with(word)
        && bytes
            .get(word.len())
            .is_none_or(|b| b.is_ascii_whitespace())
}

/// `Some` where `bytes` is a PLY (its first line is `ply`): the format its `format` line
/// names, or why that line is not one.
fn ply_format(bytes: &[u8]) -> Option<std::result::Result<MeshFormat, String>> {
    let mut lines = bytes
        .split(|&b| b == b'\n')
        .map(|l| l.strip_suffix(b"\r").unwrap_or(l));
    if lines.next()? != b"ply" {
        return None;
    }
    let line = lines.find(|l| !l.starts_with(b"comment") && !l.starts_with(b"obj_info"));
    let words: Vec<&[u8]> = line
        .unwrap_or_default()
        .split(|b| b.is_ascii_whitespace())
        .filter(|w| !w.is_empty())
        .collect();
    Some(match words.as_slice() {
        [b"format", b"ascii", _] => Ok(MeshFormat::PlyAscii),
        [b"format", b"binary_little_endian", _] => Ok(MeshFormat::PlyBinaryLittleEndian),
        [b"format", b"binary_big_endian", _] => Ok(MeshFormat::PlyBinaryBigEndian),
        _ => Err("malformed PLY: the line after `ply` must be `format ascii|binary_little_endian|binary_big_endian 1.0`".into()),
    })
}

/// A binary STL: 80-byte header, a little-endian triangle count, 50 bytes per triangle, and
/// exactly that size (`len`).
fn binary_stl_size_matches(bytes: &[u8], len: u64) -> bool {
    let Some(count) = bytes.get(80..84) else {
        return false;
    };
    let count = u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as u64;
    84 + 50 * count == len
}

/// The name of a mesh or scene format the loader does not read, recognised by its signature.
fn foreign_format(bytes: &[u8], text: &[u8], len: u64) -> Option<&'static str> {
    let signatures: [(&[u8], &str); 9] = [
        (b"Kaydara FBX Binary", "FBX (binary)"),
        (b"BLENDER", "Blender (.blend)"),
        (b"PK\x03\x04", "a ZIP archive (3MF, USDZ, …)"),
        (b"PXR-USDC", "USD (binary)"),
        (b"#usda", "USD (ASCII)"),
        (b"xof ", "DirectX (.x)"),
        (b"#Inventor", "Open Inventor"),
        (b"#VRML", "VRML"),
        (b"ISO-10303-21", "STEP"),
    ];
    if let Some((_, name)) = signatures.iter().find(|(s, _)| bytes.starts_with(s)) {
        return Some(name);
    }
    if text.starts_with(b"; FBX") {
        return Some("FBX (ASCII)");
    }
    if bytes.len() >= 6 && bytes[0..2] == [0x4D, 0x4D] {
        // 3DS: the main chunk's id 0x4D4D and its length, the file's size.
        let chunk = u32::from_le_bytes([bytes[2], bytes[3], bytes[4], bytes[5]]) as u64;
        if chunk == len {
            return Some("3DS");
        }
    }
    let first_line = text.split(|&b| b == b'\n').next().unwrap_or_default();
    let first_line = first_line.strip_suffix(b"\r").unwrap_or(first_line);
    if [
        b"OFF".as_slice(),
        b"COFF",
        b"NOFF",
        b"STOFF",
        b"4OFF",
        b"nOFF",
    ]
    .iter()
    .any(|w| first_line.trim_ascii_end() == *w)
    {
        return Some("OFF");
    }
    if text.starts_with(b"<") {
        let head = &text[..text.len().min(4096)];
        let has = |s: &[u8]| head.windows(s.len()).any(|w| w == s);
        return Some(if has(b"<COLLADA") {
            "COLLADA (.dae)"
        } else if has(b"<X3D") {
            "X3D"
        } else if has(b"<amf") {
            "AMF"
        } else {
            "XML"
        });
    }
    None
}

/// Text whose lines start with OBJ keywords: the first 64 lines that are neither blank nor
/// comments each begin with a keyword OBJ defines (a file of only comments counts).
fn looks_like_obj(bytes: &[u8]) -> bool {
    const KEYWORDS: [&[u8]; 22] = [
        b"v", b"vt", b"vn", b"vp", b"f", b"l", b"p", b"o", b"g", b"s", b"mtllib", b"usemtl",
        b"cstype", b"deg", b"curv", b"curv2", b"surf", b"parm", b"end", b"mg", b"fo", b"bevel",
    ];
    let mut seen = 0;
    let mut continued = false;
    for line in bytes.split(|&b| b == b'\n') {
        // A line after one ending in `\` continues it, whatever its first word.
        let was_continued =
            std::mem::replace(&mut continued, line.trim_ascii_end().ends_with(b"\\"));
        let line = line.trim_ascii_start();
        if was_continued || line.is_empty() || line.starts_with(b"#") {
            continue;
        }
        let word = line
            .split(|b| b.is_ascii_whitespace())
            .next()
            .unwrap_or_default();
        if !KEYWORDS.contains(&word) && !word.starts_with(b"\\") {
            return false;
        }
        seen += 1;
        if seen == 64 {
            break;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detect(name: &str, bytes: &[u8]) -> std::result::Result<MeshFormat, String> {
        detect_format(Path::new(name), bytes, bytes.len() as u64).map_err(|e| e.to_string())
    }

    #[test]
    fn formats_are_told_by_content_whatever_the_extension() {
        assert_eq!(detect("a.obj", b"glTF\x02\0\0\0"), Ok(MeshFormat::Glb));
        assert_eq!(
            detect("a.bin", b"\xEF\xBB\xBF  {\"asset\":{}}"),
            Ok(MeshFormat::Gltf)
        );
        assert_eq!(
            detect("a.stl", b"ply\r\nformat binary_big_endian 1.0\n"),
            Ok(MeshFormat::PlyBinaryBigEndian)
        );
        assert_eq!(
            detect("a", b"ply\ncomment x\nformat ascii 1.0\n"),
            Ok(MeshFormat::PlyAscii)
        );
        let mut binary = b"solid but binary".to_vec();
        binary.resize(80, 0);
        binary.extend_from_slice(&1u32.to_le_bytes());
        binary.resize(134, 0);
        assert_eq!(detect("a.obj", &binary), Ok(MeshFormat::StlBinary));
        assert_eq!(
            detect("a.ply", b"solid x\n facet normal 0 0 1\n"),
            Ok(MeshFormat::StlAscii)
        );
        assert_eq!(
            detect("a.stl", b"# c\xe9\nv 0 0 0\nf 1 1 1\n"),
            Ok(MeshFormat::Obj)
        );
    }

    #[test]
    fn other_formats_are_refused_by_name() {
        for (bytes, name) in [
            (b"Kaydara FBX Binary  \0".as_slice(), "FBX (binary)"),
            (b"OFF\n3 1 0\n", "OFF"),
            (b"<?xml version=\"1.0\"?>\n<COLLADA>", "COLLADA (.dae)"),
            (b"MM\x06\0\0\0", "3DS"),
        ] {
            let err = detect("m.obj", bytes).unwrap_err();
            assert!(
                err.starts_with(&format!(
                    "m.obj: {name} is not a supported mesh format (supported: OBJ, glTF"
                )),
                "{err}"
            );
        }
        let err = detect("m.obj", b"").unwrap_err();
        assert!(err.starts_with("m.obj: empty file (0 bytes)"), "{err}");
        let err = detect("m.obj", b"\x00\x01binary junk").unwrap_err();
        assert!(
            err.contains("not a mesh format obscurance recognises"),
            "{err}"
        );
        let err = detect("m.ply", b"ply\nformat binary 1.0\n").unwrap_err();
        assert!(err.starts_with("m.ply:2: malformed PLY"), "{err}");
    }
}
