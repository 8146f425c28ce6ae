//! `obscurance bake --occluders` and `--self-occlusion object`, and the refusals of the
//! transfer and occlusion flags.

use std::fmt::Write as _;
use std::path::Path;

use crate::util::{ok, ply_vertices, property, run, s, stderr, write};

/// An OBJ object (`o NAME`) of the axis-aligned box from `lo` to `hi`, outward faces, its
/// vertex numbers starting at `base` (1-based).
fn box_obj(name: &str, lo: [f32; 3], hi: [f32; 3], base: usize) -> String {
    let mut obj = format!("o {name}\n");
    for k in 0..8 {
        let c = |axis: usize| {
            if k >> axis & 1 == 1 {
                hi[axis]
            } else {
                lo[axis]
            }
        };
        writeln!(obj, "v {} {} {}", c(0), c(1), c(2)).expect("write");
    }
    // Corner k has x = bit 0, y = bit 1, z = bit 2.
    for f in [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ] {
        let f = f.map(|i| i + base);
        writeln!(obj, "f {} {} {} {}", f[0], f[1], f[2], f[3]).expect("write");
    }
    obj
}

/// Options every test here bakes with.
const COMMON: [&str; 8] = [
    "--dmax",
    "2",
    "--samples",
    "2048",
    "--sampler",
    "random",
    "--rho",
    "sqrt",
];

fn bake(mesh: &Path, ply: &Path, extra: &[&str]) -> Vec<f32> {
    let mut args = vec!["bake", s(mesh), "--per-vertex", s(ply), "-q"];
    args.extend(COMMON);
    args.extend(extra);
    ok(&args);
    property(&ply_vertices(ply), "obscurance").to_vec()
}

/// Two estimates with 2048 samples each agree within 4 standard errors of their difference.
fn close(a: f32, b: f32) -> bool {
    f64::from((a - b).abs()) <= 4.0 * 2.0f64.sqrt() * 0.5 / 2048f64.sqrt()
}

#[test]
fn an_occluder_floor_darkens_a_box_bottom_but_is_not_baked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(
        dir.path(),
        "box.obj",
        &box_obj("box", [0.0; 3], [1.0; 3], 1),
    );
    let floor = write(
        dir.path(),
        "floor.obj",
        "v -3 0 -3\nv -3 0 3\nv 3 0 3\nv 3 0 -3\nf 1 2 3 4\n",
    );
    let ply = dir.path().join("v.ply");
    let alone = bake(&mesh, &ply, &[]);
    let on_floor = bake(&mesh, &ply, &["--occluders", s(&floor)]);
    assert_eq!(on_floor.len(), 8, "only the box's vertices are written");
    let y = property(&ply_vertices(&ply), "y").to_vec();
    for i in 0..8 {
        if y[i] == 0.0 {
            // A bottom corner on the floor (a contact): the floor hides the directions
            // below it.
            assert!(
                on_floor[i] < alone[i] - 0.1,
                "vertex {i}: {} on the floor, {} alone",
                on_floor[i],
                alone[i]
            );
        } else {
            assert!(on_floor[i] > alone[i] - 0.2, "vertex {i}");
        }
    }
}

#[test]
fn object_self_occlusion_bakes_each_box_as_if_alone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let a = box_obj("a", [0.0; 3], [1.0; 3], 1);
    let b = box_obj("b", [0.5, 0.2, 0.3], [1.5, 1.2, 1.3], 9);
    let both = write(dir.path(), "both.obj", &format!("{a}{b}"));
    let alone_a = write(dir.path(), "a.obj", &a);
    let alone_b = write(
        dir.path(),
        "b.obj",
        &box_obj("b", [0.5, 0.2, 0.3], [1.5, 1.2, 1.3], 1),
    );
    let ply = dir.path().join("v.ply");
    let all = bake(&both, &ply, &[]);
    let object = bake(&both, &ply, &["--self-occlusion", "object"]);
    let ply_a = dir.path().join("a.ply");
    let (va, vb) = (bake(&alone_a, &ply_a, &[]), bake(&alone_b, &ply, &[]));
    assert_eq!(object.len(), 16);
    // Box a's vertices are the first 8, keyed alike: the same values bit for bit.
    assert_eq!(object[..8], va[..], "box a");
    for i in 0..8 {
        assert!(
            close(object[8 + i], vb[i]),
            "box b vertex {i}: {} vs {}",
            object[8 + i],
            vb[i]
        );
    }
    // Together, the boxes occlude each other: a's corner (1, 1, 1), inside b, reads dark.
    let v = ply_vertices(&ply_a);
    let (x, y, z) = (property(&v, "x"), property(&v, "y"), property(&v, "z"));
    let inside = (0..8)
        .find(|&i| (x[i], y[i], z[i]) == (1.0, 1.0, 1.0))
        .expect("corner (1, 1, 1)");
    assert!(all[inside] < 0.6, "inside b: {}", all[inside]);
    assert_eq!(object[inside], 1.0, "a convex corner with nothing else");
}

/// Runs `bake` with `args` and checks it fails with exit 1 and the one line `message`.
fn refused(args: &[&str], message: &str) {
    let o = run(args);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert!(err.contains(message), "{args:?}: {err}");
}

#[test]
fn transfer_and_occlusion_flags_that_do_not_apply_are_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(
        dir.path(),
        "box.obj",
        &box_obj("box", [0.0; 3], [1.0; 3], 1),
    );
    let other = write(
        dir.path(),
        "two.obj",
        &format!(
            "{}{}",
            box_obj("a", [0.0; 3], [1.0; 3], 1),
            box_obj("b", [2.0; 3], [3.0; 3], 9)
        ),
    );
    let (m, o) = (s(&mesh), s(&other));
    let ply = dir.path().join("v.ply");
    let exr = dir.path().join("l.exr");
    let v = ["bake", m, "--per-vertex", s(&ply)];
    fn with<'a>(v: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [v, extra].concat()
    }
    for (flag, value) in [
        ("--cage", Some(o)),
        ("--extrusion", Some("0.1")),
        ("--max-ray-distance", Some("0.1")),
        ("--occlude-with-low", None),
        ("--miss-map", Some("m.png")),
    ] {
        let args: Vec<&str> = [flag].into_iter().chain(value).collect();
        refused(
            &with(&v, &args),
            &format!("{flag} is a transfer-bake option (with --from HIGH)"),
        );
    }
    refused(
        &with(&v, &["--from", m, "--cage", o]),
        &format!(
            "{o}: a cage needs the mesh's topology: it has 16 vertices and 24 triangles, {m} has 8 vertices and 12 triangles"
        ),
    );
    refused(
        &with(&v, &["--from", o, "--miss-map", "m.png"]),
        "--miss-map is a lightmap option (with --lightmap)",
    );
    refused(
        &with(&v, &["--from", o, "--self-occlusion", "object"]),
        "--self-occlusion object: a transfer bake traces the high meshes",
    );
    refused(
        &with(&v, &["--from", o, "--extrusion=-1"]),
        "--extrusion -1: must be finite and at least 0",
    );
    refused(
        &with(&v, &["--from", o, "--max-ray-distance", "0"]),
        "--max-ray-distance 0: must be finite and greater than 0",
    );
    refused(&with(&v, &["--from", s(&ply)]), s(&ply));
    let lm = [
        "bake",
        m,
        "--from",
        o,
        "--lightmap",
        "8",
        "--out",
        s(&exr),
        "--miss-map",
        "m.png",
        "--shard",
        "0/2",
    ];
    refused(&lm, "--miss-map m.png: a shard writes no miss map");
    refused(&with(&v, &["--from", o, "--occluders", s(&ply)]), s(&ply));
}
