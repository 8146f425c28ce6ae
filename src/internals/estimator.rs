//! The estimator's passes, so that a benchmark can time one of them alone.

use glam::{Vec2, Vec3};

use crate::estimator::SurfacePoint;
use crate::estimator::directions::{Warp, WarpKind};
use crate::geom::RayStream;
use crate::sampling::HemisphereSampler;

/// The estimator's ray generation with the default directions (cosine over the hemisphere,
/// polar):
/// rays `first .. first + take` of each of `points` into `rays`, point-major.
#[allow(clippy::too_many_arguments)]
pub fn generate_rays<S: HemisphereSampler>(
    sampler: &S,
    points: &[SurfacePoint],
    origins: &[Vec3],
    first: u32,
    take: usize,
    t_max: f32,
    us: &mut Vec<Vec2>,
    rays: &mut RayStream,
) {
    crate::estimator::kernel::generate_rays(
        sampler,
        points,
        origins,
        &[],
        first,
        take,
        t_max,
        Warp::Cosine { sin2_max: 1.0 },
        WarpKind::Polar,
        us,
        rays,
        &mut Vec::new(),
    );
}
