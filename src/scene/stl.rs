//! STL input: ASCII (one or more `solid … endsolid` blocks) and binary (an 80-byte header
//! that may begin with `solid` too, a little-endian triangle count, 50 bytes a triangle).
//!
//! Identical positions are welded into shared vertices, numbered in order of first
//! occurrence, so the mesh is connected as the modelled surface is (per-vertex bakes and
//! contacts need that). STL has no vertex normals: the file's facet normals are ignored and
//! each triangle's normal comes from its winding (counter-clockwise front), so flat shading.
//! A binary file whose count needs more bytes than it holds, an ASCII file that ends inside a
//! solid, and a non-finite coordinate are refused with one line naming the byte offset or
//! line.

use std::collections::HashMap;
use std::path::Path;

use glam::Vec3;

use super::TriangleMesh;
use super::loaded::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat, structure_estimate};
use crate::error::{Error, Result};

/// Loads an STL file whose contents are `bytes`: binary where its size is what its count
/// says or it is not text, else ASCII.
pub(super) fn load_stl(path: &Path, bytes: &[u8], options: &LoadOptions) -> Result<LoadedMesh> {
    let err = |line: usize, message: String| Error::Parse {
        path: path.to_owned(),
        line,
        message,
    };
    let text = bytes.trim_ascii_start();
    let ascii = !binary_size_matches(bytes)
        && text.len() >= 5
        && text[..5].eq_ignore_ascii_case(b"solid")
        && !bytes[..bytes.len().min(1024)].contains(&0);
    let mut welder = Welder::default();
    let (format, objects, warnings) = if ascii {
        let solids = read_ascii(bytes, &mut welder).map_err(|(line, m)| err(line, m))?;
        (MeshFormat::StlAscii, solids, Vec::new())
    } else {
        if let Some(c) = bytes.get(80..84) {
            let count = u64::from(u32::from_le_bytes([c[0], c[1], c[2], c[3]]));
            // A count beyond the file's size is refused by the reader, whatever the limit.
            let count = count.min(bytes.len() as u64 / 50);
            let what = format!("{count} STL triangles");
            structure_estimate(count * BINARY_LOAD_BYTES_PER_TRIANGLE, what)
                .check(options.max_memory)?;
        }
        let warnings = read_binary(bytes, &mut welder).map_err(|m| err(0, m))?;
        (MeshFormat::StlBinary, 1, warnings)
    };
    let mut info = AssetInfo::new(format);
    info.objects = objects;
    info.primitives = objects;
    info.warnings = warnings;
    let mesh = TriangleMesh::new(welder.positions, welder.triangles, None);
    Ok(super::loaded::self_contained(mesh, info, bytes))
}

/// Bytes per triangle of a binary STL at its load's peak, besides the file: up to three new
/// welded positions each (the position, its key and index in the welding map, with the map's
/// slack), its indices, and the mesh built from them (padded positions, indices, face
/// normals).
const BINARY_LOAD_BYTES_PER_TRIANGLE: u64 = 3 * (12 + 32) + 12 + 3 * 12 + 24;

fn binary_size_matches(bytes: &[u8]) -> bool {
    bytes.get(80..84).is_some_and(|c| {
        84 + 50 * u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64 == bytes.len() as u64
    })
}

/// Shared vertices: each distinct position once, in order of first occurrence.
#[derive(Default)]
struct Welder {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    index: HashMap<[u32; 3], u32>,
}

impl Welder {
    fn vertex(&mut self, p: Vec3) -> u32 {
        // -0 and +0 are one position.
        let key = (p + Vec3::ZERO).to_array().map(f32::to_bits);
        *self.index.entry(key).or_insert_with(|| {
            self.positions.push(p);
            (self.positions.len() - 1) as u32
        })
    }

    /// Adds a polygon (a facet's loop), fan-triangulated.
    fn polygon(&mut self, corners: &[Vec3]) {
        let ids: Vec<u32> = corners.iter().map(|&p| self.vertex(p)).collect();
        for k in 1..ids.len().saturating_sub(1) {
            self.triangles.push([ids[0], ids[k], ids[k + 1]]);
        }
    }
}

/// Reads a binary STL; the warnings say what was ignored.
fn read_binary(bytes: &[u8], welder: &mut Welder) -> std::result::Result<Vec<String>, String> {
    let Some(c) = bytes.get(80..84) else {
        return Err(format!(
            "binary STL of {} bytes is shorter than its 84-byte header and count",
            bytes.len()
        ));
    };
    let count = u32::from_le_bytes([c[0], c[1], c[2], c[3]]) as u64;
    let needs = 84 + 50 * count;
    if needs > bytes.len() as u64 {
        return Err(format!(
            "binary STL says {count} triangles but holds {} bytes: needs {needs}",
            bytes.len()
        ));
    }
    welder.positions.reserve(count as usize / 2);
    welder.triangles.reserve(count as usize);
    for (t, facet) in bytes[84..needs as usize].chunks_exact(50).enumerate() {
        let f = |k: usize| {
            let b = &facet[12 + 4 * k..16 + 4 * k];
            f32::from_le_bytes([b[0], b[1], b[2], b[3]])
        };
        let corners = [0, 1, 2].map(|v| Vec3::new(f(3 * v), f(3 * v + 1), f(3 * v + 2)));
        if let Some(v) = corners.iter().position(|p| !p.is_finite()) {
            return Err(format!(
                "byte offset {}: STL triangle {t} (from 0) has a coordinate that is not a \
                 finite number",
                84 + 50 * t + 12 + 12 * v
            ));
        }
        welder.polygon(&corners);
    }
    let extra = bytes.len() as u64 - needs;
    Ok(if extra > 0 {
        vec![format!(
            "binary STL: {extra} bytes after its {count} triangles ignored"
        )]
    } else {
        Vec::new()
    })
}

/// Whitespace-separated words with their 1-based lines.
struct Words<'a> {
    bytes: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Words<'a> {
    fn next(&mut self) -> Option<&'a [u8]> {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            self.line += usize::from(b == b'\n');
            self.pos += 1;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|b| !b.is_ascii_whitespace())
        {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.bytes[start..self.pos])
    }

    /// The rest of the current line (a solid's name).
    fn rest_of_line(&mut self) -> &'a [u8] {
        let start = self.pos;
        while self.bytes.get(self.pos).is_some_and(|&b| b != b'\n') {
            self.pos += 1;
        }
        self.bytes[start..self.pos].trim_ascii()
    }
}

fn is(word: Option<&[u8]>, keyword: &str) -> bool {
    word.is_some_and(|w| w.eq_ignore_ascii_case(keyword.as_bytes()))
}

/// Reads an ASCII STL; returns the number of solids with facets. An error gives the line.
fn read_ascii(bytes: &[u8], welder: &mut Welder) -> std::result::Result<usize, (usize, String)> {
    let mut words = Words {
        bytes,
        pos: 0,
        line: 1,
    };
    let mut solids = 0;
    let mut solid: Option<(String, usize, usize)> = None;
    let mut corners = Vec::new();
    loop {
        let word = words.next();
        let line = words.line;
        let shown = |w: Option<&[u8]>| match w {
            Some(w) => format!("`{}`", String::from_utf8_lossy(w)),
            None => "the end of the file".into(),
        };
        let Some((name, solid_line, facets)) = solid.as_mut() else {
            match word {
                None if solids > 0 || !welder.triangles.is_empty() => return Ok(solids),
                _ if is(word, "solid") => {
                    let name = String::from_utf8_lossy(words.rest_of_line()).into_owned();
                    solid = Some((name, line, 0));
                    continue;
                }
                None => return Err((0, "ASCII STL without a `solid`".into())),
                _ => {
                    return Err((
                        line,
                        format!("ASCII STL: expected `solid`, found {}", shown(word)),
                    ));
                }
            }
        };
        if is(word, "endsolid") {
            words.rest_of_line();
            solids += usize::from(*facets > 0);
            solid = None;
            continue;
        }
        if word.is_none() {
            return Err((
                line,
                format!(
                    "truncated ASCII STL: the file ends inside solid `{name}` (line \
                     {solid_line}) without `endsolid`"
                ),
            ));
        }
        if !is(word, "facet") {
            return Err((
                line,
                format!(
                    "ASCII STL: expected `facet` or `endsolid`, found {}",
                    shown(word)
                ),
            ));
        }
        let expect = |keyword: &str, words: &mut Words| {
            let word = words.next();
            if is(word, keyword) {
                return Ok(());
            }
            let what = if word.is_none() {
                "truncated ASCII STL: the file ends inside a facet".to_owned()
            } else {
                format!("ASCII STL: expected `{keyword}`, found {}", shown(word))
            };
            Err((words.line, what))
        };
        expect("normal", &mut words)?;
        for _ in 0..3 {
            if words.next().is_none() {
                return Err((
                    words.line,
                    "truncated ASCII STL: the file ends inside a facet".into(),
                ));
            }
        }
        expect("outer", &mut words)?;
        expect("loop", &mut words)?;
        corners.clear();
        loop {
            let word = words.next();
            if is(word, "endloop") {
                break;
            }
            if !is(word, "vertex") {
                let what = match word {
                    None => "truncated ASCII STL: the file ends inside a facet".to_owned(),
                    Some(_) => format!(
                        "ASCII STL: expected `vertex` or `endloop`, found {}",
                        shown(word)
                    ),
                };
                return Err((words.line, what));
            }
            let mut p = [0.0f32; 3];
            for c in &mut p {
                let word = words.next();
                let value = word
                    .and_then(|w| std::str::from_utf8(w).ok())
                    .and_then(|w| w.parse::<f32>().ok());
                *c = match value {
                    Some(v) if v.is_finite() => v,
                    Some(_) => {
                        return Err((
                            words.line,
                            "STL vertex coordinate is not a finite number".into(),
                        ));
                    }
                    None if word.is_none() => {
                        return Err((
                            words.line,
                            "truncated ASCII STL: the file ends inside a facet".into(),
                        ));
                    }
                    None => {
                        return Err((
                            words.line,
                            format!("ASCII STL: {} is not a number", shown(word)),
                        ));
                    }
                };
            }
            corners.push(Vec3::from_array(p));
        }
        if corners.len() < 3 {
            return Err((
                words.line,
                format!(
                    "ASCII STL: a facet of {} vertices (at least 3)",
                    corners.len()
                ),
            ));
        }
        expect("endfacet", &mut words)?;
        welder.polygon(&corners);
        *facets += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(bytes: &[u8]) -> std::result::Result<LoadedMesh, String> {
        load_stl(Path::new("m.stl"), bytes, &Default::default()).map_err(|e| e.to_string())
    }

    const TWO_SOLIDS: &[u8] = b"solid first one\n facet normal 0 0 0\n  outer loop\n\
        vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n endloop\n endfacet\nendsolid first one\n\
        SOLID second\nfacet normal 1 2 3 outer loop vertex 1 0 0 vertex 1 1 -0 vertex -0 1 0 \
        endloop endfacet\nendsolid\nsolid empty\nendsolid empty\n";

    #[test]
    fn ascii_solids_are_welded_into_one_connected_mesh() {
        let loaded = load(TWO_SOLIDS).unwrap();
        assert_eq!(loaded.info.format, MeshFormat::StlAscii);
        assert_eq!(loaded.info.objects, 2);
        assert!(!loaded.info.normals);
        assert_eq!(loaded.mesh.num_vertices(), 4);
        assert_eq!(loaded.mesh.indices(), &[[0, 1, 2], [1, 3, 2]]);
        // The facet normal (0 0 0, 1 2 3) is ignored: the winding gives +z.
        assert_eq!(loaded.mesh.face_normal(1), Vec3::Z);
    }

    fn binary(header: &[u8], count: u32, triangles: &[[f32; 9]]) -> Vec<u8> {
        let mut bytes = header.to_vec();
        bytes.resize(80, b' ');
        bytes.extend_from_slice(&count.to_le_bytes());
        for t in triangles {
            bytes.extend_from_slice(&[0; 12]);
            bytes.extend(t.iter().flat_map(|v| v.to_le_bytes()));
            bytes.extend_from_slice(&[0; 2]);
        }
        bytes
    }

    const SQUARE: [[f32; 9]; 2] = [
        [0., 0., 0., 1., 0., 0., 1., 1., 0.],
        [0., 0., 0., 1., 1., 0., 0., 1., 0.],
    ];

    #[test]
    fn binary_files_may_begin_with_solid() {
        let loaded = load(&binary(b"solid but binary", 2, &SQUARE)).unwrap();
        assert_eq!(loaded.info.format, MeshFormat::StlBinary);
        assert_eq!(loaded.mesh.indices(), &[[0, 1, 2], [0, 2, 3]]);
        assert_eq!(loaded.info.objects, 1);
        let mut padded = binary(b"x", 2, &SQUARE);
        padded.extend_from_slice(b"tail");
        let loaded = load(&padded).unwrap();
        assert_eq!(
            loaded.info.warnings,
            ["binary STL: 4 bytes after its 2 triangles ignored"]
        );
    }

    #[test]
    fn lying_or_broken_files_are_refused_with_one_line() {
        assert_eq!(
            load(&binary(b"x", 3, &SQUARE)).unwrap_err(),
            "m.stl: binary STL says 3 triangles but holds 184 bytes: needs 234"
        );
        assert_eq!(
            load(&binary(b"x", u32::MAX, &SQUARE)).unwrap_err(),
            "m.stl: binary STL says 4294967295 triangles but holds 184 bytes: needs 214748364834"
        );
        assert_eq!(
            load(b"\0\0\0").unwrap_err(),
            "m.stl: binary STL of 3 bytes is shorter than its 84-byte header and count"
        );
        let mut nan = SQUARE;
        nan[1][4] = f32::INFINITY;
        assert_eq!(
            load(&binary(b"x", 2, &nan)).unwrap_err(),
            "m.stl: byte offset 158: STL triangle 1 (from 0) has a coordinate that is not a \
             finite number"
        );
        let text = std::str::from_utf8(TWO_SOLIDS).unwrap();
        let cases = [
            (
                &text[..text.find("vertex 1 0 0").unwrap() + 9],
                "m.stl:5: truncated ASCII STL: the file ends inside a facet",
            ),
            (
                &text[..text.find("endsolid first").unwrap()],
                "m.stl:9: truncated ASCII STL: the file ends inside solid `first one` (line 1) \
                 without `endsolid`",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 nan\n",
                "m.stl:4: STL vertex coordinate is not a finite number",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 q\n",
                "m.stl:4: ASCII STL: `q` is not a number",
            ),
            (
                "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nendloop\nendfacet\nendsolid\n",
                "m.stl:5: ASCII STL: a facet of 1 vertices (at least 3)",
            ),
            (
                "solid x\nfacet normal 0 0 1\ninner loop\n",
                "m.stl:3: ASCII STL: expected `outer`, found `inner`",
            ),
            (
                "solid x\nendsolid x\nhello\n",
                "m.stl:3: ASCII STL: expected `solid`, found `hello`",
            ),
            (
                "solid x\n  bogus\n",
                "m.stl:2: ASCII STL: expected `facet` or `endsolid`, found `bogus`",
            ),
        ];
        for (text, message) in cases {
            assert_eq!(load(text.as_bytes()).unwrap_err(), message, "{text}");
        }
    }
}
