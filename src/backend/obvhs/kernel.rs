//! The node and triangle tests the traversal is generic over: a portable version, straight-line
//! code over `[f32; 8]` lanes that the compiler vectorises, and an AVX2 version in intrinsics
//! for CPUs that have it. Both give the same bits: the triangle test is, lane by lane, the
//! shared [`intersect_edges`], and no FMA is enabled (Rust never contracts `a * b + c` on its
//! own).

use glam::Vec3;

use super::collapse::{Node, P, Packet, W};
use crate::backend::triangle::intersect_edges;
use crate::geom::Ray;

#[cfg(target_arch = "x86_64")]
mod avx2;

/// The node and triangle tests, in a portable and an AVX2 version; the traversal is generic
/// over them.
pub(super) trait Kernel {
    /// A ray's origin, reciprocal direction and lower bound in the form [`Kernel::slabs`]
    /// takes them, made once per ray.
    type Prepared;

    /// The per-ray constants of the slab test: origin `o`, per-axis `inv = 1 / dir`, and the
    /// lower bound `t_lo`.
    fn prepare(o: &[f32; 3], inv: &[f32; 3], t_lo: f32) -> Self::Prepared;

    /// The slab test of a node's eight boxes against a ray prepared by [`Kernel::prepare`], up
    /// to `t_hi`: the entry distances, and a bit per hit child.
    fn slabs(node: &Node, ray: &Self::Prepared, t_hi: f32) -> ([f32; W], u32);

    /// The triangle test of a packet: a bit per hit lane, and every lane's `t`, `b1`, `b2`.
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]);
}

/// A ray's slab-test constants for the portable kernel.
pub(super) struct PortableRay {
    o: [f32; 3],
    inv: [f32; 3],
    /// Per axis, which side of a box (0 low, 1 high) the ray enters through.
    near: [usize; 3],
    t_lo: f32,
}

/// Straight-line code over arrays, left to the compiler to vectorise.
pub(super) struct Portable;

impl Kernel for Portable {
    type Prepared = PortableRay;

    #[inline(always)]
    fn prepare(o: &[f32; 3], inv: &[f32; 3], t_lo: f32) -> PortableRay {
        PortableRay {
            o: *o,
            inv: *inv,
            near: inv.map(|i| usize::from(i < 0.0)),
            t_lo,
        }
    }

    #[inline(always)]
    fn slabs(node: &Node, ray: &PortableRay, t_hi: f32) -> ([f32; W], u32) {
        slabs(node, &ray.o, &ray.inv, &ray.near, ray.t_lo, t_hi)
    }

    #[inline(always)]
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
        intersect(ray, p)
    }
}

/// AVX2 intrinsics; only used where the CPU has them.
#[cfg(target_arch = "x86_64")]
pub(super) struct Avx2;

#[cfg(target_arch = "x86_64")]
impl Kernel for Avx2 {
    type Prepared = avx2::Avx2Ray;

    #[inline(always)]
    fn prepare(o: &[f32; 3], inv: &[f32; 3], t_lo: f32) -> avx2::Avx2Ray {
        // SAFETY: `Avx2` is only used by the traversals compiled for AVX2, which run only
        // where the CPU has it.
        unsafe { avx2::prepare(o, inv, t_lo) }
    }

    #[inline(always)]
    fn slabs(node: &Node, ray: &avx2::Avx2Ray, t_hi: f32) -> ([f32; W], u32) {
        // SAFETY: as for `prepare`.
        unsafe { avx2::slabs(node, ray, t_hi) }
    }

    #[inline(always)]
    fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
        // SAFETY: as for `slabs`.
        unsafe { avx2::intersect(ray, p) }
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

/// [`intersect_edges`] on eight triangles at once, with a bit per hit lane.
#[inline(always)]
pub(super) fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
    let mut t = [0.0; P];
    let mut b1 = [0.0; P];
    let mut b2 = [0.0; P];
    let mut mask = 0u32;
    for l in 0..P {
        let lane = |v: &[[f32; P]; 3]| Vec3::new(v[0][l], v[1][l], v[2][l]);
        let hit;
        (hit, t[l], b1[l], b2[l]) = intersect_edges(ray, lane(&p.a), lane(&p.e1), lane(&p.e2));
        mask |= u32::from(hit) << l;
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

/// The AVX2 triangle test, for the test that it matches [`intersect`].
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx2")]
pub(super) unsafe fn avx2_intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
    // SAFETY: the caller guarantees AVX2.
    unsafe { avx2::intersect(ray, p) }
}
