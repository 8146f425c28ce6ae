//! The sampler study: for every sampler × sample count × run, the wall time of one image and
//! its MSE against a high-sample reference, as in Méndez-Feliu & Sbert's comparison.
//!
//! [`run_study`] is the whole job; [`run_sweep`] renders; [`report`] writes and reads the
//! CSVs, which stay the source of truth: the summary, the chart and the report are computed
//! from the rows read back from `runs.csv`.

pub mod chart;
mod job;
pub mod maps;
pub mod markdown;
pub mod metrics;
pub mod reference;
pub mod report;

pub use job::{
    REFERENCE_SAMPLER, REFERENCE_SEED, StudyEvent, StudyPlan, StudyResult, check_paths,
    output_names, reference_key, run_study,
};

use std::fmt;
use std::str::FromStr;
use std::time::Instant;

use crate::backend::RayBackend;
use crate::error::{Error, Result as LibResult};
use crate::estimator::EstimatorConfig;
use crate::film::Film;
use crate::jobs::render::{Camera, render};
use crate::jobs::{SamplerJob, with_sampler_job};
use crate::sampling::{CpMode, HemisphereSampler, SampleCount, SamplerConfig, SamplerKind};
use crate::scene::TriangleMesh;

use metrics::PixelStats;

/// A sampler as the study names it: one of the CLI's five, or `halton-norot` (plain Halton,
/// the same points for every pixel), which only the study and the tests use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StudySampler {
    /// The sampler.
    pub kind: SamplerKind,
    /// Halton's offset mode (ignored by the others).
    pub cp: CpMode,
}

impl StudySampler {
    /// Plain Halton without a Cranley–Patterson rotation.
    pub const HALTON_NOROT: StudySampler = StudySampler {
        kind: SamplerKind::Halton,
        cp: CpMode::None,
    };

    /// The paper's four, in the order of its figures.
    pub const PAPER: [StudySampler; 4] = [
        StudySampler::of(SamplerKind::Random),
        StudySampler::of(SamplerKind::Systematic),
        StudySampler::of(SamplerKind::Stratified),
        StudySampler::of(SamplerKind::Halton),
    ];

    /// `kind` with its default offset mode (one per pixel).
    pub const fn of(kind: SamplerKind) -> Self {
        StudySampler {
            kind,
            cp: CpMode::Point,
        }
    }

    /// The name used in the CSVs, the file names and `--samplers`.
    pub fn name(self) -> String {
        match (self.kind, self.cp) {
            (SamplerKind::Halton, CpMode::None) => "halton-norot".to_owned(),
            (SamplerKind::Halton, CpMode::Global) => "halton-global".to_owned(),
            (kind, _) => kind.name().to_owned(),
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
                kind: SamplerKind::Halton,
                cp: CpMode::Global,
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
    /// Sample counts, in increasing order.
    pub series: Vec<SampleCount>,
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
    /// Samples per pixel as given (e.g. `4x4`).
    pub samples: SampleCount,
    /// Run index.
    pub run: u32,
    /// Seed of this run.
    pub seed: u64,
    /// Wall time of the image (rendering only).
    pub seconds: f64,
    /// MSE against the reference over covered pixels.
    pub mse: f64,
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
}

/// Renders every sampler × count × run through `camera` and compares it with `reference`.
/// Runs are interleaved (run-major, then count, then sampler) so that a machine getting busier
/// or quieter affects every sampler alike. Only [`render`] is timed. `progress` sees each row
/// as it is made.
#[allow(clippy::too_many_arguments)]
pub fn run_sweep<B: RayBackend>(
    backend: &B,
    mesh: &TriangleMesh,
    camera: &Camera,
    estimator: EstimatorConfig,
    reference: &Film,
    config: &SweepConfig,
    mut progress: impl FnMut(&RunRow),
) -> LibResult<Sweep> {
    let pixels = config.width as usize * config.height as usize;
    let mut sweep = Sweep {
        rows: Vec::new(),
        map_stats: vec![PixelStats::new(pixels); config.samplers.len()],
        map_images: Vec::new(),
    };
    for run in 0..config.runs {
        let seed = config.first_seed + u64::from(run);
        for (ci, &count) in config.series.iter().enumerate() {
            for (si, &sampler) in config.samplers.iter().enumerate() {
                let sc = sampler.config(count, seed).map_err(Error::InvalidConfig)?;
                let mut body = RenderBody {
                    mesh,
                    camera,
                    estimator,
                    size: (config.width, config.height),
                };
                let start = Instant::now();
                let film = with_sampler_job(backend, sc, &mut body)?;
                let seconds = start.elapsed().as_secs_f64();
                let mse = metrics::mse(&film, reference).ok_or_else(|| {
                    Error::InvalidConfig("the camera sees no surface: nothing to compare".into())
                })?;
                if ci == config.map_count {
                    sweep.map_stats[si].add(&film, reference);
                    if run == 0 {
                        sweep.map_images.push(film);
                    }
                }
                let row = RunRow {
                    sampler: sampler.name(),
                    samples: count,
                    run,
                    seed,
                    seconds,
                    mse,
                };
                progress(&row);
                sweep.rows.push(row);
            }
        }
    }
    Ok(sweep)
}

/// Renders the reference image: `sampler` at `count` with `seed`.
#[allow(clippy::too_many_arguments)]
pub fn render_reference<B: RayBackend>(
    backend: &B,
    mesh: &TriangleMesh,
    camera: &Camera,
    estimator: EstimatorConfig,
    sampler: StudySampler,
    count: SampleCount,
    seed: u64,
    (width, height): (u32, u32),
) -> LibResult<Film> {
    let sc = sampler.config(count, seed).map_err(Error::InvalidConfig)?;
    let mut body = RenderBody {
        mesh,
        camera,
        estimator,
        size: (width, height),
    };
    with_sampler_job(backend, sc, &mut body)
}

/// One image through `camera`, generic over the sampler.
struct RenderBody<'a> {
    mesh: &'a TriangleMesh,
    camera: &'a Camera,
    estimator: EstimatorConfig,
    size: (u32, u32),
}

impl SamplerJob for RenderBody<'_> {
    type Output = Film;

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> LibResult<Film> {
        let (w, h) = self.size;
        Ok(render(
            backend,
            self.mesh,
            sampler,
            self.estimator,
            self.camera,
            w,
            h,
        ))
    }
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
        assert!("sobolx".parse::<StudySampler>().is_err());
        assert!(
            StudySampler::of(SamplerKind::Systematic)
                .config("5".parse().expect("count"), 0)
                .is_err()
        );
    }
}
