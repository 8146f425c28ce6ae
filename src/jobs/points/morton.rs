//! Morton (Z-order) sorting of points, so that a chunk of points traced together lies close
//! together in space.

use rayon::prelude::*;

use crate::estimator::SurfacePoint;
use crate::geom::Bounds;
use crate::geom::morton::{MORTON_BITS, MortonGrid};

/// The indices of `points` sorted by the Morton code of their positions, quantised to
/// 2^10 cells per axis of `bounds` (positions outside are clamped); ties keep
/// input order. A stable radix sort of 30-bit codes (three passes of 10 bits) over codes packed
/// with their indices.
pub fn morton_order(points: &[SurfacePoint], bounds: Bounds) -> Vec<u32> {
    let grid = MortonGrid::new(bounds);
    let mut keyed: Vec<u64> = points
        .par_iter()
        .enumerate()
        .map(|(i, pt)| u64::from(grid.code(pt.p)) << 32 | i as u64)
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

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::geom::morton::spread_bits;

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
                    own: Default::default(),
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
            own: Default::default(),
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
