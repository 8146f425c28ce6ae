//! The 4-wide traversal the obvhs backend traced before [`super::bvh8`], kept for
//! `trace_bench` to measure against: obvhs's binary BVH collapsed into a
//! 4-wide BVH whose nodes hold their children's boxes as structure-of-arrays, and whose leaves
//! hold triangles four at a time as precomputed Möller–Trumbore data (corner `a`, edges
//! `b - a` and `c - a`). Four boxes and four triangles are tested with straight-line
//! arithmetic over `[f32; 4]` lanes that the compiler turns into SSE (or wider) instructions
//! on any x86-64, without CPU-specific code.
//!
//! The triangle test is, lane by lane, the same sequence of f32 operations as
//! [`crate::backend::intersect_triangle`] (glam's scalar `Vec3` cross and dot products, in the
//! same order), so hits agree exactly with the brute-force reference.

use glam::Vec3;
use obvhs::bvh2::Bvh2;

use super::bvh8::TraversalRay;
use crate::geom::Ray;

/// Children and triangles per node and per leaf packet.
const W: usize = 4;
/// Marks a child reference as a leaf (the low bits index its first triangle packet).
const LEAF: u32 = 1 << 31;
/// An absent child.
const EMPTY: u32 = u32::MAX;

/// A traversal stack entry: child reference, leaf packet count, entry distance.
pub(super) type Entry = (u32, u32, f32);

/// A 4-wide node: the children's boxes, and what each child is.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// `bounds[0]` is the low corner and `bounds[1]` the high one, per axis, per child.
    bounds: [[[f32; W]; 3]; 2],
    /// Inner node index, `LEAF | first packet`, or `EMPTY`.
    child: [u32; W],
    /// A leaf's number of triangle packets (0 for an inner node).
    packets: [u32; W],
}

/// Four triangles as (a, e1 = b - a, e2 = c - a) per axis per lane, and their mesh ids
/// (`u32::MAX` for padding lanes, whose zero edges never hit).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Tri4 {
    a: [[f32; W]; 3],
    e1: [[f32; W]; 3],
    e2: [[f32; W]; 3],
    prim: [u32; W],
}

/// The 4-wide BVH and its triangles.
#[derive(Clone, Debug, Default)]
pub(super) struct Bvh4 {
    nodes: Vec<Node>,
    tris: Vec<Tri4>,
    /// The root reference: a node, a leaf or `EMPTY`.
    root: (u32, u32),
    /// Levels of nodes below the root (0 for a leaf root).
    depth: usize,
}

/// A hit: distance, mesh triangle id and barycentrics.
pub(super) type LaneHit = (f32, u32, f32, f32);

impl Bvh4 {
    /// Collapses `bvh` (whose node boxes the caller has already padded) over triangle corners
    /// `triangle(mesh_id)`.
    pub(super) fn from_bvh2(bvh: &Bvh2, triangle: impl Fn(u32) -> [Vec3; 3]) -> Self {
        let mut out = Bvh4 {
            root: (EMPTY, 0),
            ..Bvh4::default()
        };
        if !bvh.nodes.is_empty() {
            (out.root, out.depth) = out.add(bvh, 0, &triangle);
        }
        out
    }

    /// Bytes held.
    pub(super) fn memory_bytes(&self) -> usize {
        self.nodes.len() * size_of::<Node>() + self.tris.len() * size_of::<Tri4>()
    }

    /// Adds obvhs node `index` (and below) and returns its reference and packet count, and the
    /// depth of the subtree in nodes.
    fn add(
        &mut self,
        bvh: &Bvh2,
        index: usize,
        triangle: &impl Fn(u32) -> [Vec3; 3],
    ) -> ((u32, u32), usize) {
        let node = &bvh.nodes[index];
        if node.is_leaf() {
            let first = self.tris.len() as u32;
            let prims = &bvh.primitive_indices
                [node.first_index as usize..(node.first_index + node.prim_count) as usize];
            for chunk in prims.chunks(W) {
                let mut packet = Tri4 {
                    a: [[0.0; W]; 3],
                    e1: [[0.0; W]; 3],
                    e2: [[0.0; W]; 3],
                    prim: [u32::MAX; W],
                };
                for (lane, &prim) in chunk.iter().enumerate() {
                    let [a, b, c] = triangle(prim);
                    let (e1, e2) = (b - a, c - a);
                    for axis in 0..3 {
                        packet.a[axis][lane] = a[axis];
                        packet.e1[axis][lane] = e1[axis];
                        packet.e2[axis][lane] = e2[axis];
                    }
                    packet.prim[lane] = prim;
                }
                self.tris.push(packet);
            }
            return ((LEAF | first, self.tris.len() as u32 - first), 0);
        }
        // Open the largest child until there are four (or only leaves are left).
        let mut kids = vec![node.first_index as usize, node.first_index as usize + 1];
        while kids.len() < W {
            let Some((k, _)) = kids
                .iter()
                .enumerate()
                .filter(|&(_, &c)| !bvh.nodes[c].is_leaf())
                .map(|(k, &c)| (k, bvh.nodes[c].aabb().half_area()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            let c = kids.swap_remove(k);
            let first = bvh.nodes[c].first_index as usize;
            kids.extend([first, first + 1]);
        }
        let slot = self.nodes.len();
        self.nodes.push(Node {
            bounds: [[[f32::INFINITY; W]; 3], [[f32::NEG_INFINITY; W]; 3]],
            child: [EMPTY; W],
            packets: [0; W],
        });
        let mut depth = 0;
        for (lane, &c) in kids.iter().enumerate() {
            let aabb = *bvh.nodes[c].aabb();
            let ((child, packets), d) = self.add(bvh, c, triangle);
            depth = depth.max(d + 1);
            let n = &mut self.nodes[slot];
            for axis in 0..3 {
                n.bounds[0][axis][lane] = aabb.min[axis];
                n.bounds[1][axis][lane] = aabb.max[axis];
            }
            n.child[lane] = child;
            n.packets[lane] = packets;
        }
        ((slot as u32, 0), depth)
    }

    /// A traversal stack deep enough for this tree: each level leaves at most `W - 1`
    /// entries behind. Batches reuse one for all their rays.
    pub(super) fn new_stack(&self) -> Vec<Entry> {
        vec![(0, 0, 0.0); (W - 1) * self.depth + W]
    }

    /// Visits the leaves the ray's box test reaches, nearest child first, calling `leaf` with
    /// the ray and each leaf's packets; `leaf` may shrink `ray.t_hi` and returns `false` to
    /// stop. `stack` comes from [`Bvh4::new_stack`].
    #[inline(always)]
    fn traverse(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
        mut leaf: impl FnMut(&mut TraversalRay<'_>, &[Tri4]) -> bool,
    ) {
        if self.root.0 == EMPTY {
            return;
        }
        let o = ray.ray.origin.to_array();
        let near = ray.inv.map(|i| usize::from(i < 0.0));
        stack[0] = (self.root.0, self.root.1, ray.t_lo);
        let mut len = 1;
        while len > 0 {
            len -= 1;
            let (r, packets, t_enter) = stack[len];
            if t_enter > ray.t_hi {
                continue;
            }
            if r & LEAF != 0 {
                let first = (r & !LEAF) as usize;
                if !leaf(ray, &self.tris[first..first + packets as usize]) {
                    return;
                }
                continue;
            }
            let node = &self.nodes[r as usize];
            let mut t0 = [ray.t_lo; W];
            let mut t1 = [ray.t_hi; W];
            for axis in 0..3 {
                let lo = &node.bounds[near[axis]][axis];
                let hi = &node.bounds[1 - near[axis]][axis];
                for l in 0..W {
                    t0[l] = max((lo[l] - o[axis]) * ray.inv[axis], t0[l]);
                    t1[l] = min((hi[l] - o[axis]) * ray.inv[axis], t1[l]);
                }
            }
            // Push the hit children farthest first, so the nearest is popped next.
            let base = len;
            for l in 0..W {
                if t0[l] <= t1[l] && node.child[l] != EMPTY {
                    let entry = (node.child[l], node.packets[l], t0[l]);
                    let mut at = len;
                    while at > base && stack[at - 1].2 < entry.2 {
                        stack[at] = stack[at - 1];
                        at -= 1;
                    }
                    stack[at] = entry;
                    len += 1;
                }
            }
        }
    }

    /// Whether anything is hit in `[t_min, t_max]`.
    pub(super) fn occluded(&self, stack: &mut [Entry], ray: &mut TraversalRay<'_>) -> bool {
        let mut hit = false;
        self.traverse(stack, ray, |ray, packets| {
            hit = packets
                .iter()
                .any(|p| intersect4(ray.ray, p).iter().any(Option::is_some));
            !hit
        });
        hit
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    pub(super) fn nearest(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
    ) -> Option<LaneHit> {
        let mut best: Option<LaneHit> = None;
        self.traverse(stack, ray, |ray, packets| {
            for p in packets {
                for (lane, h) in intersect4(ray.ray, p).into_iter().enumerate() {
                    let Some((t, b1, b2)) = h else { continue };
                    let prim = p.prim[lane];
                    if best.is_none_or(|(bt, bp, _, _)| t < bt || (t == bt && prim < bp)) {
                        best = Some((t, prim, b1, b2));
                        ray.t_hi = ray.t_hi.min(super::widen(t, ray.slack));
                    }
                }
            }
            true
        });
        best
    }
}

/// [`crate::backend::intersect_triangle`] on four triangles at once: the same f32 operations
/// per lane, with its early exits turned into one acceptance mask at the end.
#[inline(always)]
fn intersect4(ray: &Ray, p: &Tri4) -> [Option<(f32, f32, f32)>; W] {
    let (d, o) = (ray.dir, ray.origin);
    let mut out = [None; W];
    let mut t = [0.0; W];
    let mut b1 = [0.0; W];
    let mut b2 = [0.0; W];
    let mut ok = [false; W];
    for l in 0..W {
        let (e1x, e1y, e1z) = (p.e1[0][l], p.e1[1][l], p.e1[2][l]);
        let (e2x, e2y, e2z) = (p.e2[0][l], p.e2[1][l], p.e2[2][l]);
        // pvec = dir × e2
        let px = d.y * e2z - e2y * d.z;
        let py = d.z * e2x - e2z * d.x;
        let pz = d.x * e2y - e2x * d.y;
        let det = (e1x * px) + (e1y * py) + (e1z * pz);
        let inv = 1.0 / det;
        let (tx, ty, tz) = (o.x - p.a[0][l], o.y - p.a[1][l], o.z - p.a[2][l]);
        b1[l] = ((tx * px) + (ty * py) + (tz * pz)) * inv;
        // qvec = tvec × e1
        let qx = ty * e1z - e1y * tz;
        let qy = tz * e1x - e1z * tx;
        let qz = tx * e1y - e1x * ty;
        b2[l] = ((d.x * qx) + (d.y * qy) + (d.z * qz)) * inv;
        t[l] = ((e2x * qx) + (e2y * qy) + (e2z * qz)) * inv;
        // Non-short-circuit `&` so the lanes' tests vectorise; `abs() < ∞` is `is_finite`.
        ok[l] = (det != 0.0)
            & (det.abs() < f32::INFINITY)
            & (0.0 <= b1[l])
            & (b1[l] <= 1.0)
            & !((b2[l] < 0.0) | (b1[l] + b2[l] > 1.0))
            & (t[l] >= ray.t_min)
            & (t[l] <= ray.t_max);
    }
    for l in 0..W {
        if ok[l] {
            out[l] = Some((t[l], b1[l], b2[l]));
        }
    }
    out
}

/// `a.max(b)` for the slab test, as one `maxss`: without `f32::max`'s NaN handling, which the
/// test never needs (its operands are never NaN: `inv` is finite and non-zero, and box
/// coordinates are finite or, in an empty slot, ±∞).
#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// `a.min(b)` for the slab test; see [`max`].
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}
