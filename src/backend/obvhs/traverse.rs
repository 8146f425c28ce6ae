//! Traversal of the 8-wide BVH, nearest child first for the nearest hit and in collapse order
//! for occlusion, generic over the [`Kernel`] that tests a node's boxes and a leaf's
//! triangles. Triangles are tested against the caller's ray exactly; the boxes only prune, with
//! bounds widened by a few ulps so that rounding never culls a triangle the exact test hits.

use super::collapse::{Bvh8, COUNT_SHIFT, INDEX_MASK, LEAF, P, W};
use super::isa::Isa;
#[cfg(target_arch = "x86_64")]
use super::kernel::Avx2;
use super::kernel::{Kernel, Portable};
use glam::{Vec3, Vec3A};

use crate::geom::{Ray, RaySlice};

/// Relative slack (2^-20, 8 f32 ulps) by which node boxes are grown and `tmax` widened.
pub(super) const SLACK_REL: f32 = 1.0 / 1_048_576.0;

/// Entries of the traversal stack kept on the call stack where the tree is shallow enough.
const ON_CALL_STACK: usize = 128;

/// A traversal stack entry: child reference and entry distance.
pub(super) type Entry = (u32, f32);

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

/// `t` plus a few ulps of itself and `slack`: the bound the box test prunes with.
fn widen(t: f32, slack: f32) -> f32 {
    t + t.abs() * SLACK_REL + slack
}

/// `1 / d` per axis, with zero and tiny components mapped to `±f32::MAX` rather than infinity
/// (so the slab test never computes `0 * ∞`) and without clamping `|d| < ε` to `1 / ε`,
/// which would shrink the slabs of nearly axis-parallel rays. In one vector division.
#[inline(always)]
fn safe_recip(d: Vec3) -> [f32; 3] {
    let d = Vec3A::from(d);
    let r = Vec3A::ONE / d;
    Vec3A::select(r.is_finite_mask(), r, Vec3A::splat(f32::MAX).copysign(d)).to_array()
}

/// `ray` prepared for traversal: the box test accepts from a little before `t_min` to a
/// widened `t_max`, with the absolute slack for [`widen`] a few ulps of the origin's
/// coordinates, the scale of the rounding error in a computed distance.
pub(super) fn traversal_ray(ray: &Ray) -> TraversalRay<'_> {
    let slack = ray.origin.abs().max_element() * SLACK_REL + f32::MIN_POSITIVE;
    TraversalRay {
        ray,
        inv: safe_recip(ray.dir),
        t_lo: ray.t_min - ray.t_min.abs() * SLACK_REL - slack,
        t_hi: widen(ray.t_max, slack),
        slack,
    }
}

/// The three traversal entry points over the AVX2 kernels (occlusion, nearest hit, stream),
/// compiled with `target_feature(enable = $features)` for a CPU that has `$needs`.
#[cfg(target_arch = "x86_64")]
macro_rules! compiled_for {
    ($features:literal, $needs:literal, $occluded:ident, $nearest:ident, $stream:ident) => {
        /// # Safety
        #[doc = concat!("The CPU must have ", $needs, ".")]
        #[target_feature(enable = $features)]
        unsafe fn $occluded(&self, stack: &mut [Entry], ray: &mut TraversalRay<'_>) -> bool {
            self.traverse::<Avx2, true>(stack, ray).is_some()
        }

        /// # Safety
        #[doc = concat!("The CPU must have ", $needs, ".")]
        #[target_feature(enable = $features)]
        unsafe fn $nearest(
            &self,
            stack: &mut [Entry],
            ray: &mut TraversalRay<'_>,
        ) -> Option<LaneHit> {
            self.traverse::<Avx2, false>(stack, ray)
        }

        /// # Safety
        #[doc = concat!("The CPU must have ", $needs, ".")]
        #[target_feature(enable = $features)]
        unsafe fn $stream<const ANY: bool>(
            &self,
            rays: RaySlice<'_>,
            put: impl FnMut(usize, Option<LaneHit>),
        ) {
            self.stream_with::<Avx2, ANY>(rays, put);
        }
    };
}

impl Bvh8 {
    /// A traversal stack deep enough for this tree: each level leaves at most `W - 1`
    /// entries behind. Streams reuse one for all their rays.
    pub(super) fn new_stack(&self) -> Vec<Entry> {
        vec![(0, 0.0); self.stack_len()]
    }

    fn stack_len(&self) -> usize {
        (W - 1) * self.depth + W
    }

    /// Calls `f` with a traversal stack: on the call stack where the tree is shallow enough
    /// (so that single-ray queries allocate nothing), else from [`Bvh8::new_stack`].
    pub(super) fn with_stack<R>(&self, f: impl FnOnce(&mut [Entry]) -> R) -> R {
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
            // SAFETY: `Isa::Avx512` is only chosen where the CPU has AVX-512 F, VL and DQ.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.occluded_avx512(stack, ray) },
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
            // SAFETY: `Isa::Avx512` is only chosen where the CPU has AVX-512 F, VL and DQ.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.nearest_avx512(stack, ray) },
            Isa::Portable => self.traverse::<Portable, false>(stack, ray),
        }
    }

    /// For each ray `i` of `rays`, calls `put(i, hit)` with its first hit found (`ANY`) or its
    /// nearest hit, reusing one traversal stack.
    pub(super) fn stream<const ANY: bool>(
        &self,
        rays: RaySlice<'_>,
        put: impl FnMut(usize, Option<LaneHit>),
    ) {
        match self.isa {
            // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => unsafe { self.stream_avx2::<ANY>(rays, put) },
            // SAFETY: `Isa::Avx512` is only chosen where the CPU has AVX-512 F, VL and DQ.
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => unsafe { self.stream_avx512::<ANY>(rays, put) },
            Isa::Portable => self.stream_with::<Portable, ANY>(rays, put),
        }
    }

    /// The stream loop. No closure may come between it and the `target_feature` function
    /// that calls it: a closure is compiled without the caller's features, and the AVX2
    /// kernels would then not inline.
    #[inline(always)]
    fn stream_with<K: Kernel, const ANY: bool>(
        &self,
        rays: RaySlice<'_>,
        mut put: impl FnMut(usize, Option<LaneHit>),
    ) {
        let mut local = [(0, 0.0); ON_CALL_STACK];
        let mut heap: Vec<Entry>;
        let stack = if self.stack_len() <= ON_CALL_STACK {
            &mut local[..self.stack_len()]
        } else {
            heap = self.new_stack();
            &mut heap[..]
        };
        let n = rays.len();
        let [ox, oy, oz] = [rays.ox, rays.oy, rays.oz].map(|c| &c[..n]);
        let [dx, dy, dz] = [rays.dx, rays.dy, rays.dz].map(|c| &c[..n]);
        let t_max = &rays.t_max[..n];
        for i in 0..n {
            let ray = Ray::new(
                Vec3::new(ox[i], oy[i], oz[i]),
                Vec3::new(dx[i], dy[i], dz[i]),
                t_max[i],
            );
            put(i, self.traverse::<K, ANY>(stack, &mut traversal_ray(&ray)));
        }
    }

    #[cfg(target_arch = "x86_64")]
    compiled_for!("avx2", "AVX2", occluded_avx2, nearest_avx2, stream_avx2);
    #[cfg(target_arch = "x86_64")]
    compiled_for!(
        "avx2,avx512f,avx512vl,avx512dq",
        "AVX2 and AVX-512 F, VL and DQ",
        occluded_avx512,
        nearest_avx512,
        stream_avx512
    );

    /// Visits the leaves the ray's box test reaches. For the nearest hit, nearest child first,
    /// shrinking `ray.t_hi` as hits are found. With `ANY`, returns the first hit found, taking
    /// children in the order they were collapsed rather than nearest first: AO rays leave a
    /// surface, so the nearest box is often the one around their origin, which rarely
    /// occludes them (the measurements are under "obvhs occlusion order" in
    /// `benches/RESULTS.md`). `stack` comes from [`Bvh8::new_stack`].
    #[inline(always)]
    fn traverse<K: Kernel, const ANY: bool>(
        &self,
        stack: &mut [Entry],
        ray: &mut TraversalRay<'_>,
    ) -> Option<LaneHit> {
        let mut cur = self.root?;
        let prepared = K::prepare(&ray.ray.origin.to_array(), &ray.inv, ray.t_lo);
        let mut best: Option<LaneHit> = None;
        let mut len = 0;
        loop {
            // Descend through inner nodes, following the nearest hit child.
            while cur & LEAF == 0 {
                let node = &self.nodes[cur as usize];
                let (t0, mask) = K::slabs(node, &prepared, ray.t_hi);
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
                for (k, p) in self.packets[first..first + count].iter().enumerate() {
                    let (mut mask, t, b1, b2) = K::intersect(ray.ray, p);
                    if mask == 0 {
                        continue;
                    }
                    if let Some(normals) = &self.back_normals {
                        mask &= !back_sides(&normals[first + k], ray.ray.dir);
                        if mask == 0 {
                            continue;
                        }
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
                            ray.t_hi = ray.t_hi.min(widen(t, ray.slack));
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

/// A bit per lane of `n` (a packet's face normals) whose triangle `dir` meets from behind.
#[inline(always)]
fn back_sides(n: &[[f32; P]; 3], dir: glam::Vec3) -> u32 {
    let mut mask = 0;
    for (l, ((&x, &y), &z)) in n[0].iter().zip(&n[1]).zip(&n[2]).enumerate() {
        let normal = glam::Vec3::new(x, y, z);
        mask |= u32::from(crate::backend::triangle::is_back_side(normal, dir)) << l;
    }
    mask
}
