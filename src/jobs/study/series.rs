//! The study's series: fixed sample counts (`4x4`) and adaptive targets (`adaptive:0.02`),
//! and how an adaptive entry becomes a sampler and a schedule.

use std::fmt;
use std::str::FromStr;

use super::StudySampler;
use crate::error::{Error, Result};
use crate::estimator::{AdaptiveConfig, AdaptiveSchedule};
use crate::sampling::{SampleCount, SamplerConfig};

/// One entry of `--series`: a fixed count per pixel, or an adaptive target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SeriesEntry {
    /// Every pixel takes this many samples.
    Fixed(SampleCount),
    /// Every pixel samples until its confidence interval's half-width is within this target.
    Adaptive(f32),
}

impl SeriesEntry {
    /// The fixed count, where this is one.
    pub fn fixed(self) -> Option<SampleCount> {
        match self {
            SeriesEntry::Fixed(c) => Some(c),
            SeriesEntry::Adaptive(_) => None,
        }
    }

    /// The adaptive target, where this is one.
    pub fn target(self) -> Option<f32> {
        match self {
            SeriesEntry::Fixed(_) => None,
            SeriesEntry::Adaptive(t) => Some(t),
        }
    }

    /// `fixed` or `adaptive`: the kind of series the entry belongs to.
    pub fn kind(self) -> &'static str {
        match self {
            SeriesEntry::Fixed(_) => "fixed",
            SeriesEntry::Adaptive(_) => "adaptive",
        }
    }

    /// The entry as it can stand in a file name (`4x4`, `adaptive_0.02`).
    pub fn file_tag(self) -> String {
        self.to_string().replace(':', "_")
    }
}

impl fmt::Display for SeriesEntry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SeriesEntry::Fixed(c) => c.fmt(f),
            SeriesEntry::Adaptive(t) => write!(f, "adaptive:{t}"),
        }
    }
}

impl FromStr for SeriesEntry {
    type Err = String;

    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let Some(target) = s.strip_prefix("adaptive:") else {
            return s.parse().map(SeriesEntry::Fixed).map_err(|e| {
                format!("{e}; a series entry is a count (N or N1xN2) or adaptive:ERR")
            });
        };
        match target.parse::<f32>() {
            Ok(t) if t.is_finite() && t > 0.0 && t < 1.0 => Ok(SeriesEntry::Adaptive(t)),
            _ => Err(format!(
                "invalid series entry `{s}`: the target of adaptive:ERR must be a number in (0, 1)"
            )),
        }
    }
}

impl From<SampleCount> for SeriesEntry {
    fn from(c: SampleCount) -> Self {
        SeriesEntry::Fixed(c)
    }
}

/// How the study's adaptive entries sample, besides their targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveStudy {
    /// The confidence level of each pixel's interval.
    pub confidence: f32,
    /// Samples every pixel takes before its first check.
    pub min_samples: u32,
    /// Samples no pixel takes more of.
    pub max_samples: u32,
    /// The grid of one round of the grid samplers (systematic, stratified).
    pub grid: SampleCount,
}

impl Default for AdaptiveStudy {
    fn default() -> Self {
        AdaptiveStudy {
            confidence: AdaptiveConfig::DEFAULT_CONFIDENCE,
            min_samples: AdaptiveConfig::DEFAULT_MIN_SAMPLES,
            max_samples: AdaptiveConfig::DEFAULT_MAX_SAMPLES,
            grid: SampleCount::grid(4, 4),
        }
    }
}

impl AdaptiveStudy {
    /// The adaptive configuration of `target`.
    pub fn config(&self, target: f32) -> AdaptiveConfig {
        AdaptiveConfig {
            target,
            confidence: self.confidence,
            min_samples: self.min_samples,
            max_samples: self.max_samples,
        }
    }

    /// The sampler an adaptive entry renders with: the grid samplers take `grid` per round;
    /// Halton tables every sample a replicate can take.
    pub fn sampler_config(&self, sampler: StudySampler, seed: u64) -> Result<SamplerConfig> {
        let count = if sampler.kind.needs_grid() {
            self.grid
        } else {
            SampleCount {
                n1: self.max_samples.max(1),
                n2: 1,
                is_grid: false,
            }
        };
        sampler
            .config(count, seed)
            .map_err(|e| Error::invalid_field("adaptive_grid", self.grid, strip_prefix(e)))
    }

    /// Checks that `target` makes a schedule with `sampler`; errors name the field at fault
    /// (`series`, `confidence`, `min_samples`, `max_samples`, `adaptive_grid`).
    pub fn check(&self, sampler: StudySampler, target: f32) -> Result<()> {
        let config = self.sampler_config(sampler, 0)?;
        let structure = crate::with_sampler!(config, |s| {
            crate::sampling::HemisphereSampler::structure(&s)
        });
        AdaptiveSchedule::new(&self.config(target), structure).map(|_| ())
    }
}

/// A sampler's message without its own `samples N:` prefix.
pub(super) fn strip_prefix(message: String) -> String {
    message
        .split_once(": ")
        .map_or(message.clone(), |(_, r)| r.to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::SamplerKind;

    #[test]
    fn entries_round_trip_and_bad_ones_name_themselves() {
        for s in ["4x4", "16", "adaptive:0.02", "adaptive:0.005"] {
            let e: SeriesEntry = s.parse().expect(s);
            assert_eq!(e.to_string(), s);
        }
        assert_eq!(
            "adaptive:0.04"
                .parse::<SeriesEntry>()
                .map(SeriesEntry::file_tag),
            Ok("adaptive_0.04".to_owned())
        );
        for bad in [
            "adaptive:",
            "adaptive:0",
            "adaptive:-1",
            "adaptive:x",
            "adaptive:nan",
        ] {
            let e = bad.parse::<SeriesEntry>().expect_err(bad);
            assert!(e.contains(bad) && !e.contains('\n'), "{e}");
        }
        assert!(
            "4y4"
                .parse::<SeriesEntry>()
                .expect_err("4y4")
                .contains("4y4")
        );
    }

    #[test]
    fn adaptive_checks_name_their_field() {
        let study = AdaptiveStudy::default();
        let halton = StudySampler::of(SamplerKind::Halton);
        assert!(study.check(halton, 0.02).is_ok());
        let tight = AdaptiveStudy {
            max_samples: 3,
            min_samples: 3,
            ..study
        };
        let field = |r: Result<()>| match r {
            Err(Error::InvalidField { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(tight.check(halton, 0.02)), "max_samples");
        let wide = AdaptiveStudy {
            confidence: 1.5,
            ..study
        };
        assert_eq!(field(wide.check(halton, 0.02)), "confidence");
        let odd = AdaptiveStudy {
            grid: SampleCount {
                n1: 5,
                n2: 1,
                is_grid: false,
            },
            ..study
        };
        let stratified = StudySampler::of(SamplerKind::Stratified);
        assert_eq!(field(odd.check(stratified, 0.02)), "adaptive_grid");
    }
}
