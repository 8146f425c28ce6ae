//! Halton points with a Cranley–Patterson rotation.

use glam::Vec2;

use super::{CpMode, Cursor, HemisphereSampler, PointId, hash_sample, hash_to_unit};

/// The first primes: the bases of Halton's dimensions.
const PRIMES: [u32; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];

/// The point id whose hash gives the single offset of [`CpMode::Global`].
const GLOBAL_POINT: PointId = u64::MAX;

/// Sample `k`, dimension `d` is the radical inverse of `k` in base `PRIMES[d]` plus a
/// Cranley–Patterson offset modulo 1. The offset is hashed from (seed, point, dimension) —
/// one per point by default, one for the whole image with [`CpMode::Global`]. Without the
/// offset every point would get the same directions and images would show patterns.
/// Dimensions past the sixteenth are independent uniform values.
#[derive(Clone, Debug)]
pub struct HaltonSampler {
    samples: u32,
    cp: CpMode,
    cursor: Cursor,
}

impl HaltonSampler {
    /// `samples` per point from `seed` with the given offset mode.
    pub fn new(samples: u32, seed: u64, cp: CpMode) -> Self {
        HaltonSampler {
            samples,
            cp,
            cursor: Cursor::new(seed),
        }
    }

    /// The Cranley–Patterson offset of `point` in dimension `dim`.
    pub fn offset(&self, point: PointId, dim: u32) -> f32 {
        self.offsets(point, [dim])[0]
    }

    /// [`HaltonSampler::offset`] in each of `dims`, hashing the point once.
    #[inline]
    fn offsets<const N: usize>(&self, point: PointId, dims: [u32; N]) -> [f32; N] {
        let key = match self.cp {
            CpMode::Point => point,
            CpMode::Global => GLOBAL_POINT,
            CpMode::None => return [0.0; N],
        };
        let key = self.cursor.point_key(key);
        dims.map(|dim| hash_to_unit(hash_sample(key, u32::MAX, dim)))
    }

    /// Dimension `dim` of the current sample; past the tabled primes, independent uniform.
    fn value(&mut self) -> f32 {
        let dim = self.cursor.dim;
        let Some(&base) = PRIMES.get(dim as usize) else {
            return self.cursor.random_1d();
        };
        self.cursor.take(1);
        rotate(
            radical_inverse(base, self.cursor.index),
            self.offset(self.cursor.point, dim),
        )
    }
}

/// Samples whose unrotated 2D Halton point [`HALTON_2D`] tables: 2^14 (128 KiB, of which a
/// point with n samples touches the first n), every sample of a point up to 128x128 samples.
const TABLED: usize = 1 << 14;

/// `(radical_inverse(2, k), radical_inverse(3, k))` for `k < TABLED`, computed by it (so the
/// same bits). Without rotation every point has the same Halton points, so a fill is a table
/// read and a rotation, which vectorise; the base-3 digit loop with its divisions was most of
/// the sampler's cost.
static HALTON_2D: std::sync::LazyLock<Vec<Vec2>> = std::sync::LazyLock::new(|| {
    (0..TABLED as u32)
        .map(|k| Vec2::new(radical_inverse(2, k), radical_inverse(3, k)))
        .collect()
});

/// `v + offset` modulo 1, kept in `[0, 1)`.
#[inline]
fn rotate(v: f32, offset: f32) -> f32 {
    let v = v + offset;
    let v = if v >= 1.0 { v - 1.0 } else { v };
    v.clamp(0.0, super::ONE_MINUS_EPSILON)
}

/// The radical inverse of `index` in `base`: its digits mirrored about the radix point, as f32
/// rounded down so that the result stays below 1.
pub fn radical_inverse(base: u32, mut index: u32) -> f32 {
    if base == 2 {
        // The digits in base 2 are the bits: mirrored, they are the bit-reversed index over
        // 2^32, exact in f64, so this is the loop's value bit for bit.
        let v = f64::from(index.reverse_bits()) * (1.0 / 4_294_967_296.0);
        return (v as f32).min(super::ONE_MINUS_EPSILON);
    }
    let inv_base = 1.0 / f64::from(base);
    let mut reversed: u64 = 0;
    let mut inv_base_n = 1.0f64;
    while index > 0 {
        let next = index / base;
        let digit = index - next * base;
        reversed = reversed * u64::from(base) + u64::from(digit);
        inv_base_n *= inv_base;
        index = next;
    }
    ((reversed as f64 * inv_base_n) as f32).min(super::ONE_MINUS_EPSILON)
}

impl HemisphereSampler for HaltonSampler {
    fn samples_per_point(&self) -> u32 {
        self.samples
    }

    fn start_point(&mut self, point: PointId, sample_index: u32) {
        self.cursor.start(point, sample_index);
    }

    fn next_1d(&mut self) -> f32 {
        self.value()
    }

    fn next_2d(&mut self) -> Vec2 {
        let x = self.value();
        Vec2::new(x, self.value())
    }

    /// The same values as [`HemisphereSampler::next_2d`] per sample, with the point's two
    /// offsets hashed once rather than once per sample.
    #[inline(always)]
    fn fill_2d(&mut self, point: PointId, first_index: u32, out: &mut [Vec2]) {
        let [o1, o2] = self.offsets(point, [0, 1]);
        let (first, end) = (first_index as usize, first_index as usize + out.len());
        if let Some(table) = HALTON_2D.get(first..end) {
            for (u, h) in out.iter_mut().zip(table) {
                *u = Vec2::new(rotate(h.x, o1), rotate(h.y, o2));
            }
        } else {
            for (k, u) in (first_index..).zip(out.iter_mut()) {
                *u = Vec2::new(
                    rotate(radical_inverse(2, k), o1),
                    rotate(radical_inverse(3, k), o2),
                );
            }
        }
        self.cursor.start(point, first_index + out.len() as u32);
        self.cursor.take(2);
    }

    fn name(&self) -> &'static str {
        "halton"
    }
}
