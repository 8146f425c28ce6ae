//! Baked GLBs of glTF files read by the loader: a mesh drawn by two nodes, with a textured
//! material (external image), two UV sets and a custom attribute, through the command line.

use std::path::{Path, PathBuf};

use obscurance::internals::gltf_build::GltfBuilder;
use serde_json::{Value, json};

use crate::util::{glb_floats, glb_view, ok, ply_vertices, property, read_glb, s, validate_gltf};

/// A 2×2 RGB PNG.
fn tiny_png() -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, 2, 2);
    encoder.set_color(png::ColorType::Rgb);
    let mut writer = encoder.write_header().expect("header");
    writer.write_image_data(&[90; 12]).expect("data");
    writer.finish().expect("finish");
    out
}

/// `dir/two.gltf` (buffer in `two.bin`, image in `tex.png`): a unit square drawn by node "low"
/// at z = 0 and node "high" at z = 0.25 (so their values differ), children of "root".
fn two_nodes(dir: &Path) -> PathBuf {
    let mut b = GltfBuilder::new();
    let p = b.positions(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
    ]);
    let n = b.floats(&[0.0, 0.0, 1.0].repeat(4), "VEC3", 3);
    let t0 = b.floats(&[0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0], "VEC2", 2);
    let t1 = b.floats(&[0.1, 0.9, 0.9, 0.9, 0.9, 0.1, 0.1, 0.1], "VEC2", 2);
    let custom = b.floats(&[1.0, 2.0, 3.0, 4.0], "SCALAR", 1);
    let i = b.indices(&[0, 1, 2, 0, 2, 3]);
    let attributes =
        json!({ "POSITION": p, "NORMAL": n, "TEXCOORD_0": t0, "TEXCOORD_1": t1, "_FOO": custom });
    b.mesh(vec![
        json!({ "attributes": attributes, "indices": i, "material": 0 }),
    ]);
    b.node(json!({ "name": "root", "children": [1, 2] }));
    b.node(json!({ "name": "low", "mesh": 0 }));
    b.node(json!({ "name": "high", "mesh": 0, "translation": [0.0, 0.0, 0.25] }));
    b.scene(&[0]);
    b.extra.insert(
        "materials".into(),
        json!([{
            "name": "paint",
            "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 }, "metallicFactor": 0.0 },
        }]),
    );
    b.extra.insert("textures".into(), json!([{ "source": 0 }]));
    b.extra
        .insert("images".into(), json!([{ "uri": "tex.png" }]));
    std::fs::write(dir.join("tex.png"), tiny_png()).expect("write png");
    b.write_external(dir, "two")
}

/// The `_OBSCURANCE` floats of node `name`'s mesh.
fn node_values(doc: &Value, bin: &[u8], name: &str) -> Vec<f32> {
    let nodes = doc["nodes"].as_array().expect("nodes");
    let node = nodes.iter().find(|n| n["name"] == name).expect(name);
    let mesh = &doc["meshes"][node["mesh"].as_u64().expect("mesh") as usize];
    let accessor = mesh["primitives"][0]["attributes"]["_OBSCURANCE"]
        .as_u64()
        .expect("value");
    glb_floats(doc, bin, accessor as usize)
}

#[test]
fn a_loaded_gltf_keeps_its_nodes_and_each_node_gets_its_values() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gltf = two_nodes(dir.path());
    let (glb, ply) = (dir.path().join("out.glb"), dir.path().join("out.ply"));
    for out in [&glb, &ply] {
        ok(&[
            "bake",
            s(&gltf),
            "--per-vertex",
            s(out),
            "--dmax",
            "1",
            "--samples",
            "8",
            "-q",
        ]);
    }
    validate_gltf(&glb);
    let (doc, bin) = read_glb(&glb);
    let (low, high) = (
        node_values(&doc, &bin, "low"),
        node_values(&doc, &bin, "high"),
    );
    let mut both = low.clone();
    both.extend(&high);
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&both),
        bits(property(&ply_vertices(&ply), "obscurance")),
        "the loaded mesh's order"
    );
    assert!(
        low.iter().zip(&high).all(|(l, h)| l < h),
        "{low:?} {high:?}"
    );
    assert_eq!(doc["nodes"][0]["children"], json!([1, 2]));
    assert_eq!(doc["nodes"][2]["translation"], json!([0.0, 0.0, 0.25]));
    assert_eq!(doc["meshes"].as_array().map(Vec::len), Some(2));
    let attributes = &doc["meshes"][1]["primitives"][0]["attributes"];
    let custom = glb_floats(
        &doc,
        &bin,
        attributes["_FOO"].as_u64().expect("_FOO") as usize,
    );
    assert_eq!(custom, [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(doc["materials"][0]["name"], "paint");
    let image = &doc["images"][0];
    assert!(image.get("uri").is_none());
    let view = image["bufferView"].as_u64().expect("embedded") as usize;
    assert_eq!(glb_view(&doc, &bin, view), tiny_png());
    assert_eq!(doc["buffers"][0].get("uri"), None);
    // The output loads again (its `_OBSCURANCE` is a custom attribute like `_FOO`).
    ok(&["info", s(&glb)]);
}

#[test]
fn a_loaded_gltfs_lightmap_names_the_uv_set_and_shards_merge_to_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gltf = two_nodes(dir.path());
    let glb = dir.path().join("lm.glb");
    let common = [
        "--lightmap",
        "16",
        "--uv-set",
        "1",
        "--dmax",
        "1",
        "--samples",
        "8",
        "-q",
    ];
    let bake = |out: &Path, extra: &[&str]| {
        let args = [&["bake", s(&gltf), "--out", s(out)][..], &common, extra].concat();
        ok(&args);
    };
    bake(&glb, &[]);
    validate_gltf(&glb);
    let (doc, _) = read_glb(&glb);
    let occlusion = &doc["materials"][0]["occlusionTexture"];
    assert_eq!(occlusion["texCoord"], 1);
    assert_eq!(
        doc["textures"][occlusion["index"].as_u64().expect("index") as usize]["source"],
        1
    );
    assert_eq!(
        doc["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"]["index"],
        0
    );
    let part = dir.path().join("part.glb");
    for k in ["0/2", "1/2"] {
        bake(&part, &["--shard", k]);
    }
    let merged = dir.path().join("merged.glb");
    let shard = |k| format!("{}.shard-{k}-of-2", part.display());
    ok(&["merge", &shard(0), &shard(1), "--out", s(&merged)]);
    let whole = std::fs::read(&glb).expect("whole");
    assert!(
        std::fs::read(&merged).expect("merged") == whole,
        "merged bytes differ"
    );
}

#[test]
fn a_replaced_color_0_is_a_warning() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut b = obscurance::internals::gltf_build::square();
    let colour = b.floats(&[0.2; 16], "VEC4", 4);
    b.meshes[0]["primitives"][0]["attributes"]["COLOR_0"] = json!(colour);
    b.node(json!({ "mesh": 0 }));
    b.scene(&[0]);
    let gltf = b.write_glb(dir.path(), "coloured");
    let glb = dir.path().join("out.glb");
    let o = ok(&[
        "bake",
        s(&gltf),
        "--per-vertex",
        s(&glb),
        "--samples",
        "4",
        "-q",
    ]);
    assert_eq!(
        crate::util::stderr(&o),
        format!(
            "warning: {}: 1 glTF primitive(s) have a COLOR_0; the output replaces it with the obscurance\n",
            gltf.display()
        )
    );
    validate_gltf(&glb);
}
