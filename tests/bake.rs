//! `obscurance bake`: lightmap texels against `points` and vertices, padding, and leaks at
//! corners (shards, determinism, bad input and Ctrl-C are in `bake_shards.rs`).

use crate::util::{backend_modes, last_column, ok, read_exr, s, scene, write};

/// A unit floor in y = 0 (2×2 quads, UVs (x, z)/2) and a wall in z = 0 facing +z (UVs in the
/// atlas's right half), so the floor's obscurance varies.
const FLOOR_AND_WALL: &str = "\
v 0 0 0\nv 0.5 0 0\nv 1 0 0\nv 0 0 0.5\nv 0.5 0 0.5\nv 1 0 0.5\nv 0 0 1\nv 0.5 0 1\nv 1 0 1
vt 0 0\nvt 0.25 0\nvt 0.5 0\nvt 0 0.25\nvt 0.25 0.25\nvt 0.5 0.25\nvt 0 0.5\nvt 0.25 0.5\nvt 0.5 0.5
f 1/1 4/4 5/5 2/2\nf 2/2 5/5 6/6 3/3\nf 4/4 7/7 8/8 5/5\nf 5/5 8/8 9/9 6/6
v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0
vt 0.6 0.1\nvt 0.9 0.1\nvt 0.9 0.4\nvt 0.6 0.4
f 10/10 11/11 12/12 13/13
";

#[test]
fn lightmap_texels_agree_with_points_and_vertices() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "fw.obj", FLOOR_AND_WALL);
    let common = [
        "--rho",
        "sqrt",
        "--dmax",
        "1",
        "--sampler",
        "random",
        "--samples",
        "4096",
    ];
    let exr = dir.path().join("lm.exr");
    let mut args = vec![
        "bake",
        s(&mesh),
        "--lightmap",
        "10",
        "--out",
        s(&exr),
        "--padding",
        "0",
    ];
    args.extend(common);
    ok(&args);
    let (w, _, y, a) = read_exr(&exr);
    assert_eq!(w, 10);
    // Row i of the points file is texel i: the floor texels' centres, mapped by hand.
    let mut rows = String::new();
    let mut floor = Vec::new();
    for i in 0..100 {
        let (tx, ty) = (i % 10, i / 10);
        let (u, v) = ((tx as f32 + 0.5) / 10.0, 1.0 - (ty as f32 + 0.5) / 10.0);
        if u < 0.5 && v < 0.5 {
            floor.push(i);
            rows.push_str(&format!("{},0,{},0,1,0\n", 2.0 * u, 2.0 * v));
        } else {
            rows.push_str("0.5,0.5,0.5,0,1,0\n");
        }
    }
    assert_eq!(floor.len(), 25);
    let input = write(dir.path(), "in.csv", &rows);
    let out = dir.path().join("out.csv");
    let mut args = vec![
        "points",
        s(&mesh),
        "--input",
        s(&input),
        "--output",
        s(&out),
    ];
    args.extend(common);
    ok(&args);
    let points = last_column(&out);
    for &i in &floor {
        assert_eq!(a[i], 1.0, "texel {i} covered");
        assert!(
            (y[i] - points[i]).abs() < 1e-4,
            "texel {i}: {} vs {}",
            y[i],
            points[i]
        );
    }
    let (lo, hi) = floor
        .iter()
        .fold((1.0f32, 0.0f32), |(l, h), &i| (l.min(y[i]), h.max(y[i])));
    assert!(hi - lo > 0.1, "the wall shades the floor: {lo}..{hi}");
    // The floor's centre vertex (0.5, 0, 0.5) lies at the centre of texel (2, 7); vertex and
    // texel draw different random numbers, so they agree within the Monte Carlo error
    // (σ ≤ 0.5/64 each).
    let ply = dir.path().join("v.ply");
    let csv = dir.path().join("v.csv");
    let mut args = vec!["bake", s(&mesh), "--per-vertex", s(&ply), "--csv", s(&csv)];
    args.extend(common);
    ok(&args);
    let vertices = last_column(&csv);
    assert_eq!(vertices.len(), 13);
    let (texel, vertex) = (y[72], vertices[4]);
    assert!(
        (texel - vertex).abs() < 0.05,
        "texel {texel} vs vertex {vertex}"
    );
    assert_ne!(texel, vertex, "independent random numbers");
}

#[test]
fn padding_fills_the_gutter_without_touching_covered_texels() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bake = |padding: &str| {
        let out = dir.path().join(format!("p{padding}.exr"));
        let args = [
            "bake",
            &scene("box_uv.obj"),
            "--lightmap",
            "128",
            "--out",
            s(&out),
        ];
        ok(&[
            &args[..],
            &["--padding", padding, "--no-preview", "--samples", "4"],
        ]
        .concat());
        let (w, _, y, a) = read_exr(&out);
        (w, y, a)
    };
    let (w, y0, a0) = bake("0");
    let (_, y3, a3) = bake("1");
    assert_eq!(a0, a3, "padding leaves the coverage alone");
    let covered: Vec<usize> = (0..w * w).filter(|&i| a0[i] == 1.0).collect();
    assert!(covered.len() > w * w / 2, "{} covered", covered.len());
    for &i in &covered {
        assert_eq!(
            y0[i].to_bits(),
            y3[i].to_bits(),
            "covered texel {i} changed"
        );
    }
    let dist = |i: usize| {
        let (x, y) = ((i % w) as i64, (i / w) as i64);
        covered
            .iter()
            .map(|&j| ((j % w) as i64 - x).abs().max(((j / w) as i64 - y).abs()))
            .min()
            .expect("some covered")
    };
    let (mut gutter, mut beyond) = (0, 0);
    for i in (0..w * w).filter(|&i| a0[i] == 0.0) {
        assert_eq!(y0[i], 0.0, "unpadded gutter texel {i}");
        if dist(i) <= 1 {
            assert!(y3[i] > 0.0, "gutter texel {i} not padded");
            gutter += 1;
        } else {
            assert_eq!(y3[i], 0.0, "texel {i} beyond the padding");
            beyond += 1;
        }
    }
    assert!(gutter > 0 && beyond > 0, "{gutter} padded, {beyond} beyond");
}

/// A closed cube, faces wound to face inwards, each face split into 2×2 quads, with per-face
/// normals in the OBJ when `normals` is set.
fn closed_cube(normals: bool) -> String {
    let mut text = String::new();
    let faces: [([f32; 3], [f32; 3], [f32; 3]); 6] = [
        ([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        ([0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
        ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 1.0, 0.0]),
    ];
    let mut base = 0;
    for (f, (o, du, dv)) in faces.iter().enumerate() {
        let n = [0, 1, 2]
            .map(|k| du[(k + 1) % 3] * dv[(k + 2) % 3] - du[(k + 2) % 3] * dv[(k + 1) % 3]);
        text.push_str(&format!("vn {} {} {}\n", n[0], n[1], n[2]));
        for j in 0..3 {
            for i in 0..3 {
                let (s, t) = (i as f32 / 2.0, j as f32 / 2.0);
                let p = [0, 1, 2].map(|k| o[k] + s * du[k] + t * dv[k]);
                text.push_str(&format!("v {} {} {}\n", p[0], p[1], p[2]));
            }
        }
        for j in 0..2 {
            for i in 0..2 {
                let a = base + j * 3 + i + 1;
                let q = [a, a + 1, a + 4, a + 3];
                let c = |v: usize| {
                    if normals {
                        format!("{v}//{}", f + 1)
                    } else {
                        v.to_string()
                    }
                };
                text.push_str(&format!(
                    "f {} {} {} {}\n",
                    c(q[0]),
                    c(q[1]),
                    c(q[2]),
                    c(q[3])
                ));
            }
        }
        base += 9;
    }
    text
}

#[test]
fn rays_from_corner_and_edge_vertices_do_not_leak_out_of_a_closed_box() {
    // With ρ = step and dmax beyond the diagonal, every ray from inside hits a wall, so a
    // vertex reads the fraction of its rays that escaped through a face.
    let dir = tempfile::tempdir().expect("tempdir");
    let flags = [
        "--rho",
        "step",
        "--dmax",
        "3",
        "--samples",
        "1024",
        "--sampler",
        "random",
    ];
    let bake = |normals: bool, extra: &[&str]| {
        let mesh = write(dir.path(), "cube.obj", &closed_cube(normals));
        let csv = dir.path().join("c.csv");
        let ply = dir.path().join("c.ply");
        let args = ["bake", s(&mesh), "--per-vertex", s(&ply), "--csv", s(&csv)];
        ok(&[&args[..], &flags[..], extra].concat());
        let values = last_column(&csv);
        assert_eq!(values.len(), 54);
        (mesh, values)
    };
    // Smooth normals: the hemisphere and the offset follow the welded normal, which points
    // into every corner and edge. The watertight tests (obvhs's inclusive edges, Embree's
    // robust mode) let no ray out.
    let (_, values) = bake(false, &["--backend", "obvhs"]);
    assert!(values.iter().all(|&v| v == 0.0), "obvhs: {values:?}");
    if cfg!(feature = "embree") {
        let (_, values) = bake(false, &["--robust"]);
        assert!(values.iter().all(|&v| v == 0.0), "robust: {values:?}");
    }
    // The default backend in its fast mode: Embree's triangle test is not watertight, and a
    // ray leaving a corner vertex can slip through the edges that meet there. Measured: on
    // AVX-512 one of the 55,296 rays (vertex (0, 1, 1)), on AVX2 none. The bound allows one
    // ray at one vertex: anything more is a new leak.
    let (mesh, values) = bake(false, &[]);
    let leaked = values.iter().map(|&v| v * 1024.0).sum::<f32>();
    assert!(leaked <= 1.0, "{leaked} rays escaped: {values:?}");
    // The same corner and edge as `points` with the floor's normal: the origin offset along
    // it alone would lie on the walls' planes (most rays escaped through them in Embree's
    // fast mode); the walls are contacts, so the origin is moved in front of them and none
    // escapes, in every mode and on both backends.
    let input = write(dir.path(), "p.csv", "0,0,0,0,1,0\n0.5,0,0,0,1,0\n");
    let out = dir.path().join("po.csv");
    let args = [
        "points",
        s(&mesh),
        "--input",
        s(&input),
        "--output",
        s(&out),
    ];
    for mode in backend_modes() {
        ok(&[&args[..], &flags[..], &mode[..]].concat());
        let at = last_column(&out);
        assert!(at.iter().all(|&v| v == 0.0), "{mode:?}: {at:?}");
    }
    // Flat OBJ normals: the hemisphere is the face's, so half of it grazes the neighbouring
    // face right at the shared vertex, where Embree's (non-watertight) triangle test lets a
    // few rays through (46 of 3.5 million at 65,536 samples per vertex); the offset along the
    // welded normal keeps it that rare.
    let (_, values) = bake(true, &[]);
    let leaked: f32 = values.iter().sum::<f32>() * 1024.0;
    assert!(
        values.iter().all(|&v| v <= 2.0 / 1024.0) && leaked <= 8.0,
        "{values:?}"
    );
}

#[cfg(feature = "embree")]
#[test]
fn robust_mode_closes_the_shared_edge_gaps() {
    // The flat-normal cube at 65,536 samples per vertex (3.5 million rays): in its fast mode
    // Embree lets a few dozen rays through where they leave along a shared edge; with
    // `--robust` (RTC_SCENE_FLAG_ROBUST) none escapes.
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "cube.obj", &closed_cube(true));
    let leaked = |extra: &[&str]| {
        let csv = dir.path().join("c.csv");
        let ply = dir.path().join("c.ply");
        let args = ["bake", s(&mesh), "--per-vertex", s(&ply), "--csv", s(&csv)];
        let flags = [
            "--rho",
            "step",
            "--dmax",
            "3",
            "--samples",
            "65536",
            "--quiet",
        ];
        ok(&[&args[..], &flags[..], extra].concat());
        (last_column(&csv).iter().map(|&v| f64::from(v)).sum::<f64>() * 65536.0).round()
    };
    eprintln!("fast mode: {} rays escaped", leaked(&[]));
    assert_eq!(leaked(&["--robust"]), 0.0);
}

#[test]
fn lightmap_texels_of_a_closed_room_see_no_way_out() {
    // box_uv.obj is closed: with ρ = step and dmax beyond the diagonal, a covered texel reads
    // the fraction of its rays that escaped, chart borders (points pulled onto triangle edges,
    // next to walls meeting at right angles) included. The residual allowed is that of a
    // non-watertight triangle test (measured: 0 of 1.8 million rays here, 3 of 53 million at
    // 256² with 1024 samples).
    let dir = tempfile::tempdir().expect("tempdir");
    let exr = dir.path().join("room.exr");
    let args = [
        "bake",
        &scene("box_uv.obj"),
        "--lightmap",
        "64",
        "--out",
        s(&exr),
    ];
    let flags = [
        "--rho",
        "step",
        "--dmax",
        "3",
        "--samples",
        "512",
        "--sampler",
        "random",
    ];
    ok(&[&args[..], &flags[..], &["--padding", "0", "--no-preview"]].concat());
    let (_, _, y, a) = read_exr(&exr);
    let covered = a.iter().filter(|&&a| a == 1.0).count();
    assert_eq!(covered, 3600);
    let escaped: f32 = y.iter().sum::<f32>() * 512.0;
    assert!(escaped <= 2.0, "{escaped} rays escaped");
}
