//! [`super::intersect`] and [`super::slabs`] in AVX2 intrinsics.

use std::arch::x86_64::*;

use super::super::collapse::{Node, P, Packet, W};
use crate::geom::Ray;

/// [`super::intersect`] in AVX2: the operations of
/// [`crate::backend::triangle::intersect_edges`], lane by lane, in the same order.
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
