//! Small analytic meshes for the tests.

use std::collections::HashMap;

use glam::Vec3;

use obscurance::scene::TriangleMesh;

/// A square in the plane z = centre.z, centred at `centre`, of half-size `half`, facing -z
/// and +z alike (backends hit both sides).
pub fn quad(centre: Vec3, half: f32) -> TriangleMesh {
    let p = [
        centre + Vec3::new(-half, -half, 0.0),
        centre + Vec3::new(half, -half, 0.0),
        centre + Vec3::new(half, half, 0.0),
        centre + Vec3::new(-half, half, 0.0),
    ];
    TriangleMesh::new(p.to_vec(), vec![[0, 1, 2], [0, 2, 3]], None)
}

/// An icosphere of radius `r` about the origin, subdivided `level` times (20·4^level
/// triangles), vertices exactly on the sphere, normals outward.
pub fn icosphere(r: f32, level: u32) -> TriangleMesh {
    let t = (1.0 + 5.0f32.sqrt()) / 2.0;
    let mut verts: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level {
        let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
        let mut mid = |a: u32, b: u32, verts: &mut Vec<Vec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                verts.push(((verts[a as usize] + verts[b as usize]) * 0.5).normalize());
                verts.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = mid(a, b, &mut verts);
            let bc = mid(b, c, &mut verts);
            let ca = mid(c, a, &mut verts);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    let verts = verts.into_iter().map(|v| v * r).collect();
    TriangleMesh::new(verts, faces, None)
}
