//! [`super::intersect`] and [`super::slabs`] in AVX2 intrinsics.

use std::arch::x86_64::*;

use super::super::collapse::{Node, P, Packet, W};
use crate::geom::Ray;

/// [`super::intersect`] in AVX2: the operations of
/// [`crate::backend::triangle::intersect_edges`], lane by lane, in the same order.
///
/// # Safety
/// The CPU must have AVX2, and the caller must be compiled for it (so that this inlines).
#[inline(always)]
pub(super) unsafe fn intersect(ray: &Ray, p: &Packet) -> (u32, [f32; P], [f32; P], [f32; P]) {
    // SAFETY: the loads read eight f32s from `[f32; 8]` arrays, the stores write as many
    // into them; AVX2 is there.
    unsafe {
        // A macro rather than a closure, which would be compiled without AVX2.
        macro_rules! ld {
            ($v:expr) => {
                _mm256_loadu_ps($v.as_ptr())
            };
        }
        use {_mm256_add_ps as add, _mm256_mul_ps as mul, _mm256_sub_ps as sub};
        let (dx, dy, dz) = (
            _mm256_set1_ps(ray.dir.x),
            _mm256_set1_ps(ray.dir.y),
            _mm256_set1_ps(ray.dir.z),
        );
        let (e1x, e1y, e1z) = (ld!(&p.e1[0]), ld!(&p.e1[1]), ld!(&p.e1[2]));
        let (e2x, e2y, e2z) = (ld!(&p.e2[0]), ld!(&p.e2[1]), ld!(&p.e2[2]));
        // pvec = dir × e2
        let px = sub(mul(dy, e2z), mul(e2y, dz));
        let py = sub(mul(dz, e2x), mul(e2z, dx));
        let pz = sub(mul(dx, e2y), mul(e2x, dy));
        let det = add(add(mul(e1x, px), mul(e1y, py)), mul(e1z, pz));
        let inv = _mm256_div_ps(_mm256_set1_ps(1.0), det);
        let tx = sub(_mm256_set1_ps(ray.origin.x), ld!(&p.a[0]));
        let ty = sub(_mm256_set1_ps(ray.origin.y), ld!(&p.a[1]));
        let tz = sub(_mm256_set1_ps(ray.origin.z), ld!(&p.a[2]));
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

/// A ray's slab-test constants, broadcast to every lane once per ray, with the byte offsets
/// in a [`Node`] of the box planes the ray enters and leaves through on each axis.
pub(in super::super) struct Avx2Ray {
    o: [__m256; 3],
    inv: [__m256; 3],
    near: [usize; 3],
    far: [usize; 3],
    t_lo: __m256,
}

/// Offset in a [`Node`] of `bounds[side][axis]`.
const fn plane(side: usize, axis: usize) -> usize {
    side * size_of::<[[f32; W]; 3]>() + axis * size_of::<[f32; W]>()
}

/// The [`Avx2Ray`] of origin `o`, reciprocal direction `inv` and lower bound `t_lo`.
///
/// # Safety
/// The CPU must have AVX2, and the caller must be compiled for it (so that this inlines).
#[inline(always)]
pub(super) unsafe fn prepare(o: &[f32; 3], inv: &[f32; 3], t_lo: f32) -> Avx2Ray {
    let [nx, ny, nz] = [0, 1, 2].map(|a| usize::from(inv[a] < 0.0));
    // SAFETY: AVX2 is there. (No closure: it would be compiled without AVX2.)
    unsafe {
        Avx2Ray {
            o: [
                _mm256_set1_ps(o[0]),
                _mm256_set1_ps(o[1]),
                _mm256_set1_ps(o[2]),
            ],
            inv: [
                _mm256_set1_ps(inv[0]),
                _mm256_set1_ps(inv[1]),
                _mm256_set1_ps(inv[2]),
            ],
            near: [plane(nx, 0), plane(ny, 1), plane(nz, 2)],
            far: [plane(1 - nx, 0), plane(1 - ny, 1), plane(1 - nz, 2)],
            t_lo: _mm256_set1_ps(t_lo),
        }
    }
}

/// [`super::slabs`] in AVX2, for a ray made by [`prepare`].
///
/// # Safety
/// The CPU must have AVX2, and the caller must be compiled for it (so that this inlines).
#[inline(always)]
pub(super) unsafe fn slabs(node: &Node, ray: &Avx2Ray, t_hi: f32) -> ([f32; W], u32) {
    let base = (node as *const Node).cast::<u8>();
    // SAFETY: every offset is that of one `[f32; 8]` plane of `node.bounds`, 32-byte aligned
    // in a 64-byte aligned node, so each load reads eight f32s of the node; AVX2 is there.
    // (A macro rather than a closure, which would be compiled without AVX2.)
    unsafe {
        macro_rules! dist {
            ($side:ident, $a:literal) => {
                _mm256_mul_ps(
                    _mm256_sub_ps(
                        _mm256_load_ps(base.add(ray.$side[$a]).cast::<f32>()),
                        ray.o[$a],
                    ),
                    ray.inv[$a],
                )
            };
        }
        let (nx, fx) = (dist!(near, 0), dist!(far, 0));
        let (ny, fy) = (dist!(near, 1), dist!(far, 1));
        let (nz, fz) = (dist!(near, 2), dist!(far, 2));
        let tn = _mm256_max_ps(_mm256_max_ps(nx, ny), _mm256_max_ps(nz, ray.t_lo));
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
