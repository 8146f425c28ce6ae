//! Chart growing: triangles joined across shared edges while the chart stays within a cone of
//! normals.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use glam::DVec3;

use crate::scene::TriangleMesh;

/// Each triangle's neighbours across its three edges (`u32::MAX` where none): edges whose
/// welded end points (equal coordinates) are shared by exactly two triangles.
pub(crate) fn adjacency(mesh: &TriangleMesh) -> Vec<[u32; 3]> {
    let nv = mesh.num_vertices();
    // Welded ids: vertices sorted by their coordinates' bits, equal coordinates one id.
    let key = |v: u32| {
        let p = mesh.vertex(v);
        [p.x, p.y, p.z].map(|c| if c == 0.0 { 0 } else { c.to_bits() })
    };
    let mut order: Vec<u32> = (0..nv as u32).collect();
    order.sort_by_key(|&v| (key(v), v));
    let mut weld = vec![0u32; nv];
    for (i, &v) in order.iter().enumerate() {
        weld[v as usize] = match i {
            0 => v,
            _ if key(order[i - 1]) == key(v) => weld[order[i - 1] as usize],
            _ => v,
        };
    }
    let mut edges: Vec<(u32, u32, u32, u8)> = Vec::with_capacity(mesh.num_triangles() * 3);
    for (t, tri) in mesh.indices().iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (weld[tri[e] as usize], weld[tri[(e + 1) % 3] as usize]);
            edges.push((a.min(b), a.max(b), t as u32, e as u8));
        }
    }
    edges.sort_unstable();
    let mut adj = vec![[u32::MAX; 3]; mesh.num_triangles()];
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && (edges[j].0, edges[j].1) == (edges[i].0, edges[i].1) {
            j += 1;
        }
        if j - i == 2 && edges[i].2 != edges[i + 1].2 {
            let (s, t) = (edges[i], edges[i + 1]);
            adj[s.2 as usize][s.3 as usize] = t.2;
            adj[t.2 as usize][t.3 as usize] = s.2;
        }
        i = j;
    }
    adj
}

/// Twice the area vector of triangle `t` (its normal times twice its area), in f64.
pub(crate) fn area_vector(mesh: &TriangleMesh, t: u32) -> DVec3 {
    let [a, b, c] = mesh.triangle(t).map(|p| p.as_dvec3());
    (b - a).cross(c - a)
}

/// The triangles of each chart, ascending, charts in order of their lowest triangle. A chart
/// grows from its lowest unassigned triangle, neighbours best aligned with the chart's mean
/// normal first, taking a neighbour while every face's unit normal has a cosine of at least
/// `min_cos` with the mean normal the chart would have.
pub(crate) fn grow_charts(mesh: &TriangleMesh, min_cos: f64) -> Vec<Vec<u32>> {
    let nt = mesh.num_triangles();
    let adj = adjacency(mesh);
    let normal = |t: u32| mesh.face_normal(t).as_dvec3();
    let mut chart = vec![u32::MAX; nt];
    let mut charts = Vec::new();
    for seed in 0..nt as u32 {
        if chart[seed as usize] != u32::MAX {
            continue;
        }
        let id = charts.len() as u32;
        let mut cone = Cone::new(normal(seed), area_vector(mesh, seed));
        let mut faces = vec![seed];
        chart[seed as usize] = id;
        let mut heap = BinaryHeap::new();
        let push = |heap: &mut BinaryHeap<_>, t: u32, cone: &Cone, chart: &[u32]| {
            for &n in &adj[t as usize] {
                if n != u32::MAX && chart[n as usize] == u32::MAX {
                    let key = (cone.axis().dot(normal(n)) * 1e9) as i64;
                    heap.push((key, Reverse(n)));
                }
            }
        };
        push(&mut heap, seed, &cone, &chart);
        while let Some((_, Reverse(t))) = heap.pop() {
            if chart[t as usize] != u32::MAX {
                continue;
            }
            if !cone.try_add(normal(t), area_vector(mesh, t), &faces, &normal, min_cos) {
                continue;
            }
            chart[t as usize] = id;
            faces.push(t);
            push(&mut heap, t, &cone, &chart);
        }
        faces.sort_unstable();
        charts.push(faces);
    }
    charts
}

/// A chart's normals: the summed area vector, and a bound on the faces' angles to its axis.
struct Cone {
    sum: DVec3,
    /// The axis the faces were last all checked against, and their least cosine to it.
    checked_axis: DVec3,
    checked_min_cos: f64,
}

impl Cone {
    fn new(n: DVec3, area: DVec3) -> Self {
        Cone {
            sum: area,
            checked_axis: n,
            checked_min_cos: 1.0,
        }
    }

    fn axis(&self) -> DVec3 {
        self.sum.normalize_or_zero()
    }

    /// Adds face `n` (unit normal) with area vector `area` if every face of the chart, `n`
    /// included, then lies within the cone; the faces are rescanned only when the bound from
    /// the last scan plus the axis's drift since cannot show it.
    fn try_add(
        &mut self,
        n: DVec3,
        area: DVec3,
        faces: &[u32],
        normal: &impl Fn(u32) -> DVec3,
        min_cos: f64,
    ) -> bool {
        let axis = (self.sum + area).normalize_or_zero();
        if axis == DVec3::ZERO || axis.dot(n) < min_cos {
            return false;
        }
        let drift = axis.dot(self.checked_axis).clamp(-1.0, 1.0).acos();
        let worst = self.checked_min_cos.clamp(-1.0, 1.0).acos() + drift;
        if worst > min_cos.clamp(-1.0, 1.0).acos() {
            let least = faces
                .iter()
                .map(|&f| axis.dot(normal(f)))
                .fold(axis.dot(n), f64::min);
            if least < min_cos {
                return false;
            }
            self.checked_axis = axis;
            self.checked_min_cos = least;
        } else {
            self.checked_min_cos = self.checked_min_cos.min(self.checked_axis.dot(n));
        }
        self.sum += area;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn cube() -> TriangleMesh {
        crate::internals::testing::boxes(&[(Vec3::ZERO, Vec3::ONE)])
    }

    #[test]
    fn a_closed_cube_has_every_edge_shared_and_six_flat_charts() {
        let mesh = cube();
        assert!(adjacency(&mesh).iter().flatten().all(|&n| n != u32::MAX));
        let charts = grow_charts(&mesh, 0.5);
        assert_eq!(charts.len(), 6);
        assert!(charts.iter().all(|c| c.len() == 2));
    }
}
