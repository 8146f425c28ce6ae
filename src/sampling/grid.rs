//! The n1×n2 grid of cells that the systematic and stratified samplers place their samples in.

use glam::Vec2;

use super::{ONE_MINUS_EPSILON, SampleCount};

/// Samples whose cell a [`Grid`] tables: 2^14 (128 KiB).
const CELLS_TABLED: u32 = 1 << 14;

/// Sample `k` of a point lies in cell `(i, j) = (k mod n1, k div n1)`. The cells of the first
/// samples (all of them, up to [`CELLS_TABLED`]) are tabled, so that fills read them instead
/// of dividing per sample, and vectorise.
#[derive(Clone, Debug)]
pub(super) struct Grid {
    n1: u32,
    n2: u32,
    cells: Box<[Vec2]>,
}

impl Grid {
    pub(super) fn new(count: SampleCount) -> Self {
        Grid {
            n1: count.n1,
            n2: count.n2,
            cells: (0..count.total().min(CELLS_TABLED))
                .map(|k| cell(k, count.n1))
                .collect(),
        }
    }

    /// Samples of a point: `n1 × n2`.
    pub(super) fn samples(&self) -> u32 {
        self.n1 * self.n2
    }

    /// Places samples `first, first + 1, …` in their cells: each `u` of `out` becomes
    /// `((j + cell) / (n1, n2)).min(ONE_MINUS_EPSILON)` per axis, where `j` is `jitter(u)` (the
    /// systematic offset, or the stratified jitter already in `u`). The cell is read from the
    /// table where it covers the samples, else computed (the same bits).
    #[inline(always)]
    pub(super) fn place(&self, first: u32, out: &mut [Vec2], jitter: impl Fn(Vec2) -> Vec2) {
        let size = Vec2::new(self.n1 as f32, self.n2 as f32);
        let place = |u: Vec2, c: Vec2| {
            let j = jitter(u);
            Vec2::new(
                ((j.x + c.x) / size.x).min(ONE_MINUS_EPSILON),
                ((j.y + c.y) / size.y).min(ONE_MINUS_EPSILON),
            )
        };
        let range = first as usize..first as usize + out.len();
        if let Some(cells) = self.cells.get(range) {
            for (u, &c) in out.iter_mut().zip(cells) {
                *u = place(*u, c);
            }
        } else {
            for (k, u) in (first..).zip(out.iter_mut()) {
                *u = place(*u, cell(k, self.n1));
            }
        }
    }
}

/// Cell `(i, j) = (k mod n1, k div n1)` of sample `k`, as floats.
#[inline]
fn cell(k: u32, n1: u32) -> Vec2 {
    Vec2::new((k % n1) as f32, (k / n1) as f32)
}
