//! Halton points with a Cranley–Patterson rotation.

use glam::Vec2;

use super::{CpMode, HemisphereSampler, PointId, SeedKey, Structure, hash_sample, hash_to_unit};

/// The point id whose hash gives the single offset of [`CpMode::Global`].
const GLOBAL_POINT: PointId = u64::MAX;

/// Samples whose unrotated point a [`HaltonSampler`] tables: 2^14 (128 KiB), every sample of
/// a point up to 128×128 samples.
pub(super) const TABLED: u32 = 1 << 14;

/// Sample `k` is `(radical_inverse(2, k), radical_inverse(3, k))` plus a Cranley–Patterson
/// offset modulo 1 in each dimension. The offset is hashed from (seed, point, dimension) —
/// one per point by default, one for the whole image with [`CpMode::Global`]. Without the
/// offset every point would get the same directions and images would show patterns.
#[derive(Clone, Debug)]
pub struct HaltonSampler {
    samples: u32,
    cp: CpMode,
    seed: SeedKey,
    /// The unrotated points of the first samples (all of them, up to [`TABLED`]), computed by
    /// [`radical_inverse`] (so the same bits). Without rotation every point has the same
    /// Halton points, so a fill is a table read and a rotation, which vectorise, instead of a
    /// base-3 digit loop with its divisions per sample.
    table: Box<[Vec2]>,
}

impl HaltonSampler {
    /// `samples` per point from `seed` with the given offset mode.
    pub fn new(samples: u32, seed: u64, cp: CpMode) -> Self {
        HaltonSampler {
            samples,
            cp,
            seed: SeedKey::new(seed),
            table: (0..samples.min(TABLED)).map(unrotated).collect(),
        }
    }

    /// The Cranley–Patterson offset of `point` in dimension `dim`.
    pub fn offset(&self, point: PointId, dim: u32) -> f32 {
        self.offsets(point, 0, [dim])[0]
    }

    /// The offsets of one replicate of `point` in each of `dims`, hashing the point once.
    /// [`CpMode::Global`] has one offset per replicate for the whole image, and
    /// [`CpMode::None`] none at all, so its replicates are all the same points.
    #[inline]
    fn offsets<const N: usize>(&self, point: PointId, replicate: u32, dims: [u32; N]) -> [f32; N] {
        let key = match self.cp {
            CpMode::Point => point,
            CpMode::Global => GLOBAL_POINT,
            CpMode::None => return [0.0; N],
        };
        let key = self.seed.replicate_key(key, replicate);
        dims.map(|dim| hash_to_unit(hash_sample(key, u32::MAX, dim)))
    }
}

/// Sample `k` of every point before its rotation.
#[inline]
fn unrotated(k: u32) -> Vec2 {
    Vec2::new(radical_inverse(2, k), radical_inverse(3, k))
}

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
    /// Hashes the point's two offsets once, then rotates the tabled points, or computes them
    /// past the table.
    #[inline(always)]
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]) {
        let [o1, o2] = self.offsets(point, replicate, [0, 1]);
        let rotated = |h: Vec2| Vec2::new(rotate(h.x, o1), rotate(h.y, o2));
        let range = first as usize..first as usize + out.len();
        if let Some(table) = self.table.get(range) {
            for (u, &h) in out.iter_mut().zip(table) {
                *u = rotated(h);
            }
        } else {
            for (k, u) in (first..).zip(out.iter_mut()) {
                *u = rotated(unrotated(k));
            }
        }
    }

    fn structure(&self) -> Structure {
        Structure::Sequence {
            power_of_two: false,
        }
    }

    fn samples_per_point(&self) -> u32 {
        self.samples
    }

    fn name(&self) -> &'static str {
        "halton"
    }
}
