//! A baked GLB keeps the glTF it was loaded from: nodes, materials, textures, extensions and
//! other attributes stay; buffers and URI images move into the binary chunk; per vertex, each
//! drawing node gets its own values; a lightmap is bound to every material. The source is built
//! here as the loader fills it (`scene::gltf::GltfSource`).

use std::path::Path;

use glam::Vec3;
use obscurance::film::Film;
use obscurance::output::{GltfBake, gltf_replaced, write_gltf};
use obscurance::scene::TriangleMesh;
use obscurance::scene::gltf::{GltfSource, PrimitiveInstance};
use serde_json::{Value, json};

use crate::util::{glb_floats, glb_view, read_glb, validate_gltf};

const POSITIONS: [f32; 9] = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0];
const UV0: [f32; 6] = [0.0, 0.0, 1.0, 0.0, 0.0, 1.0];
const UV1: [f32; 6] = [0.1, 0.1, 0.9, 0.1, 0.1, 0.9];
const FOO: [f32; 3] = [7.0, 8.0, 9.0];

fn le(floats: &[f32]) -> Vec<u8> {
    floats.iter().flat_map(|f| f.to_le_bytes()).collect()
}

/// A 2×2 RGB PNG.
fn tiny_png() -> Vec<u8> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, 2, 2);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().expect("header");
    writer.write_image_data(&[200; 12]).expect("data");
    writer.finish().expect("finish");
    out
}

/// One triangle mesh of two primitives (the first with a material, a COLOR_0 and a custom
/// `_FOO`, the second without a material), drawn by two child nodes of a root; two buffers
/// (external `data.bin`, and indices in a data URI's place) and an external image.
fn source() -> GltfSource {
    let mut data = le(&POSITIONS);
    data.extend(le(&UV0));
    data.extend(le(&UV1));
    data.extend(le(&FOO));
    data.extend(le(&[0.5; 12]));
    let indices: Vec<u8> = [0u16, 1, 2].iter().flat_map(|i| i.to_le_bytes()).collect();
    let view = |buffer, offset, length, target| json!({ "buffer": buffer, "byteOffset": offset, "byteLength": length, "target": target });
    let float =
        |view, kind| json!({ "bufferView": view, "componentType": 5126, "count": 3, "type": kind });
    let mut position = float(0, "VEC3");
    position["min"] = json!([0.0, 0.0, 0.0]);
    position["max"] = json!([1.0, 1.0, 0.0]);
    let json = json!({
        "asset": { "version": "2.0", "generator": "a test" },
        "extensionsUsed": ["KHR_materials_emissive_strength"],
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [
            { "name": "root", "children": [1, 2] },
            { "name": "a", "mesh": 0, "translation": [2.0, 0.0, 0.0] },
            { "name": "b", "mesh": 0, "scale": [1.0, 2.0, 1.0], "extras": { "keep": true } },
        ],
        "meshes": [{ "name": "tri", "primitives": [
            { "attributes": { "POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 2, "_FOO": 3,
                              "COLOR_0": 4 }, "indices": 5, "material": 0 },
            { "attributes": { "POSITION": 0, "TEXCOORD_0": 1, "TEXCOORD_1": 2 }, "indices": 5 },
        ]}],
        "materials": [{
            "name": "paint",
            "pbrMetallicRoughness": { "baseColorTexture": { "index": 0 } },
            "emissiveFactor": [1.0, 1.0, 1.0],
            "extensions": { "KHR_materials_emissive_strength": { "emissiveStrength": 2.0 } },
        }],
        "textures": [{ "source": 0 }],
        "images": [{ "uri": "tex.png" }],
        "buffers": [
            { "uri": "data.bin", "byteLength": data.len() },
            { "uri": "indices.bin", "byteLength": indices.len() },
        ],
        "bufferViews": [
            view(0, 0, 36, 34962), view(0, 36, 24, 34962), view(0, 60, 24, 34962),
            view(0, 84, 12, 34962), view(0, 96, 48, 34962), view(1, 0, 6, 34963),
        ],
        "accessors": [
            position, float(1, "VEC2"), float(2, "VEC2"), float(3, "SCALAR"), float(4, "VEC4"),
            { "bufferView": 5, "componentType": 5123, "count": 3, "type": "SCALAR" },
        ],
    });
    let instance = |node, primitive, first_vertex| PrimitiveInstance {
        node,
        mesh: 0,
        primitive,
        first_vertex,
        vertex_count: 3,
    };
    GltfSource {
        json,
        buffers: vec![data, indices],
        images: vec![Some((tiny_png(), "image/png".to_owned()))],
        instances: vec![
            instance(1, 0, 0),
            instance(1, 1, 3),
            instance(2, 0, 6),
            instance(2, 1, 9),
        ],
    }
}

/// The loaded mesh of [`source`]: 4 instances of the triangle, 12 vertices.
fn loaded_mesh() -> TriangleMesh {
    let positions: Vec<Vec3> = (0..12)
        .map(|i| Vec3::from_slice(&POSITIONS[3 * (i % 3)..]) + Vec3::X * (i / 3) as f32)
        .collect();
    let triangles = (0..4).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
    TriangleMesh::new(positions, triangles, None)
}

fn write(path: &Path, source: &GltfSource, bake: GltfBake<'_>) {
    let mesh = loaded_mesh();
    let normals = vec![Vec3::Z; 12];
    let prov = vec![("bake".to_owned(), "test".to_owned())];
    write_gltf(path, (&mesh, &normals), Some(source), bake, &prov)
        .expect("writes")
        .commit()
        .expect("commits");
}

/// What must survive any bake: the nodes' names, hierarchy and transforms, the materials'
/// own fields, the extensions, the image's bytes and the untouched attributes' data.
fn check_kept(doc: &Value, bin: &[u8], source: &GltfSource) {
    let before = &source.json;
    for (key, field) in [
        ("name", 0),
        ("children", 0),
        ("translation", 1),
        ("scale", 2),
    ] {
        assert_eq!(
            doc["nodes"][field][key], before["nodes"][field][key],
            "{key}"
        );
    }
    assert_eq!(doc["nodes"][2]["extras"], json!({ "keep": true }));
    assert_eq!(doc["extensionsUsed"], before["extensionsUsed"]);
    let (m, was) = (&doc["materials"][0], &before["materials"][0]);
    for key in [
        "name",
        "pbrMetallicRoughness",
        "emissiveFactor",
        "extensions",
    ] {
        assert_eq!(m[key], was[key], "material {key}");
    }
    assert_eq!(doc["textures"][0], before["textures"][0]);
    let image = &doc["images"][0];
    assert!(image.get("uri").is_none() && image["mimeType"] == "image/png");
    let view = image["bufferView"].as_u64().expect("embedded") as usize;
    assert_eq!(glb_view(doc, bin, view), tiny_png());
    assert_eq!(doc["buffers"].as_array().map(Vec::len), Some(1));
    assert!(doc["buffers"][0].get("uri").is_none());
    assert_eq!(doc["asset"]["generator"], "a test");
    assert_eq!(doc["asset"]["extras"]["obscurance"]["bake"], "test");
    for mesh in doc["meshes"].as_array().expect("meshes") {
        let p = &mesh["primitives"][0]["attributes"];
        let floats = |name: &str| glb_floats(doc, bin, p[name].as_u64().expect(name) as usize);
        assert_eq!(floats("POSITION"), POSITIONS);
        assert_eq!(floats("TEXCOORD_0"), UV0);
        assert_eq!(floats("TEXCOORD_1"), UV1);
        assert_eq!(floats("_FOO"), FOO);
        let indices = doc["meshes"][0]["primitives"][0]["indices"]
            .as_u64()
            .expect("indices");
        let view = doc["accessors"][indices as usize]["bufferView"]
            .as_u64()
            .expect("view");
        assert_eq!(glb_view(doc, bin, view as usize), [0, 0, 1, 0, 2, 0]);
    }
}

#[test]
fn per_vertex_glb_keeps_the_asset_and_gives_each_node_its_values() {
    let source = source();
    assert_eq!(
        gltf_replaced(&source, false),
        1,
        "the first primitive's COLOR_0"
    );
    let dir = tempfile::tempdir().expect("tempdir");
    let glb = dir.path().join("kept.glb");
    let values: Vec<f32> = (0..12).map(|i| i as f32 / 16.0).collect();
    write(&glb, &source, GltfBake::Vertex(&values));
    validate_gltf(&glb);
    let (doc, bin) = read_glb(&glb);
    check_kept(&doc, &bin, &source);
    assert_eq!(doc["nodes"][1]["mesh"], 0);
    assert_eq!(doc["nodes"][2]["mesh"], 1, "the second node draws a copy");
    assert_eq!(doc["meshes"][1]["name"], "tri");
    assert_eq!(doc["meshes"].as_array().map(Vec::len), Some(2));
    for (mesh, primitive, first) in [(0, 0, 0), (0, 1, 3), (1, 0, 6), (1, 1, 9)] {
        let attributes = &doc["meshes"][mesh]["primitives"][primitive]["attributes"];
        let accessor = |name: &str| attributes[name].as_u64().expect(name) as usize;
        let want = &values[first..first + 3];
        assert_eq!(glb_floats(&doc, &bin, accessor("_OBSCURANCE")), want);
        let rgba: Vec<f32> = want.iter().flat_map(|&v| [v, v, v, 1.0]).collect();
        assert_eq!(
            glb_floats(&doc, &bin, accessor("COLOR_0")),
            rgba,
            "replaced"
        );
    }
    assert_eq!(
        doc["materials"], source.json["materials"],
        "no material touched"
    );
}

#[test]
fn lightmap_glb_binds_every_material_over_the_baked_uv_set() {
    let source = source();
    assert_eq!(gltf_replaced(&source, true), 0);
    let dir = tempfile::tempdir().expect("tempdir");
    let glb = dir.path().join("kept.glb");
    let mut film = Film::new(4, 4);
    film.y
        .iter_mut()
        .enumerate()
        .for_each(|(i, y)| *y = i as f32 / 15.0);
    write(
        &glb,
        &source,
        GltfBake::Lightmap {
            film: &film,
            tex_coord: 1,
        },
    );
    validate_gltf(&glb);
    let (doc, bin) = read_glb(&glb);
    check_kept(&doc, &bin, &source);
    assert_eq!(
        doc["meshes"].as_array().map(Vec::len),
        Some(1),
        "no copies for a lightmap"
    );
    assert_eq!(doc["meshes"][0]["primitives"][0]["material"], 0);
    assert_eq!(
        doc["meshes"][0]["primitives"][1]["material"], 1,
        "a material added"
    );
    for m in 0..2 {
        let occlusion = &doc["materials"][m]["occlusionTexture"];
        assert_eq!(occlusion["texCoord"], 1);
        assert_eq!(
            occlusion["index"], 1,
            "the lightmap's texture, after the asset's"
        );
    }
    assert_eq!(doc["textures"][1]["source"], 1);
    assert_eq!(doc["images"][1]["mimeType"], "image/png");
}

#[test]
fn a_source_that_does_not_match_the_mesh_is_refused() {
    let mut source = source();
    source.instances[3].vertex_count = 4;
    let dir = tempfile::tempdir().expect("tempdir");
    let glb = dir.path().join("bad.glb");
    let mesh = loaded_mesh();
    let values = [0.0; 12];
    let err = write_gltf(
        &glb,
        (&mesh, &[]),
        Some(&source),
        GltfBake::Vertex(&values),
        &vec![],
    )
    .expect_err("refused");
    assert_eq!(
        err.to_string(),
        format!(
            "{}: the glTF's mesh 0 primitive 1 does not match the loaded mesh",
            glb.display()
        )
    );
    assert!(!glb.exists());
}

/// An asset without images, textures or materials gains none of those keys per vertex (an
/// empty or null `images` is a schema error), and only what the lightmap needs.
#[test]
fn absent_arrays_stay_absent() {
    let mut source = source();
    let doc = source.json.as_object_mut().expect("object");
    for key in ["images", "textures", "materials"] {
        doc.remove(key);
    }
    doc["meshes"][0]["primitives"][0]
        .as_object_mut()
        .expect("primitive")
        .remove("material");
    source.images.clear();
    let dir = tempfile::tempdir().expect("tempdir");
    let glb = dir.path().join("bare.glb");
    let values = [0.5; 12];
    write(&glb, &source, GltfBake::Vertex(&values));
    validate_gltf(&glb);
    let (doc, _) = read_glb(&glb);
    let keys: Vec<&String> = doc.as_object().expect("object").keys().collect();
    for key in ["images", "textures", "materials", "samplers"] {
        assert!(doc.get(key).is_none(), "{key} in {keys:?}");
    }
    let film = Film::new(2, 2);
    write(
        &glb,
        &source,
        GltfBake::Lightmap {
            film: &film,
            tex_coord: 0,
        },
    );
    validate_gltf(&glb);
    let (doc, _) = read_glb(&glb);
    assert_eq!(doc["materials"].as_array().map(Vec::len), Some(1));
    assert_eq!(doc["meshes"][0]["primitives"][0]["material"], 0);
    assert_eq!(doc["meshes"][0]["primitives"][1]["material"], 0);
}
