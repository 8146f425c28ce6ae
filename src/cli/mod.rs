//! The command line: clap types, their conversion to library plans, progress on stderr, and
//! one file per command. Each command builds a plan and calls one library job.

mod adaptive;
mod bake;
mod bake_geometry;
mod directions;
mod info;
mod merge;
mod points;
mod render;
mod study;

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{Result, anyhow, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

use obscurance::Error;
use obscurance::backend::{BackendConfig, BackendKind};
use obscurance::estimator::{EstimatorConfig, QueryMode, Rho};
use obscurance::files::FilePolicy;
use obscurance::film::MAX_IMAGE_EDGE;
use obscurance::jobs::{Sampling, Tracing};
use obscurance::output::MapPreview;
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::Scene;

/// Obscurances (generalised ambient occlusion) on Embree 4 or pure Rust.
#[derive(Debug, Parser)]
#[command(name = "obscurance", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
    /// Where files may be read and written.
    #[command(flatten)]
    pub files: FileArgs,
}

/// Where every command may read and write (given before or after the subcommand).
#[derive(Debug, Args)]
pub struct FileArgs {
    /// Confine every path read or written (inputs, the files an asset refers to, sidecars,
    /// outputs and their temporaries) to DIR: anything that resolves outside it, and any
    /// output that is a symlink, is refused before work starts. For services baking other
    /// people's files.
    #[arg(long, value_name = "DIR", env = "OBSCURANCE_CONFINE", global = true)]
    pub confine: Option<PathBuf>,
    /// Let the files an asset refers to (glTF buffer and image URIs, the sidecar) resolve
    /// anywhere inside DIR instead of only inside the asset's own folder.
    #[arg(long, value_name = "DIR", global = true)]
    pub asset_root: Option<PathBuf>,
}

impl FileArgs {
    /// The policy the flags set; `force` lets implicit outputs replace any file.
    fn policy(&self, force: bool) -> Result<FilePolicy> {
        let flags = [("confine", "--confine"), ("asset_root", "--asset-root")];
        let mut policy = FilePolicy::new().with_force(force);
        if let Some(dir) = &self.confine {
            policy = policy.confine(dir).map_err(|e| flag_error(e, &flags))?;
        }
        if let Some(dir) = &self.asset_root {
            policy = policy.asset_root(dir).map_err(|e| flag_error(e, &flags))?;
        }
        Ok(policy)
    }
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Render an obscurance image: an EXR (channels Y, A; N, E with --adaptive) and a PNG
    /// preview.
    Render(render::RenderArgs),
    /// Obscurance at the positions and normals of a CSV file.
    Points(points::PointsArgs),
    /// Describe a scene and the backend built over it.
    Info(info::InfoArgs),
    /// Compare samplers: MSE against time over runs, error and variance maps, a report.
    Study(study::StudyArgs),
    /// Bake obscurance per vertex (PLY, CSV) or into a lightmap (EXR, PNG), whole or as a shard.
    Bake(bake::BakeArgs),
    /// Merge the shards of a bake into exactly the output a single run writes.
    Merge(merge::MergeArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<()> {
    handle_signals();
    let files = &cli.files;
    match cli.command {
        Command::Render(args) => render::run(&args, &files.policy(args.force)?),
        Command::Points(args) => points::run(&args, &files.policy(false)?),
        Command::Info(args) => info::run(&args, &files.policy(false)?),
        Command::Study(args) => study::run(&args, &files.policy(false)?),
        Command::Bake(args) => bake::run(&args, &files.policy(args.force)?),
        Command::Merge(args) => merge::run(&args, &files.policy(args.force)?),
    }
}

/// From now on SIGINT, SIGTERM and SIGHUP remove the temporaries of every output not yet
/// renamed into place (waiting for a commit in progress, so an output set is never mixed)
/// and exit with status 128 + the signal (130, 143, 129), whatever the command is doing.
fn handle_signals() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    // Registration fails only where the platform has no such signals; then the default
    // action applies.
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    std::thread::spawn(move || {
        if let Some(signal) = signals.forever().next() {
            obscurance::output::remove_temporaries();
            let name = match signal {
                SIGINT => "SIGINT",
                SIGTERM => "SIGTERM",
                _ => "SIGHUP",
            };
            eprintln!("\nerror: interrupted by {name}; no partial output is left");
            std::process::exit(128 + signal);
        }
    });
}

/// Options every estimating command shares.
#[derive(Debug, Args)]
pub struct SamplingArgs {
    /// Hemisphere sampler: random, halton, systematic, stratified or sobol.
    #[arg(long, default_value = "halton")]
    pub sampler: SamplerKind,
    /// Samples per point: N or N1xN2 (systematic and stratified need a grid). With
    /// --adaptive: the grid of each round for systematic and stratified, unused otherwise.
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
    /// Distribution, weight, spread, minimum distance and warp of the directions.
    #[command(flatten)]
    pub directions: directions::DirectionArgs,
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
    /// Hits on a face's back side (the ray travelling along its face normal) do not count:
    /// the ray passes through, as if every face were one-sided (a floor under an up-facing
    /// plane sees the sky).
    #[arg(long)]
    pub ignore_backfaces: bool,
    /// Most memory the job may need, e.g. 512M, 8G, 1.5GiB or plain bytes; a job estimated
    /// to need more is refused before it allocates [default: 80% of the least of the
    /// machine's memory, the cgroup's memory limit and the address space ulimit -v leaves].
    #[arg(long, value_name = "SIZE", value_parser = parse_size)]
    pub max_memory: Option<u64>,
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

/// Parses `x,y,z` into a vector of three finite numbers.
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

/// Parses a size in bytes: a number with an optional unit K, M, G or T (powers of 1024,
/// optionally followed by `i` and `B`: `512M`, `8G`, `1.5GiB`), or plain bytes.
fn parse_size(s: &str) -> std::result::Result<u64, String> {
    let bad = || format!("`{s}` is not a size such as 512M, 8G, 1.5GiB or a number of bytes");
    let t = s.trim();
    let end = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = t.split_at(end);
    let number: f64 = number.parse().map_err(|_| bad())?;
    let unit = unit.trim().to_ascii_lowercase();
    let unit = unit.strip_suffix('b').unwrap_or(&unit);
    let unit = unit.strip_suffix('i').unwrap_or(unit);
    let power = match unit {
        "" => 0,
        "k" => 1,
        "m" => 2,
        "g" => 3,
        "t" => 4,
        _ => return Err(bad()),
    };
    let bytes = number * 1024f64.powi(power);
    if !(bytes >= 1.0 && bytes < u64::MAX as f64) {
        return Err(format!("`{s}`: must be at least 1 byte and finite"));
    }
    Ok(bytes as u64)
}

/// A library error with the flag that set the field named in it: an
/// [`Error::InvalidField`] for one of `flags`' fields reads `FLAG VALUE: REASON`, an
/// [`Error::SameFile`] names both flags, and a job over its memory limit names `--max-memory`.
/// Fields no flag sets but every command has (the scene, its sidecar, the PNG preview) are
/// described in words.
fn flag_error(e: Error, flags: &[(&str, &str)]) -> anyhow::Error {
    if let Error::Memory {
        job,
        needs,
        detail,
        limit,
        default,
    } = &e
    {
        use obscurance::units::{describe_limit, format_bytes};
        let limit = describe_limit("--max-memory", *limit, *default);
        let needs = format_bytes(*needs);
        return anyhow!("{job} needs about {needs} ({detail}), more than {limit}");
    }
    let name = |field: &str| {
        let flag = flags
            .iter()
            .find(|(f, _)| *f == field)
            .map(|(_, flag)| *flag);
        flag.or(match field {
            "scene" => Some("the scene"),
            "mesh" => Some("the mesh"),
            "sidecar" => Some("the scene's sidecar"),
            "preview" => Some("the PNG preview"),
            "samples_png" => Some("the samples PNG"),
            "unwrapped" => Some("the unwrapped OBJ"),
            "shard" => Some("the shard file"),
            "parts" => Some("a shard"),
            "reference" => Some("a file the mesh refers to"),
            "confine" => Some("--confine"),
            "asset_root" => Some("--asset-root"),
            _ => None,
        })
    };
    match &e {
        Error::InvalidField {
            field,
            value,
            reason,
        } => {
            if let Some(flag) = name(field) {
                return anyhow!("{flag} {value}: {reason}");
            }
        }
        Error::SameFile {
            output,
            other,
            path,
        } => {
            let output = name(output).unwrap_or(output);
            let other = name(other).unwrap_or(other);
            return anyhow!("{output} and {other} are the same file: {}", path.display());
        }
        Error::NotWrittenByUs { output, path } => {
            let output = name(output).unwrap_or(output);
            return anyhow!(
                "{}: {output} would replace this file, which obscurance did not write; remove or rename it, or pass --force",
                path.display()
            );
        }
        _ => {}
    }
    e.into()
}

/// A library message `FIELD VALUE: REASON` with the field replaced by `flag`.
fn flag_message(flag: &str, message: &str) -> anyhow::Error {
    match message.split_once(' ') {
        Some((_, rest)) => anyhow!("{flag} {rest}"),
        None => anyhow!("{flag}: {message}"),
    }
}

impl BackendArgs {
    /// The backend the flags choose.
    fn tracing(&self) -> Tracing {
        let kind = match self.backend {
            Some(BackendArg::Embree) => BackendKind::Embree,
            Some(BackendArg::Obvhs) => BackendKind::Obvhs,
            None => BackendKind::DEFAULT,
        };
        let config = BackendConfig {
            threads: self.threads,
            robust: self.robust,
            ignore_backfaces: self.ignore_backfaces,
            max_memory: self.max_memory,
        };
        Tracing { kind, config }
    }

    /// A thread pool of `--threads` workers, each prepared for tracing.
    fn pool(&self) -> Result<rayon::ThreadPool> {
        obscurance::backend::worker_pool(self.threads)
            .map_err(|e| flag_error(e, &[("threads", "--threads")]))
    }
}

/// How a command loads its meshes: within `--max-memory` and `policy`, the texture set
/// `uv_set`, and the images only where `images` (an output keeps the asset).
fn load_options(
    backend: &BackendArgs,
    policy: &FilePolicy,
    uv_set: usize,
    images: bool,
) -> obscurance::scene::LoadOptions {
    obscurance::scene::LoadOptions {
        uv_set,
        images,
        max_memory: backend.max_memory,
        files: policy.clone(),
    }
}

/// Loads the scene `path` (refused where it would need more than `--max-memory`, or where
/// `options.files` does not allow a file it reads), and prints the loader's warnings (one line
/// each, on stderr).
fn load_scene(path: &std::path::Path, options: &obscurance::scene::LoadOptions) -> Result<Scene> {
    let scene = Scene::load_with(path, options).map_err(|e| flag_error(e, &[]))?;
    for w in &scene.asset.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    Ok(scene)
}

impl SamplingArgs {
    /// The sampler the flags choose.
    fn sampler(&self) -> Result<SamplerConfig> {
        let count = self
            .samples
            .for_sampler(self.sampler)
            .map_err(|m| flag_message("--samples", &m))?;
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

    /// The sampler and estimator for `scene` (whose sidecar or size gives the default dmax).
    fn sampling(&self, sampler: SamplerConfig, scene: &Scene) -> Result<Sampling> {
        let estimator = estimator(self.rho, self.dmax, scene)?.with_queries(self.queries);
        let estimator = self.directions.apply(estimator)?;
        Ok(Sampling { sampler, estimator })
    }
}

/// The estimator for `--rho` and `--dmax` (default: the scene's).
fn estimator(rho: Rho, dmax: Option<f32>, scene: &Scene) -> Result<EstimatorConfig> {
    let dmax = dmax.unwrap_or_else(|| scene.default_max_distance());
    EstimatorConfig::new(rho, dmax).map_err(|e| flag_error(e, &[("max_distance", "--dmax")]))
}

/// Checks an image edge given by `--{flag}`.
fn check_size(flag: &str, v: u32) -> Result<u32> {
    if v == 0 || v > MAX_IMAGE_EDGE {
        bail!("--{flag} {v}: must be between 1 and {MAX_IMAGE_EDGE}");
    }
    Ok(v)
}

/// A progress bar over `len` items of `unit` on stderr (hidden when `quiet`), showing the
/// trace rate from the rays that [`advance`] counts.
fn progress_bar(len: u64, unit: &str, quiet: bool) -> (ProgressBar, Arc<AtomicU64>) {
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    let rays = Arc::new(AtomicU64::new(0));
    let template =
        format!("{{wide_bar}} {{human_pos}}/{{human_len}} {unit}, {{rays}}, ETA {{eta}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        let traced = rays.clone();
        bar.set_style(style.with_key(
            "rays",
            move |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let secs = s.elapsed().as_secs_f64().max(1e-9);
                let rate = traced.load(Ordering::Relaxed) as f64 / secs / 1e6;
                let _ = write!(w, "{rate:.1} Mrays/s");
            },
        ));
    }
    (bar, rays)
}

/// Moves `bar` on by a job's progress report of `n` items and their `traced` rays (added to
/// `rays`); the report of `(0, 0)` that marks the start of tracing restarts the bar's clock and
/// the count, so the rate and the ETA leave out loading, the preparation and the backend's
/// build.
fn advance(bar: &ProgressBar, rays: &AtomicU64, n: u64, traced: u64) {
    if (n, traced) == (0, 0) {
        rays.store(0, Ordering::Relaxed);
        bar.reset_elapsed();
        bar.reset_eta();
    } else {
        rays.fetch_add(traced, Ordering::Relaxed);
        bar.inc(n);
    }
}

/// The lightmap preview `--no-preview`, `--png-alpha` and `--png16` choose.
fn map_preview(no_preview: bool, png_alpha: bool, png16: bool) -> Option<MapPreview> {
    match (no_preview, png_alpha, png16) {
        (true, _, _) => None,
        (_, true, _) => Some(MapPreview::GreyAlpha),
        (_, _, true) => Some(MapPreview::Grey16),
        _ => Some(MapPreview::Grey),
    }
}

/// `A` or `A and B and …`: the files a command wrote.
fn joined(paths: &[std::path::PathBuf]) -> String {
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    names.join(" and ")
}

#[cfg(test)]
mod tests {
    use super::parse_size;

    #[test]
    fn sizes_take_binary_units() {
        for (text, bytes) in [
            ("4096", 4096),
            ("512M", 512 << 20),
            ("8G", 8 << 30),
            ("8g", 8 << 30),
            ("1.5GiB", 3 << 29),
            ("2 GB", 2 << 30),
            ("1k", 1024),
            ("1T", 1 << 40),
        ] {
            assert_eq!(parse_size(text), Ok(bytes), "{text}");
        }
        for bad in ["", "G", "0", "0.1", "-1G", "1X", "1.2.3M", "nanG", "1e3"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
