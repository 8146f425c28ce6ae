//! Stratified sampling: one uniform sample inside each of the n1×n2 strata.

use glam::Vec2;

use super::grid::Grid;
use super::{
    HemisphereSampler, PointId, SampleCount, SeedKey, Structure, hash_sample, hash_to_unit2,
};

/// Sample `k` of a point lies in cell `(i, j) = (k mod n1, k div n1)`, jittered by a fresh
/// uniform (ξ_i, ξ_j) for that cell: `u = ((ξ_i + i)/n1, (ξ_j + j)/n2)` — the paper's
/// equation (4).
#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    grid: Grid,
    seed: SeedKey,
}

impl StratifiedSampler {
    /// An `count.n1 × count.n2` grid of strata per point from `seed`.
    pub fn new(count: SampleCount, seed: u64) -> Self {
        StratifiedSampler {
            grid: Grid::new(count),
            seed: SeedKey::new(seed),
        }
    }
}

impl HemisphereSampler for StratifiedSampler {
    /// Hashes the point once; writes the jitters first, then places them in their cells: two
    /// simple loops that vectorise.
    #[inline(always)]
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]) {
        let key = self.seed.replicate_key(point, replicate);
        for (k, u) in (first..).zip(out.iter_mut()) {
            *u = hash_to_unit2(hash_sample(key, k, 0));
        }
        self.grid.place(first, out, |u| u);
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
        "stratified"
    }
}
