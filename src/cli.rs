//! The command line: clap types, their conversion to library configs, and the three jobs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;

use obscurance::backend::{BackendConfig, BackendInfo, BackendKind, RayBackend};
use obscurance::estimator::{EstimatorConfig, QueryMode, Rho, SurfacePoint};
use obscurance::output::{self, Provenance};
use obscurance::render::{Camera, render};
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::{CameraSpec, Scene};
use obscurance::{with_backend, with_sampler};

#[path = "cli_study.rs"]
mod study;

/// Default image size without a sidecar or flags.
const DEFAULT_SIZE: (u32, u32) = (640, 480);
/// Largest image edge accepted.
const MAX_IMAGE_EDGE: u32 = 32768;

/// Obscurances (generalised ambient occlusion) on Embree 4 or pure Rust.
#[derive(Debug, Parser)]
#[command(name = "obscurance", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render an obscurance image: an EXR (channels Y, A) and a PNG preview.
    Render(RenderArgs),
    /// Obscurance at the positions and normals of a CSV file.
    Points(PointsArgs),
    /// Describe a scene and the backend built over it.
    Info(crate::cli_info::InfoArgs),
    /// Compare samplers: MSE against time over runs, error and variance maps, a report.
    Study(study::StudyArgs),
    /// Bake obscurance per vertex (PLY, CSV) or into a lightmap (EXR, PNG), whole or as a shard.
    Bake(crate::cli_bake::BakeArgs),
    /// Merge the shards of a bake into exactly the output a single run writes.
    Merge(crate::cli_merge::MergeArgs),
}

/// `render` options.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene (an OBJ; SCENE.toml beside it supplies defaults).
    pub scene: PathBuf,
    /// Output EXR; the preview goes to the same name with .png.
    #[arg(long)]
    pub out: PathBuf,
    /// Do not write the PNG preview.
    #[arg(long)]
    pub no_preview: bool,
    /// Image width in pixels [default: the sidecar's, else 640].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height in pixels [default: the sidecar's, else 480].
    #[arg(long)]
    pub height: Option<u32>,
    /// Camera position x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub eye: Option<Vec3>,
    /// Point the camera looks at, x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub look_at: Option<Vec3>,
    /// Camera up direction x,y,z.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub up: Option<Vec3>,
    /// Vertical field of view in degrees.
    #[arg(long)]
    pub fov: Option<f32>,
    /// Sampling options.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// `points` options.
#[derive(Debug, Args)]
pub struct PointsArgs {
    /// The scene (an OBJ).
    pub scene: PathBuf,
    /// Input CSV with rows x,y,z,nx,ny,nz.
    #[arg(long)]
    pub input: PathBuf,
    /// Output CSV with columns x,y,z,nx,ny,nz,obscurance.
    #[arg(long)]
    pub output: PathBuf,
    /// Sampling options.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// Options every estimating command shares.
#[derive(Debug, Args)]
pub struct SamplingArgs {
    /// Hemisphere sampler: random, halton, systematic or stratified.
    #[arg(long, default_value = "halton")]
    pub sampler: SamplerKind,
    /// Samples per point: N or N1xN2 (systematic and stratified need a grid).
    #[arg(long, default_value = "4x4")]
    pub samples: SampleCount,
    /// ρ(d): step (ambient occlusion), linear, sqrt or exp[:K].
    #[arg(long, default_value = "sqrt")]
    pub rho: Rho,
    /// Distance beyond which hits count as misses [default: the sidecar's, else 1/4 of the
    /// bounding-box diagonal].
    #[arg(long, allow_negative_numbers = true)]
    pub dmax: Option<f32>,
    /// Seed of every random number.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Halton's Cranley–Patterson offset: one per point, or one for all.
    #[arg(long, value_enum, default_value_t = CpArg::Point)]
    pub cp: CpArg,
    /// How rays reach the backend: one at a time (single), one point's samples as packets
    /// (packet), or whole tiles/chunks in the sampler's layout (stream).
    #[arg(long, default_value = "stream")]
    pub queries: QueryMode,
}

/// Backend selection.
#[derive(Debug, Args)]
pub struct BackendArgs {
    /// Ray-casting backend [default: embree where compiled in, else obvhs].
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Embree: robust (watertight) traversal, RTC_SCENE_FLAG_ROBUST — no ray slips through
    /// shared edges; costs 25–35% of the trace rate.
    #[arg(long)]
    pub robust: bool,
}

/// `--backend` values.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BackendArg {
    /// Intel Embree 4 (cargo feature `embree`).
    Embree,
    /// Pure-Rust obvhs BVH (cargo feature `obvhs`).
    Obvhs,
}

/// `--cp` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CpArg {
    /// One offset per pixel or point.
    Point,
    /// One offset for the whole image or point set.
    Global,
}

fn parse_vec3(s: &str) -> std::result::Result<Vec3, String> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("`{s}` is not x,y,z"))?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("`{s}` is not three finite numbers x,y,z")),
    }
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render(args) => run_render(&args),
        Command::Points(args) => run_points(&args),
        Command::Info(args) => crate::cli_info::run_info(&args),
        Command::Study(args) => study::run_study(&args),
        Command::Bake(args) => crate::cli_bake::run_bake(&args),
        Command::Merge(args) => crate::cli_merge::run_merge(&args),
    }
}

impl BackendArgs {
    pub(crate) fn kind(&self) -> BackendKind {
        match self.backend {
            Some(BackendArg::Embree) => BackendKind::Embree,
            Some(BackendArg::Obvhs) => BackendKind::Obvhs,
            None => BackendKind::DEFAULT,
        }
    }

    pub(crate) fn config(&self) -> BackendConfig {
        BackendConfig {
            threads: self.threads,
            robust: self.robust,
        }
    }

    /// A thread pool of `--threads` workers, each prepared for tracing.
    pub(crate) fn pool(&self) -> Result<rayon::ThreadPool> {
        if self.threads == Some(0) {
            bail!("--threads 0: must be at least 1");
        }
        obscurance::backend::worker_pool(self.threads).context("cannot start worker threads")
    }
}

impl SamplingArgs {
    pub(crate) fn sampler(&self) -> Result<SamplerConfig> {
        let count = self
            .samples
            .for_sampler(self.sampler)
            .map_err(anyhow::Error::msg)?;
        Ok(SamplerConfig {
            kind: self.sampler,
            count,
            seed: self.seed,
            cp: match self.cp {
                CpArg::Point => CpMode::Point,
                CpArg::Global => CpMode::Global,
            },
        })
    }

    pub(crate) fn estimator(&self, scene: &Scene) -> Result<EstimatorConfig> {
        let dmax = self.dmax.unwrap_or_else(|| scene.default_max_distance());
        Ok(EstimatorConfig::new(self.rho, dmax)?.with_queries(self.queries))
    }
}

/// The provenance every output records.
pub(crate) fn provenance(
    scene: &Path,
    sampler: &SamplerConfig,
    estimator: &EstimatorConfig,
    backend: &BackendInfo,
) -> Provenance {
    let mut p = vec![
        ("version".to_owned(), env!("CARGO_PKG_VERSION").to_owned()),
        ("scene".to_owned(), scene.display().to_string()),
        ("sampler".to_owned(), sampler.kind.name().to_owned()),
        ("samples".to_owned(), sampler.count.to_string()),
        ("seed".to_owned(), sampler.seed.to_string()),
        ("rho".to_owned(), estimator.rho.to_string()),
        ("dmax".to_owned(), estimator.max_distance.to_string()),
        ("backend".to_owned(), backend.name.to_owned()),
    ];
    if sampler.kind == SamplerKind::Halton {
        let cp = match sampler.cp {
            CpMode::Point => "point",
            CpMode::Global => "global",
            CpMode::None => "none",
        };
        p.push(("cp".to_owned(), cp.to_owned()));
    }
    if backend.robust {
        p.push(("robust".to_owned(), "true".to_owned()));
    }
    p
}

fn check_size(flag: &str, v: u32) -> Result<u32> {
    if v == 0 || v > MAX_IMAGE_EDGE {
        bail!("--{flag} {v}: must be between 1 and {MAX_IMAGE_EDGE}");
    }
    Ok(v)
}

fn run_render(args: &RenderArgs) -> Result<()> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("exr") {
        bail!(
            "--out {}: the output must be a .exr file",
            args.out.display()
        );
    }
    let sampler = args.sampling.sampler()?;
    let pool = args.backend.pool()?;
    let scene = Scene::load(&args.scene)?;
    let estimator = args.sampling.estimator(&scene)?;
    let size = scene
        .defaults
        .image
        .map_or(DEFAULT_SIZE, |s| (s.width, s.height));
    let width = check_size("width", args.width.unwrap_or(size.0))?;
    let height = check_size("height", args.height.unwrap_or(size.1))?;
    let default = scene.default_camera();
    let spec = CameraSpec {
        eye: args.eye.unwrap_or(default.eye),
        look_at: args.look_at.unwrap_or(default.look_at),
        up: args.up.unwrap_or(default.up),
        fov: args.fov.unwrap_or(default.fov),
    };
    let camera = Camera::new(&spec, width, height)?;
    let mesh = scene.mesh.clone();
    let (film, info, trace_secs) = pool.install(|| -> Result<_> {
        with_backend!(
            args.backend.kind(),
            mesh.clone(),
            &args.backend.config(),
            |b| {
                let start = Instant::now();
                let film = with_sampler!(sampler, |s| render(
                    &b, &mesh, &s, estimator, &camera, width, height
                ));
                Ok((film, b.info(), start.elapsed().as_secs_f64()))
            }
        )
    })?;
    let mut prov = provenance(&args.scene, &sampler, &estimator, &info);
    prov.push(("width".to_owned(), width.to_string()));
    prov.push(("height".to_owned(), height.to_string()));
    let exr = output::write_exr(&args.out, &film, &prov)?;
    let png_path = args.out.with_extension("png");
    let png = if args.no_preview {
        None
    } else {
        Some(output::write_png_preview(&png_path, &film, &prov)?)
    };
    exr.commit()?;
    if let Some(png) = png {
        png.commit()?;
    }
    let covered = film.a.iter().filter(|&&a| a > 0.0).count();
    let rays = covered as f64 * f64::from(sampler.count.total());
    eprintln!(
        "wrote {}{}: {width}x{height}, {} {} (seed {}), rho {}, dmax {}, {}; build {:.3} s, trace {:.3} s, {:.1} Mrays/s",
        args.out.display(),
        if args.no_preview {
            String::new()
        } else {
            format!(" and {}", png_path.display())
        },
        sampler.kind,
        sampler.count,
        sampler.seed,
        estimator.rho,
        estimator.max_distance,
        info.name,
        info.build_secs,
        trace_secs,
        rays / trace_secs.max(1e-9) / 1e6,
    );
    Ok(())
}

fn run_points(args: &PointsArgs) -> Result<()> {
    let sampler = args.sampling.sampler()?;
    let pool = args.backend.pool()?;
    let scene = Scene::load(&args.scene)?;
    let estimator = args.sampling.estimator(&scene)?;
    let rows = output::read_points(&args.input)?;
    let points: Vec<SurfacePoint> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| SurfacePoint {
            id: i as u64,
            p: r.p,
            n: r.n,
            ng: r.n,
        })
        .collect();
    let mesh = scene.mesh.clone();
    let (values, info, trace_secs) = pool.install(|| -> Result<_> {
        with_backend!(
            args.backend.kind(),
            mesh.clone(),
            &args.backend.config(),
            |b| {
                let start = Instant::now();
                let values = with_sampler!(sampler, |s| obscurance::points::estimate_points(
                    &b, &mesh, &s, estimator, &points
                ));
                Ok((values, b.info(), start.elapsed().as_secs_f64()))
            }
        )
    })?;
    output::write_points(&args.output, &rows, &values)?;
    let prov = provenance(&args.scene, &sampler, &estimator, &info);
    let prov: Vec<String> = prov.iter().map(|(k, v)| format!("{k}={v}")).collect();
    eprintln!(
        "wrote {} ({} points; {}); trace {trace_secs:.3} s",
        args.output.display(),
        rows.len(),
        prov.join(" ")
    );
    Ok(())
}
