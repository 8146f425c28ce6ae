//! What the estimator is asked for: the points and the configuration.

use glam::Vec3;

use super::directions::{self, Distribution, Weight};
use super::{QueryMode, Rho};
use crate::error::{Error, Result};
use crate::geom::spawn::OwnSurface;
use crate::sampling::PointId;

/// A point to estimate obscurance at.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Which point: the key of every random number it draws.
    pub id: PointId,
    /// Position.
    pub p: Vec3,
    /// Unit hemisphere axis (the shading normal).
    pub n: Vec3,
    /// Unit normal of the side rays leave from (the geometric normal); the spawn offset goes
    /// along it.
    pub leave_dir: Vec3,
    /// The point's own surface, which never counts as a contact
    /// ([`crate::scene::ContactIndex`]).
    pub own: OwnSurface,
}

/// What is estimated: ρ, dmax and the directions ([`directions`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EstimatorConfig {
    /// The obscurance function.
    pub rho: Rho,
    /// dmax: hits at or beyond it count as misses.
    pub max_distance: f32,
    /// How rays are submitted to the backend ([`QueryMode::Stream`] by default).
    pub queries: QueryMode,
    /// How sample directions are distributed (cosine by default).
    pub distribution: Distribution,
    /// How each direction's ρ is weighted (cosine by default).
    pub weight: Weight,
    /// Half-angle in degrees of the cone around the normal directions are drawn from, in
    /// (0, 90] (90, the hemisphere, by default).
    pub spread_degrees: f32,
    /// Hits nearer than this do not count: every ray starts this far along its direction
    /// from its origin (0 by default).
    pub min_distance: f32,
}

impl EstimatorConfig {
    /// A checked configuration: `max_distance` must be finite and positive.
    pub fn new(rho: Rho, max_distance: f32) -> Result<Self> {
        if !(max_distance.is_finite() && max_distance > 0.0) {
            return Err(Error::invalid_field(
                "max_distance",
                max_distance,
                "must be finite and greater than 0",
            ));
        }
        Ok(EstimatorConfig {
            rho,
            max_distance,
            queries: QueryMode::default(),
            distribution: Distribution::default(),
            weight: Weight::default(),
            spread_degrees: Self::HEMISPHERE_DEGREES,
            min_distance: 0.0,
        })
    }

    /// The default spread: the whole hemisphere.
    pub const HEMISPHERE_DEGREES: f32 = 90.0;

    /// The same configuration with rays submitted as `queries`.
    pub fn with_queries(self, queries: QueryMode) -> Self {
        EstimatorConfig { queries, ..self }
    }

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
        v
    }

    /// The kernel's warp for these options.
    pub(crate) fn warp(&self) -> directions::Warp {
        directions::Warp::new(self.distribution, self.weight, self.spread_degrees)
    }
}
