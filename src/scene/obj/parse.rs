//! The OBJ text as bytes: logical lines (CRLF, `\` continuations, `#` comments), the elements
//! obscurance uses (`v`, `vt`, `vn`, `f`, `o`, `g`) and the ones it counts and ignores (`l`,
//! `p`, free-form curves and surfaces). Nothing here needs UTF-8: keywords and
//! numbers are ASCII, names are kept as bytes.

use glam::{Vec2, Vec3};

/// A missing `vt` or `vn` of a face corner.
pub(super) const MISSING: u32 = u32::MAX;

/// One face: its corners (`Parsed::corners[start..start + len]`), the 1-based line it starts
/// on and the object (`o`/`g` group) it belongs to.
#[derive(Clone, Copy, Debug)]
pub(super) struct Face {
    pub start: usize,
    pub len: usize,
    pub line: usize,
    pub object: u32,
}

/// The elements of one OBJ file, indices resolved to 0-based (relative ones against the
/// elements read before their line; positive ones are checked against the whole file later,
/// so a face may name a vertex defined after it).
#[derive(Debug, Default)]
pub(super) struct Parsed {
    pub positions: Vec<Vec3>,
    pub texcoords: Vec<Vec2>,
    pub normals: Vec<Vec3>,
    /// Per corner: the `v`, `vt` and `vn` indices, [`MISSING`] where the corner has none.
    pub corners: Vec<[u32; 3]>,
    pub faces: Vec<Face>,
    /// `l` segments (a polyline of n corners has n − 1).
    pub lines_ignored: usize,
    /// `p` points.
    pub points_ignored: usize,
    /// `curv`, `curv2` and `surf` elements.
    pub free_form_ignored: usize,
    /// Faces of fewer than 3 corners (skipped, as Blender skips them), and the first's line.
    pub short_faces: (usize, usize),
}

/// A parse error: the 1-based line and the message.
pub(super) type LineError = (usize, String);

const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];

fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\r' | b'\x0b' | b'\x0c')
}

fn trim(mut s: &[u8]) -> &[u8] {
    while let [first, rest @ ..] = s {
        if !is_space(*first) {
            break;
        }
        s = rest;
    }
    while let [rest @ .., last] = s {
        if !is_space(*last) {
            break;
        }
        s = rest;
    }
    s
}

/// The line without its comment: from a `#` at its start or after whitespace to the end.
fn strip_comment(line: &[u8]) -> &[u8] {
    let cut = (0..line.len()).find(|&i| line[i] == b'#' && (i == 0 || is_space(line[i - 1])));
    &line[..cut.unwrap_or(line.len())]
}

/// Calls `each(line_number, logical_line)` for every logical line of `bytes`: physical lines
/// end at `\n` (a `\r` before it is whitespace), one ending in `\` (before trailing
/// whitespace) continues on the next, and the logical line is numbered by its first physical
/// line (1-based).
pub(super) fn for_each_line(
    bytes: &[u8],
    mut each: impl FnMut(usize, &[u8]) -> Result<(), LineError>,
) -> Result<(), LineError> {
    let mut joined: Vec<u8> = Vec::new();
    let mut start_line = 0;
    for (i, physical) in bytes.split(|&b| b == b'\n').enumerate() {
        let trimmed = trim(physical);
        let continues = trimmed.last() == Some(&b'\\');
        if joined.is_empty() && !continues {
            each(i + 1, physical)?;
            continue;
        }
        if joined.is_empty() {
            start_line = i + 1;
        }
        if continues {
            joined.extend_from_slice(&trimmed[..trimmed.len() - 1]);
            joined.push(b' ');
        } else {
            joined.extend_from_slice(physical);
            each(start_line, &joined)?;
            joined.clear();
        }
    }
    if !joined.is_empty() {
        each(start_line, &joined)?;
    }
    Ok(())
}

/// Parses an OBJ file.
pub(super) fn parse(bytes: &[u8]) -> Result<Parsed, LineError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    let mut parsed = Parsed::default();
    let mut object = 0u32;
    let mut object_has_faces = false;
    for_each_line(bytes, |line, text| {
        let text = strip_comment(text);
        let mut words = text.split(|&b| is_space(b)).filter(|w| !w.is_empty());
        let Some(keyword) = words.next() else {
            return Ok(());
        };
        let bad = |message: String| (line, format!("malformed OBJ: {message}"));
        match keyword {
            b"v" => {
                let [x, y, z] = numbers::<3>(&mut words, 3).map_err(|w| {
                    bad(format!(
                        "a vertex needs 3 coordinates{}",
                        found(w.as_deref())
                    ))
                })?;
                let p = Vec3::new(x, y, z);
                if !p.is_finite() {
                    return Err((line, "vertex coordinate is not a finite number".into()));
                }
                // A 4th value (the weight w, used by rational curves and surfaces only) or
                // vertex colours are ignored, as Blender does.
                parsed.positions.push(p);
            }
            b"vt" => {
                let [u, v] = numbers::<2>(&mut words, 1).map_err(|w| {
                    bad(format!(
                        "a texture coordinate needs a number{}",
                        found(w.as_deref())
                    ))
                })?;
                let t = Vec2::new(u, v);
                if !t.is_finite() {
                    return Err((line, "texture coordinate is not a finite number".into()));
                }
                parsed.texcoords.push(t);
            }
            b"vn" => {
                let [x, y, z] = numbers::<3>(&mut words, 3).map_err(|w| {
                    bad(format!(
                        "a normal needs 3 coordinates{}",
                        found(w.as_deref())
                    ))
                })?;
                parsed.normals.push(Vec3::new(x, y, z));
            }
            b"f" | b"fo" => {
                let start = parsed.corners.len();
                let counts = [
                    parsed.positions.len(),
                    parsed.texcoords.len(),
                    parsed.normals.len(),
                ];
                for word in words {
                    let corner = corner(word, counts).map_err(bad)?;
                    parsed.corners.push(corner);
                }
                let len = parsed.corners.len() - start;
                if len < 3 {
                    parsed.corners.truncate(start);
                    if parsed.short_faces.0 == 0 {
                        parsed.short_faces.1 = line;
                    }
                    parsed.short_faces.0 += 1;
                    return Ok(());
                }
                parsed.faces.push(Face {
                    start,
                    len,
                    line,
                    object,
                });
                object_has_faces = true;
            }
            b"l" => parsed.lines_ignored += words.count().saturating_sub(1),
            b"p" => parsed.points_ignored += words.count(),
            b"curv" | b"curv2" | b"surf" => parsed.free_form_ignored += 1,
            // A new object or group starts a new object where the current one has faces
            // (each object's vertices are numbered on their own, in first-use order).
            b"o" | b"g" if object_has_faces => {
                object += 1;
                object_has_faces = false;
            }
            // Materials (`mtllib` and `usemtl`: no material library is ever opened), smoothing
            // groups (`s`), free-form parameters and anything unknown do not change the
            // triangles.
            _ => {}
        }
        Ok(())
    })?;
    Ok(parsed)
}

/// ", found 'WORD'" for a word that did not parse, "" where the line ended.
fn found(word: Option<&[u8]>) -> String {
    word.map_or_else(String::new, |w| {
        format!(", found '{}'", String::from_utf8_lossy(w))
    })
}

/// The first `N` numbers of `words`, of which at least `required` (the rest default to 0);
/// more words are ignored. The error carries the word that did not parse (None: too few).
fn numbers<'a, const N: usize>(
    words: &mut impl Iterator<Item = &'a [u8]>,
    required: usize,
) -> Result<[f32; N], Option<Vec<u8>>> {
    let mut out = [0.0; N];
    for (k, slot) in out.iter_mut().enumerate() {
        match words.next() {
            Some(w) => {
                *slot = std::str::from_utf8(w)
                    .ok()
                    .and_then(|s| s.parse::<f32>().ok())
                    .ok_or_else(|| Some(w.to_vec()))?;
            }
            None if k < required => return Err(None),
            None => break,
        }
    }
    Ok(out)
}

/// One face corner, `v`, `v/vt`, `v//vn` or `v/vt/vn`, resolved to 0-based indices against
/// `counts` (the vertices, texture coordinates and normals so far) where relative.
fn corner(word: &[u8], counts: [usize; 3]) -> Result<[u32; 3], String> {
    let mut out = [MISSING; 3];
    let mut parts = word.split(|&b| b == b'/');
    for (k, slot) in out.iter_mut().enumerate() {
        let Some(part) = parts.next() else { break };
        if part.is_empty() && k > 0 {
            continue;
        }
        *slot = index(part, counts[k], KINDS[k])
            .map_err(|e| e.unwrap_or_else(|| format!("bad face corner '{}'", lossy(word))))?;
    }
    if parts.next().is_some() {
        return Err(format!("bad face corner '{}'", lossy(word)));
    }
    Ok(out)
}

fn lossy(word: &[u8]) -> String {
    String::from_utf8_lossy(word).into_owned()
}

/// One index of a corner: 1-based, or negative counting back from the last of its `kind`
/// read so far (`count`). Err(None): not a number.
fn index(part: &[u8], count: usize, kind: &str) -> Result<u32, Option<String>> {
    let text = std::str::from_utf8(part).map_err(|_| None)?;
    if text.is_empty()
        || !text
            .bytes()
            .all(|b| b.is_ascii_digit() || b == b'-' || b == b'+')
    {
        return Err(None);
    }
    let out_of_range = || Some(format!("face index {text} is out of range"));
    let x: i64 = text.parse().map_err(|e: std::num::ParseIntError| {
        use std::num::IntErrorKind::{NegOverflow, PosOverflow};
        matches!(e.kind(), PosOverflow | NegOverflow)
            .then(out_of_range)
            .flatten()
    })?;
    if x.unsigned_abs() > u64::from(u32::MAX) {
        return Err(out_of_range());
    }
    let resolved = match x {
        0 => return Err(Some("face index 0 is invalid (indices start at 1)".into())),
        x if x > 0 => x - 1,
        x => {
            let back = x.unsigned_abs();
            if back > count as u64 {
                return Err(Some(format!(
                    "face index {x} reaches before the first {kind} ({count} so far)"
                )));
            }
            count as i64 + x
        }
    };
    u32::try_from(resolved)
        .ok()
        .filter(|&i| i != MISSING)
        .ok_or_else(out_of_range)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(bytes: &[u8]) -> Vec<(usize, String)> {
        let mut out = Vec::new();
        for_each_line(bytes, |n, l| {
            out.push((n, String::from_utf8_lossy(l).into_owned()));
            Ok(())
        })
        .expect("no error");
        out
    }

    #[test]
    fn continuations_join_lines_numbered_by_the_first() {
        let got = lines(b"a\r\nf 1 \\\r\n 2 \\  \n3\nb\\");
        assert_eq!(got[0], (1, "a\r".into()));
        assert_eq!(got[1], (2, "f 1  2  3".into()));
        assert_eq!(got[2].0, 5);
    }

    #[test]
    fn corners_resolve_every_shape() {
        let counts = [5, 4, 3];
        assert_eq!(corner(b"2", counts), Ok([1, MISSING, MISSING]));
        assert_eq!(corner(b"2/3", counts), Ok([1, 2, MISSING]));
        assert_eq!(corner(b"2//3", counts), Ok([1, MISSING, 2]));
        assert_eq!(corner(b"-1/-4/-3", counts), Ok([4, 0, 0]));
        assert_eq!(corner(b"+2/", counts), Ok([1, MISSING, MISSING]));
        assert_eq!(
            corner(b"1/2/3/4", counts),
            Err("bad face corner '1/2/3/4'".into())
        );
        assert_eq!(corner(b"x", counts), Err("bad face corner 'x'".into()));
        assert_eq!(corner(b"/1", counts), Err("bad face corner '/1'".into()));
        assert_eq!(
            corner(b"1/-5", counts),
            Err("face index -5 reaches before the first texture coordinate (4 so far)".into())
        );
        for huge in [
            "4294967296",
            "99999999999999999999999",
            "-99999999999999999999",
        ] {
            assert_eq!(
                corner(huge.as_bytes(), counts),
                Err(format!("face index {huge} is out of range"))
            );
        }
    }

    #[test]
    fn non_utf8_names_and_comments_are_read_as_bytes() {
        let parsed = parse(
            b"# caf\xe9\nmtllib Terraind\xe6k.mtl\no Terraind\xe6k\nusemtl Terraind\xe6k\n\
              v 0 0 0 # end \xff\nv 1 0 0\nv 0 1 0 1\nf 1 2 3\nl 1 2 3\np 1 2\ncurv 0 1 1 2\n",
        )
        .expect("parses");
        assert_eq!(parsed.positions.len(), 3);
        assert_eq!(parsed.faces.len(), 1);
        assert_eq!(
            (
                parsed.lines_ignored,
                parsed.points_ignored,
                parsed.free_form_ignored
            ),
            (2, 2, 1)
        );
    }
}
