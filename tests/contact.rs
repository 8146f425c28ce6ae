//! Contact creases: points lying on another surface (an object resting on the floor, a wall's
//! foot) read the limit approached from the free side, the same in fast and robust mode and on
//! both backends.

use std::path::Path;

use crate::util::*;

/// A floor (y = 0, 8 × 8, facing up) and a wall (x = 0, facing +x, 4 wide, 2 high) standing on
/// it,
/// sharing no vertices; nothing else.
const WALL_ON_FLOOR: &str = "v -4 0 -4\nv -4 0 4\nv 4 0 4\nv 4 0 -4\nf 1 2 3\nf 1 3 4\n\
                             v 0 0 -2\nv 0 0 2\nv 0 2 2\nv 0 2 -2\nf 5 7 6\nf 5 8 7\n";

/// The rows of a CSV written by `bake --csv` (vertex, x, y, z, nx, ny, nz, obscurance).
fn bake_rows(path: &Path) -> Vec<[f64; 8]> {
    let text = std::fs::read_to_string(path).expect("read");
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|f| f.parse().expect("number")).collect();
            v.try_into().expect("8 columns")
        })
        .collect()
}

fn mean(v: &[f32]) -> f64 {
    v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64
}

#[test]
fn a_wall_foot_reads_one_half_for_every_rho() {
    // Rays into the floor stop at distance zero (ρ = 0), the rest see nothing (ρ = 1): the
    // exact value is 1/2 for every ρ. Before the contact rule, fast traversal let the lower
    // half through (about 1) and robust traversal stopped every ray at the floor (0).
    let dir = tempfile::tempdir().expect("tempdir");
    let rows: String = (0..100)
        .map(|k| format!("0,0,{},1,0,0\n", -1.0 + 0.02 * f64::from(k)))
        .collect();
    let input = write(dir.path(), "foot.csv", &rows);
    let out = dir.path().join("o.csv");
    let mesh = write(dir.path(), "wall.obj", WALL_ON_FLOOR);
    for rho in ["step", "linear", "sqrt", "exp:4"] {
        for mode in backend_modes() {
            let args = [
                "points",
                s(&mesh),
                "--input",
                s(&input),
                "--out",
                s(&out),
                "--rho",
                rho,
                "--dmax",
                "1",
                "--samples",
                "16x16",
                "--sampler",
                "stratified",
                "-q",
            ];
            ok(&[&args[..], &mode[..]].concat());
            let w = mean(&last_column(&out));
            // Stratified 16 × 16 splits the hemisphere's halves evenly to within its noise
            // (about 0.002 over these points); sqrt's ρ of the floor hits at the spawn offset
            // adds under 0.006.
            assert!((w - 0.5).abs() < 0.01, "ρ {rho} {mode:?}: {w}");
        }
    }
}

#[test]
fn a_wall_foot_vertex_reads_one_half_in_a_bake() {
    // The same crease as a per-vertex bake sees it: the wall's two bottom vertices (the
    // floor's own vertices are its corners, far from the wall).
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "wall.obj", WALL_ON_FLOOR);
    let (ply, csv) = (dir.path().join("w.ply"), dir.path().join("w.csv"));
    for mode in backend_modes() {
        let args = [
            "bake",
            s(&mesh),
            "--per-vertex",
            s(&ply),
            "--csv",
            s(&csv),
            "--rho",
            "step",
            "--dmax",
            "1",
            "--samples",
            "32x32",
            "--sampler",
            "stratified",
            "-q",
        ];
        ok(&[&args[..], &mode[..]].concat());
        let rows = bake_rows(&csv);
        let foot: Vec<f64> = rows
            .iter()
            .filter(|r| r[1] == 0.0 && r[2] == 0.0)
            .map(|r| r[7])
            .collect();
        assert_eq!(foot.len(), 2, "{mode:?}");
        for w in foot {
            assert!((w - 0.5).abs() < 0.02, "{mode:?}: {w}");
        }
    }
}

/// Per-vertex bake of `scene` in `mode`: the mean value at its contact vertices (on the floor,
/// y = the lowest y, with a normal neither vertical nor horizontal-on-a-room-wall: the bottom
/// vertices of objects standing on the floor) and the mean value `points` gives 1e-4 above
/// them with the same normals.
fn contact_means(dir: &Path, scene: &str, samples: &str, mode: &[&str]) -> (usize, f64, f64) {
    let (ply, csv) = (dir.join("v.ply"), dir.join("v.csv"));
    let args = [
        "bake",
        scene,
        "--per-vertex",
        s(&ply),
        "--csv",
        s(&csv),
        "--samples",
        samples,
        "-q",
    ];
    ok(&[&args[..], mode].concat());
    let rows = bake_rows(&csv);
    let lo: Vec<f64> = (1..4)
        .map(|k| rows.iter().map(|r| r[k]).fold(f64::INFINITY, f64::min))
        .collect();
    let hi: Vec<f64> = (1..4)
        .map(|k| rows.iter().map(|r| r[k]).fold(f64::NEG_INFINITY, f64::max))
        .collect();
    let on_room_wall = |r: &[f64; 8]| {
        [1, 3]
            .iter()
            .any(|&k| r[k] == lo[k - 1] || r[k] == hi[k - 1])
    };
    let contact: Vec<&[f64; 8]> = rows
        .iter()
        .filter(|r| r[2] == lo[1] && r[5].abs() < 0.99 && !on_room_wall(r))
        .collect();
    let baked = contact.iter().map(|r| r[7]).sum::<f64>() / contact.len() as f64;
    let lifted: String = contact
        .iter()
        .map(|r| {
            format!(
                "{},{},{},{},{},{}\n",
                r[1],
                r[2] + 1e-4,
                r[3],
                r[4],
                r[5],
                r[6]
            )
        })
        .collect();
    let input = write(dir, "above.csv", &lifted);
    let out = dir.join("above.out.csv");
    let args = [
        "points",
        scene,
        "--input",
        s(&input),
        "--out",
        s(&out),
        "--samples",
        samples,
        "-q",
    ];
    ok(&[&args[..], mode].concat());
    (contact.len(), baked, mean(&last_column(&out)))
}

#[test]
fn the_box_blocks_bottom_vertices_read_what_points_just_above_them_read() {
    // Before the contact rule: 0.90 in fast mode (rays leaked through the floor), 0 in robust
    // mode and on obvhs (every ray stopped at it), against 0.417 just above.
    let dir = tempfile::tempdir().expect("tempdir");
    let mut at = Vec::new();
    for mode in backend_modes() {
        let (n, baked, above) = contact_means(dir.path(), &scene("box.obj"), "16x16", &mode);
        assert_eq!(n, 104, "{mode:?}");
        // Just above, rays into the floor travel up to 1e-4 / cos: ρ = sqrt of that is
        // about 0.01 where the contact gives 0.
        assert!((baked - above).abs() < 0.03, "{mode:?}: {baked} vs {above}");
        at.push(baked);
    }
    let spread = at.iter().fold(0.0f64, |m, &a| m.max((a - at[0]).abs()));
    assert!(spread < 1e-3, "modes disagree: {at:?}");
}

#[test]
fn the_kitchens_contact_vertices_read_what_points_just_above_them_read() {
    // Objects resting on the kitchen floor or against its walls: before the contact rule
    // 0.757 (fast) and 0.722 (robust, obvhs) against 0.252 just above.
    let dir = tempfile::tempdir().expect("tempdir");
    let mut at = Vec::new();
    for mode in [vec![], vec!["--backend", "obvhs"]] {
        let (n, baked, above) = contact_means(dir.path(), &scene("kitchen.obj"), "4x4", &mode);
        assert!(n > 500, "{n} contact vertices");
        assert!((baked - above).abs() < 0.04, "{mode:?}: {baked} vs {above}");
        at.push(baked);
    }
    assert!((at[0] - at[1]).abs() < 1e-3, "backends disagree: {at:?}");
}

/// A 2 × 2 card on y = 0 modelled double-sided, as a quad and its reversed copy, without
/// normals: on the same four vertices or on a copy of them, the copy triangulated along the
/// same diagonal (its triangles the reversed triangles) or the other (the quad's corners
/// listed backwards, which the loader fans from another corner).
fn double_sided_card(shared: bool, same_diagonal: bool) -> String {
    let mut obj = String::from("v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\nf 1 2 3 4\n");
    let k = if shared {
        1
    } else {
        obj.push_str("v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\n");
        5
    };
    let [a, b, c, d] = [k, k + 1, k + 2, k + 3];
    obj.push_str(&if same_diagonal {
        format!("f {a} {c} {b}\nf {a} {d} {c}\n")
    } else {
        format!("f {d} {c} {b} {a}\n")
    });
    obj
}

#[test]
fn a_double_sided_card_reads_one_on_both_sides() {
    // Welded together, the sides' normals cancel at shared vertices (left unbaked, 0) and the
    // sides' areas decide at duplicated ones (half of each copy would take the other's
    // hemisphere): each vertex must get its own side.
    let dir = tempfile::tempdir().expect("tempdir");
    let (ply, csv, out) = (
        dir.path().join("c.ply"),
        dir.path().join("c.csv"),
        dir.path().join("p.csv"),
    );
    let input = write(
        dir.path(),
        "in.csv",
        "0,0,0,0,1,0\n0,0,0,0,-1,0\n0.25,0,0.25,0,1,0\n0.25,0,0.25,0,-1,0\n",
    );
    let common = ["--rho", "step", "--dmax", "1", "--samples", "8x8", "-q"];
    for shared in [true, false] {
        for same_diagonal in [true, false] {
            let case = format!("shared {shared}, same diagonal {same_diagonal}");
            let mesh = write(
                dir.path(),
                "card.obj",
                &double_sided_card(shared, same_diagonal),
            );
            for mode in backend_modes() {
                let bake = ["bake", s(&mesh), "--per-vertex", s(&ply), "--csv", s(&csv)];
                ok(&[&bake[..], &common, &mode].concat());
                let rows = bake_rows(&csv);
                assert_eq!(rows.len(), if shared { 4 } else { 8 }, "{case}");
                for r in &rows {
                    // A copy's vertices face the way its triangles do; a vertex both sides
                    // share takes one side.
                    let ny = match (shared, r[0] < 4.0) {
                        (true, _) => r[5].signum(),
                        (false, front) => {
                            if front {
                                1.0
                            } else {
                                -1.0
                            }
                        }
                    };
                    let v = r[0];
                    assert_eq!([r[4], r[5], r[6]], [0.0, ny, 0.0], "{case}: vertex {v}");
                    assert_eq!(r[7], 1.0, "{case} {mode:?}: vertex {v}");
                }
                let points = ["points", s(&mesh), "--input", s(&input), "--out", s(&out)];
                ok(&[&points[..], &common, &mode].concat());
                assert_eq!(last_column(&out), [1.0; 4], "{case} {mode:?}");
            }
        }
    }
}

#[test]
fn a_double_sided_cards_lightmap_reads_one_on_both_sides() {
    // The front in the left half of the atlas, the back in the right half.
    let obj = "v -1 0 -1\nv -1 0 1\nv 1 0 1\nv 1 0 -1\n\
               vt 0.05 0.05\nvt 0.05 0.95\nvt 0.45 0.95\nvt 0.45 0.05\n\
               vt 0.55 0.05\nvt 0.55 0.95\nvt 0.95 0.95\nvt 0.95 0.05\n\
               f 1/1 2/2 3/3 4/4\nf 4/8 3/7 2/6 1/5\n";
    let dir = tempfile::tempdir().expect("tempdir");
    let mesh = write(dir.path(), "card.obj", obj);
    let exr = dir.path().join("lm.exr");
    for mode in backend_modes() {
        let args = [
            "bake",
            s(&mesh),
            "--lightmap",
            "32",
            "--out",
            s(&exr),
            "--rho",
            "step",
            "--dmax",
            "1",
            "--samples",
            "8x8",
            "-q",
        ];
        ok(&[&args[..], &mode[..]].concat());
        let (w, _, y, a) = read_exr(&exr);
        let covered: Vec<usize> = (0..y.len()).filter(|&i| a[i] > 0.0).collect();
        for half in [0, 1] {
            let n = covered
                .iter()
                .filter(|&&i| (i % w) / (w / 2) == half)
                .count();
            assert!(n > 200, "{mode:?}: {n} texels in half {half}");
        }
        for i in covered {
            assert_eq!(y[i], 1.0, "{mode:?}: texel {i}");
        }
    }
}

/// A closed unit cube (its bottom face too, outward) standing on a 4 × 4 floor: `floor` gives
/// the floor's faces as OBJ lines on vertices 9-12 and, where it duplicates them, 13-16.
fn block_on(floor: &str) -> String {
    let mut obj = String::new();
    for k in 0..8 {
        let (x, y, z) = (k >> 2 & 1, k >> 1 & 1, k & 1);
        obj.push_str(&format!("v {} {y} {}\n", x as f32 - 0.5, z as f32 - 0.5));
    }
    obj.push_str("f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n");
    obj.push_str("v -2 0 -2\nv -2 0 2\nv 2 0 2\nv 2 0 -2\n");
    obj + floor
}

#[test]
fn a_blocks_bottom_vertices_read_the_same_on_a_floor_wound_down_or_doubled() {
    // The block's bottom face lies in the floor's plane, facing the way a floor wound
    // downwards (alone or as a double-sided floor's second face) does: it must not keep that
    // floor from being turned to its free side, or the bottom vertices' rays leave below the
    // floor and read the complement of their value (0.79 for 0.21).
    let up = "f 9 10 11 12\n";
    let floors = [
        ("down", "f 12 11 10 9\n".to_owned()),
        ("doubled", format!("{up}f 12 11 10 9\n")),
        (
            "doubled on copies",
            format!("{up}v -2 0 -2\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nf 16 15 14 13\n"),
        ),
    ];
    let dir = tempfile::tempdir().expect("tempdir");
    let (ply, csv) = (dir.path().join("b.ply"), dir.path().join("b.csv"));
    let bottom = |floor: &str, mode: &[&str]| -> Vec<f64> {
        let mesh = write(dir.path(), "block.obj", &block_on(floor));
        let args = [
            "bake",
            s(&mesh),
            "--per-vertex",
            s(&ply),
            "--csv",
            s(&csv),
            "--rho",
            "step",
            "--dmax",
            "1",
            "--samples",
            "16x16",
            "-q",
        ];
        ok(&[&args[..], mode].concat());
        let rows = bake_rows(&csv);
        let feet: Vec<f64> = rows[..8]
            .iter()
            .filter(|r| r[2] == 0.0)
            .map(|r| r[7])
            .collect();
        assert_eq!(feet.len(), 4);
        feet
    };
    for mode in backend_modes() {
        let want = bottom(up, &mode);
        // Rays into the floor and into the block stop at once: well under a half.
        assert!(
            want.iter().all(|&w| w > 0.05 && w < 0.35),
            "{mode:?}: {want:?}"
        );
        for (name, floor) in &floors {
            assert_eq!(bottom(floor, &mode), want, "{name} {mode:?}");
        }
    }
}

#[test]
fn a_wall_foot_on_a_floors_diagonal_reads_one_half_in_every_mode() {
    // Each point lies on the edge between the floor's two triangles and on a wall's foot, the
    // wall facing either way: rays into the wall stop at once, the rest see nothing. Near the
    // coordinate origin the spawn offset follows the point's small coordinates (at the origin,
    // the scene's floor), below the rounding of the big triangles' tests: a wall standing on
    // the diagonal read 1 in fast mode and 0 robust or on obvhs there, unless the contact
    // raises the offset to its triangles' coordinates.
    let floor = "v -4 0 -4\nv -4 0 4\nv 4 0 4\nv 4 0 -4\nf 1 2 3\nf 1 3 4\n";
    let diagonal = "v -2 0 -2\nv 2 0 2\nv 2 2 2\nv -2 2 -2\n";
    let cases = [
        (
            "v 0.5 0 -1\nv 0.5 0 1\nv 0.5 1 1\nv 0.5 1 -1\n",
            "0.5,0,0.5",
        ),
        ("v 0 0 -2\nv 0 0 2\nv 0 2 2\nv 0 2 -2\n", "0,0,0"),
        (diagonal, "0,0,0"),
        (diagonal, "0.01,0,0.01"),
    ];
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("o.csv");
    for (wall, p) in cases {
        let input = write(dir.path(), "p.csv", &format!("{p},0,1,0\n"));
        for winding in ["f 5 6 7 8\n", "f 8 7 6 5\n"] {
            let mesh = write(dir.path(), "wall.obj", &format!("{floor}{wall}{winding}"));
            for samples in ["16x16", "32x32"] {
                let mut at = Vec::new();
                for mode in backend_modes() {
                    let args = [
                        "points",
                        s(&mesh),
                        "--input",
                        s(&input),
                        "--out",
                        s(&out),
                        "--rho",
                        "step",
                        "--dmax",
                        "1",
                        "--samples",
                        samples,
                        "-q",
                    ];
                    ok(&[&args[..], &mode[..]].concat());
                    at.push(last_column(&out)[0]);
                }
                // A ray into a wall meets its plane about ε from the point, so only rays
                // within a hair of that plane pass its end or top: far under one sample.
                let case = format!("{p} {winding:?} {samples}: {at:?}");
                assert!(at.iter().all(|&w| w == at[0]), "{case}");
                assert!((at[0] - 0.5).abs() < 1.0 / 256.0, "{case}");
            }
        }
    }
}
