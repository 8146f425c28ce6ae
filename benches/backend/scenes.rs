//! The meshes and rays the backend benches trace: the bundled scenes, two generated
//! ~500k-triangle meshes, and ambient-occlusion rays leaving their surfaces.

use std::path::Path;

use glam::Vec3;
use obscurance::geom::RayStream;
use obscurance::internals::testing::surface_rays;
use obscurance::scene::{TriangleMesh, load_mesh};

/// `scenes/NAME`, or `None` (with a note) where it is missing.
pub fn bundled(name: &str) -> Option<TriangleMesh> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    match load_mesh(&path, &Default::default()).map(|l| l.mesh) {
        Ok(mesh) => Some(mesh),
        Err(e) => {
            println!("{name}: skipped ({e})");
            None
        }
    }
}

/// A closed, bumpy sphere: a UV sphere of `n_phi × n_theta` quads with its radius displaced by
/// a sum of sines, so that rays leaving its surface hit it again at all distances.
pub fn bumpy_sphere(n_phi: u32, n_theta: u32) -> TriangleMesh {
    let mut p = Vec::with_capacity(((n_phi + 1) * (n_theta + 1)) as usize);
    for j in 0..=n_theta {
        let theta = std::f32::consts::PI * j as f32 / n_theta as f32;
        for i in 0..=n_phi {
            let phi = std::f32::consts::TAU * i as f32 / n_phi as f32;
            let r = 1.0
                + 0.08 * (7.0 * phi).sin() * (5.0 * theta).sin()
                + 0.03 * (23.0 * phi + 3.0 * theta).cos();
            let (st, ct) = theta.sin_cos();
            p.push(r * Vec3::new(st * phi.cos(), st * phi.sin(), ct));
        }
    }
    let at = |i: u32, j: u32| j * (n_phi + 1) + i;
    let mut tris = Vec::with_capacity((2 * n_phi * n_theta) as usize);
    for j in 0..n_theta {
        for i in 0..n_phi {
            tris.push([at(i, j), at(i, j + 1), at(i + 1, j + 1)]);
            tris.push([at(i, j), at(i + 1, j + 1), at(i + 1, j)]);
        }
    }
    TriangleMesh::new(p, tris, None)
}

/// A city: an `n × n` grid of boxes (12 triangles each) of random heights on a unit
/// footprint, the long, thin triangles of architectural scenes.
pub fn city(n: u32) -> TriangleMesh {
    const FACES: [[u32; 3]; 12] = [
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let mut rng = Xorshift::new(9);
    let mut p = Vec::with_capacity((8 * n * n) as usize);
    let mut tris = Vec::with_capacity((12 * n * n) as usize);
    for j in 0..n {
        for i in 0..n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            let w = 0.8 / n as f32;
            let h = w * (0.2 + 12.0 * rng.next() * rng.next());
            let base = p.len() as u32;
            for k in 0..8 {
                let pick = |bit: u32, d: f32| if k & bit != 0 { d } else { 0.0 };
                p.push(Vec3::new(x + pick(1, w), y + pick(2, w), pick(4, h)));
            }
            tris.extend(FACES.iter().map(|f| f.map(|v| base + v)));
        }
    }
    TriangleMesh::new(p, tris, None)
}

/// A small deterministic generator of floats in `[0, 1)`.
pub struct Xorshift(u64);

impl Xorshift {
    /// The generator for `seed`.
    pub fn new(seed: u64) -> Self {
        Xorshift(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    /// The next float.
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// `points × 16` cosine-distributed rays out to `t_max` from random surface points, leaving
/// from either side of the surface in turn, as the estimator spawns them.
pub fn ao_rays(mesh: &TriangleMesh, points: usize, t_max: f32) -> RayStream {
    surface_rays(mesh, points, 16, t_max, 42)
        .into_iter()
        .collect()
}
