//! Shirley and Chiu's concentric map, as an area-preserving map of the unit square onto itself:
//! (u1, u2) ↦ (φ/2π, r²) with (r, φ) the concentric disk point. Fed to the polar warps, it
//! keeps the strata of a sample set compact on the disk (and so on the hemisphere): Malley's
//! projection of the concentric disk point is exactly [`super::sample_cosine_hemisphere`] of
//! the mapped point, and the uniform and cone warps take the same mapped point.

use std::f32::consts::FRAC_1_PI;

use glam::Vec2;

use super::{sin_cos_2pi, unit_phi};

/// The largest f32 below 1: the mapped r² stays in [0, 1) as every sampler's points do, so the
/// warps never reach the horizon.
const BELOW_ONE: f32 = 1.0 - f32::EPSILON / 2.0;

/// The concentric map of the unit square onto itself: `u` ↦ (φ/2π, r²) where (r, φ) is
/// Shirley and Chiu's disk point of `u`. Area-preserving (its pdf over the square is 1,
/// [`concentric_square_pdf`]).
#[inline(always)]
pub fn concentric_square(u: Vec2) -> Vec2 {
    let (t, s) = concentric_square_xy(u.x, u.y);
    Vec2::new(t, s)
}

/// [`concentric_square`] on plain floats, without atan and with selects only, so that loops
/// over many samples vectorise. With a = 2u1 − 1 and b = 2u2 − 1: where |a| > |b|, r = a and
/// φ = (π/4)(b/a), else r = b and φ = π/2 − (π/4)(a/b); a negative r turns φ by half a turn;
/// φ/2π is wrapped into [0, 1) and r² kept below 1. The centre (a = b = 0) maps to r = 0.
#[inline(always)]
pub fn concentric_square_xy(u1: f32, u2: f32) -> (f32, f32) {
    let a = 2.0 * u1 - 1.0;
    let b = 2.0 * u2 - 1.0;
    let wide = a.abs() > b.abs();
    let (r, num, den) = if wide { (a, b, a) } else { (b, a, b) };
    // den is 0 only at the centre, where num is 0 too.
    let q = if den == 0.0 { 0.0 } else { num / den };
    let t = if wide { 0.125 * q } else { 0.25 - 0.125 * q };
    let t = if r < 0.0 { t + 0.5 } else { t };
    let t = if t < 0.0 { t + 1.0 } else { t };
    // A tiny negative t rounds to exactly 1 above.
    let t = if t >= 1.0 { 0.0 } else { t };
    (t, (r * r).min(BELOW_ONE))
}

/// Density of [`concentric_square`] over the unit square: 1 (the map preserves area).
#[inline]
pub fn concentric_square_pdf() -> f32 {
    1.0
}

/// The unit-square point that [`concentric_square`] maps to `v` (v.x, the turn, taken modulo 1).
pub fn invert_concentric_square(v: Vec2) -> Vec2 {
    let r = v.y.max(0.0).sqrt();
    let t = v.x.rem_euclid(1.0);
    let octant = 8.0 * t;
    let (a, b) = if !(1.0..7.0).contains(&octant) {
        let t = if octant >= 7.0 { t - 1.0 } else { t };
        (r, r * 8.0 * t)
    } else if octant < 3.0 {
        (r * 8.0 * (0.25 - t), r)
    } else if octant < 5.0 {
        (-r, -r * 8.0 * (t - 0.5))
    } else {
        (-r * 8.0 * (0.75 - t), -r)
    };
    Vec2::new(0.5 * (a + 1.0), 0.5 * (b + 1.0))
}

/// Shirley and Chiu's concentric map of the unit square onto the unit disk: the point at
/// radius √(v.y) and turn v.x for v = [`concentric_square`]`(u)`, in the cosine warp's
/// arithmetic (so its x and y are [`super::sample_cosine_hemisphere`]`(v)`'s bit for bit).
#[inline]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let v = concentric_square(u);
    let r = v.y.sqrt();
    let (s, c) = sin_cos_2pi(v.x);
    Vec2::new(c * r, s * r)
}

/// Density of [`sample_concentric_disk`] per unit area of the disk: 1/π.
#[inline]
pub fn concentric_disk_pdf() -> f32 {
    FRAC_1_PI
}

/// The unit-square point that [`sample_concentric_disk`] maps to `p` (inside the unit disk).
pub fn invert_concentric_disk(p: Vec2) -> Vec2 {
    let turn = unit_phi(p.extend(0.0));
    invert_concentric_square(Vec2::new(turn, p.length_squared().min(1.0)))
}

#[cfg(test)]
mod tests;
