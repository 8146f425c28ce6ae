//! The study's renders: the sweep of every sampler × series entry × run, and the reference.

use std::time::Instant;

use super::metrics::{self, PixelStats};
use super::{RunRow, SampleMap, SeriesEntry, StudySampler, Sweep, SweepConfig};
use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::estimator::{AdaptiveConfig, AdaptiveSchedule, EstimatorConfig};
use crate::film::Film;
use crate::jobs::render::{Camera, render};
use crate::jobs::{SamplerJob, with_sampler_job};
use crate::sampling::{HemisphereSampler, SampleCount};
use crate::scene::TriangleMesh;

/// Renders every sampler × series entry × run through `camera` and compares it with
/// `reference`, each sampler's points through its own warp (`estimator`'s other options for
/// all). Runs are interleaved (run-major, then entry, then sampler) so that a machine
/// getting busier or quieter affects every sampler alike. Only the render (with its adaptive
/// schedule) is timed. `progress` sees each row as it is made.
#[allow(clippy::too_many_arguments)]
pub fn run_sweep<B: RayBackend>(
    backend: &B,
    mesh: &TriangleMesh,
    camera: &Camera,
    estimator: EstimatorConfig,
    reference: &Film,
    config: &SweepConfig,
    mut progress: impl FnMut(&RunRow),
) -> Result<Sweep> {
    let pixels = config.width as usize * config.height as usize;
    let mut sweep = Sweep {
        rows: Vec::new(),
        map_stats: vec![PixelStats::new(pixels); config.samplers.len()],
        map_images: Vec::new(),
        sample_maps: Vec::new(),
    };
    for run in 0..config.runs {
        let seed = config.first_seed + u64::from(run);
        for (ci, &entry) in config.series.iter().enumerate() {
            for (si, &sampler) in config.samplers.iter().enumerate() {
                let (sc, adaptive, fixed_samples) = match entry {
                    SeriesEntry::Fixed(count) => (
                        sampler.config(count, seed).map_err(Error::InvalidConfig)?,
                        None,
                        count.total(),
                    ),
                    SeriesEntry::Adaptive(target) => (
                        config.adaptive.sampler_config(sampler, seed)?,
                        Some(config.adaptive.config(target)),
                        0,
                    ),
                };
                let mut body = RenderBody {
                    mesh,
                    camera,
                    estimator: estimator.with_warp(sampler.warp),
                    adaptive,
                    size: (config.width, config.height),
                };
                let start = Instant::now();
                let film = with_sampler_job(backend, sc, &mut body)?;
                let seconds = start.elapsed().as_secs_f64();
                let stats = metrics::image_stats(&film, reference, fixed_samples, entry.target())
                    .ok_or_else(|| {
                    Error::InvalidConfig("the camera sees no surface: nothing to compare".into())
                })?;
                if run == 0
                    && let Some(maps) = &film.adaptive
                {
                    sweep.sample_maps.push(SampleMap {
                        sampler,
                        entry,
                        samples: maps.samples.clone(),
                    });
                }
                if ci == config.map_count {
                    sweep.map_stats[si].add(&film, reference);
                    if run == 0 {
                        sweep.map_images.push(film);
                    }
                }
                let row = RunRow {
                    sampler: sampler.name(),
                    samples: entry,
                    run,
                    seed,
                    seconds,
                    mse: stats.mse,
                    mean_samples: stats.mean_samples,
                    coverage: stats.coverage,
                    within_half_width: stats.within_half_width,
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
) -> Result<Film> {
    let sc = sampler.config(count, seed).map_err(Error::InvalidConfig)?;
    let mut body = RenderBody {
        mesh,
        camera,
        estimator,
        adaptive: None,
        size: (width, height),
    };
    with_sampler_job(backend, sc, &mut body)
}

/// One image through `camera`, generic over the sampler, adaptive where `adaptive` is given.
struct RenderBody<'a> {
    mesh: &'a TriangleMesh,
    camera: &'a Camera,
    estimator: EstimatorConfig,
    adaptive: Option<AdaptiveConfig>,
    size: (u32, u32),
}

impl SamplerJob for RenderBody<'_> {
    type Output = Film;

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Film> {
        let (w, h) = self.size;
        let schedule = self
            .adaptive
            .map(|a| AdaptiveSchedule::new(&a, sampler.structure()))
            .transpose()?;
        Ok(render(
            backend,
            self.mesh,
            sampler,
            self.estimator,
            schedule.as_ref(),
            self.camera,
            w,
            h,
        ))
    }
}
