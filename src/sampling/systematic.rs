//! Systematic sampling: one random offset per point shifts a regular grid.

use std::sync::Arc;

use glam::Vec2;

use super::{
    Cursor, HemisphereSampler, ONE_MINUS_EPSILON, PointId, SampleCount, cell_table, hash_sample,
    hash_to_unit2, place_in_cells,
};

/// Sample `k` of a point is cell `(i, j) = (k mod n1, k div n1)` of the n1×n2 grid, shifted by
/// the point's one offset (ξ1, ξ2): `u = ((ξ1 + i)/n1, (ξ2 + j)/n2)`. Warped by the cosine
/// map this is the paper's φ_i = t1(ξ1 + i), θ_j = asin √(t2(ξ2 + j)). Every point's directions
/// form the same shifted grid, so neighbouring points' ray (i, j) point into the same cell.
/// Dimensions past the first two are independent uniform values.
#[derive(Clone, Debug)]
pub struct SystematicSampler {
    n1: u32,
    n2: u32,
    cells: Arc<[Vec2]>,
    cursor: Cursor,
}

impl SystematicSampler {
    /// An `count.n1 × count.n2` grid per point from `seed`.
    pub fn new(count: SampleCount, seed: u64) -> Self {
        SystematicSampler {
            n1: count.n1,
            n2: count.n2,
            cells: cell_table(count),
            cursor: Cursor::new(seed),
        }
    }

    /// The point's grid offset (ξ1, ξ2).
    pub fn offset(&self, point: PointId) -> Vec2 {
        hash_to_unit2(hash_sample(self.cursor.point_key(point), u32::MAX, 0))
    }

    /// Sample `k` of the grid shifted by `xi`.
    #[inline]
    fn grid_point(&self, xi: Vec2, k: u32) -> Vec2 {
        let (i, j) = (k % self.n1, k / self.n1);
        Vec2::new(
            ((xi.x + i as f32) / self.n1 as f32).min(ONE_MINUS_EPSILON),
            ((xi.y + j as f32) / self.n2 as f32).min(ONE_MINUS_EPSILON),
        )
    }
}

impl HemisphereSampler for SystematicSampler {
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
        if self.cursor.dim != 0 {
            return self.cursor.random_2d();
        }
        self.cursor.take(2);
        self.grid_point(self.offset(self.cursor.point), self.cursor.index)
    }

    #[inline(always)]
    fn fill_2d(&mut self, point: PointId, first_index: u32, out: &mut [Vec2]) {
        let xi = self.offset(point);
        place_in_cells(&self.cells, (self.n1, self.n2), first_index, out, |_| xi);
        self.cursor.start(point, first_index + out.len() as u32);
        self.cursor.take(2);
    }

    fn name(&self) -> &'static str {
        "systematic"
    }
}
