//! Stratified sampling: one uniform sample inside each of the n1×n2 strata.

use glam::Vec2;

use super::{
    HemisphereSampler, ONE_MINUS_EPSILON, PointId, SampleCount, hash_to_unit, hash_to_unit2, hash4,
};

/// Sample `k` of a point lies in cell `(i, j) = (k mod n1, k div n1)`, jittered by a fresh
/// uniform (ξ_i, ξ_j) for that cell: `u = ((ξ_i + i)/n1, (ξ_j + j)/n2)` — the paper's
/// equation (4). Dimensions past the first two are independent uniform values.
#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    n1: u32,
    n2: u32,
    seed: u64,
    point: PointId,
    index: u32,
    dim: u32,
}

impl StratifiedSampler {
    /// An `count.n1 × count.n2` grid of strata per point from `seed`.
    pub fn new(count: SampleCount, seed: u64) -> Self {
        StratifiedSampler {
            n1: count.n1,
            n2: count.n2,
            seed,
            point: 0,
            index: 0,
            dim: 0,
        }
    }
}

impl HemisphereSampler for StratifiedSampler {
    fn samples_per_point(&self) -> u32 {
        self.n1 * self.n2
    }

    fn start_point(&mut self, point: PointId, sample_index: u32) {
        self.point = point;
        self.index = sample_index;
        self.dim = 0;
    }

    fn next_1d(&mut self) -> f32 {
        let u = hash_to_unit(hash4(self.seed, self.point, self.index, self.dim));
        self.dim += 1;
        u
    }

    fn next_2d(&mut self) -> Vec2 {
        let jitter = hash_to_unit2(hash4(self.seed, self.point, self.index, self.dim));
        if self.dim != 0 {
            self.dim += 2;
            return jitter;
        }
        self.dim = 2;
        let (i, j) = (self.index % self.n1, self.index / self.n1);
        Vec2::new(
            ((jitter.x + i as f32) / self.n1 as f32).min(ONE_MINUS_EPSILON),
            ((jitter.y + j as f32) / self.n2 as f32).min(ONE_MINUS_EPSILON),
        )
    }

    fn name(&self) -> &'static str {
        "stratified"
    }
}
