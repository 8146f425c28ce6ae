//! glTF 2.0 input through the command line, on files built in code
//! (`obscurance::internals::gltf_build`): world bounds after transforms, the three buffer
//! kinds giving one mesh, refusals as one line with no output, and the uv-set message.

use std::path::Path;

use serde_json::{Value, json};

use obscurance::internals::gltf_build::{BufferAt, glb, square};

use crate::util::{ok, run, s, stderr};

/// `info --json` of `path`.
fn info(path: &Path) -> Value {
    let o = ok(&["info", s(path), "--json"]);
    serde_json::from_slice(&o.stdout).expect("json")
}

/// Runs `args`, expects exit 1 and one line on stderr starting with `start`.
fn fails(args: &[&str], start: &str) {
    let o = run(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err:?}");
    assert!(
        err.starts_with(start),
        "{args:?}:\n got {err}\nwant {start}"
    );
}

#[test]
fn transformed_nodes_give_world_bounds_and_every_buffer_kind_the_same_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    let child = b.node(json!({"mesh": 0, "matrix": [2,0,0,0, 0,2,0,0, 0,0,2,0, 0,0,3,1]}));
    b.node(json!({"mesh": 0, "children": [child], "translation": [-1, 0, 0]}));
    b.scene(&[1]);
    let files = [
        b.write_external(dir.path(), "ext"),
        b.write_data_uri(dir.path(), "data"),
        b.write_glb(dir.path(), "glb"),
    ];
    let infos = files.each_ref().map(|p| info(p));
    for v in &infos {
        assert_eq!(v["triangles"], 4);
        assert_eq!(v["vertices"], 8);
        assert_eq!(v["bounds_min"], json!([-1.0, 0.0, 0.0]));
        assert_eq!(v["bounds_max"], json!([1.0, 2.0, 3.0]));
        for k in ["bounds_min", "bounds_max", "triangles", "diagonal"] {
            assert_eq!(v[k], infos[0][k]);
        }
    }
    // The per-vertex bake gives the same bytes from each.
    let bake = |p: &Path, out: &str| {
        let ply = dir.path().join(out);
        ok(&["bake", s(p), "--per-vertex", s(&ply), "--seed", "3"]);
        std::fs::read(ply).expect("ply")
    };
    let first = bake(&files[0], "a.ply");
    assert_eq!(bake(&files[1], "b.ply"), first);
    assert_eq!(bake(&files[2], "c.ply"), first);
}

#[test]
fn refused_files_give_one_line_and_no_output() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    b.node(json!({"mesh": 0}));
    let doc = b.json(BufferAt::DataUri);
    let out = dir.path().join("out.ply");
    let write = |name: &str, edit: &dyn Fn(&mut Value)| {
        let mut d = doc.clone();
        edit(&mut d);
        let path = dir.path().join(name);
        std::fs::write(&path, d.to_string()).expect("write");
        path
    };
    let cases = [
        (
            write("meshopt.gltf", &|d| {
                d["extensionsRequired"] = json!(["KHR_materials_unlit", "EXT_meshopt_compression"])
            }),
            "extensionsRequired[1]: the required extension EXT_meshopt_compression is not supported",
        ),
        (
            write("loop.gltf", &|d| {
                d["nodes"] = json!([{"mesh": 0, "children": [1]}, {"children": [0]}])
            }),
            "node loop: nodes[0] is its own ancestor",
        ),
        (
            write("syntax.gltf", &|d| d["asset"] = json!("x")),
            "invalid glTF: invalid type: string \"x\"",
        ),
    ];
    for (path, message) in &cases {
        fails(
            &["bake", s(path), "--per-vertex", s(&out)],
            &format!("error: {}: {message}", path.display()),
        );
        assert!(!out.exists());
    }
    let v1 = dir.path().join("v1.gltf");
    std::fs::write(&v1, r#"{"asset": {"version": "1.0"}, "meshes": {"m": {}}}"#).expect("write");
    fails(
        &["info", s(&v1)],
        &format!(
            "error: {}: glTF 1.0 is not supported (glTF 2.0 only)",
            v1.display()
        ),
    );
    let cut = dir.path().join("cut.glb");
    let bytes = glb(&b.json(BufferAt::Glb), Some(&b.bin));
    std::fs::write(&cut, &bytes[..bytes.len() - 8]).expect("write");
    fails(
        &["info", s(&cut)],
        &format!(
            "error: {}: truncated GLB: the header gives a length of {} bytes",
            cut.display(),
            bytes.len()
        ),
    );
}

#[test]
fn a_lightmap_over_a_missing_uv_set_names_the_flag_and_the_sets() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = square();
    b.node(json!({"mesh": 0}));
    let path = b.write_glb(dir.path(), "sq");
    let out = dir.path().join("map.exr");
    fails(
        &[
            "bake",
            s(&path),
            "--uv-set",
            "3",
            "--lightmap",
            "8",
            "--out",
            s(&out),
        ],
        &format!(
            "error: {}: --uv-set 3: TEXCOORD_3 is not on every triangle primitive; the sets they all have are 0 to 0",
            path.display()
        ),
    );
    assert!(!out.exists());
    // The per-vertex bake needs no UVs: the flag does not matter there.
    ok(&[
        "bake",
        s(&path),
        "--uv-set",
        "3",
        "--per-vertex",
        s(&dir.path().join("v.ply")),
    ]);
    ok(&["bake", s(&path), "--lightmap", "8", "--out", s(&out)]);
}
