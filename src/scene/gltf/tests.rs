//! The glTF reader on files built in code: transforms, primitive modes, buffers three ways,
//! and each refusal's message.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use serde_json::json;

use crate::internals::gltf_build::{BufferAt, GltfBuilder, glb, square};
use crate::scene::{LoadOptions, LoadedMesh, MeshFormat, load_mesh};

fn load(path: &Path) -> LoadedMesh {
    load_mesh(path, &LoadOptions::default()).unwrap_or_else(|e| panic!("{e}"))
}

fn refusal(path: &Path) -> String {
    match load_mesh(path, &LoadOptions::default()) {
        Ok(_) => panic!("{} loaded", path.display()),
        Err(e) => e.to_string(),
    }
}

fn write_doc(dir: &Path, name: &str, doc: &serde_json::Value) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, doc.to_string()).expect("write");
    path
}

fn bounds(m: &LoadedMesh) -> (Vec3, Vec3) {
    let b = m.mesh.bounds();
    (b.min, b.max)
}

#[test]
fn external_bin_data_uri_and_glb_give_the_same_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    b.node(json!({"mesh": 0}));
    b.scene(&[0]);
    let meshes = [
        b.write_external(dir.path(), "ext"),
        b.write_data_uri(dir.path(), "data"),
        b.write_glb(dir.path(), "bin"),
    ]
    .map(|p| load(&p));
    for m in &meshes {
        assert_eq!(m.mesh.num_triangles(), 2);
        assert_eq!(m.mesh.positions_padded(), meshes[0].mesh.positions_padded());
        assert_eq!(m.mesh.indices(), meshes[0].mesh.indices());
        assert_eq!(m.mesh.uvs(), meshes[0].mesh.uvs());
        assert!(m.info.normals && m.info.uv_sets == 1 && m.info.uv_set == Some(0));
        let source = m.gltf.as_ref().expect("source");
        assert_eq!(source.buffers, vec![b.bin.clone()]);
        assert_eq!(source.instances.len(), 1);
    }
    assert_eq!(meshes[0].info.format, MeshFormat::Gltf);
    let bom = dir.path().join("bom.gltf");
    let text = std::fs::read(dir.path().join("data.gltf")).expect("read");
    std::fs::write(&bom, [b"\xEF\xBB\xBF".as_slice(), &text].concat()).expect("write");
    assert_eq!(load(&bom).mesh.indices(), meshes[0].mesh.indices());
    assert_eq!(meshes[2].info.format, MeshFormat::Glb);
    // glTF's v runs down, the mesh's up: vertex 0 has (0, 1) in the file.
    assert_eq!(meshes[0].mesh.uvs().expect("uvs")[0], Vec2::new(0.0, 0.0));
    assert_eq!(meshes[0].mesh.uvs().expect("uvs")[3], Vec2::new(0.0, 1.0));
}

#[test]
fn trs_and_matrix_transforms_and_the_hierarchy_place_the_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    // A 90° turn about x (z → -y), scaled by 2, moved by (10, 0, 0); its child moved up 5
    // more by a matrix.
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let child = b.node(json!({"mesh": 0, "matrix": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1]}));
    b.node(
        json!({"mesh": 0, "children": [child], "translation": [10, 0, 0],
        "rotation": [h, 0, 0, h], "scale": [2, 2, 2]}),
    );
    b.scene(&[1]);
    let m = load(&b.write_glb(dir.path(), "trs"));
    assert_eq!(m.info.objects, 2);
    assert_eq!(m.info.primitives, 2);
    // Each node is an object, numbered parents first.
    let objects = m.mesh.triangle_objects().expect("objects");
    let half = objects.len() / 2;
    assert!(objects[..half].iter().all(|&o| o == 0) && objects[half..].iter().all(|&o| o == 1));
    let (lo, hi) = bounds(&m);
    // The child's +5 in z becomes -10 in y after the parent's turn and scale.
    assert!(
        (lo - Vec3::new(10.0, -10.0, 0.0)).abs().max_element() < 1e-5,
        "{lo}"
    );
    assert!(
        (hi - Vec3::new(12.0, 0.0, 2.0)).abs().max_element() < 1e-5,
        "{hi}"
    );
    let n = m.mesh.vertex_normals().expect("normals");
    assert!(
        (n[0] - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6,
        "{}",
        n[0]
    );
    assert!((m.mesh.face_normal(0) - Vec3::new(0.0, -1.0, 0.0)).length() < 1e-6);
    let source = m.gltf.as_ref().expect("source");
    assert_eq!(source.instances[0].node, 1);
    assert_eq!(
        (source.instances[1].node, source.instances[1].first_vertex),
        (0, 4)
    );
}

#[test]
fn a_mirroring_transform_keeps_the_geometric_normals_outward() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    b.node(json!({"mesh": 0, "scale": [-1, 1, 1]}));
    let m = load(&b.write_glb(dir.path(), "mirror"));
    assert_eq!(
        bounds(&m),
        (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0))
    );
    for t in 0..2 {
        assert_eq!(m.mesh.face_normal(t), Vec3::Z);
    }
    assert_eq!(m.mesh.vertex_normals().expect("normals")[0], Vec3::Z);
}

#[test]
fn strips_fans_and_unindexed_lists_give_their_triangles() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = GltfBuilder::new();
    let strip = b.positions(&[[0., 0., 0.], [1., 0., 0.], [0., 1., 0.], [1., 1., 0.]]);
    let fan = b.positions(&[
        [0., 0., 0.],
        [1., 0., 0.],
        [1., 1., 0.],
        [0., 1., 0.],
        [-1., 1., 0.],
    ]);
    let list = b.positions(&[[0., 0., 0.], [1., 0., 0.], [0., 1., 0.]]);
    b.mesh(vec![
        json!({"attributes": {"POSITION": strip}, "mode": 5}),
        json!({"attributes": {"POSITION": fan}, "mode": 6}),
        json!({"attributes": {"POSITION": list}}),
    ]);
    b.node(json!({"mesh": 0}));
    let m = load(&b.write_data_uri(dir.path(), "modes"));
    assert_eq!(m.mesh.num_triangles(), 2 + 3 + 1);
    assert_eq!(m.info.primitives, 3);
    assert!(!m.info.normals && m.info.uv_sets == 0 && m.mesh.uvs().is_none());
    // Every triangle of the strip and the fan faces +z (the strip's odd ones reordered).
    for t in 0..6 {
        assert_eq!(m.mesh.face_normal(t), Vec3::Z, "triangle {t}");
    }
    assert_eq!(m.mesh.indices()[1], [1, 3, 2]);
    assert_eq!(m.mesh.indices()[2], [5, 6, 4]);
}

#[test]
fn points_and_lines_are_counted_and_left_out() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    let p = b.positions(&[[0., 0., 0.], [1., 0., 0.], [1., 1., 0.], [0., 1., 0.]]);
    b.mesh(vec![
        json!({"attributes": {"POSITION": p}, "mode": 0}),
        json!({"attributes": {"POSITION": p}, "mode": 1}),
        json!({"attributes": {"POSITION": p}, "mode": 2}),
        json!({"attributes": {"POSITION": p}, "mode": 3}),
    ]);
    b.node(json!({"mesh": 0}));
    let lines = b.node(json!({"mesh": 1}));
    let m = load(&b.write_glb(dir.path(), "mixed"));
    assert_eq!(
        (m.info.points_ignored, m.info.lines_ignored),
        (4, 2 + 4 + 3)
    );
    assert_eq!(
        (m.mesh.num_triangles(), m.info.primitives, m.info.objects),
        (2, 1, 2)
    );
    let mut only = b.clone();
    only.nodes = vec![only.nodes[lines].clone()];
    let path = only.write_glb(dir.path(), "only-lines");
    assert_eq!(
        refusal(&path),
        format!(
            "{}: no usable triangles (0 degenerate skipped)",
            path.display()
        )
    );
}

/// The square drawn by one node, as a GLB-less document with its buffer as a data URI.
fn square_doc() -> (GltfBuilder, serde_json::Value) {
    let mut b = square();
    b.node(json!({"mesh": 0}));
    b.scene(&[0]);
    let doc = b.json(BufferAt::DataUri);
    (b, doc)
}

/// An edit that breaks a document.
type Edit = Box<dyn Fn(&mut serde_json::Value)>;

#[test]
fn bad_documents_are_refused_in_one_line_naming_the_json_path() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (b, doc) = square_doc();
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "draco",
            Box::new(|d| d["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])),
            "extensionsRequired[0]: the required extension KHR_draco_mesh_compression is not supported (compressed geometry; decompress the file first)",
        ),
        (
            "index",
            Box::new(|d| d["meshes"][0]["primitives"][0]["indices"] = json!(9)),
            "invalid glTF: meshes[0].primitives[0].indices: index 9 out of range (4 accessors)",
        ),
        (
            "position",
            Box::new(|d| d["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99)),
            "invalid glTF: meshes[0].primitives[0].attributes[\"POSITION\"]: index 99 out of range (4 accessors)",
        ),
        (
            "loop",
            Box::new(|d| {
                d["nodes"] =
                    json!([{"mesh": 0}, {"children": [2]}, {"children": [3]}, {"children": [1]}]);
            }),
            "node loop: nodes[1] is its own ancestor",
        ),
        (
            "self",
            Box::new(|d| {
                d["nodes"] = json!([{"children": [0]}]);
            }),
            "node loop: nodes[0] is its own ancestor",
        ),
        (
            "parents",
            Box::new(|d| {
                d["nodes"] = json!([{"children": [2]}, {"children": [2]}, {"mesh": 0}]);
            }),
            "nodes[2] has two parents (nodes[0] and nodes[1])",
        ),
        (
            "v1",
            Box::new(|d| d["asset"]["version"] = json!("1.0")),
            "glTF 1.0 is not supported (glTF 2.0 only)",
        ),
        (
            "schema",
            Box::new(|d| d["nodes"][0]["mesh"] = json!("zero")),
            "invalid glTF: invalid type: string \"zero\", expected index into child of root at line 1 column",
        ),
        (
            "short",
            Box::new(|d| d["buffers"][0]["byteLength"] = json!(10_000)),
            "buffers[0] is short: byteLength is 10000 but a data URI has",
        ),
        (
            "missing",
            Box::new(|d| d["buffers"][0]["uri"] = json!("gone.bin")),
            "buffers[0]: cannot read ",
        ),
        (
            "view",
            Box::new(|d| d["bufferViews"][0]["byteLength"] = json!(4000)),
            "bufferViews[0]: bytes 0..4000 lie beyond buffers[0]",
        ),
        (
            "accessor",
            Box::new(|d| d["accessors"][0]["count"] = json!(400)),
            "meshes[0].primitives[0].attributes[\"POSITION\"]: accessors[0]: 400 elements of 12 bytes from byte 0 (stride 12) lie beyond bufferViews[0] (48 bytes)",
        ),
    ];
    for (name, edit, want) in cases {
        let mut d = doc.clone();
        edit(&mut d);
        let path = write_doc(dir.path(), &format!("{name}.gltf"), &d);
        let err = refusal(&path);
        let want = format!("{}: {want}", path.display());
        assert!(err.starts_with(&want), "{name}:\n got {err}\nwant {want}");
        assert!(!err.contains('\n'), "{err}");
    }
    // An index beyond the primitive's vertices, and a position that is not finite.
    let mut bad = b.clone();
    let i = bad.indices(&[0, 1, 7]);
    let p = bad.floats(
        &[0.0, 0.0, 0.0, f32::INFINITY, 0.0, 0.0, 0.0, 1.0, 0.0],
        "VEC3",
        3,
    );
    bad.accessors[p]["min"] = json!([0, 0, 0]);
    bad.accessors[p]["max"] = json!([1, 1, 0]);
    bad.meshes[0]["primitives"][0]["indices"] = json!(i);
    let path = bad.write_glb(dir.path(), "range");
    assert_eq!(
        refusal(&path),
        format!(
            "{}: meshes[0].primitives[0].indices: element 2 is 7, out of range (the primitive has 4 vertices)",
            path.display()
        )
    );
    bad.meshes[0]["primitives"][0] = json!({"attributes": {"POSITION": p}});
    let path = bad.write_glb(dir.path(), "inf");
    assert_eq!(
        refusal(&path),
        format!(
            "{}: meshes[0].primitives[0].attributes[\"POSITION\"]: element 1 is not a finite position",
            path.display()
        )
    );
}

#[test]
fn bad_glb_containers_are_refused_with_their_byte_offsets() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (b, _) = square_doc();
    let good = glb(&b.json(BufferAt::Glb), Some(&b.bin));
    let json_len = u32::from_le_bytes([good[12], good[13], good[14], good[15]]) as usize;
    let bin_at = 20 + json_len;
    let mut cases: Vec<(&str, Vec<u8>, String)> = vec![
        (
            "header",
            good[..10].to_vec(),
            "truncated GLB: the 12-byte header at byte 0 needs 12 bytes, the file has 10".into(),
        ),
        (
            "cut",
            good[..bin_at + 20].to_vec(),
            format!(
                "truncated GLB: the header gives a length of {} bytes, the file has {}",
                good.len(),
                bin_at + 20
            ),
        ),
    ];
    let mut lying = good.clone();
    lying[bin_at..bin_at + 4].copy_from_slice(&(b.bin.len() as u32 + 64).to_le_bytes());
    cases.push(("chunk", lying, format!("truncated GLB: the binary chunk at byte {bin_at} gives {} bytes, beyond the GLB's {} bytes", b.bin.len() + 64, good.len())));
    let mut v1 = good.clone();
    v1[4] = 1;
    cases.push(("v1", v1, "glTF 1.0 is not supported (glTF 2.0 only)".into()));
    let mut no_bin = glb(&b.json(BufferAt::Glb), None);
    no_bin.truncate(no_bin.len());
    cases.push((
        "nobin",
        no_bin,
        "buffers[0] has no uri and the file has no GLB binary chunk".into(),
    ));
    for (name, bytes, want) in cases {
        let path = dir.path().join(format!("{name}.glb"));
        std::fs::write(&path, bytes).expect("write");
        assert_eq!(
            refusal(&path),
            format!("{}: {want}", path.display()),
            "{name}"
        );
    }
}

#[test]
fn a_uv_set_the_primitives_lack_leaves_the_mesh_without_uvs_and_says_why() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mut b, _) = square_doc();
    let t = b.uvs_u16(&[[0, 65535], [65535, 65535], [65535, 0], [0, 0]]);
    b.meshes[0]["primitives"][0]["attributes"]["TEXCOORD_1"] = json!(t);
    let path = b.write_glb(dir.path(), "uv");
    let second = load_mesh(
        &path,
        &LoadOptions {
            uv_set: 1,
            ..Default::default()
        },
    )
    .expect("loads");
    assert_eq!((second.info.uv_sets, second.info.uv_set), (2, Some(1)));
    // Normalised u16 decoded, v flipped: the same coordinates as set 0.
    assert_eq!(second.mesh.uvs(), load(&path).mesh.uvs());
    let third = load_mesh(
        &path,
        &LoadOptions {
            uv_set: 2,
            ..Default::default()
        },
    )
    .expect("loads");
    assert!(third.mesh.uvs().is_none() && third.info.uv_set.is_none());
    assert_eq!(
        third.info.missing_uvs.as_deref(),
        Some(
            "--uv-set 2: TEXCOORD_2 is not on every triangle primitive; the sets they all have are 0 to 1 (TEXCOORD_0 to TEXCOORD_1); a lightmap needs texture coordinates on every triangle"
        )
    );
}

#[test]
fn skins_and_morph_targets_load_the_bind_pose_with_a_warning() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (mut b, _) = square_doc();
    let d = b.floats(&[0.0, 0.0, 1.0].repeat(4), "VEC3", 3);
    b.meshes[0]["primitives"][0]["targets"] = json!([{"POSITION": d}]);
    b.nodes[0]["skin"] = json!(0);
    b.extra.insert("skins".into(), json!([{"joints": [0]}]));
    let m = load(&b.write_glb(dir.path(), "skin"));
    assert_eq!(bounds(&m), (Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0)));
    assert_eq!(
        m.info.warnings,
        [
            "skinned meshes are loaded in their bind pose (skins ignored)",
            "morph targets are ignored: the base meshes are loaded"
        ]
    );
}
