//! Stratified sampling: one uniform sample inside each of the n1×n2 strata.

use std::sync::Arc;

use glam::Vec2;

use super::{
    Cursor, HemisphereSampler, ONE_MINUS_EPSILON, PointId, SampleCount, cell_table, hash_sample,
    hash_to_unit2, place_in_cells,
};

/// Sample `k` of a point lies in cell `(i, j) = (k mod n1, k div n1)`, jittered by a fresh
/// uniform (ξ_i, ξ_j) for that cell: `u = ((ξ_i + i)/n1, (ξ_j + j)/n2)` — the paper's
/// equation (4). Dimensions past the first two are independent uniform values.
#[derive(Clone, Debug)]
pub struct StratifiedSampler {
    n1: u32,
    n2: u32,
    cells: Arc<[Vec2]>,
    cursor: Cursor,
}

impl StratifiedSampler {
    /// An `count.n1 × count.n2` grid of strata per point from `seed`.
    pub fn new(count: SampleCount, seed: u64) -> Self {
        StratifiedSampler {
            n1: count.n1,
            n2: count.n2,
            cells: cell_table(count),
            cursor: Cursor::new(seed),
        }
    }
}

impl HemisphereSampler for StratifiedSampler {
    fn samples_per_point(&self) -> u32 {
        self.n1 * self.n2
    }

    fn start_point(&mut self, point: PointId, sample_index: u32) {
        self.cursor.start(point, sample_index);
    }

    fn next_1d(&mut self) -> f32 {
        self.cursor.random_1d()
    }

    fn next_2d(&mut self) -> Vec2 {
        let first = self.cursor.dim == 0;
        let jitter = self.cursor.random_2d();
        if !first {
            return jitter;
        }
        let k = self.cursor.index;
        let (i, j) = (k % self.n1, k / self.n1);
        Vec2::new(
            ((jitter.x + i as f32) / self.n1 as f32).min(ONE_MINUS_EPSILON),
            ((jitter.y + j as f32) / self.n2 as f32).min(ONE_MINUS_EPSILON),
        )
    }

    /// The same values as [`HemisphereSampler::next_2d`] per sample, hashing the point once.
    #[inline(always)]
    fn fill_2d(&mut self, point: PointId, first_index: u32, out: &mut [Vec2]) {
        let key = self.cursor.point_key(point);
        // The jitters first, then the cells: two simple loops that vectorise.
        for (k, u) in (first_index..).zip(out.iter_mut()) {
            *u = hash_to_unit2(hash_sample(key, k, 0));
        }
        place_in_cells(&self.cells, (self.n1, self.n2), first_index, out, |u| u);
        self.cursor.start(point, first_index + out.len() as u32);
        self.cursor.take(2);
    }

    fn name(&self) -> &'static str {
        "stratified"
    }
}
