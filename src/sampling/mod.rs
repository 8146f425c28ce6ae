//! Point sets in the unit square for hemisphere sampling, one file per sampler.
//!
//! A sampler yields points `u ∈ [0,1)²` only; the estimator warps them to directions (see
//! [`warp`]), so point sets and warps are tested separately. Every value is a pure function of
//! (seed, point, sample index, dimension): results never depend on threads or tile order.

mod grid;
mod halton;
mod random;
mod sobol;
mod stratified;
mod systematic;
pub mod warp;

use std::fmt;
use std::str::FromStr;

use glam::Vec2;

pub use halton::{HaltonSampler, radical_inverse};
pub use random::RandomSampler;
pub use sobol::SobolSampler;
pub use stratified::StratifiedSampler;
pub use systematic::SystematicSampler;

/// Identifies a surface point (a pixel, a row of a points file, a vertex or a texel).
pub type PointId = u64;

/// The largest f32 below 1.
pub const ONE_MINUS_EPSILON: f32 = 1.0 - f32::EPSILON / 2.0;

/// Most samples one point may take (1024×1024).
pub const MAX_SAMPLES_PER_POINT: u32 = 1 << 20;

/// A source of unit-square sample points for hemisphere sampling.
///
/// A sampler is immutable: [`HemisphereSampler::fill`] is a pure function of (seed, point,
/// sample index, dimension), so one sampler is shared by reference between every thread, and
/// any sample of any point can be asked for in any order.
pub trait HemisphereSampler: Send + Sync {
    /// Dimensions 0 and 1 of samples `first, first + 1, …` of `point`, one per element of
    /// `out`: those of replicate 0.
    #[inline(always)]
    fn fill(&self, point: PointId, first: u32, out: &mut [Vec2]) {
        self.fill_replicate(point, 0, first, out);
    }

    /// [`HemisphereSampler::fill`] for one of the point's independent randomisations: replicate
    /// `r` is the same construction (grid, sequence) with its random offsets, scrambles and
    /// jitters hashed from (seed, point, `r`), so different replicates are independent and
    /// replicate 0 is [`HemisphereSampler::fill`]. Adaptive sampling estimates a point's error
    /// from the spread of its replicates ([`Structure`]).
    fn fill_replicate(&self, point: PointId, replicate: u32, first: u32, out: &mut [Vec2]);

    /// How the sampler's samples may be extended and replicated ([`Structure`]).
    fn structure(&self) -> Structure;

    /// Samples each point takes.
    fn samples_per_point(&self) -> u32;

    /// The sampler's name, as the CLI spells it.
    fn name(&self) -> &'static str;
}

/// How a sampler's samples may be extended, which decides the rounds adaptive sampling takes
/// and how it estimates a point's error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Structure {
    /// Every sample independent of every other (uniform random): any count, and the error
    /// from the spread of the samples themselves.
    Independent,
    /// A randomised low-discrepancy sequence (Halton, Sobol): every prefix is balanced, and
    /// most of all prefixes of a power-of-two length where `power_of_two` is set. A point's
    /// error comes from the spread of independent replicates of equal length.
    Sequence {
        /// Whether only power-of-two prefixes keep the sequence's balance.
        power_of_two: bool,
    },
    /// A whole grid of `samples` (systematic, stratified): only whole grids are balanced, so
    /// a point takes whole grids, each a fresh replicate, and its error comes from the spread
    /// of the grids' means.
    Grid {
        /// Samples per grid.
        samples: u32,
    },
}

/// Which sampler to use; the values match the CLI's `--sampler`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SamplerKind {
    /// Independent uniform random samples.
    Random,
    /// Halton (bases 2, 3, …) with a Cranley–Patterson rotation.
    Halton,
    /// One random offset per point shifting a regular n1×n2 grid.
    Systematic,
    /// One uniform sample inside each of the n1×n2 strata.
    Stratified,
    /// Sobol (dimensions 0 and 1) with a hash-based Owen scramble per point.
    Sobol,
}

impl SamplerKind {
    /// Every kind: the paper's four in its order, then Sobol.
    pub const ALL: [SamplerKind; 5] = [
        SamplerKind::Random,
        SamplerKind::Halton,
        SamplerKind::Systematic,
        SamplerKind::Stratified,
        SamplerKind::Sobol,
    ];

    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            SamplerKind::Random => "random",
            SamplerKind::Halton => "halton",
            SamplerKind::Systematic => "systematic",
            SamplerKind::Stratified => "stratified",
            SamplerKind::Sobol => "sobol",
        }
    }

    /// Whether the kind needs an n1×n2 grid.
    pub fn needs_grid(self) -> bool {
        matches!(self, SamplerKind::Systematic | SamplerKind::Stratified)
    }
}

impl fmt::Display for SamplerKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for SamplerKind {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        SamplerKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                format!(
                    "unknown sampler `{s}` (expected random, halton, systematic, stratified or sobol)"
                )
            })
    }
}

/// Where Halton's Cranley–Patterson offset comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CpMode {
    /// A fresh offset per point (pixel): no visible pattern.
    #[default]
    Point,
    /// One offset for the whole image or point set.
    Global,
    /// No offset: plain Halton, the same points for every point (pixel). Biased and patterned;
    /// the study's and the stability tests' `halton-norot`, never offered by the CLI's `--cp`.
    None,
}

/// Samples per point: `n1 × n2` (longitude × latitude strata for the grid samplers).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SampleCount {
    /// Divisions in φ.
    pub n1: u32,
    /// Divisions in sin²θ.
    pub n2: u32,
    /// Whether the count was given as a grid (`N1xN2`) rather than a plain `N`.
    pub is_grid: bool,
}

impl SampleCount {
    /// An `n1 × n2` grid.
    pub fn grid(n1: u32, n2: u32) -> Self {
        SampleCount {
            n1,
            n2,
            is_grid: true,
        }
    }

    /// Total samples per point.
    pub fn total(&self) -> u32 {
        self.n1 * self.n2
    }

    /// The grid a sampler of `kind` uses: a plain `N` is `√N × √N` for the grid samplers (an
    /// error if `N` is not a perfect square) and `N × 1` for the others.
    pub fn for_sampler(self, kind: SamplerKind) -> Result<SampleCount, String> {
        if self.is_grid || !kind.needs_grid() {
            return Ok(self);
        }
        let n = self.total();
        let r = (n as f64).sqrt().round() as u32;
        if r * r != n {
            return Err(format!(
                "samples {n}: {kind} sampling needs a grid; {n} is not a perfect square (give N1xN2, e.g. 4x4)"
            ));
        }
        Ok(SampleCount::grid(r, r))
    }
}

impl fmt::Display for SampleCount {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.is_grid {
            write!(f, "{}x{}", self.n1, self.n2)
        } else {
            write!(f, "{}", self.total())
        }
    }
}

impl FromStr for SampleCount {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let parse = |t: &str| -> Result<u32, String> {
            t.trim().parse::<u32>().map_err(|_| {
                format!("invalid sample count `{s}` (expected N or N1xN2, e.g. 16 or 4x4)")
            })
        };
        let count = match s.split_once(['x', 'X']) {
            Some((a, b)) => SampleCount::grid(parse(a)?, parse(b)?),
            None => SampleCount {
                n1: parse(s)?,
                n2: 1,
                is_grid: false,
            },
        };
        let total = u64::from(count.n1) * u64::from(count.n2);
        if total == 0 {
            return Err(format!("sample count `{s}` must be at least 1"));
        }
        if total > u64::from(MAX_SAMPLES_PER_POINT) {
            return Err(format!(
                "sample count `{s}` is {total} per point; the most allowed is {MAX_SAMPLES_PER_POINT}"
            ));
        }
        Ok(count)
    }
}

/// Everything that defines a sampler.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerConfig {
    /// Which sampler.
    pub kind: SamplerKind,
    /// Samples per point.
    pub count: SampleCount,
    /// Seed of every random number.
    pub seed: u64,
    /// Halton's offset mode.
    pub cp: CpMode,
}

/// Builds the sampler `config.kind` and calls `$body` with it bound to `$s`, generically: the
/// one place where a runtime sampler choice becomes a static type.
#[macro_export]
macro_rules! with_sampler {
    ($config:expr, |$s:ident| $body:expr) => {{
        let config: $crate::sampling::SamplerConfig = $config;
        match config.kind {
            $crate::sampling::SamplerKind::Random => {
                let $s = $crate::sampling::RandomSampler::new(config.count.total(), config.seed);
                $body
            }
            $crate::sampling::SamplerKind::Halton => {
                let $s = $crate::sampling::HaltonSampler::new(
                    config.count.total(),
                    config.seed,
                    config.cp,
                );
                $body
            }
            $crate::sampling::SamplerKind::Systematic => {
                let $s = $crate::sampling::SystematicSampler::new(config.count, config.seed);
                $body
            }
            $crate::sampling::SamplerKind::Stratified => {
                let $s = $crate::sampling::StratifiedSampler::new(config.count, config.seed);
                $body
            }
            $crate::sampling::SamplerKind::Sobol => {
                let $s = $crate::sampling::SobolSampler::new(config.count.total(), config.seed);
                $body
            }
        }
    }};
}

/// A 64-bit hash of (seed, point, sample index, dimension): the root of every random number.
#[inline]
pub fn hash4(seed: u64, point: PointId, index: u32, dim: u32) -> u64 {
    hash_sample(point_key(seed, point), index, dim)
}

/// The part of [`hash4`] that depends on (seed, point) only, for samplers that hash many
/// samples of one point.
#[inline]
pub fn point_key(seed: u64, point: PointId) -> u64 {
    mix64(seed_key(seed) ^ point)
}

/// The part of [`hash4`] that depends on the seed only.
#[inline]
fn seed_key(seed: u64) -> u64 {
    mix64(seed ^ 0x9e37_79b9_7f4a_7c15)
}

/// A seed hashed once, for samplers that key many points on it:
/// `SeedKey::new(s).point_key(p) == point_key(s, p)`.
#[derive(Clone, Copy, Debug)]
struct SeedKey(u64);

impl SeedKey {
    fn new(seed: u64) -> Self {
        SeedKey(seed_key(seed))
    }

    /// [`point_key`] of (seed, `point`), one mix from the hashed seed.
    #[inline]
    fn point_key(self, point: PointId) -> u64 {
        mix64(self.0 ^ point)
    }

    /// The key of one replicate of `point`: [`SeedKey::point_key`] for replicate 0, and for
    /// the others that key mixed with the replicate number.
    #[inline]
    fn replicate_key(self, point: PointId, replicate: u32) -> u64 {
        replicate_key(self.point_key(point), replicate)
    }
}

/// A point key (from [`point_key`]) turned into the key of the point's replicate `replicate`:
/// unchanged for replicate 0, so that replicate 0 is the point's only randomisation when it
/// takes a fixed count.
#[inline]
pub fn replicate_key(key: u64, replicate: u32) -> u64 {
    if replicate == 0 {
        key
    } else {
        mix64(key ^ (u64::from(replicate) << 32 | 0x5eed_u64).wrapping_mul(0x9e37_79b9_7f4a_7c15))
    }
}

/// [`hash4`] from a [`point_key`]: `hash_sample(point_key(s, p), i, d) == hash4(s, p, i, d)`.
#[inline]
pub fn hash_sample(key: u64, index: u32, dim: u32) -> u64 {
    mix64(key ^ ((u64::from(index) << 32) | u64::from(dim)))
}

/// A uniform value in `[0, 1)` from a hash: its top 24 bits.
#[inline]
pub fn hash_to_unit(h: u64) -> f32 {
    (h >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// Two uniform values in `[0, 1)` from one hash.
#[inline]
pub fn hash_to_unit2(h: u64) -> Vec2 {
    let scale = 1.0 / (1u64 << 24) as f32;
    Vec2::new(
        (h >> 40) as f32 * scale,
        ((h >> 8) & 0xff_ffff) as f32 * scale,
    )
}

/// Murmur3's 64-bit finaliser: every input bit affects every output bit.
#[inline]
fn mix64(mut x: u64) -> u64 {
    x ^= x >> 33;
    x = x.wrapping_mul(0xff51_afd7_ed55_8ccd);
    x ^= x >> 33;
    x = x.wrapping_mul(0xc4ce_b9fe_1a85_ec53);
    x ^ (x >> 33)
}

#[cfg(test)]
mod tests;
