//! `obscurance study`: the sampler comparison's command line, from flags to the files in
//! `--out`. The study itself is [`obscurance::jobs::study::run_study`].

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use obscurance::estimator::{AdaptiveConfig, Rho, WarpKind};
use obscurance::jobs::study::chart::Crop;
use obscurance::jobs::study::{
    AdaptiveStudy, SeriesEntry, StudyEvent, StudyPlan, StudySampler, SweepConfig, run_study,
};
use obscurance::sampling::SampleCount;

use super::{BackendArgs, check_size, estimator, flag_error};
use obscurance::files::FilePolicy;

/// `study` options.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The scene (OBJ, glTF/GLB, PLY or STL; SCENE.toml beside it supplies the camera and dmax).
    pub scene: PathBuf,
    /// Output folder (created if missing).
    #[arg(long, visible_alias = "output")]
    pub out: PathBuf,
    /// Samplers to compare, comma-separated; also halton-norot (no offset).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "random,systematic,stratified,halton,sobol"
    )]
    pub samplers: Vec<StudySampler>,
    /// Warps to compare, comma-separated (polar, concentric): every sampler runs with each,
    /// and a sampler with a warp other than polar is named `SAMPLER+WARP` in the outputs
    /// [default: --warp's].
    #[arg(long, value_delimiter = ',')]
    pub warps: Option<Vec<WarpKind>>,
    /// Sample counts per pixel (N or N1xN2) and adaptive targets (adaptive:ERR, the
    /// half-width each pixel's interval aims for), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "2x2,3x3,4x4,5x5,6x6")]
    pub series: Vec<SeriesEntry>,
    /// Confidence level of the adaptive entries' intervals.
    #[arg(long, default_value_t = AdaptiveConfig::DEFAULT_CONFIDENCE)]
    pub confidence: f32,
    /// Samples every pixel of an adaptive entry takes before its first check.
    #[arg(long, default_value_t = AdaptiveConfig::DEFAULT_MIN_SAMPLES)]
    pub min_samples: u32,
    /// Samples no pixel of an adaptive entry takes more of.
    #[arg(long, default_value_t = AdaptiveConfig::DEFAULT_MAX_SAMPLES)]
    pub max_samples: u32,
    /// The grid systematic and stratified sampling take per round in the adaptive entries
    /// (each pixel takes at least 4 grids).
    #[arg(long, default_value = "4x4")]
    pub adaptive_grid: SampleCount,
    /// Runs per sampler and count; run r has seed --seed + r.
    #[arg(long, default_value_t = 10)]
    pub runs: u32,
    /// Seed of run 0.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Image width in pixels.
    #[arg(long, default_value_t = 320)]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 240)]
    pub height: u32,
    /// Samples per pixel of the reference (stratified).
    #[arg(long, default_value = "64x64")]
    pub reference_samples: SampleCount,
    /// Folder of cached references [default: $XDG_CACHE_HOME/obscurance or
    /// ~/.cache/obscurance].
    #[arg(long)]
    pub cache: Option<PathBuf>,
    /// The entry (one of --series) the maps and crops show [default: the middle one].
    #[arg(long)]
    pub map_samples: Option<SeriesEntry>,
    /// Crop x,y,w,h in pixels for crops.png [default: the central third].
    #[arg(long, value_delimiter = ',')]
    pub crop: Option<Vec<u32>>,
    /// ρ(d): step (ambient occlusion), linear, sqrt or exp[:K].
    #[arg(long, default_value = "sqrt")]
    pub rho: Rho,
    /// Distance beyond which hits count as misses [default: the sidecar's, else 1/4 of the
    /// bounding-box diagonal].
    #[arg(long, allow_negative_numbers = true)]
    pub dmax: Option<f32>,
    /// Distribution, weight, spread, minimum distance and warp of the directions (the
    /// reference uses the same).
    #[command(flatten)]
    pub directions: super::directions::DirectionArgs,
    /// No progress bar and no summary line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

fn default_cache() -> Option<PathBuf> {
    let from = |var: &str, sub: &str| {
        std::env::var_os(var)
            .filter(|v| !v.is_empty())
            .map(|v| PathBuf::from(v).join(sub))
    };
    from("XDG_CACHE_HOME", "obscurance").or_else(|| from("HOME", ".cache/obscurance"))
}

/// The flags behind the study plan's fields.
const FLAGS: [(&str, &str); 10] = [
    ("out", "--out"),
    ("cache", "--cache"),
    ("runs", "--runs"),
    ("series", "--series"),
    ("crop", "--crop"),
    ("reference_samples", "--reference-samples"),
    ("confidence", "--confidence"),
    ("min_samples", "--min-samples"),
    ("max_samples", "--max-samples"),
    ("adaptive_grid", "--adaptive-grid"),
];

/// Runs `obscurance study`.
pub fn run(args: &StudyArgs, files: &FilePolicy) -> Result<()> {
    let (width, height) = (
        check_size("width", args.width)?,
        check_size("height", args.height)?,
    );
    let map_count = match args.map_samples {
        Some(m) => args
            .series
            .iter()
            .position(|c| *c == m)
            .with_context(|| format!("--map-samples {m}: not one of --series"))?,
        None => args.series.len() / 2,
    };
    let crop = match args.crop.as_deref() {
        Some(&[x, y, w, h]) => Crop {
            x,
            y,
            width: w,
            height: h,
        },
        Some(_) => bail!("--crop: x,y,w,h must give a non-empty rectangle inside the image"),
        None => Crop {
            x: width / 3,
            y: height / 3,
            width: (width / 3).max(1),
            height: (height / 3).max(1),
        },
    };
    let warps = warps(args);
    if args.samplers.is_empty() || args.series.is_empty() || warps.is_empty() {
        bail!("--samplers, --series and --warps must each name at least one");
    }
    let samplers = StudySampler::cross(&args.samplers, &warps);
    let pool = args.backend.pool()?;
    let names = (samplers.as_slice(), args.series.as_slice());
    obscurance::jobs::study::check_paths(&args.scene, &args.out, names, files)
        .map_err(|e| flag_error(e, &[("out", "--out")]))?;
    let options = super::load_options(&args.backend, files, 0, false);
    let scene = super::load_scene(&args.scene, &options)?;
    let plan = StudyPlan {
        out: args.out.clone(),
        cache: args
            .cache
            .clone()
            .or_else(default_cache)
            .unwrap_or_else(|| args.out.join(".cache")),
        sweep: SweepConfig {
            samplers,
            series: args.series.clone(),
            runs: args.runs,
            first_seed: args.seed,
            width,
            height,
            map_count,
            adaptive: AdaptiveStudy {
                confidence: args.confidence,
                min_samples: args.min_samples,
                max_samples: args.max_samples,
                grid: args.adaptive_grid,
            },
        },
        reference_samples: args.reference_samples,
        crop,
        estimator: args
            .directions
            .apply(estimator(args.rho, args.dmax, &scene)?)?,
        tracing: args.backend.tracing(),
        command: command_line(args),
        files: files.clone(),
    };
    plan.check().map_err(|e| flag_error(e, &FLAGS))?;
    let bar = indicatif::ProgressBar::hidden();
    let quiet = args.quiet;
    let mut events = |e: StudyEvent<'_>| match e {
        StudyEvent::Reference { sampler, samples } if !quiet => {
            eprintln!("rendering the reference ({sampler} {samples}) ...");
        }
        StudyEvent::DamagedReference { path } => {
            eprintln!(
                "warning: {}: damaged reference cache entry (checksum mismatch or truncated); rendering it again",
                path.display()
            );
        }
        StudyEvent::Sweep { images } if !quiet => {
            bar.set_length(images);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} images, eta {eta} {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
        }
        StudyEvent::Image(r) => {
            bar.set_message(format!("{} {} run {}", r.sampler, r.samples, r.run));
            bar.inc(1);
        }
        _ => {}
    };
    let r = pool.install(|| run_study(&plan, &scene, &mut events));
    bar.finish_and_clear();
    let r = r.map_err(|e| flag_error(e, &FLAGS))?;
    if !args.quiet {
        eprintln!(
            "wrote {}: {} images in {:.1} s (reference {})",
            args.out.display(),
            r.images,
            r.wall_secs,
            r.reference_note
        );
    }
    Ok(())
}

/// `--warps`, or `--warp` alone without it.
fn warps(args: &StudyArgs) -> Vec<WarpKind> {
    args.warps
        .clone()
        .unwrap_or_else(|| vec![args.directions.warp])
}

fn command_line(args: &StudyArgs) -> String {
    let list = |v: Vec<String>| v.join(",");
    let warps = warps(args);
    let warp_flags = match (args.directions.warp, &warps[..]) {
        (WarpKind::Polar, [WarpKind::Polar]) => String::new(),
        (warp, _) => format!(
            " --warp {warp} --warps {}",
            list(warps.iter().map(|w| w.to_string()).collect())
        ),
    };
    format!(
        "obscurance study {} --out {} --samplers {} --series {} --runs {} --seed {} --width {} --height {} --reference-samples {} --rho {}{}{warp_flags}",
        args.scene.display(),
        args.out.display(),
        list(args.samplers.iter().map(|s| s.name()).collect()),
        list(args.series.iter().map(|c| c.to_string()).collect()),
        args.runs,
        args.seed,
        args.width,
        args.height,
        args.reference_samples,
        args.rho,
        args.dmax.map_or(String::new(), |d| format!(" --dmax {d}")),
    ) + &adaptive_flags(args)
}

/// The adaptive flags of the command line, where the series has adaptive entries.
fn adaptive_flags(args: &StudyArgs) -> String {
    if args.series.iter().all(|e| e.target().is_none()) {
        return String::new();
    }
    format!(
        " --confidence {} --min-samples {} --max-samples {} --adaptive-grid {}",
        args.confidence, args.min_samples, args.max_samples, args.adaptive_grid
    )
}
