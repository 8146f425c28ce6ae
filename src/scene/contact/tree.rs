//! The contact index's tree: a bounding-box tree over a mesh's triangles in Morton order of
//! their centroids, split where the codes' highest differing bit changes (octree cells, as in
//! a linear BVH), with leaves of at most [`LEAF`] references. Triangles longer than a piece
//! ([`SPLIT_FRACTION`]) are split into several references first (early split clipping), so a
//! wall does not inflate every box above it. `obscurance info` prints its size: 27 bytes per
//! triangle on the kitchen, 65 on the box (whose long wall triangles are split).

use glam::{DVec3, Vec3};
use rayon::prelude::*;

use crate::geom::morton::MortonGrid;
use crate::scene::TriangleMesh;

/// Triangles per leaf of the index.
pub const LEAF: usize = 4;

/// An axis-aligned box in `f32`.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: Vec3,
    hi: Vec3,
}

impl Aabb {
    const EMPTY: Aabb = Aabb {
        lo: Vec3::splat(f32::INFINITY),
        hi: Vec3::splat(f32::NEG_INFINITY),
    };

    fn union(self, o: Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    fn of_triangle(mesh: &TriangleMesh, t: u32) -> Aabb {
        let [a, b, c] = mesh.triangle(t);
        Aabb {
            lo: a.min(b).min(c),
            hi: a.max(b).max(c),
        }
    }

    /// Whether `p` lies within `r` of the box, per axis.
    #[inline(always)]
    fn near32(&self, p: Vec3, r: f32) -> bool {
        p.cmpge(self.lo - r).all() && p.cmple(self.hi + r).all()
    }
}

/// The size of the pieces big triangles are split into, as a fraction of the scene's diagonal.
const SPLIT_FRACTION: f32 = 64.0;

/// The most halvings of one triangle (at most 2^10 pieces).
const MAX_SPLIT_DEPTH: u32 = 10;

/// The most references the tree of a mesh of `triangles` triangles holds: one per triangle,
/// plus as many pieces of split triangles as the mesh has triangles (and at least 2^16). Where
/// the big triangles would split into more, every big triangle is halved fewer times: a file
/// that draws one scene-sized square a million times would otherwise take 2^10 references per
/// triangle, a thousand times the mesh's memory. Splitting only tightens boxes: fewer pieces
/// change which boxes a query visits, never which triangles it returns.
pub(super) fn max_references(triangles: usize) -> usize {
    triangles.saturating_add(triangles.max(1 << 16))
}

/// Marks a leaf in [`Node::b`].
const LEAF_FLAG: u32 = 1 << 31;

/// A node of the tree: an inner node's left child follows it, `b` is its right child; a leaf's
/// triangles are `order[a .. a + (b & !LEAF_FLAG)]`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    a: u32,
    b: u32,
}
/// The bounding-box tree over a mesh's triangles (see the module docs).
#[derive(Clone, Debug)]
pub(super) struct Tree {
    /// Triangle ids in Morton order of their centroids.
    order: Vec<u32>,
    /// The tree, depth first from the root (empty for a mesh without triangles).
    nodes: Vec<Node>,
}

impl Tree {
    /// The index of `mesh`'s triangles.
    pub(super) fn new(mesh: &TriangleMesh) -> Tree {
        let grid = MortonGrid::new(mesh.bounds());
        let piece = mesh.bounds().diagonal() / SPLIT_FRACTION;
        // Most triangles are one reference; the few longer than a piece are split.
        let whole = |t: u32| {
            let b = Aabb::of_triangle(mesh, t);
            (b.hi - b.lo).max_element() <= piece
        };
        let reference = |t: u32, b: Aabb| {
            (
                u64::from(grid.code((b.lo + b.hi) * 0.5)) << 32 | u64::from(t),
                b,
            )
        };
        let mut refs: Vec<(u64, Aabb)> = (0..mesh.num_triangles() as u32)
            .into_par_iter()
            .filter(|&t| whole(t))
            .map(|t| reference(t, Aabb::of_triangle(mesh, t)))
            .collect();
        // The big triangles share what `max_references` leaves after the whole ones: each is
        // halved at most `depth` times, 2^depth pieces.
        let big: Vec<u32> = (0..mesh.num_triangles() as u32)
            .filter(|&t| !whole(t))
            .collect();
        let budget = max_references(mesh.num_triangles()) - refs.len();
        let mut depth = MAX_SPLIT_DEPTH;
        while depth > 0 && big.len() << depth > budget {
            depth -= 1;
        }
        let mut pieces = Vec::new();
        for &t in &big {
            pieces.clear();
            split(&mesh.triangle(t), piece, depth, &mut pieces);
            refs.extend(pieces.iter().map(|&b| reference(t, b)));
        }
        refs.par_sort_unstable_by_key(|r| r.0);
        let codes: Vec<u32> = refs.iter().map(|r| (r.0 >> 32) as u32).collect();
        let boxes: Vec<Aabb> = refs.iter().map(|r| r.1).collect();
        let order: Vec<u32> = refs.into_iter().map(|r| r.0 as u32).collect();
        let mut nodes = Vec::with_capacity(order.len() / 2 + 1);
        if !order.is_empty() {
            build(&boxes, &codes, 0, order.len(), &mut nodes);
        }
        Tree { order, nodes }
    }

    /// Bytes the index holds.
    pub(super) fn memory_bytes(&self) -> usize {
        self.order.len() * 4 + self.nodes.len() * std::mem::size_of::<Node>()
    }

    /// Appends to `out` every triangle of `mesh` (the mesh the index was built over) within `r`
    /// of `p`, in no particular order; a big triangle may appear more than once.
    pub(super) fn near(&self, mesh: &TriangleMesh, p: Vec3, r: f32, out: &mut Vec<u32>) {
        if self.nodes.is_empty() {
            return;
        }
        // Boxes are tested in f32 with the radius widened by a few ulps of the point's
        // coordinates (more than the rounding of `lo - r` for any box that near), triangles in
        // f64.
        let r32 = r + 4.0 * p.abs().max_element().max(r) * f32::EPSILON;
        let (pd, r) = (p.as_dvec3(), f64::from(r));
        // Depth first: the tree is at most 30 Morton bits plus log2(references) deep, and each
        // level leaves at most one pending sibling.
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(i) = stack.pop() {
            let i = i as usize;
            let node = self.nodes[i];
            if !node.bounds.near32(p, r32) {
                continue;
            }
            if node.b & LEAF_FLAG != 0 {
                let (first, count) = (node.a as usize, (node.b & !LEAF_FLAG) as usize);
                for &t in &self.order[first..first + count] {
                    if !Aabb::of_triangle(mesh, t).near32(p, r32) {
                        continue;
                    }
                    let [a, b, c] = mesh.triangle(t).map(Vec3::as_dvec3);
                    if (closest_on_triangle(pd, a, b, c) - pd).length_squared() <= r * r {
                        out.push(t);
                    }
                }
            } else {
                stack.extend([node.b, i as u32 + 1]);
            }
        }
    }
}

/// Appends to `out` boxes that together cover the polygon `poly` (a triangle, or a part of one
/// clipped by axis planes), each at most `piece` long on every axis where `depth` allows: the
/// polygon is halved across the longest axis of its box, as in early split clipping, so a big
/// triangle does not inflate every box above it in the tree. Each box is widened by a few
/// ulps, so rounding in the clipping never leaves part of the triangle uncovered.
fn split(poly: &[Vec3], piece: f32, depth: u32, out: &mut Vec<Aabb>) {
    let bounds = poly.iter().fold(Aabb::EMPTY, |b, &v| Aabb {
        lo: b.lo.min(v),
        hi: b.hi.max(v),
    });
    let extent = bounds.hi - bounds.lo;
    let axis = extent.max_position();
    if depth == 0 || extent[axis] <= piece {
        let pad = 4.0 * f32::EPSILON * bounds.lo.abs().max(bounds.hi.abs());
        out.push(Aabb {
            lo: bounds.lo - pad,
            hi: bounds.hi + pad,
        });
        return;
    }
    let mid = 0.5 * (bounds.lo[axis] + bounds.hi[axis]);
    let (mut below, mut above) = (Vec::with_capacity(8), Vec::with_capacity(8));
    for (k, &a) in poly.iter().enumerate() {
        let b = poly[(k + 1) % poly.len()];
        let (da, db) = (a[axis] - mid, b[axis] - mid);
        if da <= 0.0 {
            below.push(a);
        }
        if da >= 0.0 {
            above.push(a);
        }
        if (da < 0.0 && db > 0.0) || (da > 0.0 && db < 0.0) {
            let mut x = a + (b - a) * (da / (da - db));
            x[axis] = mid;
            below.push(x);
            above.push(x);
        }
    }
    for part in [below, above] {
        if part.len() >= 3 {
            split(&part, piece, depth - 1, out);
        }
    }
}

/// Builds the subtree over `boxes[lo..hi]` (references sorted by their Morton `codes`) at the end of
/// `nodes` and returns its index. Ranges split where their codes' highest differing bit
/// changes (an octree cell's halves), or in the middle where all codes are equal.
fn build(boxes: &[Aabb], codes: &[u32], lo: usize, hi: usize, nodes: &mut Vec<Node>) -> u32 {
    let index = nodes.len();
    nodes.push(Node {
        bounds: Aabb::EMPTY,
        a: 0,
        b: 0,
    });
    if hi - lo <= LEAF {
        let bounds = boxes[lo..hi].iter().fold(Aabb::EMPTY, |b, &o| b.union(o));
        nodes[index] = Node {
            bounds,
            a: lo as u32,
            b: (hi - lo) as u32 | LEAF_FLAG,
        };
        return index as u32;
    }
    let (first, last) = (codes[lo], codes[hi - 1]);
    let split = if first == last {
        (lo + hi) / 2
    } else {
        let bit = 31 - (first ^ last).leading_zeros();
        lo + codes[lo..hi].partition_point(|&c| (c >> bit) & 1 == 0)
    };
    let left = build(boxes, codes, lo, split, nodes) as usize;
    let right = build(boxes, codes, split, hi, nodes);
    nodes[index] = Node {
        bounds: nodes[left].bounds.union(nodes[right as usize].bounds),
        a: 0,
        b: right,
    };
    index as u32
}

/// The point of triangle `abc` closest to `p` (Ericson, "Real-Time Collision Detection", 5.1.5).
fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> DVec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closest_points_on_a_triangle() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let cases = [
            (DVec3::new(0.25, 0.25, 1.0), DVec3::new(0.25, 0.25, 0.0)),
            (DVec3::new(-1.0, -1.0, 0.0), a),
            (DVec3::new(2.0, -0.5, 0.0), b),
            (DVec3::new(0.5, -1.0, 0.5), DVec3::new(0.5, 0.0, 0.0)),
            (DVec3::new(1.0, 1.0, 0.0), DVec3::new(0.5, 0.5, 0.0)),
        ];
        for (p, want) in cases {
            assert!(
                (closest_on_triangle(p, a, b, c) - want).length() < 1e-12,
                "{p}"
            );
        }
    }

    #[test]
    fn near_finds_what_a_scan_finds() {
        // A soup of small triangles from a fixed hash.
        let h = |k: u64| crate::sampling::hash_to_unit2(crate::sampling::hash4(7, k, 0, 0));
        let positions: Vec<Vec3> = (0..9000u64)
            .map(|k| {
                let (c, d) = (h(k / 3), h(k + 100_000));
                Vec3::new(c.x, c.y, h(k / 3 + 50_000).x) + 0.05 * Vec3::new(d.x, d.y, h(k).y)
            })
            .collect();
        let tris = (0..3000).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let mesh = TriangleMesh::new(positions, tris, None);
        let index = Tree::new(&mesh);
        let mut got = Vec::new();
        for k in 0..300u32 {
            let [a, b, _] = mesh.triangle(k * 7);
            let p = a.lerp(b, 0.3) + Vec3::splat(0.001 * (k % 5) as f32);
            let r = 0.02;
            got.clear();
            index.near(&mesh, p, r, &mut got);
            got.sort_unstable();
            got.dedup();
            let want: Vec<u32> = (0..mesh.num_triangles() as u32)
                .filter(|&t| {
                    let [a, b, c] = mesh.triangle(t).map(Vec3::as_dvec3);
                    let q = closest_on_triangle(p.as_dvec3(), a, b, c);
                    (q - p.as_dvec3()).length() <= f64::from(r)
                })
                .collect();
            assert_eq!(got, want, "query {k}");
            assert!(!want.is_empty());
        }
    }

    /// Many scene-sized triangles (a square drawn again and again, and long slivers across
    /// it) split within `max_references`, and queries still find what a scan finds.
    #[test]
    fn big_triangles_split_within_the_reference_budget() {
        let n = 3 * 40_000;
        let positions: Vec<Vec3> = (0..n)
            .map(|k| {
                let t = (k / 3) as f32 / 40_000.0;
                match k % 3 {
                    0 => Vec3::new(0.0, 0.0, t),
                    1 => Vec3::new(1.0, 0.0, t),
                    _ => Vec3::new(t, 1.0, 0.5 * t),
                }
            })
            .collect();
        let tris = (0..40_000).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect();
        let mesh = TriangleMesh::new(positions, tris, None);
        let index = Tree::new(&mesh);
        // Before the budget: 2^10 references for each of the 40,000 triangles.
        assert!(index.order.len() <= max_references(mesh.num_triangles()));
        assert!(
            index.order.len() > mesh.num_triangles(),
            "the triangles are still split"
        );
        let mut got = Vec::new();
        for k in 0..20u32 {
            let p = Vec3::new(0.05 * k as f32, 0.02 * k as f32, 0.3);
            got.clear();
            index.near(&mesh, p, 0.01, &mut got);
            got.sort_unstable();
            got.dedup();
            let want: Vec<u32> = (0..mesh.num_triangles() as u32)
                .filter(|&t| {
                    let [a, b, c] = mesh.triangle(t).map(Vec3::as_dvec3);
                    let q = closest_on_triangle(p.as_dvec3(), a, b, c);
                    (q - p.as_dvec3()).length() <= 0.01
                })
                .collect();
            assert_eq!(got, want, "query {k}");
        }
    }
}
