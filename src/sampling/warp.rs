//! Warps from the unit square to the hemisphere around +z, in triples: sample, pdf, inverse.

use std::f32::consts::{FRAC_1_PI, PI, TAU};

use glam::{Vec2, Vec3};

/// The paper's cosine-weighted direction: φ = 2π u.x, θ = asin √u.y (so sin²θ = u.y and
/// cos θ = √(1 − u.y)).
#[inline]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let phi = TAU * u.x;
    let sin_theta = u.y.sqrt();
    let cos_theta = (1.0 - u.y).max(0.0).sqrt();
    let (s, c) = phi.sin_cos();
    Vec3::new(c * sin_theta, s * sin_theta, cos_theta)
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
