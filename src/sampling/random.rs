//! Independent uniform random samples.

use glam::Vec2;

use super::{HemisphereSampler, PointId, SeedKey, Structure, hash_sample, hash_to_unit2};

/// Every (ξ1, ξ2) independent and uniform, hashed from (seed, point, sample index, dimension).
#[derive(Clone, Debug)]
pub struct RandomSampler {
    samples: u32,
    seed: SeedKey,
}

impl RandomSampler {
    /// `samples` per point from `seed`.
    pub fn new(samples: u32, seed: u64) -> Self {
        RandomSampler {
            samples,
            seed: SeedKey::new(seed),
        }
    }
}

impl HemisphereSampler for RandomSampler {
    /// Hashes the point once, then each sample from the point's key.
    #[inline(always)]
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]) {
        let key = self.seed.replicate_key(point, replicate);
        for (k, u) in (first..).zip(out.iter_mut()) {
            *u = hash_to_unit2(hash_sample(key, k, 0));
        }
    }

    fn structure(&self) -> Structure {
        Structure::Independent
    }

    fn samples_per_point(&self) -> u32 {
        self.samples
    }

    fn name(&self) -> &'static str {
        "random"
    }
}
