//! OBJ input as people bring it: non-UTF-8 names and comments, broken or missing material
//! libraries, CRLF and continuations, every corner shape, lines and points (not triangles),
//! concave polygons and a ring with a bridge edge (its hole open), and every refusal as one
//! line naming the file and line.

use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::geom::Ray;
use obscurance::scene::{LoadOptions, LoadedMesh, load_mesh};

use crate::util::{run, s, stderr, write};

fn load(path: &Path) -> LoadedMesh {
    load_mesh(path, &LoadOptions::default()).expect("loads")
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

/// Latin-1 names load; a broken `.mtl`, a missing one and one outside the asset's folder make
/// no difference: the same triangles, the same `info` output and nothing on stderr, so an OBJ
/// cannot be used to ask whether a path exists on this host.
#[test]
fn latin1_names_load_and_material_libraries_are_never_looked_up() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Blender 2.61 wrote `newmtl` with an empty name; old exporters wrote Latin-1 names.
    write(dir.path(), "broken.mtl", "newmtl\nKd 1 1\n");
    let obj = |name: &str, mtllib: &str| {
        let mut bytes = b"# caf\xe9\nmtllib ".to_vec();
        bytes.extend_from_slice(mtllib.as_bytes());
        bytes.extend_from_slice(b"\no Terraind\xe6k\nusemtl Terraind\xe6k\n");
        bytes.extend_from_slice(TRIANGLE.as_bytes());
        bytes.extend_from_slice(b"f 1 2 3\n");
        let path = dir.path().join(name);
        std::fs::write(&path, &bytes).expect("write");
        path
    };
    let present = obj("present.obj", "broken.mtl");
    let loaded = load(&present);
    assert_eq!(loaded.mesh.num_triangles(), 1);
    assert!(
        loaded.info.warnings.is_empty(),
        "{:?}",
        loaded.info.warnings
    );
    let info = |path: &Path| {
        let o = run(&["info", s(path)]);
        assert!(o.status.success(), "{}", stderr(&o));
        let name = path.file_name().and_then(|n| n.to_str()).expect("name");
        // Everything but the timing.
        let stdout = String::from_utf8_lossy(&o.stdout).replace(name, "NAME");
        let stdout: Vec<&str> = stdout
            .lines()
            .filter(|l| !l.starts_with("bvh build"))
            .collect();
        (stdout.join("\n"), stderr(&o))
    };
    let (stdout, err) = info(&present);
    assert_eq!(err, "");
    for (k, mtllib) in ["gone.mtl", "/etc/passwd", "/no/such/dir/x.mtl", "."]
        .iter()
        .enumerate()
    {
        let other = obj(&format!("other{k}.obj"), mtllib);
        assert_eq!(
            info(&other),
            (stdout.clone(), String::new()),
            "mtllib {mtllib}"
        );
    }
}

#[test]
fn lines_and_points_are_not_triangles() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 6 faces and 6 lines: 6 triangles (not 12), 6 segments and 2 points counted.
    let mut text = String::from(TRIANGLE);
    for _ in 0..6 {
        text += "f 1 2 3\nl 1 2\n";
    }
    text += "p 1 3\n";
    let path = write(dir.path(), "lines.obj", &text);
    let loaded = load(&path);
    assert_eq!(loaded.mesh.num_triangles(), 6);
    assert_eq!(
        (loaded.info.lines_ignored, loaded.info.points_ignored),
        (6, 2)
    );
    let only = write(dir.path(), "only.obj", &format!("{TRIANGLE}l 1 2 3 1\n"));
    let o = run(&["info", s(&only)]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        format!(
            "error: {}: no usable triangles (0 degenerate skipped)\n",
            s(&only)
        )
    );
}

#[test]
fn every_layout_loads_the_same_triangles() {
    let dir = tempfile::tempdir().expect("tempdir");
    let plain = "v 0 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n\
                 f 1/1/1 2/2/1 3/3/1 4/4/1\n";
    let odd = "v 0 0 0\r\nv\t2 0 0   \r\nv 2 1 \\\r\n 0\r\nv 0 1 0 1\r\nvt 0 0\r\nvt 1 0\r\nvt 1 1\r\n\
               vt 0 1\r\nvn 0 0 1\r\n# a comment\r\nf -4/-4/-1 2/2/1 \\\r\n 3/-2/1 -1/4/-1 \r\n";
    let a = load(&write(dir.path(), "plain.obj", plain));
    let b = load(&write(dir.path(), "odd.obj", odd));
    assert_eq!(a.mesh.indices(), b.mesh.indices());
    assert_eq!(a.mesh.positions_padded(), b.mesh.positions_padded());
    assert_eq!(a.mesh.uvs(), b.mesh.uvs());
    assert!(b.mesh.has_vertex_normals());
    assert_eq!((b.info.uv_sets, b.info.objects), (1, 1));
    // v, v/vt, v//vn and v/vt/vn mixed in one face: neither UVs nor normals for the mesh.
    let mixed = load(&write(
        dir.path(),
        "mixed.obj",
        &format!("{plain}f 1 2/2 3//1 4/4/1\n"),
    ));
    assert_eq!(mixed.mesh.num_triangles(), 4);
    assert!(mixed.mesh.uvs().is_none() && !mixed.mesh.has_vertex_normals());
}

/// The 66-corner ring with a bridge edge: 64 triangles, and a ray through the hole's centre
/// misses (the fan filled the hole).
#[test]
fn a_ring_with_a_bridge_edge_keeps_its_hole_open() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut text = String::new();
    for r in [2.0f32, 1.0] {
        for k in 0..32 {
            let t = k as f32 * std::f32::consts::TAU / 32.0;
            text += &format!("v {} 0.5 {}\n", r * t.cos(), -r * t.sin());
        }
    }
    let corners: Vec<String> = (1..=32)
        .chain([1, 33])
        .chain((34..=64).rev())
        .chain([33])
        .map(|c: u32| c.to_string())
        .collect();
    text += &format!("f {}\n", corners.join(" "));
    let loaded = load(&write(dir.path(), "ring.obj", &text));
    assert_eq!(loaded.mesh.num_triangles(), 64);
    let b =
        BruteForceBackend::new(Arc::new(loaded.mesh), &BackendConfig::default()).expect("backend");
    let down = |x: f32, z: f32| Ray::new(Vec3::new(x, 3.0, z), Vec3::NEG_Y, 10.0);
    for (x, z) in [(0.0, 0.0), (0.5, 0.3), (-0.6, -0.6)] {
        assert!(
            !b.occluded(&down(x, z)),
            "the hole is covered at ({x}, {z})"
        );
    }
    for (x, z) in [(1.5, 0.0), (0.0, -1.5), (-1.2, 0.9)] {
        assert!(b.occluded(&down(x, z)), "the ring is open at ({x}, {z})");
    }
}

#[test]
fn refusals_are_one_line_naming_the_file_and_line() {
    let dir = tempfile::tempdir().expect("tempdir");
    let cases: &[(&[u8], &str)] = &[
        (
            b"v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n",
            ":3: vertex coordinate is not a finite number",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 nan\nf 1/1 2/1 3/1\n",
            ":4: texture coordinate is not a finite number",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n",
            ":4: malformed OBJ: face index 4 is out of range (3 vertices)",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -99999999999999999999\n",
            ":4: malformed OBJ: face index -99999999999999999999 is out of range",
        ),
        (
            b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n",
            ":4: malformed OBJ: face index -4 reaches before the first vertex (3 so far)",
        ),
        (
            b"v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvn 0 0 x\r\n",
            ":4: malformed OBJ: a normal needs 3 coordinates, found 'x'",
        ),
    ];
    for (i, (bytes, tail)) in cases.iter().enumerate() {
        let path = dir.path().join(format!("bad{i}.obj"));
        std::fs::write(&path, bytes).expect("write");
        let o = run(&["info", s(&path)]);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert_eq!(stderr(&o), format!("error: {}{tail}\n", s(&path)));
    }
    // A missing file: one line, the OS error once.
    let missing = dir.path().join("missing.obj");
    for cmd in ["info", "render"] {
        let o = run(&[cmd, s(&missing), "--out", s(&dir.path().join("o.exr"))]
            [..if cmd == "info" { 2 } else { 4 }]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    }
}

/// The third-party files this reader was written for (Debian's assimp-testmodels, unpacked
/// by `scripts/corpus` at `OBSCURANCE_CORPUS`, else `.corpus/x`): the 66-corner ring with a
/// bridge edge is 64 triangles that cover its area once (a fan's overlapping triangles cover
/// more), a Latin-1 file and one with a broken `.mtl` load.
#[test]
fn corpus_obj_files_load_as_blender_does() {
    let root = std::env::var_os("OBSCURANCE_CORPUS").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join(".corpus/x"),
        Into::into,
    );
    let dir = root.join("usr/share/assimp/models/OBJ");
    if !dir.is_dir() {
        println!("skipped: no corpus at {}", root.display());
        return;
    }
    let ring = load(&dir.join("concave_polygon.obj"));
    assert_eq!(ring.mesh.num_triangles(), 64);
    let m = &ring.mesh;
    let (mut unsigned, mut signed) = (0.0f64, Vec3::ZERO.as_dvec3());
    for t in m.indices() {
        let [a, b, c] = t.map(|i| m.vertex(i).as_dvec3());
        let n = (b - a).cross(c - a) / 2.0;
        unsigned += n.length();
        signed += n;
    }
    assert!(
        (unsigned - signed.length()).abs() < 1e-6 * unsigned,
        "{unsigned} vs {signed}"
    );
    for name in ["regr01.obj", "empty_mat.obj"] {
        assert!(load(&dir.join(name)).mesh.num_triangles() > 0);
    }
}
