//! Systematic sampling: one random offset per point shifts a regular grid.

use glam::Vec2;

use super::grid::Grid;
use super::{
    HemisphereSampler, PointId, SampleCount, SeedKey, Structure, hash_sample, hash_to_unit2,
};

/// Sample `k` of a point is cell `(i, j) = (k mod n1, k div n1)` of the n1×n2 grid, shifted by
/// the point's one offset (ξ1, ξ2): `u = ((ξ1 + i)/n1, (ξ2 + j)/n2)`. Warped by the cosine
/// map this is the paper's φ_i = t1(ξ1 + i), θ_j = asin √(t2(ξ2 + j)). Every point's directions
/// form the same shifted grid, so neighbouring points' ray (i, j) point into the same cell.
#[derive(Clone, Debug)]
pub struct SystematicSampler {
    grid: Grid,
    seed: SeedKey,
}

impl SystematicSampler {
    /// An `count.n1 × count.n2` grid per point from `seed`.
    pub fn new(count: SampleCount, seed: u64) -> Self {
        SystematicSampler {
            grid: Grid::new(count),
            seed: SeedKey::new(seed),
        }
    }

    /// The point's grid offset (ξ1, ξ2).
    pub fn offset(&self, point: PointId) -> Vec2 {
        self.replicate_offset(point, 0)
    }

    /// The grid offset of one replicate of the point.
    #[inline]
    fn replicate_offset(&self, point: PointId, replicate: u32) -> Vec2 {
        hash_to_unit2(hash_sample(
            self.seed.replicate_key(point, replicate),
            u32::MAX,
            0,
        ))
    }
}

impl HemisphereSampler for SystematicSampler {
    #[inline(always)]
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]) {
        let xi = self.replicate_offset(point, replicate);
        self.grid.place(first, out, |_| xi);
    }

    fn structure(&self) -> Structure {
        Structure::Grid {
            samples: self.grid.samples(),
        }
    }

    fn samples_per_point(&self) -> u32 {
        self.grid.samples()
    }

    fn name(&self) -> &'static str {
        "systematic"
    }
}
