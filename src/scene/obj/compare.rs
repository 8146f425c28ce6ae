//! The reader against tobj 4 (the reader the project used before, a dev-dependency): on
//! generated files, the same vertices in the same order, the same triangles, normals and
//! texture coordinates, so that the meshes of existing scenes are unchanged.

use glam::{Vec2, Vec3};

use super::{build, parse};

/// Positions, triangles, normals and texture coordinates.
type Mesh = (
    Vec<Vec3>,
    Vec<[u32; 3]>,
    Option<Vec<Vec3>>,
    Option<Vec<Vec2>>,
);

/// The mesh tobj 4 builds (`triangulate`, `single_index`), assembled as this reader's
/// predecessor did: models in order, each model's normals kept only where it has one per
/// vertex, texture coordinates likewise.
fn tobj_mesh(text: &str) -> Mesh {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .expect("tobj loads");
    let (mut positions, mut normals, mut uvs, mut triangles) = (vec![], vec![], vec![], vec![]);
    let (mut all_normals, mut all_uvs) = (true, true);
    for m in models.iter().map(|m| &m.mesh) {
        let base = positions.len() as u32;
        let count = m.positions.len() / 3;
        positions.extend(m.positions.chunks_exact(3).map(Vec3::from_slice));
        all_normals &= m.normals.len() == m.positions.len();
        normals.extend(m.normals.chunks_exact(3).map(Vec3::from_slice));
        all_uvs &= m.texcoords.len() / 2 == count && !m.texcoords.is_empty();
        uvs.extend(m.texcoords.chunks_exact(2).map(Vec2::from_slice));
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    (
        positions,
        triangles,
        all_normals.then_some(normals),
        all_uvs.then_some(uvs),
    )
}

/// A random OBJ of objects and groups, triangles over earlier vertices and convex polygons
/// (3 to 9 corners, in random planes) over their own, every corner shape, absolute and
/// relative indices, corners shared between faces; it ends with a face (tobj drops the
/// texture coordinates of a file whose last group is empty).
fn random_obj(seed: u64) -> String {
    let mut state = seed | 1;
    let mut next = move |n: u64| {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state % n
    };
    let mut text = String::new();
    let (mut nv, mut nt, mut nn) = (0u64, 0u64, 0u64);
    let shape = next(5);
    let faces = 1 + next(12);
    for f in 0..faces {
        if next(4) == 0 {
            text += if next(2) == 0 {
                "o part\n"
            } else {
                "g group a\n"
            };
        }
        for _ in 0..next(3) {
            text += &format!("vt {} {}\n", next(100) as f32 / 7.0, next(100) as f32 / 9.0);
            nt += 1;
            text += &format!("vn {} {} 1\n", next(3) as f32 - 1.0, next(5) as f32 / 4.0);
            nn += 1;
        }
        let n = if f == 0 || next(3) == 0 {
            3 + next(7)
        } else {
            3
        };
        let mut ids = Vec::new();
        if n == 3 && nv >= 3 && next(2) == 0 {
            ids.extend((0..3).map(|_| 1 + next(nv)));
        } else {
            let (c, r) = (
                Vec3::new(next(9) as f32, next(9) as f32, next(9) as f32),
                1.0 + next(4) as f32,
            );
            let axis = Vec3::new(next(7) as f32 - 3.0, next(7) as f32 - 3.0, 1.0).normalize();
            let u = axis.any_orthonormal_vector();
            let v = axis.cross(u);
            for k in 0..n {
                let t = k as f32 * std::f32::consts::TAU / n as f32;
                let p = c + r * (t.cos() * u + t.sin() * v);
                text += &format!("v {:.5} {:.5} {:.5}\n", p.x, p.y, p.z);
                nv += 1;
                ids.push(nv);
            }
        }
        text += "f";
        for id in ids {
            let rel = next(3) == 0;
            let idx = |i: u64, count: u64| {
                if rel {
                    format!("-{}", count + 1 - i)
                } else {
                    i.to_string()
                }
            };
            let (t, m) = (1 + next(nt.max(1)), 1 + next(nn.max(1)));
            let corner = match (shape, next(4)) {
                (0, _) | (4, 0) => idx(id, nv),
                (1, _) | (4, 1) if nt > 0 => format!("{}/{}", idx(id, nv), idx(t, nt)),
                (2, _) | (4, 2) if nn > 0 => format!("{}//{}", idx(id, nv), idx(m, nn)),
                (3, _) | (4, 3) if nt > 0 && nn > 0 => {
                    format!("{}/{}/{}", idx(id, nv), idx(t, nt), idx(m, nn))
                }
                _ => idx(id, nv),
            };
            text += " ";
            text += &corner;
        }
        text += "\n";
    }
    text
}

proptest::proptest! {
    #[test]
    fn the_mesh_is_the_one_tobj_made(seed in proptest::prelude::any::<u64>()) {
        let text = random_obj(seed);
        let (positions, triangles, normals, uvs) = tobj_mesh(&text);
        let parsed = parse::parse(text.as_bytes()).expect("parses");
        let built = build(&parsed).expect("builds");
        proptest::prop_assert_eq!(&built.positions, &positions, "{}", text);
        proptest::prop_assert_eq!(&built.triangles, &triangles, "{}", text);
        proptest::prop_assert_eq!(&built.normals, &normals, "{}", text);
        proptest::prop_assert_eq!(&built.uvs, &uvs, "{}", text);
    }
}
