//! The study job: the cached reference, the sweep, and the files of `out` (runs.csv,
//! summary.csv, the chart, the maps, the crops and report.md).

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::chart::{self, Crop};
use super::check_paths;
use super::maps::write_maps;
use super::markdown::{ReportMeta, report_md};
use super::metrics;
use super::reference::{self, Cached, ReferenceKey};
use super::report::{self, RunContext};
use super::series::strip_prefix;
use super::{RunRow, SeriesEntry, StudySampler, Sweep, SweepConfig, render_reference, run_sweep};
use crate::backend::RayBackend;
use crate::error::{Error, Result};
use crate::estimator::EstimatorConfig;
use crate::files::FilePolicy;
use crate::film::Film;
use crate::jobs::Tracing;
use crate::jobs::dispatch::{BackendJob, with_backend_job};
use crate::jobs::render::Camera;
use crate::sampling::{SampleCount, SamplerKind};
use crate::scene::{CameraSpec, Scene, TriangleMesh};

/// Seed of the reference image: far from the runs' seeds 1, 2, …
pub const REFERENCE_SEED: u64 = 0x5eed_0000_0000_0001;

/// The reference's sampler: unbiased, low variance, independent of the compared samplers.
pub const REFERENCE_SAMPLER: StudySampler = StudySampler::of(SamplerKind::Stratified);

/// A study: what to compare, at what size, and where the files go.
#[derive(Clone, Debug)]
pub struct StudyPlan {
    /// Output folder (created if missing).
    pub out: PathBuf,
    /// Folder of cached references.
    pub cache: PathBuf,
    /// The sweep: samplers, counts, runs, seeds, size and the count the maps show.
    pub sweep: SweepConfig,
    /// Samples per pixel of the reference.
    pub reference_samples: SampleCount,
    /// The crop `crops.png` shows.
    pub crop: Crop,
    /// ρ and dmax.
    pub estimator: EstimatorConfig,
    /// Backend.
    pub tracing: Tracing,
    /// The command that reproduces the study, quoted in the report.
    pub command: String,
    /// Where the study may read and write ([`crate::files`]): its folder and its cache too.
    pub files: FilePolicy,
}

/// What a study reports while it runs.
#[derive(Clone, Copy, Debug)]
pub enum StudyEvent<'a> {
    /// The reference is not cached and is being rendered.
    Reference {
        /// Its sampler.
        sampler: StudySampler,
        /// Its samples per pixel.
        samples: SampleCount,
    },
    /// The cached reference is damaged (truncated, or its checksum does not match); it is
    /// rendered again and replaced.
    DamagedReference {
        /// The cache file.
        path: &'a Path,
    },
    /// The sweep starts: this many images.
    Sweep {
        /// Images to render.
        images: u64,
    },
    /// One image of the sweep is done.
    Image(&'a RunRow),
}

/// A finished study.
#[derive(Clone, Debug)]
pub struct StudyResult {
    /// Images rendered in the sweep.
    pub images: usize,
    /// Seconds from the backend's build to the sweep's end.
    pub wall_secs: f64,
    /// Where the reference came from: rendered (and how long it took) or cached, and where.
    pub reference_note: String,
    /// The backend's name.
    pub backend: &'static str,
    /// Worker threads.
    pub threads: usize,
}

impl StudyPlan {
    /// Checks the plan's fields; errors name them (`runs`, `series`, `map_count`, ...).
    pub fn check(&self) -> Result<()> {
        let s = &self.sweep;
        if s.runs < 2 {
            let reason = "the variance maps need at least 2 runs";
            return Err(Error::invalid_field("runs", s.runs, reason));
        }
        if s.samplers.is_empty() || s.series.is_empty() {
            let reason = "the study needs at least one sampler and one count";
            return Err(Error::invalid_field("series", s.series.len(), reason));
        }
        for sampler in &s.samplers {
            for &entry in &s.series {
                match entry {
                    SeriesEntry::Fixed(c) => {
                        sampler
                            .config(c, 0)
                            .map_err(|e| count_error("series", c, e))?;
                    }
                    SeriesEntry::Adaptive(t) => {
                        s.adaptive.check(*sampler, t).map_err(|e| match e {
                            Error::InvalidField {
                                field: "target",
                                reason,
                                ..
                            } => Error::invalid_field("series", entry, reason),
                            e => e,
                        })?
                    }
                }
            }
        }
        if s.map_count >= s.series.len() {
            let reason = "not one of the series";
            return Err(Error::invalid_field("map_count", s.map_count, reason));
        }
        let c = self.crop;
        if c.width == 0 || c.height == 0 || c.x + c.width > s.width || c.y + c.height > s.height {
            let value = format!("{},{},{},{}", c.x, c.y, c.width, c.height);
            let reason = "x,y,w,h must give a non-empty rectangle inside the image";
            return Err(Error::invalid_field("crop", value, reason));
        }
        let reference = self.reference_samples;
        REFERENCE_SAMPLER
            .config(reference, REFERENCE_SEED)
            .map_err(|e| count_error("reference_samples", reference, e))?;
        Ok(())
    }
}

/// A sample count in `field` that does not suit a sampler: the sampler's message without its
/// own `samples N:` prefix.
fn count_error(field: &'static str, count: SampleCount, message: String) -> Error {
    Error::invalid_field(field, count, strip_prefix(message))
}

/// The reference cache key: every parameter that changes the reference image.
pub fn reference_key(
    plan: &StudyPlan,
    scene_hash: u64,
    camera: &CameraSpec,
    backend: &str,
) -> ReferenceKey {
    seeded_reference_key(plan, scene_hash, camera, backend, REFERENCE_SEED)
}

/// The cache key of the reference rendered with `seed`.
fn seeded_reference_key(
    plan: &StudyPlan,
    scene_hash: u64,
    camera: &CameraSpec,
    backend: &str,
    seed: u64,
) -> ReferenceKey {
    let key = ReferenceKey::default()
        .with("version", env!("CARGO_PKG_VERSION"))
        .with("numerics", crate::estimator::NUMERICS_REVISION)
        .with("scene_fnv1a64", format!("{scene_hash:016x}"))
        .with("eye", format!("{:?}", camera.eye.to_array()))
        .with("look_at", format!("{:?}", camera.look_at.to_array()))
        .with("up", format!("{:?}", camera.up.to_array()))
        .with("fov", camera.fov)
        .with("width", plan.sweep.width)
        .with("height", plan.sweep.height)
        .with("rho", plan.estimator.rho)
        .with("dmax", plan.estimator.max_distance)
        .with("sampler", REFERENCE_SAMPLER)
        .with("samples", plan.reference_samples)
        .with("seed", seed)
        .with("backend", backend);
    // Only options away from their defaults, so default references keep their keys.
    plan.estimator
        .direction_options()
        .into_iter()
        .fold(key, |key, (k, v)| key.with(k, v))
}

struct StudyBody<'a> {
    plan: &'a StudyPlan,
    mesh: &'a TriangleMesh,
    spec: CameraSpec,
    camera: Camera,
    scene_hash: u64,
    events: &'a mut dyn FnMut(StudyEvent<'_>),
}

/// A seed for the second reference, which measures the first one's own error.
const SECOND_REFERENCE_SEED: u64 = REFERENCE_SEED + 1;

/// What the study's backend job hands back.
struct Rendered {
    sweep: Sweep,
    reference: Film,
    note: String,
    /// The reference's own RMS error, where a second reference measured it.
    reference_rmse: Option<f64>,
    threads: usize,
}

impl StudyBody<'_> {
    /// The reference of `seed`, from the cache or rendered and cached, and a note on where it
    /// came from.
    fn reference<B: RayBackend>(&mut self, b: &B, seed: u64) -> Result<(Film, String)> {
        let plan = self.plan;
        let key = seeded_reference_key(plan, self.scene_hash, &self.spec, b.name(), seed);
        let cached = key.path_in(&plan.cache);
        let lookup = reference::load(&plan.cache, &key);
        if let Cached::Hit(f) = lookup {
            return Ok((f, format!("cached in {}", cached.display())));
        }
        if let Cached::Damaged(path) = &lookup {
            (self.events)(StudyEvent::DamagedReference { path });
        }
        (self.events)(StudyEvent::Reference {
            sampler: REFERENCE_SAMPLER,
            samples: plan.reference_samples,
        });
        let t = Instant::now();
        let f = render_reference(
            b,
            self.mesh,
            &self.camera,
            plan.estimator,
            REFERENCE_SAMPLER,
            plan.reference_samples,
            seed,
            (plan.sweep.width, plan.sweep.height),
        )?;
        reference::store(&plan.cache, &key, &f)?;
        let secs = t.elapsed().as_secs_f64();
        Ok((
            f,
            format!("rendered in {secs:.1} s, cached in {}", cached.display()),
        ))
    }
}

impl BackendJob for StudyBody<'_> {
    type Output = Rendered;

    fn run<B: RayBackend>(mut self, b: &B) -> Result<Rendered> {
        let plan = self.plan;
        let (estimator, config) = (plan.estimator, &plan.sweep);
        let (reference, note) = self.reference(b, REFERENCE_SEED)?;
        // With adaptive entries, a second reference of another seed measures the first one's
        // error: the two differ by √2 times it.
        let reference_rmse = if config.series.iter().any(|e| e.target().is_some()) {
            let (second, _) = self.reference(b, SECOND_REFERENCE_SEED)?;
            metrics::mse(&second, &reference).map(|m| (m / 2.0).sqrt())
        } else {
            None
        };
        // One untimed render, so the first timed image does not pay for page faults and
        // thread start-up.
        if let Some((&first, count)) = config
            .samplers
            .first()
            .zip(config.series.iter().find_map(|e| e.fixed()))
        {
            render_reference(
                b,
                self.mesh,
                &self.camera,
                estimator.with_warp(first.warp),
                first,
                count,
                0,
                (config.width, config.height),
            )?;
        }
        let images = u64::from(config.runs) * (config.series.len() * config.samplers.len()) as u64;
        (self.events)(StudyEvent::Sweep { images });
        let events = self.events;
        let sweep = run_sweep(
            b,
            self.mesh,
            &self.camera,
            estimator,
            &reference,
            config,
            |r| events(StudyEvent::Image(r)),
        )?;
        Ok(Rendered {
            sweep,
            reference,
            note,
            reference_rmse,
            threads: rayon::current_num_threads(),
        })
    }
}

/// Runs the study of `plan` on `scene` from its default camera and writes its files (checked
/// first, [`check_paths`]).
pub fn run_study(
    plan: &StudyPlan,
    scene: &Scene,
    events: &mut dyn FnMut(StudyEvent<'_>),
) -> Result<StudyResult> {
    plan.check()?;
    let config = &plan.sweep;
    let names = (config.samplers.as_slice(), config.series.as_slice());
    check_paths(&scene.path, &plan.out, names, &plan.files)?;
    plan.files.check_write("cache", &plan.cache)?;
    let (width, height) = (config.width, config.height);
    let spec = scene.default_camera();
    let camera = Camera::new(&spec, width, height)?;
    std::fs::create_dir_all(&plan.out).map_err(|e| Error::io(&plan.out, e))?;
    let scene_name = scene
        .path
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let mesh = scene.mesh.clone();
    let started = Instant::now();
    let body = StudyBody {
        plan,
        mesh: &mesh,
        spec,
        camera,
        scene_hash: scene.content_hash,
        events,
    };
    let (r, info) = with_backend_job(plan.tracing.kind, mesh.clone(), &plan.tracing.config, body)?;
    let wall_secs = started.elapsed().as_secs_f64();
    let threads = r.threads;
    let ctx = RunContext {
        scene: scene_name.clone(),
        backend: info.name.to_owned(),
        threads,
    };
    let out = |name: &str| plan.out.join(name);
    report::write_runs(&out("runs.csv"), &ctx, &r.sweep.rows)?;
    let (_, rows) = report::read_runs(&out("runs.csv"))?;
    let summary = report::summarise(&rows);
    report::write_summary(&out("summary.csv"), &scene_name, &summary, r.reference_rmse)?;
    let runs = config.runs;
    let size = format!("{width}x{height}, {runs} runs");
    chart::error_vs_time(
        (&out("mse_vs_time.svg"), &out("mse_vs_time.png")),
        &format!("{scene_name}: MSE against time, {size}"),
        &summary,
        chart::Measure::Mse,
    )?;
    chart::error_vs_time(
        (&out("rmse_vs_time.svg"), &out("rmse_vs_time.png")),
        &format!("{scene_name}: RMSE against time, {size}"),
        &summary,
        chart::Measure::Rmse,
    )?;
    let maps = write_maps(
        &plan.out,
        &config.samplers,
        &r.sweep,
        &r.reference,
        plan.crop,
    )?;
    let reference_error = r.reference_rmse.map_or(String::new(), |e| {
        format!(" Its own RMS error, from a second reference of another seed: {e:.2e}.")
    });
    let meta = ReportMeta {
        title: scene_name,
        command: plan.command.clone(),
        setup: format!(
            "{width} × {height} pixels, ρ = {}, backend {}, {threads} threads; reference: {REFERENCE_SAMPLER} {} ({}).{reference_error} Wall time of the whole command: {wall_secs:.1} s.",
            plan.estimator.rho, info.name, plan.reference_samples, r.note
        ),
        map_count: config.series[config.map_count].to_string(),
        scales: maps.scales,
        crop: plan.crop,
        sample_maps: maps.sample_maps,
    };
    let md = report_md(&meta, &summary, &maps.structure);
    let report = out("report.md");
    crate::output::write_atomically(&report, |w| {
        std::io::Write::write_all(w, md.as_bytes()).map_err(|e| Error::io(&report, e))
    })?;
    Ok(StudyResult {
        images: r.sweep.rows.len(),
        wall_secs,
        reference_note: r.note,
        backend: info.name,
        threads,
    })
}
