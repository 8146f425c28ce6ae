//! PLY and STL input on files the tests write: every encoding reads back the mesh it was
//! written from, the format is told by content, and broken files are refused with one line.

use std::path::Path;

use glam::{Vec2, Vec3};
use obscurance::scene::{LoadOptions, LoadedMesh, MeshFormat, load_mesh};

use crate::assets_util::{
    MeshData, PlyEncoding, in_order_of_use, ply_bytes, stl_ascii, stl_binary,
};
use crate::util::{icosphere, ok, run, s, stderr};

/// An icosphere with normals and UVs (a latitude-longitude map).
fn sphere() -> MeshData {
    let mut mesh = MeshData::from_mesh(&icosphere(1.5, 2));
    mesh.normals = Some(mesh.positions.iter().map(|p| p.normalize()).collect());
    mesh.uvs = Some(
        mesh.positions
            .iter()
            .map(|p| Vec2::new(p.y.atan2(p.x) * 0.1 + 0.5, p.z * 0.25 + 0.5))
            .collect(),
    );
    mesh
}

fn load_bytes(dir: &Path, name: &str, bytes: &[u8]) -> LoadedMesh {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write");
    load_mesh(&path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn every_ply_and_stl_encoding_reads_back_its_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = sphere();
    for (encoding, format) in [
        (PlyEncoding::Ascii, MeshFormat::PlyAscii),
        (PlyEncoding::LittleEndian, MeshFormat::PlyBinaryLittleEndian),
        (PlyEncoding::BigEndian, MeshFormat::PlyBinaryBigEndian),
    ] {
        // The extension lies: the content decides.
        let loaded = load_bytes(dir.path(), "sphere.stl", &ply_bytes(&mesh, encoding));
        assert_eq!(loaded.info.format, format);
        assert_eq!(MeshData::from_mesh(&loaded.mesh), mesh, "{format:?}");
        assert!(loaded.info.normals);
        assert_eq!((loaded.info.uv_sets, loaded.info.uv_set), (1, Some(0)));
    }
    let welded = in_order_of_use(&mesh);
    for (bytes, format) in [
        (stl_ascii(&mesh, "sphere"), MeshFormat::StlAscii),
        (stl_binary(&mesh, b"solid sphere"), MeshFormat::StlBinary),
    ] {
        let loaded = load_bytes(dir.path(), "sphere.ply", &bytes);
        assert_eq!(loaded.info.format, format);
        assert_eq!(MeshData::from_mesh(&loaded.mesh), welded, "{format:?}");
        assert!(!loaded.info.normals);
        assert_eq!(loaded.info.uv_sets, 0);
        // Welded: every edge is shared by two triangles, as on the closed sphere.
        assert_eq!(loaded.mesh.num_vertices(), mesh.positions.len());
        let n = loaded.mesh.num_triangles() as u32;
        for t in 0..n {
            let [a, b, c] = loaded.mesh.triangle(t);
            let outward = loaded.mesh.face_normal(t).dot(a + b + c) > 0.0;
            assert!(outward, "triangle {t}: normal from the winding");
        }
    }
}

#[test]
fn polygons_are_fan_triangulated_and_degenerate_faces_skipped() {
    let dir = tempfile::tempdir().expect("tempdir");
    let text = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\n\
        property float z\nelement face 3\nproperty list uchar int vertex_index\nend_header\n\
        0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0\n3 0 0\n5 0 1 2 3 0\n3 0 4 5\n4 3 2 1 0\n";
    let loaded = load_bytes(dir.path(), "poly", text.as_bytes());
    // The pentagon (with a repeated corner) gives 3 fan triangles, one of zero area; the
    // collinear triangle has zero area; the quad gives 2.
    assert_eq!(loaded.mesh.num_triangles(), 4);
    assert_eq!(loaded.mesh.skipped_degenerate(), 2);
    assert_eq!(loaded.mesh.bounds().max, Vec3::new(1.0, 1.0, 0.0));
}

/// Writes `bytes` to `dir/name`, runs `info` on it and expects exit 1 with exactly the one
/// line `error: PATH` followed by `rest` (`: message`, or `:LINE: message`).
fn refused(dir: &Path, name: &str, bytes: &[u8], rest: &str) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).expect("write");
    let o = run(&["info", s(&path)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{name}: {err}");
    assert_eq!(err, format!("error: {}{rest}\n", path.display()), "{name}");
}

#[test]
fn broken_ply_and_stl_files_are_refused_with_one_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    let mesh = sphere();
    let ply = ply_bytes(&mesh, PlyEncoding::LittleEndian);
    let body = ply
        .windows(11)
        .position(|w| w == b"end_header\n")
        .expect("header")
        + 11;
    let faces = mesh.triangles.len();

    // Header lies: one face more than the file holds.
    let text = String::from_utf8_lossy(&ply[..body]).replace(
        &format!("element face {faces}"),
        &format!("element face {}", faces + 1),
    );
    let mut lying = text.into_bytes();
    lying.extend_from_slice(&ply[body..]);
    let end = lying.len();
    refused(
        d,
        "lying.ply",
        &lying,
        &format!(
            ": byte offset {end}: PLY file too short: it ends inside `face` {faces} (from 0), \
             property `vertex_indices`; the header (line 13) declares {} `face` elements",
            faces + 1
        ),
    );
    // Header lies about the vertices: refused before reading (or allocating) them.
    let text = String::from_utf8_lossy(&ply[..body]).replace(
        &format!("element vertex {}", mesh.positions.len()),
        "element vertex 1000000000",
    );
    let mut lying = text.into_bytes();
    let new_body = lying.len();
    lying.extend_from_slice(&ply[body..]);
    refused(
        d,
        "lying_vertices.ply",
        &lying,
        &format!(
            ": byte offset {new_body}: PLY file too short: the header (line 4) declares 1000000000 \
             `vertex` elements of at least 32 bytes each (32000000000 bytes), but the file has \
             {} bytes from here",
            lying.len() - new_body
        ),
    );
    // A face index out of range: the last face's last index.
    let mut bad_index = ply.clone();
    let n = bad_index.len();
    bad_index[n - 4..].copy_from_slice(&(mesh.positions.len() as i32).to_le_bytes());
    refused(
        d,
        "index.ply",
        &bad_index,
        &format!(
            ": byte offset {}: PLY face {} (from 0) has vertex index {}, out of range (the file \
             has {} vertices)",
            n - 13,
            faces - 1,
            mesh.positions.len(),
            mesh.positions.len()
        ),
    );
    refused(
        d,
        "empty.ply",
        b"",
        ": empty file (0 bytes), not a mesh (supported: OBJ, glTF 2.0 (.gltf, .glb), PLY (ASCII \
         or binary), STL (ASCII or binary))",
    );
    refused(
        d,
        "truncated.ply",
        &ply[..body - 11],
        ": malformed PLY header: no `end_header` line (the header is truncated)",
    );

    let stl = stl_binary(&mesh, b"binary");
    refused(
        d,
        "short.stl",
        &stl[..stl.len() - 1],
        &format!(
            ": binary STL says {faces} triangles but holds {} bytes: needs {}",
            stl.len() - 1,
            stl.len()
        ),
    );
    let ascii = stl_ascii(&mesh, "sphere");
    let cut = ascii.len() - "endsolid sphere\n".len();
    let lines = ascii[..cut].iter().filter(|&&b| b == b'\n').count();
    refused(
        d,
        "truncated.stl",
        &ascii[..cut],
        &format!(
            ":{}: truncated ASCII STL: the file ends inside solid `sphere` (line 1) without \
             `endsolid`",
            lines + 1
        ),
    );
}

#[test]
fn info_reads_ply_and_stl() {
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("sphere.stl");
    std::fs::write(&path, stl_binary(&sphere(), b"solid")).expect("write");
    let o = ok(&["info", s(&path)]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("triangles           320"), "{out}");
}
