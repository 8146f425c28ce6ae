//! Warps from the unit square to the hemisphere around +z, in triples: sample, pdf, inverse;
//! and the concentric map of the square onto itself that may come before them
//! ([`concentric_square`]).

mod concentric;

pub use concentric::{
    concentric_disk_pdf, concentric_square, concentric_square_pdf, concentric_square_xy,
    invert_concentric_disk, invert_concentric_square, sample_concentric_disk,
};

use std::f32::consts::{FRAC_1_PI, PI, TAU};

use glam::{Vec2, Vec3};

/// The paper's cosine-weighted direction: φ = 2π u.x, θ = asin √u.y (so sin²θ = u.y and
/// cos θ = √(1 − u.y)).
#[inline(always)]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let (x, y, z) = cosine_hemisphere_xyz(u.x, u.y);
    Vec3::new(x, y, z)
}

/// [`sample_cosine_hemisphere`] on plain floats: straight-line arithmetic without calls or
/// branches, so that loops over many samples vectorise (the estimator's batch kernel runs it
/// lane by lane and gets the same bits as the scalar warp).
#[inline(always)]
pub fn cosine_hemisphere_xyz(u1: f32, u2: f32) -> (f32, f32, f32) {
    let sin_theta = u2.sqrt();
    let cos_theta = (1.0 - u2).max(0.0).sqrt();
    let (s, c) = sin_cos_2pi(u1);
    (c * sin_theta, s * sin_theta, cos_theta)
}

/// `(sin 2πu, cos 2πu)` for `|u| < 2^20`, to within 2 f32 ulps of 1 (absolute error below
/// 2.5e-7; tested against f64), branch-free so that it vectorises. The angle is reduced
/// exactly in units of a quarter turn (`4u − q` with `q` the nearest integer, found by the
/// 1.5·2^23 rounding trick, whose low bits are the quadrant), and the remainder, at most an
/// eighth of a turn, goes through Cephes's minimax polynomials for sin and cos on [−π/4, π/4];
/// the quadrant swaps and negates them.
#[inline(always)]
pub fn sin_cos_2pi(u: f32) -> (f32, f32) {
    const ROUND: f32 = 12_582_912.0; // 1.5 · 2^23: adding it rounds to an integer.
    let r = 4.0 * u;
    let biased = r + ROUND;
    let q = biased.to_bits();
    let f = r - (biased - ROUND); // exact: in [-0.5, 0.5]
    let x = f * std::f32::consts::FRAC_PI_2;
    let z = x * x;
    let sin = x + x * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
    let cos = 1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
    // Quadrant q mod 4: (sin, cos) = (s, c), (c, -s), (-s, -c), (-c, s).
    let swap = q & 1 != 0;
    let (s, c) = if swap { (cos, sin) } else { (sin, cos) };
    let s = f32::from_bits(s.to_bits() ^ ((q & 2) << 30));
    let c = f32::from_bits(c.to_bits() ^ ((q.wrapping_add(1) & 2) << 30));
    (s, c)
}

/// Density of [`sample_cosine_hemisphere`] per unit solid angle.
#[inline]
pub fn cosine_hemisphere_pdf(cos_theta: f32) -> f32 {
    cos_theta.max(0.0) * FRAC_1_PI
}

/// The unit-square point that [`sample_cosine_hemisphere`] maps to `w`.
pub fn invert_cosine_hemisphere(w: Vec3) -> Vec2 {
    Vec2::new(unit_phi(w), (w.x * w.x + w.y * w.y).min(1.0))
}

/// A uniformly distributed direction: cos θ = 1 − u.y, φ = 2π u.x ([`sample_uniform_cone`]
/// over the whole hemisphere).
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    sample_uniform_cone(u, 1.0)
}

/// Density of [`sample_uniform_hemisphere`] per unit solid angle.
#[inline]
pub fn uniform_hemisphere_pdf() -> f32 {
    1.0 / (2.0 * PI)
}

/// The unit-square point that [`sample_uniform_hemisphere`] maps to `w`.
pub fn invert_uniform_hemisphere(w: Vec3) -> Vec2 {
    Vec2::new(unit_phi(w), 1.0 - w.z)
}

/// A cosine-weighted direction in the cone θ ≤ θmax around +z, with `sin2_max` = sin²θmax:
/// φ = 2π u.x, sin²θ = u.y · sin²θmax. With `sin2_max` = 1 it is [`sample_cosine_hemisphere`]
/// bit for bit (u.y · 1 = u.y).
#[inline(always)]
pub fn sample_cosine_cone(u: Vec2, sin2_max: f32) -> Vec3 {
    let (x, y, z) = cosine_cone_xyz(u.x, u.y, sin2_max);
    Vec3::new(x, y, z)
}

/// [`sample_cosine_cone`] on plain floats, straight-line so that it vectorises.
#[inline(always)]
pub fn cosine_cone_xyz(u1: f32, u2: f32, sin2_max: f32) -> (f32, f32, f32) {
    cosine_hemisphere_xyz(u1, u2 * sin2_max)
}

/// Density of [`sample_cosine_cone`] per unit solid angle: cos θ / (π sin²θmax) inside the cone.
#[inline]
pub fn cosine_cone_pdf(cos_theta: f32, sin2_max: f32) -> f32 {
    let cos_max = (1.0 - sin2_max).max(0.0).sqrt();
    if cos_theta < cos_max {
        return 0.0;
    }
    cos_theta.max(0.0) * FRAC_1_PI / sin2_max
}

/// The unit-square point that [`sample_cosine_cone`] maps to `w`.
pub fn invert_cosine_cone(w: Vec3, sin2_max: f32) -> Vec2 {
    let u = invert_cosine_hemisphere(w);
    Vec2::new(u.x, (u.y / sin2_max).min(1.0))
}

/// A uniformly distributed direction in the cone θ ≤ θmax around +z, with
/// `one_minus_cos_max` = 1 − cos θmax: φ = 2π u.x, cos θ = 1 − u.y · (1 − cos θmax), so
/// cos θ ∈ (cos θmax, 1] for u.y ∈ [0, 1).
#[inline(always)]
pub fn sample_uniform_cone(u: Vec2, one_minus_cos_max: f32) -> Vec3 {
    let (x, y, z) = uniform_cone_xyz(u.x, u.y, one_minus_cos_max);
    Vec3::new(x, y, z)
}

/// [`sample_uniform_cone`] on plain floats, straight-line so that it vectorises. sin θ comes
/// from sin²θ = t (2 − t) with t = 1 − cos θ, which keeps its precision near the pole.
#[inline(always)]
pub fn uniform_cone_xyz(u1: f32, u2: f32, one_minus_cos_max: f32) -> (f32, f32, f32) {
    let t = u2 * one_minus_cos_max;
    let cos_theta = 1.0 - t;
    let sin_theta = (t * (2.0 - t)).max(0.0).sqrt();
    let (s, c) = sin_cos_2pi(u1);
    (c * sin_theta, s * sin_theta, cos_theta)
}

/// Density of [`sample_uniform_cone`] per unit solid angle: 1 / (2π (1 − cos θmax)) inside the
/// cone.
#[inline]
pub fn uniform_cone_pdf(cos_theta: f32, one_minus_cos_max: f32) -> f32 {
    if 1.0 - cos_theta > one_minus_cos_max {
        return 0.0;
    }
    1.0 / (TAU * one_minus_cos_max)
}

/// The unit-square point that [`sample_uniform_cone`] maps to `w`.
pub fn invert_uniform_cone(w: Vec3, one_minus_cos_max: f32) -> Vec2 {
    Vec2::new(unit_phi(w), ((1.0 - w.z) / one_minus_cos_max).min(1.0))
}

fn unit_phi(w: Vec3) -> f32 {
    let phi = w.y.atan2(w.x);
    let u = if phi < 0.0 { phi + TAU } else { phi } / TAU;
    if u >= 1.0 { 0.0 } else { u }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: u32) -> impl Iterator<Item = Vec2> {
        (0..n * n).map(move |k| {
            Vec2::new(
                ((k % n) as f32 + 0.5) / n as f32,
                ((k / n) as f32 + 0.5) / n as f32,
            )
        })
    }

    #[test]
    fn sin_cos_2pi_is_within_two_ulps_of_one() {
        let mut worst = 0.0f64;
        for k in 0..1_000_000u32 {
            let u = k as f32 / 1_000_000.0;
            let (s, c) = sin_cos_2pi(u);
            let a = std::f64::consts::TAU * f64::from(u);
            worst = worst
                .max((f64::from(s) - a.sin()).abs())
                .max((f64::from(c) - a.cos()).abs());
        }
        for u in [
            -3.75f32,
            -0.125,
            0.0,
            0.25,
            0.5,
            0.75,
            0.999_999_9,
            17.3,
            1000.1,
        ] {
            let (s, c) = sin_cos_2pi(u);
            let a = std::f64::consts::TAU * f64::from(u);
            worst = worst
                .max((f64::from(s) - a.sin()).abs())
                .max((f64::from(c) - a.cos()).abs());
        }
        assert!(worst < 2.5e-7, "worst error {worst:e}");
        assert_eq!(sin_cos_2pi(0.0), (0.0, 1.0));
        assert_eq!(sin_cos_2pi(0.25), (1.0, 0.0));
    }

    #[test]
    fn cosine_directions_are_unit_length() {
        for u in grid(256) {
            let w = sample_cosine_hemisphere(u);
            assert!((w.length() - 1.0).abs() < 4e-7, "{u}: |w| = {}", w.length());
        }
    }

    #[test]
    fn inverses_round_trip() {
        for u in grid(64) {
            let back = invert_cosine_hemisphere(sample_cosine_hemisphere(u));
            assert!(
                (back - u).abs().max_element() < 2e-4,
                "cosine {u} -> {back}"
            );
            let back = invert_uniform_hemisphere(sample_uniform_hemisphere(u));
            assert!(
                (back - u).abs().max_element() < 2e-4,
                "uniform {u} -> {back}"
            );
        }
    }

    #[test]
    fn the_paper_formula_holds() {
        for u in grid(16) {
            let w = sample_cosine_hemisphere(u);
            let theta = u.y.sqrt().asin();
            assert!((w.z - theta.cos()).abs() < 1e-5);
            assert!((w.length() - 1.0).abs() < 1e-5);
            assert!(w.z >= 0.0);
        }
    }

    #[test]
    fn pdfs_integrate_to_one() {
        // Midpoint rule in (cos θ, φ): dω = d(cos θ) dφ.
        let n = 2000;
        let (mut cosine, mut uniform) = (0.0f64, 0.0f64);
        for k in 0..n {
            let mu = (k as f32 + 0.5) / n as f32;
            let dw = TAU as f64 / n as f64;
            cosine += f64::from(cosine_hemisphere_pdf(mu)) * dw;
            uniform += f64::from(uniform_hemisphere_pdf()) * dw;
        }
        assert!((cosine - 1.0).abs() < 1e-4, "{cosine}");
        assert!((uniform - 1.0).abs() < 1e-4, "{uniform}");
    }

    #[test]
    fn cone_warps_stay_in_their_cone_and_invert() {
        for deg in [10.0f64, 45.0, 89.0] {
            let cos_max = deg.to_radians().cos();
            let (sin2, omc) = ((1.0 - cos_max * cos_max) as f32, (1.0 - cos_max) as f32);
            for u in grid(64) {
                for (w, back) in [
                    {
                        let w = sample_cosine_cone(u, sin2);
                        (w, invert_cosine_cone(w, sin2))
                    },
                    {
                        let w = sample_uniform_cone(u, omc);
                        (w, invert_uniform_cone(w, omc))
                    },
                ] {
                    assert!(f64::from(w.z) >= cos_max - 1e-6, "{deg}: {w}");
                    assert!((w.length() - 1.0).abs() < 1e-6, "{deg}: |{w}|");
                    assert!(
                        (back - u).abs().max_element() < 2e-3,
                        "{deg}: {u} -> {back}"
                    );
                }
            }
        }
        for u in grid(32) {
            let (a, b) = (sample_cosine_cone(u, 1.0), sample_cosine_hemisphere(u));
            assert_eq!(
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits)
            );
        }
    }

    #[test]
    fn cone_pdfs_integrate_to_one() {
        let n = 200_000;
        for deg in [15.0f64, 60.0, 90.0] {
            let cos_max = deg.to_radians().cos();
            let (sin2, omc) = ((1.0 - cos_max * cos_max) as f32, (1.0 - cos_max) as f32);
            let (mut cosine, mut uniform) = (0.0f64, 0.0f64);
            for k in 0..n {
                let mu = (k as f64 + 0.5) / n as f64;
                let dw = std::f64::consts::TAU / n as f64;
                cosine += f64::from(cosine_cone_pdf(mu as f32, sin2)) * dw;
                uniform += f64::from(uniform_cone_pdf(mu as f32, omc)) * dw;
            }
            assert!((cosine - 1.0).abs() < 2e-3, "{deg}: {cosine}");
            assert!((uniform - 1.0).abs() < 2e-3, "{deg}: {uniform}");
        }
    }

    #[test]
    fn uniform_sampling_has_mean_cosine_one_half() {
        let n = 256;
        let mean: f64 = grid(n)
            .map(|u| f64::from(sample_uniform_hemisphere(u).z))
            .sum::<f64>()
            / f64::from(n * n);
        assert!((mean - 0.5).abs() < 1e-4, "{mean}");
        // Under cosine sampling E[cos θ] = 2/3.
        let mean: f64 = grid(n)
            .map(|u| f64::from(sample_cosine_hemisphere(u).z))
            .sum::<f64>()
            / f64::from(n * n);
        assert!((mean - 2.0 / 3.0).abs() < 1e-4, "{mean}");
    }
}
