//! Which directions the estimator samples and how it weights them: the distribution of the
//! directions (cosine or uniform), the weight each direction's ρ gets (cosine or none), the
//! cone they are drawn from (the spread), the distance below which hits do not count, and
//! whether the sampler's points pass through the concentric map first ([`WarpKind`]).
//!
//! With a cone of half-angle α around the normal (α = 90° is the hemisphere), the estimate is
//! - weight cosine: W = ∫ ρ cos θ dω / ∫ cos θ dω over the cone, which is
//!   (1/π) ∫ ρ cos θ dω over the hemisphere;
//! - weight none: W = ∫ ρ dω / ∫ dω over the cone, which is (1/2π) ∫ ρ dω over the hemisphere.
//!
//! Cosine-distributed samples (pdf cos θ / (π sin²α)) estimate the cosine weight as the plain
//! mean of ρ. Uniform samples (pdf 1 / (2π (1 − cos α))) estimate the unweighted mean as the
//! plain mean of ρ, and the cosine weight as the mean of ρ · 2 cos θ / (1 + cos α). The
//! remaining pair, cosine-distributed samples weighted by (1 + cos α) / (2 cos θ), has
//! unbounded variance over the hemisphere and is refused.

use std::fmt;
use std::str::FromStr;

/// How the estimator distributes its sample directions over the cone.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Distribution {
    /// Density proportional to cos θ (the paper's warp).
    #[default]
    Cosine,
    /// Uniform over solid angle.
    Uniform,
}

/// How each direction's ρ counts in the estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Weight {
    /// By cos θ: W = (1/π) ∫ ρ cos θ dω over the hemisphere (the obscurance of the paper).
    #[default]
    Cosine,
    /// Not at all: W = (1/2π) ∫ ρ dω over the hemisphere (the unweighted ambient occlusion some bakers compute).
    Unweighted,
}

/// How the sampler's unit-square points reach the polar warps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum WarpKind {
    /// As they are: φ = 2π u.x and the distribution's θ from u.y (the paper's warp).
    #[default]
    Polar,
    /// Through the concentric map first ([`crate::sampling::warp::concentric_square`]):
    /// Shirley and Chiu's disk point, so each stratum stays compact on the hemisphere.
    Concentric,
}

impl WarpKind {
    /// Every warp, in the CLI's order.
    pub const ALL: [WarpKind; 2] = [WarpKind::Polar, WarpKind::Concentric];

    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            WarpKind::Polar => "polar",
            WarpKind::Concentric => "concentric",
        }
    }
}

impl Distribution {
    /// Every distribution, in the CLI's order.
    pub const ALL: [Distribution; 2] = [Distribution::Cosine, Distribution::Uniform];

    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            Distribution::Cosine => "cosine",
            Distribution::Uniform => "uniform",
        }
    }
}

impl Weight {
    /// Every weight, in the CLI's order.
    pub const ALL: [Weight; 2] = [Weight::Cosine, Weight::Unweighted];

    /// The name, as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            Weight::Cosine => "cosine",
            Weight::Unweighted => "none",
        }
    }

    /// The distribution that estimates this weight with the plain mean of ρ: cosine for the
    /// cosine weight, uniform for none.
    pub fn natural_distribution(self) -> Distribution {
        match self {
            Weight::Cosine => Distribution::Cosine,
            Weight::Unweighted => Distribution::Uniform,
        }
    }
}

macro_rules! named {
    ($t:ident, $what:literal, $expected:literal) => {
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }

        impl FromStr for $t {
            type Err = String;

            fn from_str(s: &str) -> Result<Self, String> {
                $t::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
                    format!(
                        concat!("unknown ", $what, " `{}` (expected ", $expected, ")"),
                        s
                    )
                })
            }
        }
    };
}

named!(Distribution, "distribution", "cosine or uniform");
named!(Weight, "weight", "cosine or none");
named!(WarpKind, "warp", "polar or concentric");

/// The warp the ray kernel applies to each unit-square sample, with the cone folded in, and
/// whether each sample's ρ is weighted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Warp {
    /// Cosine-distributed in the cone of sin²α = `sin2_max`; weight 1.
    Cosine {
        /// sin²α (exactly 1 for the hemisphere).
        sin2_max: f32,
    },
    /// Uniform in the cone of 1 − cos α = `one_minus_cos_max`; weight 1.
    Uniform {
        /// 1 − cos α (exactly 1 for the hemisphere).
        one_minus_cos_max: f32,
    },
    /// Uniform in the cone; each sample's ρ weighted by cos θ · `scale`, scale = 2 / (1 + cos α).
    UniformCosine {
        /// 1 − cos α.
        one_minus_cos_max: f32,
        /// 2 / (1 + cos α) (exactly 2 for the hemisphere).
        scale: f32,
    },
}

impl Warp {
    /// The warp for `distribution` and `weight` in the cone of half-angle `spread_degrees`
    /// (in (0, 90], checked by the configuration; cosine-distributed unweighted is refused
    /// there too).
    pub(crate) fn new(distribution: Distribution, weight: Weight, spread_degrees: f32) -> Warp {
        let (sin2_max, one_minus_cos_max, scale) = if spread_degrees >= 90.0 {
            (1.0, 1.0, 2.0)
        } else {
            let a = f64::from(spread_degrees).to_radians();
            let (s, c) = a.sin_cos();
            ((s * s) as f32, (1.0 - c) as f32, (2.0 / (1.0 + c)) as f32)
        };
        match (distribution, weight) {
            (Distribution::Uniform, Weight::Cosine) => Warp::UniformCosine {
                one_minus_cos_max,
                scale,
            },
            (Distribution::Uniform, Weight::Unweighted) => Warp::Uniform { one_minus_cos_max },
            (Distribution::Cosine, _) => Warp::Cosine { sin2_max },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for d in Distribution::ALL {
            assert_eq!(d.name().parse::<Distribution>(), Ok(d));
        }
        for w in Weight::ALL {
            assert_eq!(w.name().parse::<Weight>(), Ok(w));
        }
        for k in WarpKind::ALL {
            assert_eq!(k.name().parse::<WarpKind>(), Ok(k));
        }
        assert_eq!(
            "shirley".parse::<WarpKind>(),
            Err("unknown warp `shirley` (expected polar or concentric)".to_owned())
        );
        assert_eq!(
            "Cosine".parse::<Distribution>(),
            Err("unknown distribution `Cosine` (expected cosine or uniform)".to_owned())
        );
        assert_eq!(
            "unweighted".parse::<Weight>(),
            Err("unknown weight `unweighted` (expected cosine or none)".to_owned())
        );
    }

    #[test]
    fn the_hemisphere_folds_in_exactly() {
        assert_eq!(
            Warp::new(Distribution::Cosine, Weight::Cosine, 90.0),
            Warp::Cosine { sin2_max: 1.0 }
        );
        assert_eq!(
            Warp::new(Distribution::Uniform, Weight::Cosine, 90.0),
            Warp::UniformCosine {
                one_minus_cos_max: 1.0,
                scale: 2.0
            }
        );
        let Warp::Uniform { one_minus_cos_max } =
            Warp::new(Distribution::Uniform, Weight::Unweighted, 60.0)
        else {
            panic!("uniform, unweighted");
        };
        assert!((one_minus_cos_max - 0.5).abs() < 1e-7);
    }
}
