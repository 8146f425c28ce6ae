//! Independent uniform random samples.

use glam::Vec2;

use super::{HemisphereSampler, PointId, hash_to_unit, hash_to_unit2, hash4};

/// Every (ξ1, ξ2) independent and uniform, hashed from (seed, point, sample index, dimension).
#[derive(Clone, Debug)]
pub struct RandomSampler {
    samples: u32,
    seed: u64,
    point: PointId,
    index: u32,
    dim: u32,
}

impl RandomSampler {
    /// `samples` per point from `seed`.
    pub fn new(samples: u32, seed: u64) -> Self {
        RandomSampler {
            samples,
            seed,
            point: 0,
            index: 0,
            dim: 0,
        }
    }
}

impl HemisphereSampler for RandomSampler {
    fn samples_per_point(&self) -> u32 {
        self.samples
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
        let u = hash_to_unit2(hash4(self.seed, self.point, self.index, self.dim));
        self.dim += 2;
        u
    }

    fn name(&self) -> &'static str {
        "random"
    }
}
