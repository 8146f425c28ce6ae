//! Loading triangle meshes from Wavefront OBJ with tobj.

use std::path::Path;

use glam::{Vec2, Vec3};

use super::TriangleMesh;
use super::asset::{AssetInfo, LoadOptions, LoadedMesh, MeshFormat};
use crate::error::{Error, Result};

/// Loads every object of an OBJ file into one mesh: polygons are triangulated, the file's
/// vertex normals are kept where every vertex of an object has one (else the mesh uses flat
/// normals), its texture coordinates (`vt`) where every vertex of every object has one,
/// materials are ignored. A missing or malformed file, a non-finite coordinate or a
/// file without any usable triangle is an error naming the file (and the line, where known);
/// degenerate triangles are skipped and counted.
pub(super) fn load_obj_bytes(
    path: &Path,
    bytes: &[u8],
    _options: &LoadOptions,
) -> Result<LoadedMesh> {
    if let Some((line, message)) = first_bad_face_index(bytes) {
        return Err(Error::Parse {
            path: path.to_owned(),
            line,
            message,
        });
    }
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = std::io::Cursor::new(bytes);
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| located_error(path, bytes, e))?;

    let mut positions = Vec::new();
    let mut normals = Vec::new();
    let mut all_have_normals = true;
    let mut uvs = Vec::new();
    let mut all_have_uvs = true;
    let mut triangles = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let base = positions.len() as u32;
        let count = m.positions.len() / 3;
        positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|c| Vec3::new(c[0], c[1], c[2])),
        );
        if m.normals.len() == m.positions.len() {
            normals.extend(
                m.normals
                    .chunks_exact(3)
                    .map(|c| Vec3::new(c[0], c[1], c[2])),
            );
        } else {
            all_have_normals = false;
            normals.extend(std::iter::repeat_n(Vec3::ZERO, count));
        }
        if m.texcoords.len() / 2 == count && !m.texcoords.is_empty() {
            uvs.extend(m.texcoords.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])));
        } else {
            all_have_uvs = false;
        }
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    if positions.iter().any(|p| !p.is_finite()) {
        let line = first_line(bytes, "v", |fields| {
            fields
                .iter()
                .take(3)
                .any(|f| f.parse::<f32>().map_or(true, |v| !v.is_finite()))
        });
        return Err(Error::Parse {
            path: path.to_owned(),
            line: line.unwrap_or(0),
            message: "vertex coordinate is not a finite number".into(),
        });
    }
    if all_have_uvs && uvs.iter().any(|t| !t.is_finite()) {
        let line = first_line(bytes, "vt", |fields| {
            fields
                .iter()
                .take(2)
                .any(|f| f.parse::<f32>().map_or(true, |v| !v.is_finite()))
        });
        return Err(Error::Parse {
            path: path.to_owned(),
            line: line.unwrap_or(0),
            message: "texture coordinate is not a finite number".into(),
        });
    }
    let mut mesh = TriangleMesh::new(positions, triangles, all_have_normals.then_some(normals));
    let has_uvs = all_have_uvs && !models.is_empty();
    if has_uvs {
        mesh = mesh.with_uvs(uvs);
    }
    let mut info = AssetInfo::new(MeshFormat::Obj);
    info.objects = models.len();
    info.primitives = models.len();
    info.normals = mesh.has_vertex_normals();
    info.uv_sets = usize::from(has_uvs);
    info.uv_set = has_uvs.then_some(0);
    Ok(LoadedMesh {
        mesh,
        info,
        gltf: None,
    })
}

/// The first face line (1-based) with an index that tobj's arithmetic cannot take, and what
/// is wrong with it: a relative (negative) index reaching before the first element of its
/// kind, or an index beyond ±u32::MAX (more elements than a mesh can have). tobj 4 computes
/// such texture and normal offsets with overflowing arithmetic: a panic with overflow checks,
/// otherwise a wrap that can land back in bounds (a wrong normal read silently). The scan
/// follows tobj's reading (lines of text, words split at whitespace, elements counted as
/// they come, stopping at a line that is not UTF-8) and splits only face lines with a `-` or
/// a run of ten digits, so it costs one pass over the bytes.
fn first_bad_face_index(bytes: &[u8]) -> Option<(usize, String)> {
    const KINDS: [&str; 3] = ["vertex", "texture coordinate", "normal"];
    let mut counts = [0usize; 3];
    let suspect = |line: &str| {
        let mut run = 0;
        line.bytes().any(|b| {
            run = if b.is_ascii_digit() { run + 1 } else { 0 };
            b == b'-' || run >= 10
        })
    };
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = std::str::from_utf8(line).ok()?;
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            Some("f") if suspect(line) => {
                for corner in words {
                    for (k, part) in corner.split('/').take(3).enumerate() {
                        let Ok(x) = part.parse::<isize>() else {
                            continue;
                        };
                        let problem = if x.unsigned_abs() > u32::MAX as usize {
                            format!("face index {x} is out of range")
                        } else if x < 0 && x.unsigned_abs() > counts[k] {
                            format!(
                                "face index {x} reaches before the first {} ({} so far)",
                                KINDS[k], counts[k]
                            )
                        } else {
                            continue;
                        };
                        return Some((i + 1, format!("malformed OBJ: {problem}")));
                    }
                }
            }
            _ => {}
        }
    }
    None
}

/// tobj reports no line numbers; find the first line its error is about.
fn located_error(path: &Path, bytes: &[u8], error: tobj::LoadError) -> Error {
    use tobj::LoadError as E;
    let bad_numbers = |n: usize| {
        move |fields: &[&str]| {
            fields.len() < n || fields.iter().take(n).any(|f| f.parse::<f32>().is_err())
        }
    };
    let vertex_counts = count_elements(bytes);
    let line = match error {
        E::PositionParseError => first_line(bytes, "v", bad_numbers(3)),
        E::NormalParseError => first_line(bytes, "vn", bad_numbers(3)),
        E::TexcoordParseError => first_line(bytes, "vt", bad_numbers(1)),
        E::FaceParseError | E::InvalidPolygon => first_line(bytes, "f", |fields| {
            fields.len() < 3 || fields.iter().any(|f| face_indices(f).is_none())
        }),
        E::FaceVertexOutOfBounds | E::FaceTexCoordOutOfBounds | E::FaceNormalOutOfBounds => {
            first_out_of_bounds_face(bytes, vertex_counts)
        }
        _ => None,
    };
    Error::Parse {
        path: path.to_owned(),
        line: line.unwrap_or(0),
        message: format!("malformed OBJ: {error}"),
    }
}

/// The 1-based number of the first line starting with `keyword` whose fields `bad` rejects.
fn first_line(bytes: &[u8], keyword: &str, bad: impl Fn(&[&str]) -> bool) -> Option<usize> {
    let text = String::from_utf8_lossy(bytes);
    text.lines().enumerate().find_map(|(i, line)| {
        let mut words = line.split_whitespace();
        (words.next() == Some(keyword) && bad(&words.collect::<Vec<_>>())).then_some(i + 1)
    })
}

/// The `v/vt/vn` indices of one face corner, if they parse.
fn face_indices(corner: &str) -> Option<[Option<i64>; 3]> {
    let mut out = [None; 3];
    for (k, part) in corner.split('/').enumerate() {
        if k >= 3 {
            return None;
        }
        if !part.is_empty() {
            out[k] = Some(part.parse::<i64>().ok().filter(|&i| i != 0)?);
        }
    }
    out[0].is_some().then_some(out)
}

/// Counts of `v`, `vt` and `vn` lines.
fn count_elements(bytes: &[u8]) -> [i64; 3] {
    let mut counts = [0; 3];
    for line in String::from_utf8_lossy(bytes).lines() {
        match line.split_whitespace().next() {
            Some("v") => counts[0] += 1,
            Some("vt") => counts[1] += 1,
            Some("vn") => counts[2] += 1,
            _ => {}
        }
    }
    counts
}

/// The first face line with an index past the end (counting every element of the file, which
/// finds the line for files whose faces come after their vertices, the usual layout).
fn first_out_of_bounds_face(bytes: &[u8], counts: [i64; 3]) -> Option<usize> {
    first_line(bytes, "f", |fields| {
        fields.iter().any(|f| {
            face_indices(f).is_some_and(|idx| {
                idx.iter()
                    .zip(counts)
                    .any(|(i, n)| i.is_some_and(|i| i > n || -i > n))
            })
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load_text(text: &str) -> Result<TriangleMesh> {
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("t.obj");
        std::fs::write(&path, text).expect("write");
        crate::scene::load_mesh(&path, &LoadOptions::default()).map(|l| l.mesh)
    }

    #[test]
    fn quads_are_triangulated_and_normals_kept() {
        let mesh =
            load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n")
                .expect("loads");
        assert_eq!(mesh.num_triangles(), 2);
        assert!(mesh.has_vertex_normals());
        assert!(mesh.uvs().is_none());
    }

    #[test]
    fn texture_coordinates_are_kept_per_vertex() {
        let mesh =
            load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 0.5\nf 1/1 2/2 3/3\n")
                .expect("loads");
        let uvs = mesh.uvs().expect("uvs");
        assert_eq!(uvs.len(), mesh.num_vertices());
        let [a, b, c] = mesh.indices()[0];
        assert_eq!(
            [uvs[a as usize], uvs[b as usize], uvs[c as usize]],
            [Vec2::ZERO, Vec2::X, Vec2::new(1.0, 0.5)]
        );
        let err = load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt nan 0\nvt 1 1\nf 1/1 2/2 3/3\n")
            .unwrap_err();
        assert!(err.to_string().contains(":5: texture coordinate"), "{err}");
    }

    /// Indices that overflow tobj's arithmetic (found by `fuzz/`, target `obj`): a texture
    /// index of -166666666 with 2 texture coordinates, a panic with overflow checks; a normal
    /// index that wraps back in bounds without them (3 × (⌊2^64 / 3⌋ + 1) ≡ 2), a wrong normal
    /// read silently.
    #[test]
    fn face_indices_tobj_cannot_take_are_refused() {
        let head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 1\nvn 1 0 0\nvn 0 1 0\n";
        let range = |x: &str| format!("face index {x} is out of range");
        for (face, problem) in [
            (
                "f 1/1/1 2/2/1 3/-166666666",
                "face index -166666666 reaches before the first texture coordinate (2 so far)"
                    .to_owned(),
            ),
            (
                "f -4 -3 -2",
                "face index -4 reaches before the first vertex (3 so far)".to_owned(),
            ),
            (
                "f 1//-3 2//1 3//1",
                "face index -3 reaches before the first normal (2 so far)".to_owned(),
            ),
            (
                "f 1//6148914691236517207 2//1 3//1",
                range("6148914691236517207"),
            ),
            (
                "f 1//1 2//1 3//-6148914691236517207",
                range("-6148914691236517207"),
            ),
            ("f 1 2 4294967296", range("4294967296")),
        ] {
            let err = load_text(&format!("{head}{face}\n"))
                .unwrap_err()
                .to_string();
            assert!(
                err.ends_with(&format!(":8: malformed OBJ: {problem}")),
                "{err}"
            );
        }
        // Relative indices in range, ten digits elsewhere and small indices written long load.
        let mesh = load_text(&format!(
            "{head}v 0.1234567890123 1 -1\nf -3/-2/-1 -2/-1/-2 0000000004//2\n"
        ))
        .expect("loads");
        assert_eq!(mesh.num_triangles(), 1);
    }

    #[test]
    fn errors_name_the_line() {
        let err = load_text("v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n").unwrap_err();
        assert!(
            err.to_string()
                .ends_with(":3: malformed OBJ: parse position error")
                || err.to_string().contains(":3:"),
            "{err}"
        );
        let err = load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nf 1 2 7\n").unwrap_err();
        assert!(err.to_string().contains(":4:"), "{err}");
        let err = load_text("v 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n").unwrap_err();
        assert!(err.to_string().contains(":2: vertex coordinate"), "{err}");
        let err = load_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap_err();
        assert!(
            err.to_string()
                .contains("no usable triangles (1 degenerate skipped)"),
            "{err}"
        );
    }
}
