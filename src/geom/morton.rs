//! Morton (Z-order) codes: 30-bit interleaved cell coordinates within a scene's bounds, the
//! sort key of every spatial ordering (points traced together, the contact index's leaves).

use glam::Vec3;

use super::Bounds;

/// Bits per axis of a Morton code: 1024 cells per axis of the bounds (a billion cells).
pub const MORTON_BITS: u32 = 10;

/// The quantisation of positions to Morton cells within one set of bounds.
#[derive(Clone, Copy, Debug)]
pub struct MortonGrid {
    min: Vec3,
    to_cells: Vec3,
}

/// The largest cell coordinate.
const SCALE: f32 = ((1u32 << MORTON_BITS) - 1) as f32;

impl MortonGrid {
    /// The grid of 2^10 cells per axis of `bounds`.
    pub fn new(bounds: Bounds) -> MortonGrid {
        let extent = (bounds.max - bounds.min).max(Vec3::splat(f32::MIN_POSITIVE));
        MortonGrid {
            min: bounds.min,
            to_cells: SCALE / extent,
        }
    }

    /// The Morton code of `p`'s cell (positions outside the bounds are clamped to them).
    #[inline]
    pub fn code(&self, p: Vec3) -> u32 {
        let q = ((p - self.min) * self.to_cells).clamp(Vec3::ZERO, Vec3::splat(SCALE));
        SPREAD[cell(q.x)] | SPREAD[cell(q.y)] << 1 | SPREAD[cell(q.z)] << 2
    }
}

/// The cell of a coordinate already scaled and clamped to `[0, 1023]`: the nearest integer,
/// read from the low mantissa bits after adding 2^23 (one add, where a saturating float to
/// integer cast takes several instructions). A NaN lands in cell 0.
#[inline]
fn cell(q: f32) -> usize {
    const MAGIC: f32 = 8_388_608.0; // 2^23: the integers' exponent
    let bits = (q + MAGIC).to_bits();
    if q.is_nan() {
        0
    } else {
        (bits & 0x3ff) as usize
    }
}

/// [`spread_bits`] of every 10-bit value.
static SPREAD: std::sync::LazyLock<[u32; 1 << MORTON_BITS]> =
    std::sync::LazyLock::new(|| std::array::from_fn(|v| spread_bits(v as u32)));

/// The low 10 bits of `v`, spread to every third bit of a 30-bit word.
pub(crate) fn spread_bits(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    x = (x | x << 2) & 0x0924_9249;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_are_the_nearest_integer_and_nan_is_cell_0() {
        for (q, want) in [(0.0, 0), (0.49, 0), (0.51, 1), (511.7, 512), (1023.0, 1023)] {
            assert_eq!(cell(q), want, "{q}");
        }
        assert_eq!(cell(f32::NAN), 0);
        assert!(
            SPREAD
                .iter()
                .enumerate()
                .all(|(v, &s)| s == spread_bits(v as u32))
        );
    }

    #[test]
    fn spread_bits_interleaves() {
        assert_eq!(spread_bits(0b1011), 0b001_000_001_001);
        assert_eq!(spread_bits(0x3ff), 0x0924_9249);
        for v in [1u32, 77, 345, 0x3ff] {
            let s = spread_bits(v);
            let back = (0..10).fold(0, |acc, b| acc | ((s >> (3 * b)) & 1) << b);
            assert_eq!(back, v);
        }
    }
}
