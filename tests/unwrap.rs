//! `bake --lightmap --unwrap`: the atlas covers the mesh, the unwrapped mesh is written with the
//! map, shards merge to the single run's bytes, and the refusals.

use std::path::Path;

use glam::Vec2;
use obscurance::jobs::bake::lightmap::rasterise;
use obscurance::scene::unwrap::{overlapping_pair, signed_area};
use obscurance::scene::{LoadOptions, TriangleMesh, load_mesh};

use crate::bake_shards::shards_merge_to_the_single_run;
use crate::util::{ok, read_exr, run, s, scene, stderr, write};

/// An OBJ without texture coordinates: a bumpy latitude-longitude sphere and, apart from it,
/// a cube.
fn bumpy_sphere_and_cube() -> String {
    let (rings, segments) = (20, 40);
    let mut v = vec![[0.0, 0.0, 1.0]];
    for i in 1..rings {
        let th = std::f64::consts::PI * f64::from(i) / f64::from(rings);
        for j in 0..segments {
            let ph = std::f64::consts::TAU * f64::from(j) / f64::from(segments);
            let r = 1.0 + 0.12 * (5.0 * th).sin() * (6.0 * ph).cos();
            v.push([
                r * th.sin() * ph.cos(),
                r * th.sin() * ph.sin(),
                r * th.cos(),
            ]);
        }
    }
    v.push([0.0, 0.0, -1.0]);
    let ring = |i: u32, j: u32| 2 + (i - 1) * segments + j % segments;
    let last = v.len() as u32;
    let mut f = Vec::new();
    for j in 0..segments {
        f.push([1, ring(1, j), ring(1, j + 1)]);
        f.push([last, ring(rings - 1, j + 1), ring(rings - 1, j)]);
        for i in 1..rings - 1 {
            let (a, b, c, d) = (
                ring(i, j),
                ring(i, j + 1),
                ring(i + 1, j),
                ring(i + 1, j + 1),
            );
            f.push([a, c, d]);
            f.push([a, d, b]);
        }
    }
    let base = v.len() as u32;
    v.extend((0..8).map(|i| {
        [
            3.0 + f64::from(i & 1),
            f64::from((i >> 1) & 1),
            f64::from(i >> 2),
        ]
    }));
    for q in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        let q = q.map(|i| i + base + 1);
        f.push([q[0], q[1], q[2]]);
        f.push([q[0], q[2], q[3]]);
    }
    let mut text = String::new();
    for p in v {
        text.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
    }
    for t in f {
        text.push_str(&format!("f {} {} {}\n", t[0], t[1], t[2]));
    }
    text
}

/// The unwrapped mesh a bake wrote, read back.
fn read_unwrapped(path: &Path) -> TriangleMesh {
    load_mesh(path, &LoadOptions::default())
        .expect("the unwrapped OBJ loads")
        .mesh
}

#[test]
fn an_unwrapped_lightmap_covers_every_triangle_and_writes_the_mesh() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "bumpy.obj", &bumpy_sphere_and_cube());
    let out = dir.path().join("lm.exr");
    let size = 256u32;
    let o = ok(&[
        "bake",
        s(&mesh),
        "--lightmap",
        "256",
        "--out",
        s(&out),
        "--unwrap",
    ]);
    let err = stderr(&o);
    assert!(
        err.contains("charts,") && err.contains("% of the UV square"),
        "{err}"
    );
    assert!(
        err.contains("lm.png and ") && err.contains("lm.obj: "),
        "{err}"
    );
    let original = load_mesh(&mesh, &LoadOptions::default())
        .expect("load")
        .mesh;
    let unwrapped = read_unwrapped(&dir.path().join("lm.obj"));
    assert_eq!(unwrapped.num_triangles(), original.num_triangles());
    for t in 0..original.num_triangles() as u32 {
        assert_eq!(unwrapped.triangle(t), original.triangle(t));
    }
    let uvs = unwrapped.uvs().expect("the OBJ has UVs");
    let tris: Vec<[Vec2; 3]> = unwrapped
        .indices()
        .iter()
        .map(|t| t.map(|i| uvs[i as usize]))
        .collect();
    assert_eq!(overlapping_pair(&tris), None);
    assert!(tris.iter().all(|t| signed_area(*t) > 0.0));
    // Every triangle whose inscribed circle is wider than a texel's diagonal (so it holds a
    // texel centre strictly inside) has texels, and the map has them baked. A thin sliver of
    // more than a texel's area may hold none: its texels go to its neighbours.
    let cov = rasterise(&unwrapped, &mesh, size, false).expect("rasterise");
    let mut has = vec![false; tris.len()];
    for &t in &cov.triangles {
        has[t as usize] = true;
    }
    let mut slivers = 0;
    for (t, q) in tris.iter().enumerate() {
        let q = q.map(|p| p.as_dvec2() * f64::from(size));
        let perimeter: f64 = (0..3).map(|e| (q[(e + 1) % 3] - q[e]).length()).sum();
        let twice_area = (q[1] - q[0]).perp_dot(q[2] - q[0]);
        let inscribed = 2.0 * twice_area / perimeter;
        assert!(has[t] || inscribed <= 1.5, "triangle {t} has no texel");
        slivers += usize::from(!has[t] && twice_area >= 2.0);
    }
    assert!(
        slivers * 100 < tris.len(),
        "{slivers} triangles of a texel or more have none"
    );
    let (_, _, _, a) = read_exr(&out);
    assert_eq!(a.iter().filter(|&&a| a == 1.0).count(), cov.texels.len());
}

#[test]
fn unwrapped_shards_merge_to_the_single_run() {
    // The box has UVs: --unwrap replaces them.
    shards_merge_to_the_single_run(
        &[
            "--lightmap",
            "40",
            "--out",
            "@/lm.exr",
            "--unwrap",
            "--padding",
            "2",
        ],
        &["lm.exr", "lm.png", "lm.obj"],
        &["--out", "@/lm.exr"],
    );
    shards_merge_to_the_single_run(
        &["--lightmap", "40", "--out", "@/lm.glb", "--unwrap"],
        &["lm.glb"],
        &["--out", "@/lm.glb"],
    );
}

#[test]
fn an_unwrapped_glb_carries_the_new_texture_coordinates() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("lm.glb");
    ok(&[
        "bake",
        &scene("box_uv.obj"),
        "--lightmap",
        "64",
        "--out",
        s(&out),
        "--unwrap",
        "-q",
    ]);
    crate::util::validate_gltf(&out);
    let (doc, bin) = crate::util::read_glb(&out);
    let prim = &doc["meshes"][0]["primitives"][0];
    let uv = crate::util::glb_floats(
        &doc,
        &bin,
        prim["attributes"]["TEXCOORD_0"].as_u64().expect("uv") as usize,
    );
    let mesh =
        obscurance::scene::load_mesh(Path::new(&scene("box_uv.obj")), &LoadOptions::default())
            .expect("load")
            .mesh;
    let atlas = obscurance::scene::unwrap::unwrap(&mesh, 64, 4).expect("unwrap");
    let expected: Vec<f32> = atlas
        .mesh
        .uvs()
        .expect("uvs")
        .iter()
        .flat_map(|q| [q.x, 1.0 - q.y])
        .collect();
    assert_eq!(uv, expected, "glTF's v points down");
}

#[test]
fn a_mesh_without_uvs_and_no_unwrap_is_refused_suggesting_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "t.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    let out = dir.path().join("lm.exr");
    let o = run(&["bake", s(&mesh), "--lightmap", "16", "--out", s(&out)]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {}: the mesh has no texture coordinates (vt) for every vertex; a lightmap needs them: pass --unwrap to make a UV atlas\n",
            mesh.display()
        )
    );
    assert!(!out.exists());
}

#[test]
fn unwrap_with_a_per_vertex_bake_is_refused_naming_the_flag() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("v.ply");
    let o = run(&[
        "bake",
        &scene("box.obj"),
        "--per-vertex",
        s(&out),
        "--unwrap",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "error: --unwrap is a lightmap option (with --lightmap); a per-vertex bake does not use it\n"
    );
}

#[test]
fn an_atlas_that_cannot_fit_the_map_is_refused_in_one_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "bumpy.obj", &bumpy_sphere_and_cube());
    let out = dir.path().join("lm.exr");
    // A non-square map is named as given, with the square it was unwrapped as.
    for (size, map) in [
        ("8", "8×8 lightmap"),
        ("16x8", "16×8 lightmap (unwrapped as 8×8, its shorter edge)"),
    ] {
        let o = run(&[
            "bake",
            s(&mesh),
            "--lightmap",
            size,
            "--out",
            s(&out),
            "--unwrap",
        ]);
        assert_eq!(o.status.code(), Some(1));
        let err = stderr(&o);
        let start = format!("error: {}: the atlas's ", mesh.display());
        let end = format!(
            " do not fit a {map} with 4 texels of padding; use a larger --lightmap or a smaller --padding\n"
        );
        assert!(
            err.starts_with(&start) && err.ends_with(&end) && err.lines().count() == 1,
            "{err}"
        );
        assert!(!out.exists() && !dir.path().join("lm.obj").exists());
    }
}

#[test]
fn the_glmark2_bunny_unwraps_without_overlap() {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(".corpus/x/usr/share/glmark2/models/bunny.obj");
    if !path.exists() {
        eprintln!("skipped: {} is absent", path.display());
        return;
    }
    let mesh = load_mesh(&path, &LoadOptions::default())
        .expect("load")
        .mesh;
    let atlas = obscurance::scene::unwrap::unwrap(&mesh, 1024, 4).expect("unwrap");
    let uvs = atlas.mesh.uvs().expect("uvs");
    let tris: Vec<[Vec2; 3]> = atlas
        .mesh
        .indices()
        .iter()
        .map(|t| t.map(|i| uvs[i as usize]))
        .collect();
    assert_eq!(overlapping_pair(&tris), None);
    assert!(tris.iter().all(|t| signed_area(*t) > 0.0));
    assert!(atlas.stats.stretch_l2 < 1.1, "{:?}", atlas.stats);
}
