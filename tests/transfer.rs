//! `obscurance bake --from`: transfer bakes from a high-poly mesh, along the normals and from a
//! cage, their misses, and their determinism (threads, backends, shards).

use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use glam::Vec3;
use obscurance::backend::brute::BruteForceBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::geom::Ray;
use obscurance::scene::{TriangleMesh, load_mesh};

use crate::util::{
    backend_modes, last_column, ok, ply_vertices, property, read_exr, run, s, stderr, write,
};

/// An OBJ of the cube [-1, 1]³ with every face split into `n × n` quads (each face its own
/// vertices), each vertex `p` moved along `p/|p|` by `bump(p)`.
pub(crate) fn cube_obj(n: usize, bump: impl Fn(Vec3) -> f32) -> String {
    let mut obj = String::new();
    let mut base = 1;
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            for j in 0..=n {
                for i in 0..=n {
                    let mut p = Vec3::ZERO;
                    p[axis] = sign;
                    p[u] = -1.0 + 2.0 * i as f32 / n as f32;
                    p[v] = -1.0 + 2.0 * j as f32 / n as f32;
                    let q = p + p.normalize() * bump(p);
                    writeln!(obj, "v {} {} {}", q.x, q.y, q.z).expect("write");
                }
            }
            for j in 0..n {
                for i in 0..n {
                    let at = |i: usize, j: usize| base + j * (n + 1) + i;
                    let mut f = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
                    if sign < 0.0 {
                        f.reverse();
                    }
                    writeln!(obj, "f {} {} {} {}", f[0], f[1], f[2], f[3]).expect("write");
                }
            }
            base += (n + 1) * (n + 1);
        }
    }
    obj
}

/// The bumps of the high-poly cube: up to 0.07 out or in.
fn bumps(p: Vec3) -> f32 {
    0.07 * (12.0 * p.x).sin() * (12.0 * p.y).sin() * (12.0 * p.z).sin()
}

/// Options every transfer test bakes and checks with.
const COMMON: [&str; 8] = [
    "--dmax",
    "0.5",
    "--samples",
    "2048",
    "--sampler",
    "random",
    "--rho",
    "sqrt",
];

/// Where each ray hits `high` (brute force), as `points` CSV rows: the hit and the face
/// normal turned to the ray's side; `None` for a miss.
fn projections(high: &Path, rays: &[Ray]) -> Vec<Option<String>> {
    let mesh: Arc<TriangleMesh> =
        Arc::new(load_mesh(high, &Default::default()).expect("high").mesh);
    let brute = BruteForceBackend::new(mesh.clone(), &BackendConfig::default()).expect("brute");
    rays.iter()
        .map(|ray| {
            let hit = brute.nearest_hit(ray)?;
            let [a, b, c] = mesh.triangle(hit.prim_id);
            let p = (1.0 - hit.b1 - hit.b2) * a + hit.b1 * b + hit.b2 * c;
            let mut n = mesh.face_normal(hit.prim_id);
            if n.dot(ray.dir) > 0.0 {
                n = -n;
            }
            Some(format!("{},{},{},{},{},{}", p.x, p.y, p.z, n.x, n.y, n.z))
        })
        .collect()
}

/// The high mesh's own obscurance at `rows` (`points`), with [`COMMON`].
fn points_on(dir: &Path, high: &Path, rows: &[String]) -> Vec<f32> {
    let input = write(dir, "points.csv", &(rows.join("\n") + "\n"));
    let out = dir.join("points-out.csv");
    let mut args = vec!["points", s(high), "--input", s(&input), "--output", s(&out)];
    args.extend(COMMON);
    ok(&args);
    last_column(&out)
}

/// Two estimates of one value with `n` samples each agree within 4 standard errors of their
/// difference (σ ≤ 0.5/√n each).
fn close(a: f32, b: f32, n: f64) -> bool {
    f64::from((a - b).abs()) <= 4.0 * (2.0f64).sqrt() * 0.5 / n.sqrt()
}

/// Checks the transfer's `values` against the high mesh's own obscurance where `rays` hit it
/// (brute force, which is not watertight: a ray exactly through an edge or a corner may miss,
/// and those few vertices are left out).
fn compare(dir: &Path, high: &Path, rays: &[Ray], values: &[f32]) {
    let hits: Vec<(usize, String)> = projections(high, rays)
        .into_iter()
        .enumerate()
        .filter_map(|(i, r)| Some((i, r?)))
        .collect();
    assert!(
        hits.len() * 10 >= values.len() * 9,
        "{} of {}",
        hits.len(),
        values.len()
    );
    let rows: Vec<String> = hits.iter().map(|(_, r)| r.clone()).collect();
    let own = points_on(dir, high, &rows);
    for ((i, _), &o) in hits.iter().zip(&own) {
        let t = values[*i];
        assert!(close(t, o, 2048.0), "vertex {i}: transfer {t}, high {o}");
    }
}

/// Bakes `low` per vertex from `high` with `extra`; the PLY's vertices.
fn transfer(dir: &Path, low: &Path, high: &Path, extra: &[&str]) -> Vec<(String, Vec<f32>)> {
    let ply = dir.join("t.ply");
    let mut args = vec!["bake", s(low), "--from", s(high), "--per-vertex", s(&ply)];
    args.extend(COMMON);
    args.extend(extra);
    ok(&args);
    ply_vertices(&ply)
}

#[test]
fn a_cube_baked_from_a_bumpy_cube_matches_the_high_polys_own_obscurance() {
    let dir = tempfile::tempdir().expect("tempdir");
    let low = write(dir.path(), "low.obj", &cube_obj(3, |_| 0.0));
    let high = write(dir.path(), "high.obj", &cube_obj(32, bumps));
    let (e, d) = (0.1, 0.1);
    let v = transfer(
        dir.path(),
        &low,
        &high,
        &["--extrusion", "0.1", "--max-ray-distance", "0.1"],
    );
    let (x, y, z) = (property(&v, "x"), property(&v, "y"), property(&v, "z"));
    let (nx, ny, nz) = (property(&v, "nx"), property(&v, "ny"), property(&v, "nz"));
    let values = property(&v, "obscurance");
    let rays: Vec<Ray> = (0..values.len())
        .map(|i| {
            let (p, n) = (Vec3::new(x[i], y[i], z[i]), Vec3::new(nx[i], ny[i], nz[i]));
            Ray::new(p + n * e, -n, e + d)
        })
        .collect();
    compare(dir.path(), &high, &rays, values);
    let min = values.iter().copied().fold(1.0f32, f32::min);
    assert!(min < 0.98, "the bumps occlude: least value {min}");
}

#[test]
fn a_cage_casts_from_its_points_towards_the_low_ones() {
    let dir = tempfile::tempdir().expect("tempdir");
    let low = write(dir.path(), "low.obj", &cube_obj(3, |_| 0.0));
    // The cage: the low cube pushed out from the centre, so its rays are radial (not along
    // the low normals).
    let cage = write(dir.path(), "cage.obj", &cube_obj(3, |p| 0.2 * p.length()));
    let high = write(dir.path(), "high.obj", &cube_obj(32, bumps));
    let v = transfer(
        dir.path(),
        &low,
        &high,
        &["--cage", s(&cage), "--max-ray-distance", "0.1"],
    );
    let (x, y, z) = (property(&v, "x"), property(&v, "y"), property(&v, "z"));
    let values = property(&v, "obscurance");
    let d = 0.1;
    let rays: Vec<Ray> = (0..values.len())
        .map(|i| {
            let p = Vec3::new(x[i], y[i], z[i]);
            let from = p * 1.2;
            Ray::new(from, -p.normalize(), (from - p).length() + d)
        })
        .collect();
    compare(dir.path(), &high, &rays, values);
}

/// A plane z = 0 over [0, 1]² of 4×4 quads with UVs (x, y), and a high plane a little above
/// it covering only x ≤ 0.6.
fn half_covered(dir: &Path) -> (std::path::PathBuf, std::path::PathBuf) {
    let mut obj = String::new();
    for j in 0..5 {
        for i in 0..5 {
            let (x, y) = (i as f32 / 4.0, j as f32 / 4.0);
            writeln!(obj, "v {x} {y} 0\nvt {x} {y}").expect("write");
        }
    }
    for j in 0..4 {
        for i in 0..4 {
            let at = |i: usize, j: usize| 1 + j * 5 + i;
            let f = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)];
            writeln!(
                obj,
                "f {0}/{0} {1}/{1} {2}/{2} {3}/{3}",
                f[0], f[1], f[2], f[3]
            )
            .expect("write");
        }
    }
    let low = write(dir, "plane.obj", &obj);
    let high = write(
        dir,
        "half.obj",
        "v -0.1 -0.1 0.005\nv 0.6 -0.1 0.005\nv 0.6 1.1 0.005\nv -0.1 1.1 0.005\nf 1 2 3 4\n",
    );
    (low, high)
}

#[test]
fn points_that_miss_are_counted_with_alpha_0() {
    let dir = tempfile::tempdir().expect("tempdir");
    let (low, high) = half_covered(dir.path());
    let ply = dir.path().join("v.ply");
    let args = ["bake", s(&low), "--from", s(&high), "--per-vertex", s(&ply)];
    let o = ok(&[&args[..], &["--samples", "16"]].concat());
    let err = stderr(&o);
    // Columns x = 0, 0.25, 0.5 hit (15 vertices), x = 0.75 and 1 miss (10).
    assert!(
        err.contains("10 of 25 vertices' projections missed"),
        "{err}"
    );
    assert!(err.contains("(10 missed)"), "{err}");
    let v = ply_vertices(&ply);
    let (x, alpha, value) = (
        property(&v, "x"),
        property(&v, "alpha"),
        property(&v, "obscurance"),
    );
    for i in 0..25 {
        let hit = x[i] < 0.6;
        assert_eq!(alpha[i], if hit { 255.0 } else { 0.0 }, "vertex {i}");
        assert_eq!(value[i] > 0.0, hit, "vertex {i}: {}", value[i]);
    }
    // The lightmap: texel centres with x < 0.6 hit (the 5 left columns of 8), A = 0 elsewhere,
    // and the miss map marks the rest red.
    let exr = dir.path().join("l.exr");
    let png = dir.path().join("miss.png");
    let args = [
        "bake",
        s(&low),
        "--from",
        s(&high),
        "--lightmap",
        "8",
        "--out",
        s(&exr),
        "--miss-map",
        s(&png),
        "--samples",
        "16",
    ];
    let err = stderr(&ok(&args));
    assert!(err.contains("24 of 64 texels' projections missed"), "{err}");
    let (w, _, y, a) = read_exr(&exr);
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(&png).expect("miss map"),
    ));
    let mut reader = decoder.read_info().expect("png");
    let mut rgb = vec![0; reader.output_buffer_size().expect("size")];
    reader.next_frame(&mut rgb).expect("frame");
    for i in 0..64 {
        let hit = (i % w) < 5;
        assert_eq!(a[i], if hit { 1.0 } else { 0.0 }, "texel {i}");
        assert_eq!(y[i] > 0.0, hit, "texel {i}");
        assert_eq!(rgb[3 * i] == 255 && rgb[3 * i + 1] == 0, !hit, "texel {i}");
    }
}

#[test]
fn transfer_bakes_are_the_same_bytes_on_every_backend_and_thread_count() {
    let dir = tempfile::tempdir().expect("tempdir");
    // Gentle bumps: where rays graze the steep ones, the backends' own bakes differ too.
    let gentle = |p: Vec3| 0.03 * (4.0 * p.x).sin() * (4.0 * p.y).sin() * (4.0 * p.z).sin();
    let low = write(dir.path(), "low.obj", &cube_obj(2, |_| 0.0));
    // Shifted off the low cube's symmetry: unshifted, a point on a low edge projects exactly
    // onto a high edge, a tie between two triangles' hits that each backend breaks its own
    // way (so the point takes one face's normal or the other's).
    let shifted: String = cube_obj(12, gentle)
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(xyz) => {
                let v: Vec<f32> = xyz.split(' ').map(|c| c.parse().expect("f32")).collect();
                format!("v {} {} {}\n", v[0] + 0.013, v[1] - 0.007, v[2] + 0.004)
            }
            None => format!("{l}\n"),
        })
        .collect();
    let high = write(dir.path(), "high.obj", &shifted);
    let mut first: Option<Vec<u8>> = None;
    for (k, mode) in backend_modes().iter().enumerate() {
        for threads in ["1", "2"] {
            let ply = dir.path().join(format!("v{k}-{threads}.ply"));
            let mut args = vec!["bake", s(&low), "--from", s(&high), "--per-vertex", s(&ply)];
            args.extend(["--samples", "64", "--threads", threads, "-q"]);
            args.extend(mode.iter().copied());
            ok(&args);
            let bytes = std::fs::read(&ply).expect("read");
            // The provenance names the backend: compare from the vertices on.
            let at = bytes
                .windows(10)
                .position(|w| w == b"end_header")
                .expect("header");
            let body = bytes[at..].to_vec();
            match &first {
                Some(f) => assert!(*f == body, "{mode:?} with {threads} threads"),
                None => first = Some(body),
            }
        }
    }
}

#[test]
fn transfer_shards_merge_to_the_single_run_and_other_options_do_not_merge() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The high mesh: the box scaled by 1.002 about its centre, so that no low point lies on
    // one of its edges.
    let scaled: String = std::fs::read_to_string(crate::util::scene("box_uv.obj"))
        .expect("box_uv.obj")
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) => {
                let p: Vec<f32> = rest.split(' ').map(|x| x.parse().expect("f32")).collect();
                let q = p.iter().map(|&x| 0.5 + (x - 0.5) * 1.002);
                let q: Vec<String> = q.map(|x| x.to_string()).collect();
                format!("v {}\n", q.join(" "))
            }
            None => format!("{l}\n"),
        })
        .collect();
    let high = write(dir.path(), "high.obj", &scaled);
    let high = s(&high);
    crate::bake_shards::shards_merge_to_the_single_run(
        &["--lightmap", "16", "--out", "@/l.exr", "--from", high],
        &["l.exr", "l.png"],
        &["--out", "@/l.exr"],
    );
    crate::bake_shards::shards_merge_to_the_single_run(
        &["--per-vertex", "@/v.ply", "--from", high],
        &["v.ply"],
        &["--out", "@/v.ply"],
    );
    let low = crate::util::scene("box_uv.obj");
    let out = dir.path().join("l.exr");
    let base = [
        "bake",
        &low,
        "--from",
        high,
        "--lightmap",
        "16",
        "--out",
        s(&out),
        "-q",
    ];
    ok(&[&base[..], &["--shard", "0/2"]].concat());
    ok(&[&base[..], &["--shard", "1/2", "--extrusion", "0.1"]].concat());
    let shard = |k| dir.path().join(format!("l.exr.shard-{k}-of-2"));
    let (a, b) = (shard(0), shard(1));
    let o = run(&["merge", s(&a), s(&b), "--out", s(&dir.path().join("m.exr"))]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("extrusion differs"), "{}", stderr(&o));
}
