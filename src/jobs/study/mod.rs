//! The sampler study: for every sampler × warp × series entry (a fixed sample count or an
//! adaptive target) × run, the wall time of one image and its error against a high-sample
//! reference, as in Méndez-Feliu & Sbert's comparison.
//!
//! [`run_study`] is the whole job; [`run_sweep`] renders; [`report`] writes and reads the
//! CSVs, which stay the source of truth: the summary, the charts and the report are computed
//! from the rows read back from `runs.csv`.

pub mod chart;
mod files;
mod job;
pub mod maps;
pub mod markdown;
pub mod metrics;
pub mod reference;
pub mod report;
pub mod series;
mod sweep;
pub mod timing;

pub use files::{check_paths, output_names, samples_map_name};
pub use job::{
    REFERENCE_SAMPLER, REFERENCE_SEED, StudyEvent, StudyPlan, StudyResult, reference_key, run_study,
};

pub use series::{AdaptiveStudy, SeriesEntry};
pub use sweep::{render_reference, run_sweep};

use std::fmt;
use std::str::FromStr;

use crate::estimator::WarpKind;
use crate::film::Film;
use crate::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};

use metrics::PixelStats;

/// A sampler as the study names it: one of the CLI's five, or `halton-norot` (plain Halton,
/// the same points for every pixel), which only the study and the tests use; with the warp
/// its points take.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StudySampler {
    /// The sampler.
    pub kind: SamplerKind,
    /// Halton's offset mode (ignored by the others).
    pub cp: CpMode,
    /// How its points reach the direction warps.
    pub warp: WarpKind,
}

impl StudySampler {
    /// Plain Halton without a Cranley–Patterson rotation.
    pub const HALTON_NOROT: StudySampler = StudySampler {
        kind: SamplerKind::Halton,
        cp: CpMode::None,
        warp: WarpKind::Polar,
    };

    /// The paper's four, in the order of its figures.
    pub const PAPER: [StudySampler; 4] = [
        StudySampler::of(SamplerKind::Random),
        StudySampler::of(SamplerKind::Systematic),
        StudySampler::of(SamplerKind::Stratified),
        StudySampler::of(SamplerKind::Halton),
    ];

    /// `kind` with its default offset mode (one per pixel) and the polar warp.
    pub const fn of(kind: SamplerKind) -> Self {
        StudySampler {
            kind,
            cp: CpMode::Point,
            warp: WarpKind::Polar,
        }
    }

    /// The same sampler with its points through `warp`.
    pub const fn with_warp(self, warp: WarpKind) -> Self {
        StudySampler { warp, ..self }
    }

    /// Every sampler of `samplers` with every warp of `warps`, sampler-major: what a study
    /// with those lists compares.
    pub fn cross(samplers: &[StudySampler], warps: &[WarpKind]) -> Vec<StudySampler> {
        samplers
            .iter()
            .flat_map(|s| warps.iter().map(|&w| s.with_warp(w)))
            .collect()
    }

    /// The name used in the CSVs, the file names and the charts: `--samplers`'s, and with a
    /// warp other than polar `+` and the warp's (`halton+concentric`).
    pub fn name(self) -> String {
        let sampler = match (self.kind, self.cp) {
            (SamplerKind::Halton, CpMode::None) => "halton-norot",
            (SamplerKind::Halton, CpMode::Global) => "halton-global",
            (kind, _) => kind.name(),
        };
        match self.warp {
            WarpKind::Polar => sampler.to_owned(),
            warp => format!("{sampler}+{warp}"),
        }
    }

    /// The sampler configuration for `count` samples and `seed`; an error where the count
    /// does not suit the sampler.
    pub fn config(self, count: SampleCount, seed: u64) -> Result<SamplerConfig, String> {
        Ok(SamplerConfig {
            kind: self.kind,
            count: count.for_sampler(self.kind)?,
            seed,
            cp: self.cp,
        })
    }
}

impl fmt::Display for StudySampler {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.name())
    }
}

impl FromStr for StudySampler {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "halton-norot" => Ok(StudySampler::HALTON_NOROT),
            "halton-global" => Ok(StudySampler {
                cp: CpMode::Global,
                ..StudySampler::of(SamplerKind::Halton)
            }),
            _ => s
                .parse::<SamplerKind>()
                .map(StudySampler::of)
                .map_err(|e| format!("{e}; the study also takes halton-norot and halton-global")),
        }
    }
}

/// What one sweep renders.
#[derive(Clone, Debug)]
pub struct SweepConfig {
    /// Samplers, in the order they are charted.
    pub samplers: Vec<StudySampler>,
    /// Fixed sample counts, in increasing order, and adaptive targets, in decreasing order.
    pub series: Vec<SeriesEntry>,
    /// How the adaptive entries of `series` sample.
    pub adaptive: AdaptiveStudy,
    /// Runs per sampler and count; run r uses seed `first_seed + r`.
    pub runs: u32,
    /// Seed of run 0.
    pub first_seed: u64,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Which entry of `series` the maps and crops show.
    pub map_count: usize,
}

/// One image of the sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRow {
    /// The sampler.
    pub sampler: String,
    /// Samples per pixel as given (e.g. `4x4`), or the adaptive target (`adaptive:0.02`).
    pub samples: SeriesEntry,
    /// Run index.
    pub run: u32,
    /// Seed of this run.
    pub seed: u64,
    /// Wall time of the image (rendering only).
    pub seconds: f64,
    /// MSE against the reference over covered pixels.
    pub mse: f64,
    /// Mean samples per covered pixel.
    pub mean_samples: f64,
    /// Adaptive images: the fraction of covered pixels within the target of the reference.
    pub coverage: Option<f64>,
    /// Adaptive images: the fraction of covered pixels within their own interval's
    /// half-width of the reference.
    pub within_half_width: Option<f64>,
}

impl RunRow {
    /// The root of the MSE.
    pub fn rmse(&self) -> f64 {
        self.mse.sqrt()
    }
}

/// What a sweep produced besides its rows.
#[derive(Debug)]
pub struct Sweep {
    /// One row per image, in the order rendered.
    pub rows: Vec<RunRow>,
    /// Per sampler (as in the config), the per-pixel statistics at the map count.
    pub map_stats: Vec<PixelStats>,
    /// Per sampler, run 0's image at the map count.
    pub map_images: Vec<Film>,
    /// Per sampler (as in the config) and adaptive entry of the series (in order), run 0's
    /// samples per pixel.
    pub sample_maps: Vec<SampleMap>,
}

/// One adaptive image's samples per pixel.
#[derive(Clone, Debug)]
pub struct SampleMap {
    /// The sampler.
    pub sampler: StudySampler,
    /// The adaptive entry.
    pub entry: SeriesEntry,
    /// Samples per pixel (0 on background).
    pub samples: Vec<u32>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn study_sampler_names_round_trip() {
        for s in StudySampler::PAPER.into_iter().chain([
            StudySampler::of(SamplerKind::Sobol),
            StudySampler::HALTON_NOROT,
        ]) {
            assert_eq!(s.name().parse::<StudySampler>(), Ok(s));
        }
        let names: Vec<String> = StudySampler::cross(&StudySampler::PAPER[..2], &WarpKind::ALL)
            .into_iter()
            .map(StudySampler::name)
            .collect();
        assert_eq!(
            names,
            [
                "random",
                "random+concentric",
                "systematic",
                "systematic+concentric"
            ]
        );
        assert!("sobolx".parse::<StudySampler>().is_err());
        assert!(
            StudySampler::of(SamplerKind::Systematic)
                .config("5".parse().expect("count"), 0)
                .is_err()
        );
    }
}
