//! The OBJ reader's unit tests: element shapes, refusals naming their line, concave
//! polygons, and agreement with tobj (the reader the project used before) on generated files.

use super::*;

fn load_text(text: &str) -> Result<TriangleMesh> {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("t.obj");
    std::fs::write(&path, text).expect("write");
    crate::scene::load_mesh(&path, &LoadOptions::default()).map(|l| l.mesh)
}

#[test]
fn quads_are_triangulated_and_normals_kept() {
    let mesh = load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1 4//1\n")
        .expect("loads");
    assert_eq!(mesh.num_triangles(), 2);
    assert!(mesh.has_vertex_normals());
    assert!(mesh.uvs().is_none());
}

#[test]
fn texture_coordinates_are_kept_per_vertex() {
    let mesh = load_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 1 0.5\nf 1/1 2/2 3/3\n")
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

/// Hostile indices (some found by `fuzz/`, target `obj`): relative ones reaching before the
/// first element of their kind, and magnitudes no mesh can have, are refused naming the line.
#[test]
fn hostile_face_indices_are_refused_naming_the_line() {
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
        (
            "f 1 2 99999999999999999999999999",
            range("99999999999999999999999999"),
        ),
        (
            "f 1 2 0",
            "face index 0 is invalid (indices start at 1)".into(),
        ),
        (
            "f 1 2 4",
            "face index 4 is out of range (3 vertices)".into(),
        ),
        (
            "f 1/3 2/1 3/1",
            "face index 3 is out of range (2 texture coordinates)".into(),
        ),
        (
            "f 1//3 2//1 3//1",
            "face index 3 is out of range (2 normals)".into(),
        ),
        ("f 1 2 3/4/5/6", "bad face corner '3/4/5/6'".into()),
        ("f 1 2 3x", "bad face corner '3x'".into()),
    ] {
        let err = load_text(&format!("{head}{face}\n"))
            .unwrap_err()
            .to_string();
        assert!(
            err.ends_with(&format!("t.obj:8: malformed OBJ: {problem}")),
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
            .ends_with(":3: malformed OBJ: a vertex needs 3 coordinates, found 'x'"),
        "{err}"
    );
    let err = load_text("v 0 0 0\nv 1 0 0\nv 1\nf 1 2 3\n").unwrap_err();
    assert!(
        err.to_string()
            .ends_with(":3: malformed OBJ: a vertex needs 3 coordinates"),
        "{err}"
    );
    let err = load_text("v 0 0 0\r\nv 1 0 0\r\nv 1 1 0\r\nf 1 2 7\r\n").unwrap_err();
    assert!(
        err.to_string().contains(":4: malformed OBJ: face index 7"),
        "{err}"
    );
    let err = load_text("v 0 0 0\nv 1 nan 0\nv 1 1 0\nf 1 2 3\n").unwrap_err();
    assert!(
        err.to_string()
            .ends_with(":2: vertex coordinate is not a finite number"),
        "{err}"
    );
    let err = load_text("v 0 0 0\nv 1 0 0\nv 1e39 1 0\nf 1 2 3\n").unwrap_err();
    assert!(err.to_string().contains(":3: vertex coordinate"), "{err}");
    let err = load_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap_err();
    assert!(
        err.to_string()
            .contains("no usable triangles (1 degenerate skipped)"),
        "{err}"
    );
    // Lines are counted as bytes: a continuation and a non-UTF-8 line before the error.
    let mut bytes = b"# caf\xe9\nv 0 0 \\\n 0\nv 1 0 0\nv 0 1 0\nf 1 2 \\\n 9\n".to_vec();
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("t.obj");
    std::fs::write(&path, &bytes).expect("write");
    let err = crate::scene::load_mesh(&path, &LoadOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("t.obj:6: malformed OBJ: face index 9 is out of range (3 vertices)"),
        "{err}"
    );
    bytes.truncate(bytes.len() - 5);
    bytes.extend_from_slice(b"3\nvn 0 0 x\n");
    std::fs::write(&path, &bytes).expect("write");
    let err = crate::scene::load_mesh(&path, &LoadOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .ends_with(":7: malformed OBJ: a normal needs 3 coordinates, found 'x'"),
        "{err}"
    );
}

#[test]
fn every_corner_shape_and_layout_loads() {
    let text = "v 0 0 0\t\r\nv 1 0 0 1\r\n\tv 1 1 0   \r\nv 0 1 0 0.5 0.5 0.5\r\nvt 0 0\r\nvt 1\r\n\
                vn 0 0 1\r\nf 1 2 3\r\nf 1/1 2/2 3/1\r\nf 1//1 2//1 4//1\r\nf -4/-2/-1 -3/-1/-1 \\\r\n -1/-2/-1\r\n";
    let mesh = load_text(text).expect("loads");
    assert_eq!(mesh.num_triangles(), 4);
    // Corners without a normal or texture coordinate: the mesh has neither.
    assert!(!mesh.has_vertex_normals() && mesh.uvs().is_none());
    // One (v, vt, vn) per distinct corner: 3 + 3 + 3 + 3.
    assert_eq!(mesh.num_vertices(), 12);
    // A forward reference (the vertex after the face) loads, as it always has.
    let mesh = load_text("v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n").expect("loads");
    assert_eq!(mesh.num_triangles(), 1);
}

#[test]
fn lines_points_and_free_form_are_ignored_and_counted() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("t.obj");
    std::fs::write(
        &path,
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3 1\nl 1 2\np 1 2 3\nf 1 2 3\ncurv 0 1 1 2\nsurf 0 1 0 1 1 2 3\n",
    )
    .expect("write");
    let loaded = crate::scene::load_mesh(&path, &LoadOptions::default()).expect("loads");
    assert_eq!(loaded.mesh.num_triangles(), 1);
    assert_eq!(
        (loaded.info.lines_ignored, loaded.info.points_ignored),
        (4, 3)
    );
    assert_eq!(loaded.info.warnings.len(), 1, "{:?}", loaded.info.warnings);
    assert!(
        loaded.info.warnings[0]
            .ends_with("2 free-form curve or surface element(s) (curv, curv2, surf) ignored")
    );
    // Only lines: no triangles, not lines made into triangles.
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2 3 1\n").expect("write");
    let err = crate::scene::load_mesh(&path, &LoadOptions::default()).unwrap_err();
    assert!(
        err.to_string()
            .ends_with("t.obj: no usable triangles (0 degenerate skipped)"),
        "{err}"
    );
}

#[test]
fn objects_number_their_own_vertices() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("t.obj");
    std::fs::write(
        &path,
        "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\ng b\nusemtl x\nf 1 2 3\ng\ng c\nl 1 2\ng d\nf 3 2 1\no e\n",
    )
    .expect("write");
    let loaded = crate::scene::load_mesh(&path, &LoadOptions::default()).expect("loads");
    assert_eq!(loaded.mesh.num_vertices(), 9);
    assert_eq!(loaded.mesh.indices(), [[0, 1, 2], [3, 4, 5], [6, 7, 8]]);
    assert_eq!((loaded.info.objects, loaded.info.primitives), (3, 3));
    assert_eq!(loaded.mesh.triangle_objects(), Some(&[0, 1, 2][..]));
}

/// A `mtllib` is never looked up: a missing library, a malformed one, a folder and an
/// absolute path outside the asset's folder give the same mesh and no warning, so the output
/// tells nothing about which paths exist on this host.
#[test]
fn material_libraries_are_never_looked_up() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("bad.mtl"), "newmtl\nKd x\n").expect("write");
    std::fs::create_dir(dir.path().join("dir.mtl")).expect("mkdir");
    let load = |name: &str, mtllib: &[u8]| {
        let path = dir.path().join(name);
        let mut text = b"mtllib ".to_vec();
        text.extend_from_slice(mtllib);
        text.extend_from_slice(b"\nusemtl Terraind\xe6k\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        std::fs::write(&path, &text).expect("write");
        crate::scene::load_mesh(&path, &LoadOptions::default()).expect("loads")
    };
    let reference = load("ref.obj", b"bad.mtl");
    assert!(
        reference.info.warnings.is_empty(),
        "{:?}",
        reference.info.warnings
    );
    for (k, mtllib) in [
        &b"missing.mtl"[..],
        b"dir.mtl",
        b"caf\xe9.mtl",
        b"/etc/passwd",
        b"/no/such/file.mtl",
        b"missing.mtl dir.mtl",
    ]
    .into_iter()
    .enumerate()
    {
        let loaded = load(&format!("t{k}.obj"), mtllib);
        assert!(
            loaded.info.warnings.is_empty(),
            "{:?}",
            loaded.info.warnings
        );
        assert_eq!(
            format!("{:?}", loaded.info),
            format!("{:?}", reference.info)
        );
        assert_eq!(loaded.mesh.indices(), reference.mesh.indices());
    }
}

/// A ring of 32 outer and 32 inner corners made one polygon by a bridge edge (outer loop,
/// bridge, inner loop reversed, bridge back): 66 corners, 64 triangles (as Blender makes),
/// with the hole open.
#[test]
fn a_ring_with_a_bridge_keeps_its_hole() {
    let mut text = String::new();
    for r in [2.0f32, 1.0] {
        for k in 0..32 {
            let t = k as f32 * std::f32::consts::TAU / 32.0;
            text += &format!("v {} {} 0\n", r * t.cos(), r * t.sin());
        }
    }
    let corners: Vec<u32> = (1..=32)
        .chain([1, 33])
        .chain((34..=64).rev())
        .chain([33])
        .collect();
    assert_eq!(corners.len(), 66);
    text += &format!(
        "f {}\n",
        corners
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(" ")
    );
    let mesh = load_text(&text).expect("loads");
    assert_eq!(mesh.num_triangles(), 64);
    let ring_area = 16.0 * (2.0f32 * 2.0 - 1.0) * (std::f32::consts::TAU / 32.0).sin();
    let mut area = 0.0;
    for t in 0..64 {
        let [a, b, c] = mesh.indices()[t].map(|i| mesh.vertex(i));
        area += (b - a).cross(c - a).z / 2.0;
        let centre_inside = [(a, b), (b, c), (c, a)]
            .iter()
            .all(|&(p, q)| (q - p).cross(-p).z >= 0.0);
        assert!(!centre_inside, "triangle {t} covers the hole");
    }
    assert!((area - ring_area).abs() < 1e-4, "{area} vs {ring_area}");
}

/// A polygon going round the same four corners 234 times (assimp's `box_longline.obj`) is the
/// quad once: 2 triangles, not hundreds overlapping; a ring whose bridge repeats two corners
/// is not such a polygon.
#[test]
fn a_polygon_gone_round_several_times_is_made_once() {
    let square = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
    let long: Vec<&str> = std::iter::repeat_n(["1", "2", "3", "4"], 234)
        .flatten()
        .chain(["1"])
        .collect();
    let mesh = load_text(&format!("{square}f {}\n", long.join(" "))).expect("loads");
    assert_eq!((mesh.num_triangles(), mesh.skipped_degenerate()), (2, 0));
    assert_eq!(mesh.indices(), [[0, 1, 2], [0, 2, 3]]);
    let twice = load_text(&format!("{square}f 1 2 2 3 4 1 2 3 3 4\n")).expect("loads");
    assert_eq!(twice.num_triangles(), 2);
}

/// Faces of fewer than 3 corners are skipped with one warning naming the first's line, as
/// Blender skips them (the corpus's `invalid/malformed2.obj` has an `f` without corners).
#[test]
fn faces_of_fewer_than_three_corners_are_skipped_with_a_warning() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("t.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\nf\nf 1 2 3\n").expect("write");
    let loaded = crate::scene::load_mesh(&path, &LoadOptions::default()).expect("loads");
    assert_eq!(loaded.mesh.num_triangles(), 1);
    assert_eq!(
        loaded.info.warnings,
        ["2 face(s) of fewer than 3 corners skipped (the first on line 4)"]
    );
}
