//! The flags that choose the estimator's directions: distribution, weight, spread, minimum
//! distance and warp ([`obscurance::estimator::directions`]).

use anyhow::{Result, bail};
use clap::Args;

use obscurance::estimator::{Distribution, EstimatorConfig, WarpKind, Weight};

use super::flag_error;

/// How directions are drawn and weighted (docs/estimator-options.md).
#[derive(Debug, Args)]
pub struct DirectionArgs {
    /// Sample directions: cosine (density ∝ cos θ) or uniform over solid angle; the estimate
    /// is the same quantity either way, with a different variance [default: cosine, or
    /// uniform with --weight none]. With a cone of half-angle α (--spread), each sample counts
    /// as: cosine distribution, cosine weight: ρ; uniform, cosine weight: ρ · 2 cos θ /
    /// (1 + cos α); uniform, weight none: ρ; cosine, weight none: refused (unbounded
    /// variance). See docs/estimator-options.md.
    #[arg(long)]
    pub distribution: Option<Distribution>,
    /// Weight of each direction's ρ: cosine, W = (1/π)∫ρ cos θ dω (the obscurance), or none,
    /// W = (1/2π)∫ρ dω (unweighted ambient occlusion as some bakers compute it; needs --distribution uniform,
    /// the default with it).
    #[arg(long, default_value = "cosine")]
    pub weight: Weight,
    /// Half-angle in degrees, in (0, 90], of the cone around the normal that directions are
    /// drawn from; W is then the (cosine- or un-) weighted mean of ρ over that cone.
    #[arg(
        long,
        value_name = "DEG",
        default_value_t = 90.0,
        allow_negative_numbers = true
    )]
    pub spread: f32,
    /// Hits nearer than this do not occlude: every ray starts this far along its direction
    /// (like a ray's t_min), on every backend and query mode. In [0, dmax).
    #[arg(
        long,
        value_name = "D",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub min_distance: f32,
    /// How the sampler's unit-square points reach the direction warps: polar (φ = 2π u1, θ
    /// from u2, the paper's) or concentric (Shirley–Chiu's concentric map of the square onto
    /// the disk first, which keeps each stratum compact; with the cosine distribution it is
    /// Malley's method). Every distribution, weight and spread works with either.
    #[arg(long, default_value = "polar")]
    pub warp: WarpKind,
}

impl DirectionArgs {
    /// `estimator` with these directions.
    pub fn apply(&self, estimator: EstimatorConfig) -> Result<EstimatorConfig> {
        if self.distribution == Some(Distribution::Cosine) && self.weight == Weight::Unweighted {
            bail!(
                "--weight none needs --distribution uniform (cosine-distributed directions \
                 weighted by 1/cos θ have unbounded variance)"
            );
        }
        let distribution = self
            .distribution
            .unwrap_or(self.weight.natural_distribution());
        let flags = [("spread", "--spread"), ("min_distance", "--min-distance")];
        let error = |e| flag_error(e, &flags);
        estimator
            .with_distribution(distribution, self.weight)
            .and_then(|e| e.with_spread(self.spread))
            .and_then(|e| e.with_min_distance(self.min_distance))
            .map(|e| e.with_warp(self.warp))
            .map_err(error)
    }
}
