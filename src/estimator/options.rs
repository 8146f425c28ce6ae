//! The configuration's direction options ([`super::directions`]): checked setters, what the
//! outputs record, and the kernel's warp.

use super::EstimatorConfig;
use super::directions::{self, Distribution, WarpKind, Weight};
use crate::error::{Error, Result};

impl EstimatorConfig {
    /// The same configuration with directions distributed as `distribution` and weighted by
    /// `weight`; the unweighted estimate from cosine-distributed directions is refused (its
    /// per-sample weight 1/cos θ has unbounded variance).
    pub fn with_distribution(self, distribution: Distribution, weight: Weight) -> Result<Self> {
        if (distribution, weight) == (Distribution::Cosine, Weight::Unweighted) {
            return Err(Error::invalid_field(
                "weight",
                weight,
                "needs the uniform distribution (cosine-distributed directions weighted by \
                 1/cos θ have unbounded variance)",
            ));
        }
        Ok(EstimatorConfig {
            distribution,
            weight,
            ..self
        })
    }

    /// The same configuration with directions drawn from the cone of half-angle
    /// `spread_degrees` around the normal, which must be in (0, 90].
    pub fn with_spread(self, spread_degrees: f32) -> Result<Self> {
        if !(spread_degrees > 0.0 && spread_degrees <= Self::HEMISPHERE_DEGREES) {
            return Err(Error::invalid_field(
                "spread",
                spread_degrees,
                "must be in (0, 90] degrees",
            ));
        }
        Ok(EstimatorConfig {
            spread_degrees,
            ..self
        })
    }

    /// The same configuration with hits nearer than `min_distance` ignored; it must be finite,
    /// at least 0 and less than dmax.
    pub fn with_min_distance(self, min_distance: f32) -> Result<Self> {
        if !(min_distance.is_finite() && min_distance >= 0.0 && min_distance < self.max_distance) {
            return Err(Error::invalid_field(
                "min_distance",
                min_distance,
                format!(
                    "must be finite, at least 0 and less than dmax ({})",
                    self.max_distance
                ),
            ));
        }
        Ok(EstimatorConfig {
            min_distance,
            ..self
        })
    }

    /// The same configuration with the sampler's points reaching the polar warps through
    /// `warp`.
    pub fn with_warp(self, warp: WarpKind) -> Self {
        EstimatorConfig { warp, ..self }
    }

    /// The options that differ from their defaults, as (key, value) pairs in a fixed order:
    /// what outputs record on top of ρ and dmax, so default outputs keep their bytes.
    pub fn direction_options(&self) -> Vec<(&'static str, String)> {
        let mut v = Vec::new();
        if self.distribution != Distribution::default() {
            v.push(("distribution", self.distribution.to_string()));
        }
        if self.weight != Weight::default() {
            v.push(("weight", self.weight.to_string()));
        }
        if self.spread_degrees != Self::HEMISPHERE_DEGREES {
            v.push(("spread", self.spread_degrees.to_string()));
        }
        if self.min_distance != 0.0 {
            v.push(("min_distance", self.min_distance.to_string()));
        }
        if self.warp != WarpKind::default() {
            v.push(("warp", self.warp.to_string()));
        }
        v
    }

    /// The kernel's polar warp for these options.
    pub(crate) fn kernel_warp(&self) -> directions::Warp {
        directions::Warp::new(self.distribution, self.weight, self.spread_degrees)
    }
}
