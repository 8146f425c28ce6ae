//! Independent uniform random samples.

use glam::Vec2;

use super::{Cursor, HemisphereSampler, PointId, hash_sample, hash_to_unit2};

/// Every (ξ1, ξ2) independent and uniform, hashed from (seed, point, sample index, dimension).
#[derive(Clone, Debug)]
pub struct RandomSampler {
    samples: u32,
    cursor: Cursor,
}

impl RandomSampler {
    /// `samples` per point from `seed`.
    pub fn new(samples: u32, seed: u64) -> Self {
        RandomSampler {
            samples,
            cursor: Cursor::new(seed),
        }
    }
}

impl HemisphereSampler for RandomSampler {
    fn samples_per_point(&self) -> u32 {
        self.samples
    }

    fn start_point(&mut self, point: PointId, sample_index: u32) {
        self.cursor.start(point, sample_index);
    }

    fn next_1d(&mut self) -> f32 {
        self.cursor.random_1d()
    }

    fn next_2d(&mut self) -> Vec2 {
        self.cursor.random_2d()
    }

    /// The same values as [`HemisphereSampler::next_2d`] per sample, hashing the point once.
    #[inline(always)]
    fn fill_2d(&mut self, point: PointId, first_index: u32, out: &mut [Vec2]) {
        let key = self.cursor.point_key(point);
        for (k, u) in (first_index..).zip(out.iter_mut()) {
            *u = hash_to_unit2(hash_sample(key, k, 0));
        }
        self.cursor.start(point, first_index + out.len() as u32);
        self.cursor.take(2);
    }

    fn name(&self) -> &'static str {
        "random"
    }
}
