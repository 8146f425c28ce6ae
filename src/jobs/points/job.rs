//! The `points` job: a CSV of positions and normals in, the same rows with their obscurance
//! out.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::{estimate_points, estimate_points_adaptive};
use crate::backend::{BackendInfo, RayBackend};
use crate::error::{Error, Result};
use crate::estimator::{AdaptiveConfig, AdaptiveSchedule, SurfacePoint};
use crate::files::FilePolicy;
use crate::film::AdaptiveMaps;
use crate::geom::spawn::OwnSurface;
use crate::jobs::adaptive::{self, AdaptiveSummary, RoundRange};
use crate::jobs::dispatch::{Sampled, with_backend_job};
use crate::jobs::{SamplerJob, Sampling, Tracing, memory};
use crate::output::{self, PathCheck, PointRow, Provenance};
use crate::sampling::HemisphereSampler;
use crate::scene::{Scene, TriangleMesh};

/// Which points to estimate and where to write them.
#[derive(Clone, Debug)]
pub struct PointsPlan<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The input CSV: rows `x,y,z,nx,ny,nz`.
    pub input: PathBuf,
    /// The output CSV: the input's columns and `obscurance` (and where sampled adaptively
    /// `samples` and `half_width`).
    pub out: PathBuf,
    /// Sampler and estimator.
    pub sampling: Sampling,
    /// Backend.
    pub tracing: Tracing,
    /// Sample each point adaptively.
    pub adaptive: Option<AdaptiveConfig>,
    /// Where the job may read and write ([`crate::files`]).
    pub files: FilePolicy,
}

/// A finished points job.
#[derive(Clone, Debug)]
pub struct PointsResult {
    /// The obscurance of each input row, in input order.
    pub values: Vec<f32>,
    /// The backend it was traced with.
    pub backend: BackendInfo,
    /// Seconds spent estimating, the backend's build excluded.
    pub trace_secs: f64,
    /// Where sampled adaptively: the samples the points took.
    pub adaptive: Option<AdaptiveSummary>,
    /// What produced the values.
    pub provenance: Provenance,
}

/// The surface points of CSV rows: rays leave along the given normal, which is also the
/// hemisphere axis; row `i` is point `i`.
pub fn points_of_rows(rows: &[PointRow]) -> Vec<SurfacePoint> {
    rows.iter()
        .enumerate()
        .map(|(i, r)| SurfacePoint {
            id: i as u64,
            p: r.p,
            n: r.n,
            leave_dir: r.n,
            own: OwnSurface::Nearest,
        })
        .collect()
}

struct PointsBody<'a> {
    mesh: &'a TriangleMesh,
    sampling: Sampling,
    points: Vec<SurfacePoint>,
    adaptive: Option<AdaptiveConfig>,
}

/// The values, where sampled adaptively each point's samples and half-width and the
/// schedule's rounds, and the seconds traced.
type Estimated = (Vec<f32>, Option<(AdaptiveMaps, RoundRange)>, f64);

impl SamplerJob for PointsBody<'_> {
    type Output = Estimated;

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Estimated> {
        let estimator = self.sampling.estimator;
        let (mesh, points) = (self.mesh, &self.points);
        let Some(config) = &self.adaptive else {
            let start = Instant::now();
            let values = estimate_points(backend, mesh, sampler, estimator, points);
            return Ok((values, None, start.elapsed().as_secs_f64()));
        };
        let schedule = AdaptiveSchedule::new(config, sampler.structure())?;
        let start = Instant::now();
        let e = estimate_points_adaptive(backend, mesh, sampler, estimator, &schedule, points);
        let secs = start.elapsed().as_secs_f64();
        let maps = AdaptiveMaps {
            samples: e.iter().map(|e| e.samples).collect(),
            half_width: e.iter().map(|e| e.half_width).collect(),
        };
        let values = e.iter().map(|e| e.value).collect();
        Ok((values, Some((maps, RoundRange::of(&schedule))), secs))
    }
}

/// Checks a points job's files before anything is loaded or traced: `files` lets it read the
/// scene and `input`, and `out` can be written and is not the scene, its sidecar or `input`
/// (see [`PathCheck`]).
pub fn check_paths(scene: &Path, input: &Path, out: &Path, files: &FilePolicy) -> Result<()> {
    PathCheck::new()
        .policy(files)
        .scene("scene", scene)
        .input("input", input)
        .output("out", out)
        .check()
}

/// Checks the files ([`check_paths`], and against every file the scene's loader read),
/// reads `plan.input`, estimates every row and writes `plan.out`.
pub fn run_points(plan: &PointsPlan<'_>) -> Result<PointsResult> {
    PathCheck::new()
        .policy(&plan.files)
        .loaded("scene", plan.scene)
        .input("input", &plan.input)
        .output("out", &plan.out)
        .check()?;
    let input = &plan.input;
    let (kind, config) = (plan.tracing.kind, &plan.tracing.config);
    let mesh = plan.scene.mesh.clone();
    // The text is checked by its size before it is read, its rows before they are parsed; it
    // is read only from a regular file.
    let (file, text_bytes) = crate::files::open_input(input)?;
    memory::points_estimate(&mesh, kind, text_bytes, 0).check(config.max_memory)?;
    let mut text = String::new();
    std::io::Read::read_to_string(&mut std::io::Read::take(file, text_bytes), &mut text)
        .map_err(|e| Error::io(input, e))?;
    let lines = output::point_lines(&text).count() as u64;
    memory::points_estimate(&mesh, kind, text.len() as u64, lines).check(config.max_memory)?;
    let rows = output::parse_points(input, &text)?;
    drop(text);
    let body = PointsBody {
        mesh: &mesh,
        sampling: plan.sampling,
        points: points_of_rows(&rows),
        adaptive: plan.adaptive,
    };
    let sampler = plan.sampling.sampler;
    let job = Sampled { sampler, job: body };
    let ((values, maps, trace_secs), backend) =
        with_backend_job(plan.tracing.kind, mesh.clone(), &plan.tracing.config, job)?;
    output::write_points_with(&plan.out, &rows, &values, maps.as_ref().map(|m| &m.0))?;
    let estimator = &plan.sampling.estimator;
    let mut provenance = output::provenance(&plan.scene.path, &sampler, estimator, &backend);
    if let (Some(config), Some((_, rounds))) = (&plan.adaptive, &maps) {
        adaptive::record(&mut provenance, config, *rounds);
    }
    let adaptive = maps.map(|(m, r)| AdaptiveSummary::of(m.samples, r.max));
    Ok(PointsResult {
        values,
        backend,
        trace_secs,
        adaptive,
        provenance,
    })
}
