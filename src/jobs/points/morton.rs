//! Morton (Z-order) sorting of points, so that a chunk of points traced together lies close
//! together in space.

use rayon::prelude::*;

use crate::estimator::SurfacePoint;
use crate::geom::Bounds;

/// Bits per axis of the Morton codes points are sorted by: 1024 cells per axis of the scene's
/// bounds (a billion cells), far finer than a chunk of points spans.
const MORTON_BITS: u32 = 10;

/// The indices of `points` sorted by the Morton code of their positions, quantised to
/// 2^10 cells per axis of `bounds` (positions outside are clamped); ties keep
/// input order. A stable radix sort of 30-bit codes (three passes of 10 bits) over codes packed
/// with their indices.
pub fn morton_order(points: &[SurfacePoint], bounds: Bounds) -> Vec<u32> {
    let extent = (bounds.max - bounds.min).max(glam::Vec3::splat(f32::MIN_POSITIVE));
    let scale = ((1u32 << MORTON_BITS) - 1) as f32;
    let to_cells = scale / extent;
    let mut keyed: Vec<u64> = points
        .par_iter()
        .enumerate()
        .map(|(i, pt)| {
            let q =
                ((pt.p - bounds.min) * to_cells).clamp(glam::Vec3::ZERO, glam::Vec3::splat(scale));
            let code = SPREAD[cell(q.x)] | SPREAD[cell(q.y)] << 1 | SPREAD[cell(q.z)] << 2;
            u64::from(code) << 32 | i as u64
        })
        .collect();
    let mut spare = vec![0u64; keyed.len()];
    for pass in 0..3 {
        let digit = |k: u64| ((k >> (32 + MORTON_BITS * pass)) & 0x3ff) as usize;
        let mut start = [0usize; 1 << MORTON_BITS];
        for &k in &keyed {
            start[digit(k)] += 1;
        }
        let mut total = 0;
        for s in &mut start {
            (*s, total) = (total, total + *s);
        }
        for &k in &keyed {
            let d = digit(k);
            spare[start[d]] = k;
            start[d] += 1;
        }
        std::mem::swap(&mut keyed, &mut spare);
    }
    keyed.into_iter().map(|k| k as u32).collect()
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
fn spread_bits(v: u32) -> u32 {
    let mut x = v & 0x3ff;
    x = (x | x << 16) & 0x0300_00ff;
    x = (x | x << 8) & 0x0300_f00f;
    x = (x | x << 4) & 0x030c_30c3;
    x = (x | x << 2) & 0x0924_9249;
    x
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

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

    #[test]
    fn morton_order_sorts_by_code_and_keeps_ties_in_input_order() {
        let bounds = Bounds {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
        let points: Vec<SurfacePoint> = (0..5000u64)
            .map(|i| {
                let u = crate::sampling::hash_to_unit2(crate::sampling::hash4(3, i, 0, 0));
                SurfacePoint {
                    id: i,
                    // Coarse positions, so that many points share a cell.
                    p: Vec3::new((u.x * 9.0).floor() / 8.0, (u.y * 5.0).floor() / 4.0, 0.5),
                    n: Vec3::Z,
                    leave_dir: Vec3::Z,
                }
            })
            .collect();
        let order = morton_order(&points, bounds);
        let code = |p: Vec3| {
            let q = (p * 1023.0).clamp(Vec3::ZERO, Vec3::splat(1023.0));
            let c = |v: f32| v.round() as u32;
            spread_bits(c(q.x)) | spread_bits(c(q.y)) << 1 | spread_bits(c(q.z)) << 2
        };
        let mut want: Vec<u32> = (0..points.len() as u32).collect();
        want.sort_by_key(|&i| (code(points[i as usize].p), i));
        assert_eq!(order, want);
    }

    #[test]
    fn morton_order_is_a_permutation_along_the_curve() {
        let bounds = Bounds {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        };
        let corner = |x: f32, y: f32, z: f32, id: u64| SurfacePoint {
            id,
            p: Vec3::new(x, y, z),
            n: Vec3::Z,
            leave_dir: Vec3::Z,
        };
        let points = [
            corner(1.0, 1.0, 1.0, 0),
            corner(0.0, 0.0, 0.0, 1),
            corner(1.0, 0.0, 0.0, 2),
            corner(0.0, 1.0, 0.0, 3),
            corner(0.0, 0.0, 1.0, 4),
            corner(-5.0, f32::NAN, 0.0, 5),
        ];
        assert_eq!(morton_order(&points, bounds), [1, 5, 2, 3, 4, 0]);
    }
}
