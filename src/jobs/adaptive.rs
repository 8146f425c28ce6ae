//! What every job that samples adaptively shares: the early check of a configuration against
//! a sampler, the provenance it records, an item's estimate from its points', the summary a
//! caller reports, and the PNG of the samples taken.

use std::path::{Path, PathBuf};

use crate::error::Result;
use crate::estimator::{AdaptiveConfig, AdaptiveEstimate, AdaptiveSchedule};
use crate::output::{self, PendingFile, PngColor, Provenance};
use crate::sampling::{HemisphereSampler, SamplerConfig};
use crate::with_sampler;

/// The schedule `config` gives the sampler `sampler` describes, built as a job builds it: a
/// caller can refuse a configuration (a `max_samples` the first round does not fit) before
/// loading or tracing anything.
pub fn schedule_for(config: &AdaptiveConfig, sampler: SamplerConfig) -> Result<AdaptiveSchedule> {
    with_sampler!(sampler, |s| AdaptiveSchedule::new(config, s.structure()))
}

/// The sample counts of a schedule's first and last rounds: the range of every point's
/// samples, and the scale of the samples PNG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RoundRange {
    /// Samples after the first round.
    pub min: u32,
    /// Samples after the last round.
    pub max: u32,
}

impl RoundRange {
    /// The range of `schedule`'s rounds.
    pub fn of(schedule: &AdaptiveSchedule) -> Self {
        RoundRange {
            min: schedule.min_samples(),
            max: schedule.max_samples(),
        }
    }

    /// Parses `MIN-MAX` as [`record`] writes it.
    pub fn parse(s: &str) -> Option<Self> {
        let (min, max) = s.split_once('-')?;
        let (min, max) = (min.parse().ok()?, max.parse().ok()?);
        (0 < min && min <= max).then_some(RoundRange { min, max })
    }
}

/// The provenance key of the rounds' range (`MIN-MAX`), which a merge reads back.
pub const ROUNDS_KEY: &str = "adaptive_rounds";

/// Records an adaptive job's configuration (target, confidence, minimum and maximum samples)
/// and its rounds' range.
pub fn record(prov: &mut Provenance, config: &AdaptiveConfig, rounds: RoundRange) {
    output::push(prov, "adaptive", config.target);
    output::push(prov, "confidence", config.confidence);
    output::push(prov, "min_samples", config.min_samples);
    output::push(prov, "max_samples", config.max_samples);
    output::push(prov, ROUNDS_KEY, format!("{}-{}", rounds.min, rounds.max));
}

/// An item's estimate from its points' (`points`, at least one): the mean of their values
/// (summed in f64, as a fixed-count item's), the sum of their samples, and the half-width of
/// the mean of independent estimates, `√(Σ h²) / k`.
pub(crate) fn combine(points: &[AdaptiveEstimate]) -> AdaptiveEstimate {
    if let [one] = points {
        return *one;
    }
    let k = points.len().max(1) as f64;
    let sum: f64 = points.iter().map(|p| f64::from(p.value)).sum();
    let sq: f64 = points.iter().map(|p| f64::from(p.half_width).powi(2)).sum();
    AdaptiveEstimate {
        value: (sum / k) as f32,
        samples: points.iter().map(|p| p.samples).sum(),
        half_width: (sq.sqrt() / k) as f32,
    }
}

/// What adaptive sampling did over a job's items.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSummary {
    /// Items estimated.
    pub items: usize,
    /// Mean samples per item.
    pub mean_samples: f64,
    /// Most samples an item took.
    pub max_samples: u32,
    /// The share of items that took the last round's samples (`cap`) or more.
    pub at_max: f64,
}

impl AdaptiveSummary {
    /// The summary of items that took `samples` each, `cap` being the last round's count for
    /// one item.
    pub fn of(samples: impl IntoIterator<Item = u32>, cap: u32) -> Self {
        let (mut items, mut sum, mut max, mut at_max) = (0usize, 0u64, 0u32, 0usize);
        for n in samples {
            items += 1;
            sum += u64::from(n);
            max = max.max(n);
            at_max += usize::from(n >= cap);
        }
        let share = |n: f64| if items == 0 { 0.0 } else { n / items as f64 };
        AdaptiveSummary {
            items,
            mean_samples: share(sum as f64),
            max_samples: max,
            at_max: share(at_max as f64),
        }
    }
}

/// The samples PNG beside a preview `X.png`: `X-samples.png`.
pub fn samples_png_path(preview: &Path) -> PathBuf {
    let stem = preview.file_stem().unwrap_or_default().to_string_lossy();
    preview.with_file_name(format!("{stem}-samples.png"))
}

/// Writes the samples each pixel took (`samples`, row-major over `size`; pixels where
/// `coverage` is 0 are transparent) as an 8-bit grey + alpha PNG on a log2 scale:
/// `rounds.min` samples is black, `rounds.max` white, `255 · log2(N / min) / log2(max / min)`
/// between (all black where the two are equal).
pub fn write_samples_png(
    path: &Path,
    size: (u32, u32),
    (samples, coverage): (&[f32], &[f32]),
    rounds: RoundRange,
    provenance: &Provenance,
) -> Result<PendingFile> {
    let (lo, hi) = (f64::from(rounds.min), f64::from(rounds.max));
    let span = (hi / lo).log2();
    let mut data = Vec::with_capacity(samples.len() * 2);
    for (&n, &a) in samples.iter().zip(coverage) {
        let level = match span > 0.0 && n > 0.0 {
            true => ((f64::from(n) / lo).log2() / span) as f32,
            false => 0.0,
        };
        data.push(output::to_u8(level));
        data.push(if a > 0.0 { 255 } else { 0 });
    }
    output::write_png(path, size, PngColor::GreyAlpha, &data, provenance)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_combine_their_points() {
        let one = AdaptiveEstimate {
            value: 0.3,
            samples: 32,
            half_width: 0.02,
        };
        assert_eq!(combine(&[one]), one);
        let two = AdaptiveEstimate {
            value: 0.5,
            samples: 64,
            half_width: 0.04,
        };
        let c = combine(&[one, two]);
        assert_eq!(c.samples, 96);
        assert!((c.value - 0.4).abs() < 1e-6);
        assert!((c.half_width - (0.02f32.powi(2) + 0.04f32.powi(2)).sqrt() / 2.0).abs() < 1e-6);
    }

    #[test]
    fn summaries_and_ranges() {
        let s = AdaptiveSummary::of([16, 32, 1024, 1024], 1024);
        assert_eq!((s.items, s.max_samples), (4, 1024));
        assert_eq!((s.mean_samples, s.at_max), (524.0, 0.5));
        assert_eq!(AdaptiveSummary::of([], 8).at_max, 0.0);
        let r = RoundRange { min: 16, max: 1024 };
        assert_eq!(RoundRange::parse("16-1024"), Some(r));
        assert_eq!(RoundRange::parse("16"), None);
        assert_eq!(RoundRange::parse("32-16"), None);
        let p = samples_png_path(Path::new("out/a.png"));
        assert_eq!(p, Path::new("out/a-samples.png"));
    }
}
