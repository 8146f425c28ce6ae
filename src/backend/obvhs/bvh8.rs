//! The traversal structure the obvhs backend traces: obvhs's binary BVH collapsed into an
//! 8-wide BVH whose nodes hold their children's boxes as structure-of-arrays, and whose leaves
//! hold triangles eight at a time as precomputed Möller–Trumbore data (corner `a`, edges
//! `b - a` and `c - a`). Eight boxes and eight triangles are tested with straight-line
//! arithmetic over `[f32; 8]` lanes, which the compiler turns into SSE pairs in the portable
//! build and into single AVX instructions in the copy of the traversal compiled for AVX2,
//! chosen at run time.
//!
//! The triangle test is, lane by lane, the same sequence of f32 operations as
//! [`crate::backend::intersect_triangle`] (glam's scalar `Vec3` cross and dot products, in the
//! same order), so hits agree exactly with the brute-force reference; no FMA is enabled in the
//! AVX2 copy, and Rust never contracts `a * b + c` on its own.

use glam::Vec3;
use obvhs::bvh2::Bvh2;

use crate::geom::Ray;

/// Children per node.
const W: usize = 8;
/// Triangles per leaf packet.
const P: usize = 8;
/// Marks a child reference as a leaf: bits `COUNT_SHIFT..31` hold its packet count less one,
/// the bits below its first packet.
const LEAF: u32 = 1 << 31;
/// Where a leaf reference's packet count starts.
const COUNT_SHIFT: u32 = 27;
/// Most packets one leaf reference can name.
const MAX_PACKETS: usize = 1 << (31 - COUNT_SHIFT);
/// Mask of a leaf reference's first packet.
const INDEX_MASK: u32 = (1 << COUNT_SHIFT) - 1;

/// A traversal stack entry: child reference and entry distance.
pub(super) type Entry = (u32, f32);

/// An 8-wide node: the children's boxes, and what each child is. Unused slots have empty
/// boxes (`+∞` low, `-∞` high corner), which the slab test never hits.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    /// `bounds[0]` is the low corner and `bounds[1]` the high one, per axis, per child.
    bounds: [[[f32; W]; 3]; 2],
    /// Inner node index or leaf reference (see [`LEAF`]).
    child: [u32; W],
}

/// Eight triangles as (a, e1 = b - a, e2 = c - a) per axis per lane, and their mesh ids
/// (`u32::MAX` for padding lanes, whose zero edges never hit).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
struct Packet {
    a: [[f32; P]; 3],
    e1: [[f32; P]; 3],
    e2: [[f32; P]; 3],
    prim: [u32; P],
}

/// A ray prepared for traversal.
pub(super) struct TraversalRay<'r> {
    /// The caller's ray: triangles are tested against it exactly.
    pub ray: &'r Ray,
    /// Per-axis `1 / dir` without infinities.
    pub inv: [f32; 3],
    /// Lower bound of the box test (`t_min` less the slack).
    pub t_lo: f32,
    /// Upper bound of the box test (`t_max` widened), shrunk as nearer hits are found.
    pub t_hi: f32,
    /// Absolute slack added when widening a hit distance into `t_hi`.
    pub slack: f32,
}

/// A hit: distance, mesh triangle id and barycentrics.
pub(super) type LaneHit = (f32, u32, f32, f32);

/// The instruction set the traversal runs with, chosen once at build time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) enum Isa {
    /// Portable code (SSE2 on x86-64).
    #[default]
    Portable,
    /// The same code compiled for AVX2.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Isa {
    /// The best the running CPU supports.
    pub(super) fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Portable
    }

    /// The name `info` reports.
    pub(super) fn name(self) -> &'static str {
        match self {
            Isa::Portable => {
                if cfg!(target_arch = "x86_64") {
                    "sse2"
                } else {
                    "portable"
                }
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => "avx2",
        }
    }
}

/// The 8-wide BVH and its triangles.
#[derive(Clone, Debug, Default)]
pub(super) struct Bvh8 {
    nodes: Vec<Node>,
    packets: Vec<Packet>,
    /// The root reference (a node or a leaf), `None` for an empty mesh.
    root: Option<u32>,
    /// Levels of nodes below the root (0 for a leaf root).
    depth: usize,
    /// What the traversal runs with.
    pub isa: Isa,
}

impl Bvh8 {
    /// Collapses `bvh` (whose node boxes the caller has already padded) over triangle corners
    /// `triangle(mesh_id)`.
    pub(super) fn from_bvh2(bvh: &Bvh2, triangle: impl Fn(u32) -> [Vec3; 3]) -> Self {
        let mut out = Bvh8 {
            isa: Isa::detect(),
            ..Bvh8::default()
        };
        if !bvh.nodes.is_empty() {
            let mut sizes = vec![0; bvh.nodes.len()];
            subtree_sizes(bvh, 0, &mut sizes);
            let (root, depth) = out.add(bvh, &sizes, 0, &triangle);
            out.root = Some(root);
            out.depth = depth;
        }
        assert!(
            out.packets.len() <= INDEX_MASK as usize + 1,
            "too many triangle packets for a leaf reference"
        );
        out
    }

    /// Bytes held.
    pub(super) fn memory_bytes(&self) -> usize {
        self.nodes.len() * size_of::<Node>() + self.packets.len() * size_of::<Packet>()
    }

    /// Adds obvhs node `index` (and below) and returns its reference and the depth of the
    /// subtree in nodes.
    fn add(
        &mut self,
        bvh: &Bvh2,
        sizes: &[u32],
        index: usize,
        triangle: &impl Fn(u32) -> [Vec3; 3],
    ) -> (u32, usize) {
        let node = &bvh.nodes[index];
        if node.is_leaf() || sizes[index] as usize <= MERGE {
            let mut prims = Vec::new();
            subtree_prims(bvh, index, &mut prims);
            let aabb = *node.aabb();
            return self.add_leaf(&prims, [aabb.min.into(), aabb.max.into()], triangle);
        }
        // Open the largest child until there are eight (or only leaves are left).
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
        let slot = self.push_empty_node();
        let mut depth = 0;
        for (lane, &c) in kids.iter().enumerate() {
            let aabb = *bvh.nodes[c].aabb();
            let (child, d) = self.add(bvh, sizes, c, triangle);
            depth = depth.max(d + 1);
            self.set_child(slot, lane, [aabb.min.into(), aabb.max.into()], child);
        }
        (slot as u32, depth)
    }

    /// Adds a leaf over `prims`, whose (padded) box is `bounds`: one leaf reference, or where
    /// there are too many triangles for one, nodes of leaves that all have `bounds`.
    fn add_leaf(
        &mut self,
        prims: &[u32],
        bounds: [Vec3; 2],
        triangle: &impl Fn(u32) -> [Vec3; 3],
    ) -> (u32, usize) {
        if prims.len() > MAX_PACKETS * P {
            let slot = self.push_empty_node();
            let mut depth = 0;
            let per_child = prims.len().div_ceil(W);
            for (lane, chunk) in prims.chunks(per_child).enumerate() {
                let (child, d) = self.add_leaf(chunk, bounds, triangle);
                depth = depth.max(d + 1);
                self.set_child(slot, lane, bounds, child);
            }
            return (slot as u32, depth);
        }
        let first = self.packets.len() as u32;
        for chunk in prims.chunks(P) {
            let mut packet = Packet {
                a: [[0.0; P]; 3],
                e1: [[0.0; P]; 3],
                e2: [[0.0; P]; 3],
                prim: [u32::MAX; P],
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
            self.packets.push(packet);
        }
        let count = self.packets.len() as u32 - first;
        (LEAF | ((count.max(1) - 1) << COUNT_SHIFT) | first, 0)
    }

    fn push_empty_node(&mut self) -> usize {
        self.nodes.push(Node {
            bounds: [[[f32::INFINITY; W]; 3], [[f32::NEG_INFINITY; W]; 3]],
            child: [0; W],
        });
        self.nodes.len() - 1
    }

    fn set_child(&mut self, slot: usize, lane: usize, bounds: [Vec3; 2], child: u32) {
        let n = &mut self.nodes[slot];
        for (side, corner) in n.bounds.iter_mut().zip(bounds) {
            for (axis, c) in side.iter_mut().zip(corner.to_array()) {
                axis[lane] = c;
            }
        }
        n.child[lane] = child;
    }

    /// A traversal stack deep enough for this tree: each level leaves at most `W - 1`
    /// entries behind. Batches reuse one for all their rays.
    pub(super) fn new_stack(&self) -> Vec<Entry> {
        vec![(0, 0.0); self.stack_len()]
    }

    fn stack_len(&self) -> usize {
        (W - 1) * self.depth + W
    }

    /// Calls `f` with a traversal stack: on the call stack where the tree is shallow enough
    /// (single-ray queries then allocate nothing: `nearest_hit` one ray at a time on the box
    /// ran 7.8 Mrays/s instead of 5.8, 1 thread), else from [`Bvh8::new_stack`].
    pub(super) fn with_stack<R>(&self, f: impl FnOnce(&mut [Entry]) -> R) -> R {
        const ON_CALL_STACK: usize = 128;
        let len = self.stack_len();
        if len <= ON_CALL_STACK {
            f(&mut [(0, 0.0); ON_CALL_STACK][..len])
        } else {
            f(&mut self.new_stack())
        }
    }

    /// Whether anything is hit in `[t_min, t_max]`.
    pub(super) fn occluded(&self, stack: &mut [Entry], ray: &mut TraversalRay<'_>) -> bool {
        match self.isa {
            // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.occluded_avx2(stack, ray) },
            Isa::Portable => self.traverse::<Portable, true>(stack, ray).is_some(),
        }
    }

    /// The hit with the smallest `t`; among equal `t`, the lowest triangle id.
    pub(super) fn nearest(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
    ) -> Option<LaneHit> {
        match self.isa {
            // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.nearest_avx2(stack, ray) },
            Isa::Portable => self.traverse::<Portable, false>(stack, ray),
        }
    }

    /// [`Bvh8::occluded`] of each ray into `out`.
    pub(super) fn occluded_batch(&self, rays: &[Ray], out: &mut [bool]) {
        match self.isa {
            // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.occluded_batch_avx2(rays, out) },
            Isa::Portable => self.occluded_batch_with::<Portable>(rays, out),
        }
    }

    /// The nearest hit distance of each ray into `out` (`∞` for a miss).
    pub(super) fn nearest_batch(&self, rays: &[Ray], out: &mut [f32]) {
        match self.isa {
            // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.nearest_batch_avx2(rays, out) },
            Isa::Portable => self.nearest_batch_with::<Portable>(rays, out),
        }
    }

    #[inline(always)]
    fn occluded_batch_with<K: Kernel>(&self, rays: &[Ray], out: &mut [bool]) {
        let mut stack = self.new_stack();
        for (ray, o) in rays.iter().zip(out) {
            *o = self
                .traverse::<K, true>(&mut stack, &mut super::traversal_ray(ray))
                .is_some();
        }
    }

    #[inline(always)]
    fn nearest_batch_with<K: Kernel>(&self, rays: &[Ray], out: &mut [f32]) {
        let mut stack = self.new_stack();
        for (ray, o) in rays.iter().zip(out) {
            *o = self
                .traverse::<K, false>(&mut stack, &mut super::traversal_ray(ray))
                .map_or(f32::INFINITY, |h| h.0);
        }
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_avx2(&self, stack: &mut [Entry], ray: &mut TraversalRay<'_>) -> bool {
        self.traverse::<Avx2, true>(stack, ray).is_some()
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn nearest_avx2(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
    ) -> Option<LaneHit> {
        self.traverse::<Avx2, false>(stack, ray)
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn occluded_batch_avx2(&self, rays: &[Ray], out: &mut [bool]) {
        self.occluded_batch_with::<Avx2>(rays, out);
    }

    /// # Safety
    /// The CPU must have AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn nearest_batch_avx2(&self, rays: &[Ray], out: &mut [f32]) {
        self.nearest_batch_with::<Avx2>(rays, out);
    }

    /// Visits the leaves the ray's box test reaches. For the nearest hit, nearest child first,
    /// shrinking `ray.t_hi` as hits are found. With `ANY`, returns the first hit found, taking
    /// children in the order they were collapsed rather than nearest first: AO rays leave a
    /// surface, so the nearest box is often the one around their origin, which rarely
    /// occludes them (`trace_bench`-style round-robin, 1 thread, occlusion Mrays/s: kitchen
    /// 4.14 unordered against 3.12 nearest first, 3.35 with only the nearest of three or more
    /// taken first; box 10.4 against 9.6; ordering the lanes by box area instead gained
    /// nothing). `stack` comes from [`Bvh8::new_stack`].
    #[inline(always)]
    fn traverse<K: Kernel, const ANY: bool>(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
    ) -> Option<LaneHit> {
        let mut cur = self.root?;
        let o = ray.ray.origin.to_array();
        let inv = ray.inv;
        let near = inv.map(|i| usize::from(i < 0.0));
        let mut best: Option<LaneHit> = None;
        let mut len = 0;
        loop {
            // Descend through inner nodes, following the nearest hit child.
            while cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                let (t0, mask) = K::slabs(node, &o, &inv, &near, ray.t_lo, ray.t_hi);
                if mask == 0 {
                    break;
                }
                let a = mask.trailing_zeros() as usize;
                let rest = mask & (mask - 1);
                if rest == 0 {
                    cur = node.child[a];
                    continue;
                }
                let b = rest.trailing_zeros() as usize;
                let rest = rest & (rest - 1);
                if rest == 0 {
                    let (near_k, far_k) = if ANY || t0[a] <= t0[b] {
                        (a, b)
                    } else {
                        (b, a)
                    };
                    stack[len] = (node.child[far_k], t0[far_k]);
                    len += 1;
                    cur = node.child[near_k];
                    continue;
                }
                if ANY {
                    // Three or more, for any hit: push them all in lane order, take the last.
                    let mut m = mask;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        stack[len] = (node.child[l], t0[l]);
                        len += 1;
                    }
                    len -= 1;
                    cur = stack[len].0;
                    continue;
                }
                // Three or more: push them all, farthest deepest, and take the nearest.
                let base = len;
                let mut m = mask;
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    m &= m - 1;
                    let entry = (node.child[l], t0[l]);
                    let mut at = len;
                    while at > base && stack[at - 1].1 < entry.1 {
                        stack[at] = stack[at - 1];
                        at -= 1;
                    }
                    stack[at] = entry;
                    len += 1;
                }
                len -= 1;
                cur = stack[len].0;
            }
            if cur & LEAF != 0 {
                let first = (cur & INDEX_MASK) as usize;
                let count = ((cur & !LEAF) >> COUNT_SHIFT) as usize + 1;
                for p in &self.packets[first..first + count] {
                    let (mask, t, b1, b2) = K::intersect(ray.ray, p);
                    if mask == 0 {
                        continue;
                    }
                    if ANY {
                        let l = mask.trailing_zeros() as usize;
                        return Some((t[l], p.prim[l], b1[l], b2[l]));
                    }
                    let mut m = mask;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        let (t, prim) = (t[l], p.prim[l]);
                        if best.is_none_or(|(bt, bp, _, _)| t < bt || (t == bt && prim < bp)) {
                            best = Some((t, prim, b1[l], b2[l]));
                            ray.t_hi = ray.t_hi.min(super::widen(t, ray.slack));
                        }
                    }
                }
            }
            // Pop the nearest entry still in reach.
            loop {
                if len == 0 {
                    return best;
                }
                len -= 1;
                let (r, t_enter) = stack[len];
                if t_enter <= ray.t_hi {
                    cur = r;
                    break;
                }
            }
        }
    }
}

/// Subtrees of at most this many triangles become one leaf (a packet tests eight triangles for
/// the cost of one box test). On the kitchen: 25.6k nodes instead of 33.2k, 37.7 MB instead
/// of 42.1, nearest 2.01 Mrays/s against 1.91, occlusion 2.85 against 2.42 (two runs of
/// `trace_bench`, 1 thread); the box unchanged at 8.0-8.2 and 9.0-9.2.
const MERGE: usize = 8;

/// Fills `sizes[i]` with the number of triangles under obvhs node `i`, for `index` and below.
fn subtree_sizes(bvh: &Bvh2, index: usize, sizes: &mut [u32]) -> u32 {
    let node = &bvh.nodes[index];
    sizes[index] = if node.is_leaf() {
        node.prim_count
    } else {
        let first = node.first_index as usize;
        subtree_sizes(bvh, first, sizes) + subtree_sizes(bvh, first + 1, sizes)
    };
    sizes[index]
}

/// Appends the triangles under obvhs node `index` to `prims`.
fn subtree_prims(bvh: &Bvh2, index: usize, prims: &mut Vec<u32>) {
    let node = &bvh.nodes[index];
    if node.is_leaf() {
        let first = node.first_index as usize;
        prims.extend(&bvh.primitive_indices[first..first + node.prim_count as usize]);
    } else {
        subtree_prims(bvh, node.first_index as usize, prims);
        subtree_prims(bvh, node.first_index as usize + 1, prims);
    }
}

/// The node and triangle tests, in a portable and an AVX2 version; the traversal is generic
/// over them.
trait Kernel {
    /// The slab test of a node's eight boxes: the entry distances, and a bit per hit child.
    fn slabs(
        node: &Node,
        o: &[f32; 3],
        inv: &[f32; 3],
        near: &[usize; 3],
        t_lo: f32,
        t_hi: f32,
    ) -> ([f32; W], u32);

    /// The triangle test of a packet: a bit per hit lane, and every lane's `t`, `b1`, `b2`.
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]);
}

/// Straight-line code over arrays, left to the compiler to vectorise.
struct Portable;

impl Kernel for Portable {
    #[inline(always)]
    fn slabs(
        node: &Node,
        o: &[f32; 3],
        inv: &[f32; 3],
        near: &[usize; 3],
        t_lo: f32,
        t_hi: f32,
    ) -> ([f32; W], u32) {
        slabs(node, o, inv, near, t_lo, t_hi)
    }

    #[inline(always)]
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
        intersect(ray, p)
    }
}

/// AVX2 intrinsics; only used where the CPU has them.
#[cfg(target_arch = "x86_64")]
struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Kernel for Avx2 {
    #[inline(always)]
    fn slabs(
        node: &Node,
        o: &[f32; 3],
        inv: &[f32; 3],
        near: &[usize; 3],
        t_lo: f32,
        t_hi: f32,
    ) -> ([f32; W], u32) {
        // SAFETY: `Avx2` is only used by the traversals compiled for AVX2, which run only
        // where the CPU has it.
        unsafe { avx2::slabs(node, o, inv, near, t_lo, t_hi) }
    }

    #[inline(always)]
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
        // SAFETY: as for `slabs`.
        unsafe { avx2::intersect(ray, p) }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::{Node, P, Packet, W};
    use crate::geom::Ray;

    /// [`super::intersect`] in AVX2: the same operations, lane by lane, in the same order.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
        // SAFETY: the loads read eight f32s from `[f32; 8]` arrays, the stores write as many
        // into them; AVX2 is there.
        unsafe {
            let ld = |v: &[f32; P]| _mm256_loadu_ps(v.as_ptr());
            let (add, sub, mul) = (_mm256_add_ps, _mm256_sub_ps, _mm256_mul_ps);
            let (dx, dy, dz) = (
                _mm256_set1_ps(ray.dir.x),
                _mm256_set1_ps(ray.dir.y),
                _mm256_set1_ps(ray.dir.z),
            );
            let (e1x, e1y, e1z) = (ld(&p.e1[0]), ld(&p.e1[1]), ld(&p.e1[2]));
            let (e2x, e2y, e2z) = (ld(&p.e2[0]), ld(&p.e2[1]), ld(&p.e2[2]));
            // pvec = dir × e2
            let px = sub(mul(dy, e2z), mul(e2y, dz));
            let py = sub(mul(dz, e2x), mul(e2z, dx));
            let pz = sub(mul(dx, e2y), mul(e2x, dy));
            let det = add(add(mul(e1x, px), mul(e1y, py)), mul(e1z, pz));
            let inv = _mm256_div_ps(_mm256_set1_ps(1.0), det);
            let tx = sub(_mm256_set1_ps(ray.origin.x), ld(&p.a[0]));
            let ty = sub(_mm256_set1_ps(ray.origin.y), ld(&p.a[1]));
            let tz = sub(_mm256_set1_ps(ray.origin.z), ld(&p.a[2]));
            let b1 = mul(add(add(mul(tx, px), mul(ty, py)), mul(tz, pz)), inv);
            // qvec = tvec × e1
            let qx = sub(mul(ty, e1z), mul(e1y, tz));
            let qy = sub(mul(tz, e1x), mul(e1z, tx));
            let qz = sub(mul(tx, e1y), mul(e1x, ty));
            let b2 = mul(add(add(mul(dx, qx), mul(dy, qy)), mul(dz, qz)), inv);
            let t = mul(add(add(mul(e2x, qx), mul(e2y, qy)), mul(e2z, qz)), inv);
            // The scalar test's comparisons, with its NaN behaviour: `!=` is unordered
            // (true for NaN), the others ordered (false for NaN).
            let zero = _mm256_setzero_ps();
            let one = _mm256_set1_ps(1.0);
            let abs = _mm256_andnot_ps(_mm256_set1_ps(-0.0), det);
            let ok = _mm256_and_ps(
                _mm256_cmp_ps::<_CMP_NEQ_UQ>(det, zero),
                _mm256_cmp_ps::<_CMP_LT_OQ>(abs, _mm256_set1_ps(f32::INFINITY)),
            );
            let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LE_OQ>(zero, b1));
            let ok = _mm256_and_ps(ok, _mm256_cmp_ps::<_CMP_LE_OQ>(b1, one));
            let reject = _mm256_or_ps(
                _mm256_cmp_ps::<_CMP_LT_OQ>(b2, zero),
                _mm256_cmp_ps::<_CMP_GT_OQ>(add(b1, b2), one),
            );
            let ok = _mm256_andnot_ps(reject, ok);
            let ok = _mm256_and_ps(
                ok,
                _mm256_cmp_ps::<_CMP_GE_OQ>(t, _mm256_set1_ps(ray.t_min)),
            );
            let ok = _mm256_and_ps(
                ok,
                _mm256_cmp_ps::<_CMP_LE_OQ>(t, _mm256_set1_ps(ray.t_max)),
            );
            let mask = _mm256_movemask_ps(ok) as u32;
            let (mut ts, mut b1s, mut b2s) = ([0.0; P], [0.0; P], [0.0; P]);
            if mask != 0 {
                _mm256_storeu_ps(ts.as_mut_ptr(), t);
                _mm256_storeu_ps(b1s.as_mut_ptr(), b1);
                _mm256_storeu_ps(b2s.as_mut_ptr(), b2);
            }
            (mask, ts, b1s, b2s)
        }
    }

    /// [`super::slabs`] in AVX2.
    ///
    /// # Safety
    /// The CPU must have AVX2.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(super) unsafe fn slabs(
        node: &Node,
        o: &[f32; 3],
        inv: &[f32; 3],
        near: &[usize; 3],
        t_lo: f32,
        t_hi: f32,
    ) -> ([f32; W], u32) {
        let b = &node.bounds;
        // SAFETY: the loads read eight f32s from `[f32; 8]` arrays; AVX2 is there.
        unsafe {
            let axis = |a: usize, near: usize| {
                let lo = _mm256_loadu_ps(b[near][a].as_ptr());
                let hi = _mm256_loadu_ps(b[1 - near][a].as_ptr());
                let (o, i) = (_mm256_set1_ps(o[a]), _mm256_set1_ps(inv[a]));
                (
                    _mm256_mul_ps(_mm256_sub_ps(lo, o), i),
                    _mm256_mul_ps(_mm256_sub_ps(hi, o), i),
                )
            };
            let (nx, fx) = axis(0, near[0]);
            let (ny, fy) = axis(1, near[1]);
            let (nz, fz) = axis(2, near[2]);
            let tn = _mm256_max_ps(
                _mm256_max_ps(nx, ny),
                _mm256_max_ps(nz, _mm256_set1_ps(t_lo)),
            );
            let tf = _mm256_min_ps(
                _mm256_min_ps(fx, fy),
                _mm256_min_ps(fz, _mm256_set1_ps(t_hi)),
            );
            let mask = _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(tn, tf)) as u32;
            let mut t0 = [0.0; W];
            _mm256_storeu_ps(t0.as_mut_ptr(), tn);
            (t0, mask)
        }
    }
}

/// The slab test of a node's eight boxes: the entry distances, and a bit per hit child.
#[inline(always)]
fn slabs(
    node: &Node,
    o: &[f32; 3],
    inv: &[f32; 3],
    near: &[usize; 3],
    t_lo: f32,
    t_hi: f32,
) -> ([f32; W], u32) {
    let b = &node.bounds;
    let (lx, ly, lz) = (&b[near[0]][0], &b[near[1]][1], &b[near[2]][2]);
    let (hx, hy, hz) = (&b[1 - near[0]][0], &b[1 - near[1]][1], &b[1 - near[2]][2]);
    let mut t0 = [0.0; W];
    let mut hit = [false; W];
    for l in 0..W {
        let nx = (lx[l] - o[0]) * inv[0];
        let ny = (ly[l] - o[1]) * inv[1];
        let nz = (lz[l] - o[2]) * inv[2];
        let fx = (hx[l] - o[0]) * inv[0];
        let fy = (hy[l] - o[1]) * inv[1];
        let fz = (hz[l] - o[2]) * inv[2];
        let tn = max(max(nx, ny), max(nz, t_lo));
        let tf = min(min(fx, fy), min(fz, t_hi));
        t0[l] = tn;
        hit[l] = tn <= tf;
    }
    let mut mask = 0u32;
    for (l, &h) in hit.iter().enumerate() {
        mask |= u32::from(h) << l;
    }
    (t0, mask)
}

/// [`crate::backend::intersect_triangle`] on eight triangles at once: the same f32 operations
/// per lane, with its early exits turned into one acceptance mask (bit per lane) at the end.
#[inline(always)]
fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
    let (d, o) = (ray.dir, ray.origin);
    let mut t = [0.0; P];
    let mut b1 = [0.0; P];
    let mut b2 = [0.0; P];
    let mut ok = [false; P];
    for l in 0..P {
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
    let mut mask = 0u32;
    for (l, &ok) in ok.iter().enumerate() {
        mask |= u32::from(ok) << l;
    }
    (mask, t, b1, b2)
}

/// `a.max(b)` for the slab test, as one `maxps` lane: without `f32::max`'s NaN handling, which
/// the test never needs (its operands are never NaN: `inv` is finite and non-zero, and box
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use obvhs::aabb::Aabb;
    use obvhs::bvh2::node::Bvh2Node;

    use super::*;
    use crate::backend::brute::BruteForceBackend;
    use crate::backend::brute::tests::{random_rays, random_soup};
    use crate::backend::{BackendConfig, RayBackend};

    /// An obvhs leaf of 300 triangles, too many for one leaf reference, becomes a node of
    /// leaves, and every instruction set still agrees with brute force.
    #[test]
    fn an_oversized_leaf_is_split_and_agrees_with_brute_force() {
        let mesh = random_soup(300, 11, 1.0);
        let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for t in 0..300 {
            for p in mesh.triangle(t) {
                (min, max) = (min.min(p), max.max(p));
            }
        }
        let mut node = Bvh2Node::new(
            Aabb {
                min: min.into(),
                max: max.into(),
            },
            300,
            0,
        );
        super::super::pad_node(&mut node);
        let bvh2 = Bvh2 {
            nodes: vec![node],
            primitive_indices: (0..300).collect(),
            ..Bvh2::default()
        };
        let mut bvh = Bvh8::from_bvh2(&bvh2, |t| mesh.triangle(t));
        assert_eq!((bvh.nodes.len(), bvh.depth), (1, 1));
        let mesh = Arc::new(mesh);
        let brute = BruteForceBackend::new(mesh, &BackendConfig::default()).unwrap();
        let rays = random_rays(1000, 3, 1.0);
        let mut isas = vec![Isa::Portable];
        if Isa::detect() != Isa::Portable {
            isas.push(Isa::detect());
        }
        for isa in isas {
            bvh.isa = isa;
            let (mut near, mut occ) = (vec![0.0; rays.len()], vec![false; rays.len()]);
            bvh.nearest_batch(&rays, &mut near);
            bvh.occluded_batch(&rays, &mut occ);
            let mut hits = 0;
            for (i, ray) in rays.iter().enumerate() {
                let expected = brute.nearest_hit(ray);
                let got = bvh.with_stack(|s| bvh.nearest(s, &mut super::super::traversal_ray(ray)));
                assert_eq!(
                    expected.map(|h| (h.t, h.prim_id, h.b1, h.b2)),
                    got,
                    "ray {i}, {isa:?}"
                );
                assert_eq!(expected.map_or(f32::INFINITY, |h| h.t), near[i]);
                assert_eq!(brute.occluded(ray), occ[i], "ray {i}, {isa:?}");
                hits += usize::from(expected.is_some());
            }
            assert!(hits > 100, "{hits} hits");
        }
    }
}
