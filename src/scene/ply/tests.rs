use super::*;

fn load(bytes: &[u8]) -> std::result::Result<LoadedMesh, String> {
    load_ply(Path::new("m.ply"), bytes, &LoadOptions::default()).map_err(|e| e.to_string())
}

/// A binary PLY: `header` lines between the format line and `end_header`, then `body`.
fn binary(big: bool, header: &str, body: &[u8]) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let mut bytes =
        format!("ply\nformat binary_{order}_endian 1.0\n{header}end_header\n").into_bytes();
    bytes.extend_from_slice(body);
    bytes
}

/// Little- or big-endian bytes of every value, each of the width `sizes` gives in turn.
fn pack(big: bool, values: &[(f64, &str)]) -> Vec<u8> {
    let mut out = Vec::new();
    for &(v, ty) in values {
        let le: Vec<u8> = match ty {
            "i8" => (v as i8).to_le_bytes().to_vec(),
            "u8" => (v as u8).to_le_bytes().to_vec(),
            "i16" => (v as i16).to_le_bytes().to_vec(),
            "u16" => (v as u16).to_le_bytes().to_vec(),
            "i32" => (v as i32).to_le_bytes().to_vec(),
            "u32" => (v as u32).to_le_bytes().to_vec(),
            "f32" => (v as f32).to_le_bytes().to_vec(),
            _ => v.to_le_bytes().to_vec(),
        };
        out.extend(if big {
            le.into_iter().rev().collect()
        } else {
            le
        });
    }
    out
}

const SQUARE_ASCII: &[u8] = b"ply\nformat ascii 1.0\ncomment a unit square\n\
    element vertex 4\nproperty float x\nproperty float y\nproperty float z\n\
    property float nx\nproperty float ny\nproperty float nz\nproperty float s\nproperty float t\n\
    element face 1\nproperty list uchar int vertex_indices\nend_header\n\
    0 0 0 0 0 1 0 0\n1 0 0 0 0 1 1 0\n1 1 0 0 0 1 1 1\n0 1 0 0 0 1 0 1\n4 0 1 2 3\n";

#[test]
fn ascii_squares_give_two_triangles_normals_and_uvs() {
    let loaded = load(SQUARE_ASCII).unwrap();
    assert_eq!(loaded.mesh.indices(), &[[0, 1, 2], [0, 2, 3]]);
    assert_eq!(loaded.info.format, MeshFormat::PlyAscii);
    assert!(loaded.info.normals);
    assert_eq!((loaded.info.uv_sets, loaded.info.uv_set), (1, Some(0)));
    assert_eq!(loaded.mesh.uvs().unwrap()[2], Vec2::ONE);
    assert_eq!(loaded.mesh.vertex_normals().unwrap()[0], Vec3::Z);
}

#[test]
fn binary_bodies_of_any_types_order_and_byte_order_read_alike() {
    // Faces before vertices, double coordinates, a ushort count and uint16 indices, an edge
    // element with a list and a material element after: all skipped by their sizes.
    let header = "element face 2\nproperty uchar flags\nproperty list ushort uint16 vertex_index\n\
        element vertex 4\nproperty double z\nproperty char pad\nproperty float64 x\n\
        property float32 y\nproperty float u\nproperty float v\n\
        element edge 1\nproperty list uchar int vertex1\nproperty int vertex2\n\
        element material 2\nproperty uchar red\nproperty short k\n";
    for big in [false, true] {
        let mut body = Vec::new();
        for face in [[0.0, 1.0, 2.0], [0.0, 2.0, 3.0]] {
            body.extend(pack(big, &[(7.0, "u8"), (3.0, "u16")]));
            body.extend(pack(big, &face.map(|i| (i, "u16"))));
        }
        for [x, y] in [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]] {
            let v = [
                (0.5, "f64"),
                (-1.0, "i8"),
                (x, "f64"),
                (y, "f32"),
                (x, "f32"),
            ];
            body.extend(pack(big, &v));
            body.extend(pack(big, &[(y, "f32")]));
        }
        body.extend(pack(
            big,
            &[(2.0, "u8"), (1.0, "i32"), (2.0, "i32"), (3.0, "i32")],
        ));
        body.extend(pack(
            big,
            &[(1.0, "u8"), (2.0, "i16"), (1.0, "u8"), (2.0, "i16")],
        ));
        let loaded = load(&binary(big, header, &body)).unwrap();
        assert_eq!(loaded.mesh.indices(), &[[0, 1, 2], [0, 2, 3]], "big {big}");
        assert_eq!(loaded.mesh.vertex(2), Vec3::new(1.0, 1.0, 0.5));
        assert_eq!(loaded.mesh.uvs().unwrap()[1], Vec2::new(1.0, 0.0));
        assert!(!loaded.info.normals);
        let format = if big {
            MeshFormat::PlyBinaryBigEndian
        } else {
            MeshFormat::PlyBinaryLittleEndian
        };
        assert_eq!(loaded.info.format, format);
        // One byte short: the material element says where it ends.
        let err = load(&binary(big, header, &body[..body.len() - 1])).unwrap_err();
        assert!(err.starts_with("m.ply: byte offset "), "{err}");
        assert!(err.contains("declares 2 `material` elements"), "{err}");
    }
}

#[test]
fn short_faces_are_skipped_with_a_warning_and_unknown_header_lines_ignored() {
    let text = b"ply\nformat ascii 1.0\nCreated by some exporter\nelement vertex 3\n\
        property float x\nproperty float y\nproperty float z\nelement face 3\n\
        property list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n\
        2 0 1\n3 0 1 2\n0\n";
    let loaded = load(text).unwrap();
    assert_eq!(loaded.mesh.num_triangles(), 1);
    assert_eq!(
        loaded.info.warnings,
        [
            "PLY header line 3: unknown keyword `Created` ignored",
            "2 PLY face(s) with fewer than 3 corners skipped"
        ]
    );
}

const TRIANGLE_HEADER: &str = "element vertex 3\nproperty float x\nproperty float y\n\
    property float z\nelement face 1\nproperty list uchar uint vertex_indices\n";

fn triangle_body(index: f64, x: f64) -> Vec<u8> {
    let mut body = pack(false, &[(x, "f32"), (0.0, "f32"), (0.0, "f32")]);
    body.extend(pack(false, &[(1.0, "f32"), (0.0, "f32"), (0.0, "f32")]));
    body.extend(pack(false, &[(0.0, "f32"), (1.0, "f32"), (0.0, "f32")]));
    body.extend(pack(
        false,
        &[(3.0, "u8"), (0.0, "u32"), (1.0, "u32"), (index, "u32")],
    ));
    body
}

#[test]
fn lying_or_broken_files_are_refused_naming_where() {
    let header_len = binary(false, TRIANGLE_HEADER, &[]).len();
    let good = binary(false, TRIANGLE_HEADER, &triangle_body(2.0, 0.0));
    assert_eq!(load(&good).unwrap().mesh.num_triangles(), 1);

    let err = load(&binary(false, TRIANGLE_HEADER, &triangle_body(3.0, 0.0))).unwrap_err();
    assert_eq!(
        err,
        format!(
            "m.ply: byte offset {}: PLY face 0 (from 0) has vertex index 3, out of range (the \
             file has 3 vertices)",
            header_len + 36
        )
    );
    let err = load(&binary(
        false,
        TRIANGLE_HEADER,
        &triangle_body(2.0, f64::NAN),
    ))
    .unwrap_err();
    assert_eq!(
        err,
        format!(
            "m.ply: byte offset {header_len}: PLY vertex 0 (from 0) has a coordinate that is \
             not a finite number (in single precision)"
        )
    );
    // A vertex count the file cannot hold: refused before reading (or allocating) anything.
    let lying = TRIANGLE_HEADER.replace("vertex 3", "vertex 4000000000");
    let err = load(&binary(false, &lying, &triangle_body(2.0, 0.0))).unwrap_err();
    assert_eq!(
        err,
        format!(
            "m.ply: byte offset {}: PLY file too short: the header (line 3) declares \
             4000000000 `vertex` elements of at least 12 bytes each (48000000000 bytes), but \
             the file has 49 bytes from here",
            header_len + 9
        )
    );
    // A list longer than the file.
    let mut body = triangle_body(2.0, 0.0);
    body[36] = 200;
    let err = load(&binary(false, TRIANGLE_HEADER, &body)).unwrap_err();
    assert!(
        err.starts_with(&format!(
            "m.ply: byte offset {}: PLY file too short: it ends inside `face` 0 (from 0), \
             property `vertex_indices`; the header (line 7) declares 1 `face` elements",
            header_len + 37
        )),
        "{err}"
    );
    let no_z = TRIANGLE_HEADER.replace("property float z\n", "");
    let err = load(&binary(false, &no_z, &[])).unwrap_err();
    assert_eq!(
        err,
        "m.ply:3: PLY element `vertex` has no `z` property (a number)"
    );
    let no_list = TRIANGLE_HEADER.replace("list uchar uint vertex_indices", "int x");
    let err = load(&binary(false, &no_list, &[])).unwrap_err();
    assert_eq!(
        err,
        "m.ply:7: PLY element `face` has no `vertex_indices` (or `vertex_index`) list"
    );
}

#[test]
fn ascii_errors_name_the_line() {
    let header = format!("ply\nformat ascii 1.0\n{TRIANGLE_HEADER}end_header\n");
    let text = |body: &str| format!("{header}{body}").into_bytes();
    assert_eq!(
        load(&text("0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n")).unwrap_err(),
        "m.ply:13: PLY face 0 (from 0) has vertex index 5, out of range (the file has 3 \
         vertices)"
    );
    assert_eq!(
        load(&text("0 0 0\n1 0 inf\n0 1 0\n3 0 1 2\n")).unwrap_err(),
        "m.ply:11: PLY vertex 1 (from 0) has a coordinate that is not a finite number (in \
         single precision)"
    );
    assert_eq!(
        load(&text("0 0 0\n1 0 0\n0 1 0\n3 0 1")).unwrap_err(),
        "m.ply:13: PLY file too short: it ends inside `face` 0 (from 0), property \
         `vertex_indices`; the header (line 7) declares 1 `face` elements"
    );
    assert_eq!(
        load(&text("0 0 0\n1 0 x\n")).unwrap_err(),
        "m.ply:11: PLY `vertex` 1 (from 0), property `z`: `x` is not valid"
    );
    assert_eq!(
        load(&text("0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n")).unwrap_err(),
        "m.ply:13: PLY `face` 0 (from 0), property `vertex_indices`: `-3 (a list count)` is \
         not valid"
    );
}

#[test]
fn a_uv_set_other_than_zero_loads_no_uvs() {
    let options = LoadOptions {
        uv_set: 1,
        ..Default::default()
    };
    let loaded = load_ply(Path::new("m.ply"), SQUARE_ASCII, &options).unwrap();
    assert!(loaded.mesh.uvs().is_none());
    assert_eq!((loaded.info.uv_sets, loaded.info.uv_set), (1, None));
}

#[test]
fn concave_polygons_cover_their_own_area_only() {
    // An arrowhead with its reflex corner last: a fan from corner 0 would add a triangle
    // facing the other way over the notch.
    let text = b"ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n\
        property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
        0 0 0\n2 1 0\n0 2 0\n1 1 0\n4 0 1 2 3\n";
    let mesh = load(text).unwrap().mesh;
    assert_eq!(mesh.num_triangles(), 2);
    let mut area = 0.0;
    for t in 0..2 {
        assert_eq!(mesh.face_normal(t), Vec3::Z, "triangle {t}");
        let [a, b, c] = mesh.triangle(t);
        area += (b - a).cross(c - a).length() / 2.0;
    }
    assert_eq!(area, 1.0);
}
