//! The flags of adaptive sampling, shared by render, points and bake
//! ([`obscurance::estimator::adaptive`], docs/adaptive.md).

use anyhow::{Result, anyhow, bail};
use clap::Args;

use obscurance::estimator::AdaptiveConfig;
use obscurance::jobs::adaptive::{AdaptiveSummary, schedule_for};
use obscurance::sampling::SamplerConfig;

use super::flag_error;

/// The flags behind [`AdaptiveConfig`]'s fields.
pub const ADAPTIVE_FLAGS: [(&str, &str); 4] = [
    ("target", "--adaptive"),
    ("confidence", "--confidence"),
    ("min_samples", "--min-samples"),
    ("max_samples", "--max-samples"),
];

/// Adaptive sampling: each estimate takes rounds of samples until its confidence interval is
/// narrow enough (docs/adaptive.md).
#[derive(Debug, Args)]
pub struct AdaptiveArgs {
    /// Sample adaptively: each estimate takes rounds of samples until the half-width of its
    /// confidence interval is at most ERR (absolute, in obscurance units) or --max-samples is
    /// reached. --samples is then the grid of each round for systematic and stratified and is
    /// unused by random, halton and sobol.
    #[arg(long, value_name = "ERR", allow_negative_numbers = true)]
    pub adaptive: Option<f32>,
    /// With --adaptive: the confidence level of the interval, in (0, 1) [default: 0.95].
    #[arg(long, value_name = "C", allow_negative_numbers = true)]
    pub confidence: Option<f32>,
    /// With --adaptive: samples every estimate takes before its first check, rounded up to
    /// the sampler's first round [default: 16].
    #[arg(long, value_name = "N")]
    pub min_samples: Option<u32>,
    /// With --adaptive: samples no estimate takes more of (the last round is the largest
    /// that fits) [default: 1024].
    #[arg(long, value_name = "N")]
    pub max_samples: Option<u32>,
}

impl AdaptiveArgs {
    /// The configuration the flags give, or `None` without --adaptive; refuses the other
    /// flags without it, values out of range, and a --max-samples the sampler's first round
    /// does not fit.
    pub fn config(&self, sampler: SamplerConfig) -> Result<Option<AdaptiveConfig>> {
        let Some(target) = self.adaptive else {
            let given = [
                ("--confidence", self.confidence.is_some()),
                ("--min-samples", self.min_samples.is_some()),
                ("--max-samples", self.max_samples.is_some()),
            ];
            if let Some((flag, _)) = given.iter().find(|(_, g)| *g) {
                bail!("{flag} is an adaptive-sampling option; it needs --adaptive ERR");
            }
            return Ok(None);
        };
        let config = AdaptiveConfig {
            target,
            confidence: self
                .confidence
                .unwrap_or(AdaptiveConfig::DEFAULT_CONFIDENCE),
            min_samples: self
                .min_samples
                .unwrap_or(AdaptiveConfig::DEFAULT_MIN_SAMPLES),
            max_samples: self
                .max_samples
                .unwrap_or(AdaptiveConfig::DEFAULT_MAX_SAMPLES),
        };
        schedule_for(&config, sampler).map_err(|e| {
            let message = flag_error(e, &ADAPTIVE_FLAGS).to_string();
            anyhow!(message.replace("min_samples (", "--min-samples ("))
        })?;
        Ok(Some(config))
    }

    /// Refuses `flag` (an option adaptive sampling cannot do yet) with --adaptive.
    pub fn refuse_with(&self, flag: &str, given: bool) -> Result<()> {
        if self.adaptive.is_some() && given {
            bail!("{flag} cannot be combined with --adaptive yet");
        }
        Ok(())
    }
}

/// The summary line's words for an adaptive job's items of `unit`.
pub fn summary(s: &AdaptiveSummary, unit: &str) -> String {
    format!(
        "adaptive: mean {:.1} samples, max {}, {:.1}% of {unit} at the maximum",
        s.mean_samples,
        s.max_samples,
        100.0 * s.at_max
    )
}
