//! The `render` job: a camera, 16×16 tiles in parallel, a film, written as an EXR and a PNG
//! preview.

mod camera;
mod tile;

use std::path::{Path, PathBuf};
use std::time::Instant;

pub use camera::Camera;
pub use tile::{TILE_SIZE, render};

use super::adaptive::{self, AdaptiveSummary, RoundRange};
use super::dispatch::{Sampled, with_backend_job};
use super::{SamplerJob, Sampling, Tracing, memory};
use crate::backend::{BackendInfo, RayBackend};
use crate::error::Result;
use crate::estimator::{AdaptiveConfig, AdaptiveSchedule};
use crate::files::FilePolicy;
use crate::film::Film;
use crate::output::{self, OutputSet, PathCheck, Provenance};
use crate::sampling::HemisphereSampler;
use crate::scene::{CameraSpec, Scene, TriangleMesh};

/// What to render and where to write it.
#[derive(Clone, Debug)]
pub struct RenderPlan<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The camera.
    pub camera: CameraSpec,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Sampler and estimator.
    pub sampling: Sampling,
    /// Backend.
    pub tracing: Tracing,
    /// The EXR to write (channels Y, A); `None` writes nothing.
    pub out: Option<PathBuf>,
    /// Also write the PNG preview beside the EXR (same name, `.png`), and where sampled
    /// adaptively the samples PNG beside it ([`adaptive::samples_png_path`]).
    pub preview: bool,
    /// Sample each pixel adaptively: the EXR gains channels `N` and `E`.
    pub adaptive: Option<AdaptiveConfig>,
    /// Where the render may write ([`crate::files`]): the PNG previews replace only files
    /// obscurance wrote unless it forces them.
    pub files: FilePolicy,
}

/// A finished render.
#[derive(Clone, Debug)]
pub struct RenderResult {
    /// The image.
    pub film: Film,
    /// The backend it was traced with.
    pub backend: BackendInfo,
    /// Seconds spent rendering, the backend's build excluded.
    pub trace_secs: f64,
    /// Obscurance rays traced: covered pixels times samples per pixel, or every pixel's
    /// samples where sampled adaptively.
    pub rays: f64,
    /// Where sampled adaptively: the samples the pixels took.
    pub adaptive: Option<AdaptiveSummary>,
    /// What the outputs record.
    pub provenance: Provenance,
    /// The files written, EXR first.
    pub written: Vec<PathBuf>,
}

struct RenderBody<'a> {
    mesh: &'a TriangleMesh,
    sampling: Sampling,
    camera: Camera,
    size: (u32, u32),
    adaptive: Option<AdaptiveConfig>,
}

impl SamplerJob for RenderBody<'_> {
    type Output = (Film, f64, Option<RoundRange>);

    fn run<B: RayBackend, S: HemisphereSampler + Sync>(
        &mut self,
        backend: &B,
        sampler: &S,
    ) -> Result<Self::Output> {
        let schedule = self
            .adaptive
            .map(|c| AdaptiveSchedule::new(&c, sampler.structure()))
            .transpose()?;
        let start = Instant::now();
        let (w, h) = self.size;
        let film = render(
            backend,
            self.mesh,
            sampler,
            self.sampling.estimator,
            schedule.as_ref(),
            &self.camera,
            w,
            h,
        );
        let rounds = schedule.as_ref().map(RoundRange::of);
        Ok((film, start.elapsed().as_secs_f64(), rounds))
    }
}

/// Checks a render's files before anything is loaded or traced: the scene is one `files`
/// lets it read, the EXR `out` and, with `preview`, the PNG beside it (and with `adaptive` the
/// samples PNG) can be written, and none is the scene, its sidecar or another (see
/// [`PathCheck`]).
pub fn check_paths(
    scene: &Path,
    out: &Path,
    (preview, adaptive): (bool, bool),
    files: &FilePolicy,
) -> Result<()> {
    let inputs = PathCheck::new().policy(files).scene("scene", scene);
    outputs(inputs, out, preview, adaptive).check()
}

/// `check` with a render's outputs added (see [`check_paths`]).
fn outputs(check: PathCheck, out: &Path, preview: bool, adaptive: bool) -> PathCheck {
    let mut check = check.output("out", out);
    if preview {
        let png = out.with_extension("png");
        if adaptive {
            check = check.implicit("samples_png", &adaptive::samples_png_path(&png));
        }
        check = check.implicit("preview", &png);
    }
    check
}

/// Renders `plan` and writes its outputs (all or none); the outputs are checked first
/// ([`check_paths`], and against every file the scene's loader read).
pub fn run_render(plan: &RenderPlan<'_>) -> Result<RenderResult> {
    if let Some(out) = &plan.out {
        let inputs = PathCheck::new()
            .policy(&plan.files)
            .loaded("scene", plan.scene);
        outputs(inputs, out, plan.preview, plan.adaptive.is_some()).check()?;
    }
    let camera = Camera::new(&plan.camera, plan.width, plan.height)?;
    let kind = plan.tracing.kind;
    memory::render_estimate(&plan.scene.mesh, kind, plan.width, plan.height)
        .check(plan.tracing.config.max_memory)?;
    let mesh = plan.scene.mesh.clone();
    let body = RenderBody {
        mesh: &mesh,
        sampling: plan.sampling,
        camera,
        size: (plan.width, plan.height),
        adaptive: plan.adaptive,
    };
    let sampler = plan.sampling.sampler;
    let job = Sampled { sampler, job: body };
    let ((film, trace_secs, rounds), backend) =
        with_backend_job(plan.tracing.kind, mesh.clone(), &plan.tracing.config, job)?;
    let estimator = &plan.sampling.estimator;
    let mut provenance = output::provenance(&plan.scene.path, &sampler, estimator, &backend);
    output::push(&mut provenance, "width", plan.width);
    output::push(&mut provenance, "height", plan.height);
    if let (Some(config), Some(rounds)) = (&plan.adaptive, rounds) {
        adaptive::record(&mut provenance, config, rounds);
    }
    let mut set = OutputSet::new();
    if let Some(out) = &plan.out {
        set.push(output::write_exr(out, &film, &provenance)?);
        if plan.preview {
            let png = out.with_extension("png");
            set.push(output::write_png_preview(&png, &film, &provenance)?);
            if let (Some(maps), Some(rounds)) = (&film.adaptive, rounds) {
                let samples: Vec<f32> = maps.samples.iter().map(|&n| n as f32).collect();
                let path = adaptive::samples_png_path(&png);
                let size = (film.width, film.height);
                let maps = (samples.as_slice(), film.a.as_slice());
                let written = adaptive::write_samples_png(&path, size, maps, rounds, &provenance);
                set.push(written?);
            }
        }
    }
    let written = set.commit(&std::sync::atomic::AtomicBool::new(false))?;
    let covered = film.a.iter().filter(|&&a| a > 0.0).count();
    let (rays, adaptive) = match (&film.adaptive, rounds) {
        (Some(maps), Some(rounds)) => {
            let covered = maps.samples.iter().zip(&film.a).filter(|(_, a)| **a > 0.0);
            let samples = covered.map(|(&n, _)| n);
            let summary = AdaptiveSummary::of(samples, rounds.max);
            (summary.mean_samples * summary.items as f64, Some(summary))
        }
        _ => (covered as f64 * f64::from(sampler.count.total()), None),
    };
    Ok(RenderResult {
        film,
        backend,
        trace_secs,
        rays,
        adaptive,
        provenance,
        written,
    })
}
