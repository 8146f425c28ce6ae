//! Warps from the unit square to the hemisphere around +z, in triples: sample, pdf, inverse.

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

/// A uniformly distributed direction: cos θ = 1 − u.y, φ = 2π u.x.
#[inline]
pub fn sample_uniform_hemisphere(u: Vec2) -> Vec3 {
    let cos_theta = 1.0 - u.y;
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    let (s, c) = (TAU * u.x).sin_cos();
    Vec3::new(c * sin_theta, s * sin_theta, cos_theta)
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
