//! Maps an artist can use and the per-vertex seams: the lightmap's PNG preview (opaque,
//! `--png-alpha`, `--png16`), seam copies of a vertex bit-identical, `--normals smooth`,
//! `--ignore-backfaces` on every backend, and the refusals of flags that do not apply.

use std::collections::HashMap;
use std::path::Path;

use crate::bake_shards::shards_merge_to_the_single_run;
use crate::util::{
    backend_modes, ok, ply_vertices, property, read_exr, run, s, scene, stderr, write,
};

/// A PNG's colour type, bit depth and samples (16-bit ones from their big-endian bytes).
fn read_png(path: &Path) -> (png::ColorType, png::BitDepth, Vec<u16>) {
    let file = std::fs::File::open(path).expect("PNG");
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("PNG header");
    let mut buf = vec![0; reader.output_buffer_size().expect("size")];
    let info = reader.next_frame(&mut buf).expect("frame");
    let samples = match info.bit_depth {
        png::BitDepth::Sixteen => buf
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]]))
            .collect(),
        _ => buf.iter().map(|&b| u16::from(b)).collect(),
    };
    (info.color_type, info.bit_depth, samples)
}

#[test]
fn the_lightmap_preview_is_opaque_with_the_padding_visible_or_as_asked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bake = |name: &str, extra: &[&str]| {
        let out = dir.path().join(format!("{name}.exr"));
        let args = [
            "bake",
            &scene("box_uv.obj"),
            "--lightmap",
            "128",
            "--out",
            s(&out),
        ];
        ok(&[&args[..], &["--samples", "8", "-q"], extra].concat());
        let (_, _, y, a) = read_exr(&out);
        (y, a, read_png(&out.with_extension("png")))
    };
    let (y, a, (color, depth, grey)) = bake("opaque", &[]);
    assert_eq!(
        (color, depth),
        (png::ColorType::Grayscale, png::BitDepth::Eight)
    );
    let to_u8 = |v: f32| u16::from((v.clamp(0.0, 1.0) * 255.0 + 0.5) as u8);
    assert_eq!(grey, y.iter().map(|&v| to_u8(v)).collect::<Vec<_>>());
    let padded = (0..y.len()).filter(|&i| a[i] == 0.0 && grey[i] > 0).count();
    assert!(padded > 0, "the padding shows in the opaque preview");
    let (y2, _, (color, depth, grey_alpha)) = bake("alpha", &["--png-alpha"]);
    assert_eq!(y2, y);
    assert_eq!(
        (color, depth),
        (png::ColorType::GrayscaleAlpha, png::BitDepth::Eight)
    );
    for (i, px) in grey_alpha.chunks_exact(2).enumerate() {
        assert_eq!(
            px,
            [to_u8(y[i]), if a[i] > 0.0 { 255 } else { 0 }],
            "texel {i}"
        );
    }
    let (_, _, (color, depth, grey16)) = bake("deep", &["--png16"]);
    assert_eq!(
        (color, depth),
        (png::ColorType::Grayscale, png::BitDepth::Sixteen)
    );
    let to_u16 = |v: f32| (v.clamp(0.0, 1.0) * 65535.0 + 0.5) as u16;
    assert_eq!(grey16, y.iter().map(|&v| to_u16(v)).collect::<Vec<_>>());
}

#[test]
fn sixteen_bit_previews_and_smooth_normals_merge_to_the_bytes_of_one_run() {
    shards_merge_to_the_single_run(
        &["--lightmap", "24", "--out", "@/lm.exr", "--png16"],
        &["lm.exr", "lm.png"],
        &["--out", "@/lm.exr", "--png16"],
    );
    shards_merge_to_the_single_run(
        &["--per-vertex", "@/v.ply", "--normals", "smooth"],
        &["v.ply"],
        &["--out", "@/v.ply"],
    );
}

/// Each position's value in a per-vertex PLY, checking that every copy has the same bits.
fn values_by_position(ply: &Path) -> HashMap<[u32; 3], u32> {
    let props = ply_vertices(ply);
    let (x, y, z) = (
        property(&props, "x"),
        property(&props, "y"),
        property(&props, "z"),
    );
    let values = property(&props, "obscurance");
    let mut seen = HashMap::new();
    for i in 0..values.len() {
        let key = [x[i], y[i], z[i]].map(f32::to_bits);
        let first = *seen.entry(key).or_insert(values[i].to_bits());
        assert_eq!(first, values[i].to_bits(), "vertex {i} at {key:?}");
    }
    seen
}

#[test]
fn vertex_copies_along_uv_seams_get_the_same_bits() {
    // box_uv.obj has a chart per face: every corner is several vertices.
    let dir = tempfile::tempdir().expect("tempdir");
    let ply = dir.path().join("v.ply");
    ok(&["bake", &scene("box_uv.obj"), "--per-vertex", s(&ply), "-q"]);
    let positions = values_by_position(&ply);
    assert!(positions.len() < property(&ply_vertices(&ply), "x").len());
}

#[test]
fn a_floor_under_an_up_facing_plane_sees_the_sky_with_ignore_backfaces() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Two up-facing squares: the floor at y = 0 and a plane at y = 0.5 above it.
    let mut obj = String::new();
    for y in [0.0, 0.5] {
        for (x, z) in [(-4, -4), (-4, 4), (4, 4), (4, -4)] {
            obj.push_str(&format!("v {x} {y} {z}\n"));
        }
    }
    obj.push_str("f 1 2 3 4\nf 5 6 7 8\n");
    let mesh = write(dir.path(), "planes.obj", &obj);
    let points = write(
        dir.path(),
        "p.csv",
        "0,0,0,0,1,0\n1,0,-1,0,1,0\n-2,0,1.5,0,1,0\n",
    );
    let w = |backend: &[&str], extra: &[&str]| -> Vec<String> {
        let out = dir.path().join("w.csv");
        let args = [
            "points",
            s(&mesh),
            "--input",
            s(&points),
            "--output",
            s(&out),
        ];
        ok(&[&args[..], &["--dmax", "2"], backend, extra].concat());
        let text = std::fs::read_to_string(&out).expect("csv");
        text.lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().expect("value").to_owned())
            .collect()
    };
    let plain = w(&["--backend", "obvhs"], &[]);
    for mode in backend_modes() {
        assert_eq!(
            w(&mode, &["--ignore-backfaces"]),
            ["1", "1", "1"],
            "{mode:?}"
        );
        let occluded = w(&mode, &[]);
        for v in &occluded {
            assert!(
                v.parse::<f32>().expect("number") < 0.8,
                "{mode:?}: {occluded:?}"
            );
        }
        if mode.len() == 2 {
            assert_eq!(occluded, plain, "{mode:?}");
        }
    }
}

#[test]
fn flags_that_do_not_apply_are_refused_naming_the_flag() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = scene("box_uv.obj");
    let (exr, glb, ply) = (
        dir.path().join("a.exr"),
        dir.path().join("a.glb"),
        dir.path().join("a.ply"),
    );
    let cases: [(Vec<&str>, &str); 4] = [
        (
            vec!["--per-vertex", s(&ply), "--png16"],
            "error: --png16 is a lightmap option (with --lightmap); a per-vertex bake does not use it",
        ),
        (
            vec!["--per-vertex", s(&ply), "--png-alpha"],
            "error: --png-alpha is a lightmap option (with --lightmap); a per-vertex bake does not use it",
        ),
        (
            vec!["--lightmap", "8", "--out", s(&exr), "--normals", "smooth"],
            "error: --normals is a per-vertex option (with --per-vertex); a lightmap texel lies on one face and takes its interpolated shading normal",
        ),
        (
            vec!["--lightmap", "8", "--out", s(&glb), "--png16"],
            "error: --png16 is a PNG preview option; a GLB has no preview (its occlusion texture is a 16-bit PNG)",
        ),
    ];
    for (args, message) in cases {
        let o = run(&[&["bake", mesh.as_str()], &args[..]].concat());
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert_eq!(stderr(&o).trim_end(), message, "{args:?}");
        assert!(std::fs::read_dir(dir.path()).expect("ls").next().is_none());
    }
}

#[test]
fn a_non_square_map_is_the_square_maps_texels_with_the_uvs_scaled() {
    let dir = tempfile::tempdir().expect("tempdir");
    // A floor quad (its UVs from v = V0 to 1) under a tilted occluder whose UVs lie outside
    // the unit square (not baked).
    let obj = |v0: &str| {
        let mut text = String::new();
        for p in [
            "0 0 0", "1 0 0", "1 1 0", "0 1 0", "0 0 0.5", "1 0 0.3", "1 1 0.6", "0 1 0.4",
        ] {
            text.push_str(&format!("v {p}\n"));
        }
        for uv in ["0 V", "1 V", "1 1", "0 1", "2 0", "3 0", "3 1", "2 1"] {
            text.push_str(&format!("vt {}\n", uv.replace('V', v0)));
        }
        text + "f 1/1 2/2 3/3 4/4\nf 5/5 8/8 7/7 6/6\n"
    };
    let bake = |name: &str, v0: &str, size: &str| {
        let mesh = write(dir.path(), &format!("{name}.obj"), &obj(v0));
        let out = dir.path().join(format!("{name}.exr"));
        let args = ["bake", s(&mesh), "--lightmap", size, "--out", s(&out), "-q"];
        ok(&[&args[..], &["--samples", "8", "--dmax", "1"]].concat());
        read_exr(&out)
    };
    // The square map's top half holds v from 0.5 to 1: the same texels, rows and indices as
    // the 16×8 map of the quad's UVs stretched over all of v.
    let (w, h, y, a) = bake("square", "0.5", "16");
    assert_eq!((w, h), (16, 16));
    let (w, h, y2, a2) = bake("wide", "0", "16x8");
    assert_eq!((w, h), (16, 8));
    assert_eq!(a2, vec![1.0; 128]);
    assert_eq!(&a[..128], &a2[..]);
    assert_eq!(&y[..128], &y2[..]);
    assert!(
        y2.iter().any(|&v| v < 0.9),
        "the occluder shadows the floor: {y2:?}"
    );
    shards_merge_to_the_single_run(
        &["--lightmap", "40x24", "--out", "@/lm.exr"],
        &["lm.exr", "lm.png"],
        &["--out", "@/lm.exr"],
    );
    let o = run(&[
        "bake",
        &scene("box_uv.obj"),
        "--lightmap",
        "0x8",
        "--out",
        s(&dir.path().join("z.exr")),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o).trim_end(),
        "error: --lightmap 0x8: must be between 1 and 16384"
    );
}
