//! Owen-scrambled Sobol points: dimensions 0 and 1 of the Sobol sequence, each with a
//! hash-based nested uniform scramble (Burley, "Practical Hash-based Owen Scrambling").

use glam::Vec2;

use super::{HemisphereSampler, PointId, SeedKey, Structure, hash_sample};

/// Sample `k` is `(x0(k), x1(k))`, dimensions 0 and 1 of the Sobol sequence, each digit
/// permuted by a nested uniform (Owen) scramble hashed from (seed, point, replicate,
/// dimension). Every run of 2^m samples starting at a multiple of 2^m (every power-of-two
/// prefix above all) is a (0,m,2)-net: each box of area 2^-m, of any shape 2^-a × 2^-(m-a),
/// holds exactly one sample. The scramble keeps the net and makes every sample uniform, so the
/// estimate is unbiased and different points and replicates are independent.
///
/// The index is not shuffled: a point's samples are one 2D set, so there are no other
/// dimensions to decorrelate it from, and a point's first N samples are the sequence's first N
/// points for every N.
#[derive(Clone, Debug)]
pub struct SobolSampler {
    samples: u32,
    seed: SeedKey,
}

impl SobolSampler {
    /// `samples` per point from `seed`; any count, balanced best at powers of two.
    pub fn new(samples: u32, seed: u64) -> Self {
        SobolSampler {
            samples,
            seed: SeedKey::new(seed),
        }
    }

    /// The scramble seeds of one replicate of `point`, one per dimension.
    #[inline]
    fn scramble_seeds(&self, point: PointId, replicate: u32) -> [u32; 2] {
        let key = self.seed.replicate_key(point, replicate);
        [0, 1].map(|dim| (hash_sample(key, u32::MAX, dim) >> 32) as u32)
    }
}

/// Dimension 1 of the Sobol sequence with its bits reversed: bit `r` is the `r`-th binary digit
/// after the radix point. Sobol's second generator matrix is Pascal's triangle modulo 2 (its
/// direction numbers are `v_0 = 2^31`, `v_j = v_{j-1} ^ (v_{j-1} >> 1)`), whose entry (r, j) is
/// 1 exactly where the bits of `r` are a subset of those of `j` (Lucas), so digit `r` is the
/// parity of the index bits `j ⊇ r`: a superset sum over the five bits of the bit position,
/// five shifts and masks instead of a loop over the index's 32 bits.
#[inline(always)]
fn sobol_1_reversed(index: u32) -> u32 {
    let mut y = index;
    y ^= (y >> 1) & 0x5555_5555;
    y ^= (y >> 2) & 0x3333_3333;
    y ^= (y >> 4) & 0x0f0f_0f0f;
    y ^= (y >> 8) & 0x00ff_00ff;
    y ^= (y >> 16) & 0x0000_ffff;
    y
}

/// A nested uniform scramble of digits held bit-reversed (the first digit in bit 0): Laine and
/// Karras's hash with Burley's constants. Bit `r` of the result depends only on bits `0..=r` of
/// `x` and on `seed` (an addition carries upwards, and a product with an even constant moves
/// every bit upwards), so each digit is flipped or not according to the digits before it
/// only, as in Owen's scramble, with the hash standing in for an independent random flip per
/// prefix. Each digit string maps to a uniform one over the seed, since `x + seed` is uniform
/// and the rest is a bijection.
#[inline(always)]
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// The top 24 bits of a 32-bit fraction as an f32 in `[0, 1)`: exact, and at most
/// [`super::ONE_MINUS_EPSILON`].
#[inline(always)]
fn to_unit(x: u32) -> f32 {
    (x >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// Sample `index` of the point whose scramble seeds are `seeds`. Dimension 0, the base-2
/// radical inverse, is the bit-reversed index, so its reversed digits are the index itself.
#[inline(always)]
fn sample(index: u32, seeds: [u32; 2]) -> Vec2 {
    let x = laine_karras(index, seeds[0]).reverse_bits();
    let y = laine_karras(sobol_1_reversed(index), seeds[1]).reverse_bits();
    Vec2::new(to_unit(x), to_unit(y))
}

impl HemisphereSampler for SobolSampler {
    /// Hashes the point's two scramble seeds once; each sample is then straight-line integer
    /// code (shifts, masks, products, bit reversals), which vectorises.
    #[inline(always)]
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]) {
        let seeds = self.scramble_seeds(point, replicate);
        for (k, u) in (first..).zip(out.iter_mut()) {
            *u = sample(k, seeds);
        }
    }

    fn structure(&self) -> Structure {
        Structure::Sequence { power_of_two: true }
    }

    fn samples_per_point(&self) -> u32 {
        self.samples
    }

    fn name(&self) -> &'static str {
        "sobol"
    }
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;

    /// Dimension 1 from its direction numbers, one index bit at a time.
    fn sobol_1_by_directions(index: u32) -> u32 {
        let (mut x, mut v) = (0u32, 1u32 << 31);
        for bit in 0..32 {
            if index >> bit & 1 == 1 {
                x ^= v;
            }
            v ^= v >> 1;
        }
        x
    }

    fn fill(s: &SobolSampler, point: PointId, replicate: u32, first: u32, n: usize) -> Vec<Vec2> {
        let mut out = vec![Vec2::ZERO; n];
        s.fill_replicate(point, replicate, first, &mut out);
        out
    }

    #[test]
    fn dimension_1_is_sobols_second_generator_matrix() {
        let reversed = |k: u32| sobol_1_reversed(k).reverse_bits();
        let firsts: Vec<f64> = (0..8)
            .map(|k| f64::from(reversed(k)) / 2f64.powi(32))
            .collect();
        assert_eq!(firsts, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875]);
        let far = [
            u32::MAX,
            u32::MAX - 1,
            1 << 31,
            (1 << 31) + 12345,
            0xdead_beef,
        ];
        for k in (0..70_000).chain(far) {
            assert_eq!(reversed(k), sobol_1_by_directions(k), "{k}");
        }
    }

    #[test]
    fn the_hash_is_a_nested_uniform_scramble() {
        for seed in [0, 1, 0x9e37_79b9, u32::MAX] {
            // Bit r of the result depends on bits 0..=r only: changing any higher bit leaves
            // the lower bits of the result as they were.
            for x in (0..2000u32).map(|i| i.wrapping_mul(0x2545_f491) ^ seed) {
                for r in 0..31 {
                    let low = (2u32 << r).wrapping_sub(1);
                    let flipped = x ^ (1 << (r + 1 + x % (31 - r)));
                    let (a, b) = (laine_karras(x, seed), laine_karras(flipped, seed));
                    assert_eq!(a & low, b & low, "seed {seed} x {x} bit {r}");
                }
            }
            // So on the low m bits it is a permutation (for every m; here m = 12).
            let images: HashSet<u32> = (0..4096).map(|x| laine_karras(x, seed) & 4095).collect();
            assert_eq!(images.len(), 4096, "seed {seed}");
        }
    }

    /// Every run of 2^m samples from a multiple of 2^m, m = 0..=12, of several points and
    /// replicates is a (0,m,2)-net: one sample in each box of every shape 2^-a × 2^-(m-a).
    /// The values are exact multiples of 2^-24, so the boxes are counted exactly.
    #[test]
    fn power_of_two_runs_are_nets() {
        let s = SobolSampler::new(1 << 12, 3);
        for point in [0, 1, 977, u64::MAX] {
            for replicate in [0, 1, 7] {
                for m in 0..=12u32 {
                    let n = 1u32 << m;
                    for first in [0, n, 5 * n, (1 << 31) / n * n] {
                        let points = fill(&s, point, replicate, first, n as usize);
                        for a in 0..=m {
                            let boxes: HashSet<(u32, u32)> = points
                                .iter()
                                .map(|u| {
                                    let x = (f64::from(u.x) * f64::from(1u32 << a)) as u32;
                                    let y = (f64::from(u.y) * f64::from(1u32 << (m - a))) as u32;
                                    (x, y)
                                })
                                .collect();
                            assert_eq!(
                                boxes.len(),
                                n as usize,
                                "point {point} replicate {replicate} from {first}: 2^{a} x 2^{}",
                                m - a
                            );
                        }
                    }
                }
            }
        }
    }

    /// The mean over many points of each point's estimate of an integrand matches the
    /// integral within 4 standard errors (the spread of the points' estimates over √n): a
    /// smooth integrand and a discontinuous one, at powers of two and other counts.
    #[test]
    fn estimates_are_unbiased_over_points_and_seeds() {
        let smooth = |u: Vec2| f64::from(u.x).exp() * f64::from(u.y).powi(2);
        let edge = |u: Vec2| f64::from(u8::from(u.x + u.y < 0.8));
        let cases: [(&dyn Fn(Vec2) -> f64, f64); 2] =
            [(&smooth, (std::f64::consts::E - 1.0) / 3.0), (&edge, 0.32)];
        for (f, exact) in cases {
            for n in [1usize, 7, 16, 64] {
                for replicate in [0, 3] {
                    let estimates: Vec<f64> = (0..4000u64)
                        .map(|p| {
                            let s = SobolSampler::new(n as u32, p / 100);
                            let u = fill(&s, p, replicate, 0, n);
                            u.into_iter().map(f).sum::<f64>() / n as f64
                        })
                        .collect();
                    let count = estimates.len() as f64;
                    let mean = estimates.iter().sum::<f64>() / count;
                    let var =
                        estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (count - 1.0);
                    let se = (var / count).sqrt();
                    assert!(
                        (mean - exact).abs() <= 4.0 * se + 1e-6,
                        "{n} samples, replicate {replicate}: {mean} ± {se}, exact {exact}"
                    );
                }
            }
        }
    }
}
