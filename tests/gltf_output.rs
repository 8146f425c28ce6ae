//! Baked glTF output (`bake --per-vertex OUT.glb`, `bake --lightmap … --out OUT.glb`): the
//! values read back equal the PLY's and the EXR's, the lightmap's rows follow the glTF's UVs,
//! shards merge to the same bytes, and every file passes the Khronos glTF Validator.

use serde_json::Value;

use crate::bake_shards::shards_merge_to_the_single_run;
use crate::util::{
    glb_floats, glb_view, ok, ply_vertices, property, read_exr, read_glb, s, scene, validate_gltf,
    write,
};

/// The accessor index of attribute `name` of the first primitive of the first mesh.
fn attribute(doc: &Value, name: &str) -> usize {
    doc["meshes"][0]["primitives"][0]["attributes"][name]
        .as_u64()
        .unwrap_or_else(|| panic!("{name}")) as usize
}

/// A 16-bit grey PNG's size and values.
fn read_png16(bytes: &[u8]) -> (u32, u32, Vec<u16>) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().expect("PNG");
    let info = reader.info();
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen)
    );
    let (w, h) = (info.width, info.height);
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    reader.next_frame(&mut buf).expect("frame");
    let values = buf
        .chunks_exact(2)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))
        .collect();
    (w, h, values)
}

/// The lightmap PNG a GLB embeds, through the occlusion texture of material `m`.
fn occlusion_png(doc: &Value, bin: &[u8], m: usize) -> (u32, u32, Vec<u16>) {
    let texture = doc["materials"][m]["occlusionTexture"]["index"]
        .as_u64()
        .expect("an occlusion texture") as usize;
    let image =
        &doc["images"][doc["textures"][texture]["source"].as_u64().expect("source") as usize];
    assert_eq!(image["mimeType"], "image/png");
    read_png16(glb_view(
        doc,
        bin,
        image["bufferView"].as_u64().expect("view") as usize,
    ))
}

#[test]
fn per_vertex_glb_holds_the_plys_values_bit_for_bit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (ply, glb) = (dir.path().join("v.ply"), dir.path().join("v.glb"));
    for out in [&ply, &glb] {
        ok(&[
            "bake",
            &scene("box_uv.obj"),
            "--per-vertex",
            s(out),
            "--samples",
            "8",
            "-q",
        ]);
    }
    validate_gltf(&glb);
    let props = ply_vertices(&ply);
    let (doc, bin) = read_glb(&glb);
    let values = glb_floats(&doc, &bin, attribute(&doc, "_OBSCURANCE"));
    let want = property(&props, "obscurance");
    let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&values), bits(want));
    let color = glb_floats(&doc, &bin, attribute(&doc, "COLOR_0"));
    for (rgba, &v) in color.chunks_exact(4).zip(want) {
        assert_eq!(bits(rgba), bits(&[v, v, v, 1.0]), "linear grey, A = 1");
    }
    let position = glb_floats(&doc, &bin, attribute(&doc, "POSITION"));
    let normal = glb_floats(&doc, &bin, attribute(&doc, "NORMAL"));
    let uv = glb_floats(&doc, &bin, attribute(&doc, "TEXCOORD_0"));
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let p: Vec<f32> = position.iter().skip(i).step_by(3).copied().collect();
        assert_eq!(bits(&p), bits(property(&props, name)));
        let n: Vec<f32> = normal.iter().skip(i).step_by(3).copied().collect();
        assert_eq!(bits(&n), bits(property(&props, &format!("n{name}"))));
    }
    let u: Vec<f32> = uv.iter().step_by(2).copied().collect();
    assert_eq!(bits(&u), bits(property(&props, "s")));
    for (v, t) in uv.iter().skip(1).step_by(2).zip(property(&props, "t")) {
        assert_eq!(*v, 1.0 - t, "glTF's v runs down");
    }
    assert!(doc["asset"]["extras"]["obscurance"]["bake"] == "vertex");
}

#[test]
fn lightmap_glb_binds_the_exrs_values_as_occlusion() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (exr, glb) = (dir.path().join("lm.exr"), dir.path().join("map.glb"));
    for out in [&exr, &glb] {
        let args = ["--lightmap", "32", "--out", s(out), "--samples", "8", "-q"];
        ok(&[&["bake", &scene("box_uv.obj")][..], &args].concat());
    }
    assert!(
        !dir.path().join("map.png").exists(),
        "a GLB has no preview beside it"
    );
    validate_gltf(&glb);
    let (doc, bin) = read_glb(&glb);
    let primitive = &doc["meshes"][0]["primitives"][0];
    let material = primitive["material"].as_u64().expect("a material") as usize;
    assert_eq!(
        doc["materials"][material]["occlusionTexture"]["texCoord"],
        0
    );
    let (w, h, png) = occlusion_png(&doc, &bin, material);
    let (ew, eh, y, _) = read_exr(&exr);
    assert_eq!((w as usize, h as usize), (ew, eh));
    let want: Vec<u16> = y
        .iter()
        .map(|&v| (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16)
        .collect();
    assert_eq!(png, want, "the EXR's rows, top to bottom");
}

/// A floor under a ceiling (the floor's texels dark, the ceiling's bright), the floor in the
/// bottom of UV space (OBJ's v up) and the ceiling in the top: each triangle's texels, found
/// through the GLB's own TEXCOORD_0 and the image's rows, must hold its own value.
#[test]
fn lightmap_rows_follow_the_gltf_uvs() {
    let dir = tempfile::tempdir().expect("tempdir");
    let obj = write(
        dir.path(),
        "room.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n\
         v -0.5 -0.5 0.05\nv 1.5 -0.5 0.05\nv 1.5 1.5 0.05\nv -0.5 1.5 0.05\n\
         vt 0 0\nvt 1 0\nvt 1 0.45\nvt 0 0.45\nvt 0 0.55\nvt 1 0.55\nvt 1 1\nvt 0 1\n\
         f 1/1 2/2 3/3 4/4\nf 5/5 6/6 7/7 8/8\n",
    );
    let glb = dir.path().join("room.glb");
    ok(&[
        "bake",
        s(&obj),
        "--lightmap",
        "16",
        "--out",
        s(&glb),
        "--dmax",
        "1",
        "-q",
    ]);
    validate_gltf(&glb);
    let (doc, bin) = read_glb(&glb);
    let (w, h, png) = occlusion_png(&doc, &bin, 0);
    let position = glb_floats(&doc, &bin, attribute(&doc, "POSITION"));
    let uv = glb_floats(&doc, &bin, attribute(&doc, "TEXCOORD_0"));
    let (mut floor, mut ceiling) = (Vec::new(), Vec::new());
    for i in 0..position.len() / 3 {
        let (u, v) = (uv[2 * i], uv[2 * i + 1]);
        // A point a little inside the vertex's chart (the half of UV space it lies in),
        // towards the chart's centre.
        let centre = if v > 0.5 { 0.775 } else { 0.225 };
        let (u, v) = (0.5 + 0.8 * (u - 0.5), centre + 0.8 * (v - centre));
        let (x, y) = ((u * w as f32) as usize, (v * h as f32) as usize);
        let value = f32::from(png[y * w as usize + x]) / 65535.0;
        match position[3 * i + 2] > 0.0 {
            true => ceiling.push(value),
            false => floor.push(value),
        }
    }
    assert_eq!((floor.len(), ceiling.len()), (4, 4));
    assert!(floor.iter().all(|&v| v < 0.5), "floor {floor:?}");
    assert!(ceiling.iter().all(|&v| v > 0.9), "ceiling {ceiling:?}");
}

#[test]
fn vertex_glb_shards_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &["--per-vertex", "@/v.glb", "--csv", "@/v.csv"],
        &["v.glb", "v.csv"],
        &["--out", "@/v.glb", "--csv", "@/v.csv"],
    );
}

#[test]
fn lightmap_glb_shards_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &["--lightmap", "24", "--out", "@/lm.glb"],
        &["lm.glb"],
        &["--out", "@/lm.glb"],
    );
}

#[test]
fn glb_outputs_refuse_other_extensions() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("v.gltf");
    let o = crate::util::run(&["bake", &scene("box_uv.obj"), "--per-vertex", s(&out)]);
    let err = crate::util::stderr(&o);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        err.trim_end(),
        format!(
            "error: --per-vertex {}: the output must be a .ply or .glb file",
            out.display()
        )
    );
}
