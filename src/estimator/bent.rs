//! Bent normals: the ρ-weighted mean direction of a point's samples, Σ wᵢ ρᵢ ωᵢ normalised
//! (wᵢ the sample's weight, so the uniform distribution gives the same direction as the
//! cosine one), in world space. Where every sample is occluded (the sum is 0) the bent normal
//! is the shading normal.

use std::ops::Range;

use glam::{DVec3, Vec3};

use super::{Estimator, SurfacePoint};
use crate::backend::RayBackend;
use crate::geom::RayStream;
use crate::sampling::HemisphereSampler;

impl<B: RayBackend, S: HemisphereSampler> Estimator<'_, B, S> {
    /// [`Estimator::estimate_batch`], and each point's bent normal written to `bent` (same
    /// length): a unit vector, the shading normal where every sample is occluded. The values
    /// in `out` are those `estimate_batch` gives, bit for bit.
    pub fn estimate_batch_bent(
        &mut self,
        points: &[SurfacePoint],
        out: &mut [f32],
        bent: &mut [Vec3],
    ) {
        assert_eq!(points.len(), bent.len(), "one bent normal per point");
        self.run::<true>(points, out, bent);
    }
}

/// Σ ρᵢ ωᵢ over the rays `run` of `rays`, `values` holding their weighted ρ, in f64 in ray
/// order.
pub(super) fn sum(rays: &RayStream, values: &[f32], run: Range<usize>) -> DVec3 {
    let mut s = DVec3::ZERO;
    for i in run {
        let d = DVec3::new(
            f64::from(rays.dx[i]),
            f64::from(rays.dy[i]),
            f64::from(rays.dz[i]),
        );
        s += d * f64::from(values[i]);
    }
    s
}

/// The bent normal from its sum: `sum` normalised, or `n` where it is 0.
pub(super) fn finish(sum: DVec3, n: Vec3) -> Vec3 {
    let len = sum.length();
    if len > 0.0 && len.is_finite() {
        (sum / len).as_vec3()
    } else {
        n
    }
}
