//! One mesh through every format the loader reads gives the same obscurance bytes: the box
//! scene converted (by `convert`, from the loaded mesh's arrays) to OBJ, glTF, GLB, PLY (ASCII,
//! binary little- and big-endian) and STL (ASCII, binary), then `points` on the same rows and
//! a small `render` on every backend mode.

use std::path::PathBuf;

use crate::assets_util::{MeshData, PlyEncoding, ply_bytes, stl_ascii, stl_binary};
use crate::convert;
use crate::util::*;

/// The box scene written in every format, in a temporary directory.
fn every_format(dir: &std::path::Path) -> Vec<PathBuf> {
    let mesh = obscurance::scene::load_mesh(scene("box.obj").as_ref(), &Default::default())
        .expect("box loads")
        .mesh;
    let data = MeshData::from_mesh(&mesh);
    let gltf = convert::gltf_of(&data);
    let mut files = vec![
        convert::write_obj(&data, &dir.join("box.obj")),
        gltf.write_external(dir, "box"),
        gltf.write_data_uri(dir, "box-data-uri"),
        gltf.write_glb(dir, "box"),
    ];
    for (name, bytes) in [
        ("box-ascii.ply", ply_bytes(&data, PlyEncoding::Ascii)),
        ("box-le.ply", ply_bytes(&data, PlyEncoding::LittleEndian)),
        ("box-be.ply", ply_bytes(&data, PlyEncoding::BigEndian)),
        ("box-ascii.stl", stl_ascii(&data, "box")),
        ("box-binary.stl", stl_binary(&data, b"solid box, binary")),
    ] {
        std::fs::write(dir.join(name), bytes).expect("write");
        files.push(dir.join(name));
    }
    files
}

/// Surface rows of the box: triangle centroids and corners, including points where a block
/// stands on the floor (contact creases).
fn rows(dir: &std::path::Path) -> PathBuf {
    let mesh = obscurance::scene::load_mesh(scene("box.obj").as_ref(), &Default::default())
        .expect("box loads")
        .mesh;
    let mut text = String::new();
    for (t, tri) in mesh.indices().iter().enumerate().step_by(97) {
        let [a, b, c] = tri.map(|i| mesh.vertex(i));
        let n = mesh.face_normal(t as u32);
        for p in [(a + b + c) / 3.0, a] {
            text.push_str(&format!(
                "{},{},{},{},{},{}\n",
                p.x, p.y, p.z, n.x, n.y, n.z
            ));
        }
    }
    write(dir, "rows.csv", &text)
}

#[test]
fn every_format_gives_the_same_bytes() {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = every_format(dir.path());
    let input = rows(dir.path());
    for mode in backend_modes() {
        let mut reference: Option<(Vec<u8>, Vec<f32>)> = None;
        for file in &files {
            let out = dir.path().join("out.csv");
            let exr = dir.path().join("out.exr");
            let mut args = vec!["points", s(file), "--input", s(&input), "--out", s(&out)];
            args.extend(["--samples", "8x8", "-q"]);
            args.extend(mode.iter().copied());
            ok(&args);
            let mut args = vec!["render", s(file), "--out", s(&exr), "--width", "48"];
            args.extend(["--height", "32", "--samples", "2x2", "-q"]);
            args.extend(mode.iter().copied());
            ok(&args);
            let got = (std::fs::read(&out).expect("csv"), read_exr(&exr).2);
            match &reference {
                None => reference = Some(got),
                Some(r) => {
                    assert!(
                        r.0 == got.0,
                        "{mode:?} {}: points differ from the OBJ's",
                        file.display()
                    );
                    let same =
                        r.1.iter()
                            .zip(&got.1)
                            .all(|(a, b)| a.to_bits() == b.to_bits());
                    assert!(
                        same,
                        "{mode:?} {}: render differs from the OBJ's",
                        file.display()
                    );
                }
            }
        }
    }
}
