//! `obscurance study`: the sampler comparison's command line, from flags to the files in
//! `--out`. The sweep itself is [`obscurance::study`].

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;

use obscurance::backend::RayBackend;
use obscurance::estimator::{EstimatorConfig, Rho};
use obscurance::render::{Camera, Film, render};
use obscurance::sampling::SampleCount;
use obscurance::scene::Scene;
use obscurance::study::chart::{self, Crop};
use obscurance::study::markdown::{ReportMeta, StructureRow, report_md};
use obscurance::study::metrics::{lag1_autocorrelation, spread};
use obscurance::study::reference::{self, ReferenceKey, fnv1a64};
use obscurance::study::report::{self, RunContext};
use obscurance::study::{StudySampler, SweepConfig, render_reference, run_sweep};
use obscurance::{with_backend, with_sampler};

use super::{BackendArgs, check_size};

/// Seed of the reference image: far from the runs' seeds 1, 2, …
const REFERENCE_SEED: u64 = 0x5eed_0000_0000_0001;
/// The reference's sampler: unbiased, low variance, independent of the compared samplers.
const REFERENCE_SAMPLER: &str = "stratified";

/// `study` options.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The scene (an OBJ; SCENE.toml beside it supplies the camera and dmax).
    pub scene: PathBuf,
    /// Output folder (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Samplers to compare, comma-separated; also halton-norot (no offset).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "random,systematic,stratified,halton"
    )]
    pub samplers: Vec<StudySampler>,
    /// Sample counts per pixel, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "2x2,3x3,4x4,5x5,6x6")]
    pub series: Vec<SampleCount>,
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
    /// The count (one of --series) the maps and crops show [default: the middle one].
    #[arg(long)]
    pub map_samples: Option<SampleCount>,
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

/// Runs `obscurance study`.
pub fn run_study(args: &StudyArgs) -> Result<()> {
    let (width, height) = (
        check_size("width", args.width)?,
        check_size("height", args.height)?,
    );
    if args.runs < 2 {
        bail!(
            "--runs {}: the variance maps need at least 2 runs",
            args.runs
        );
    }
    if args.samplers.is_empty() || args.series.is_empty() {
        bail!("--samplers and --series must each name at least one");
    }
    for s in &args.samplers {
        for &c in &args.series {
            s.config(c, 0).map_err(anyhow::Error::msg)?;
        }
    }
    let map_count = match args.map_samples {
        Some(m) => args
            .series
            .iter()
            .position(|c| *c == m)
            .with_context(|| format!("--map-samples {m}: not one of --series"))?,
        None => args.series.len() / 2,
    };
    let crop = match args.crop.as_deref() {
        Some(&[x, y, w, h]) if w > 0 && h > 0 && x + w <= width && y + h <= height => Crop {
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
    let ref_sampler: StudySampler = REFERENCE_SAMPLER.parse().map_err(anyhow::Error::msg)?;
    ref_sampler
        .config(args.reference_samples, REFERENCE_SEED)
        .map_err(|e| anyhow::anyhow!("--reference-samples: {e}"))?;
    let pool = args.backend.pool()?;
    let scene = Scene::load(&args.scene)?;
    let dmax = args.dmax.unwrap_or_else(|| scene.default_max_distance());
    let estimator = EstimatorConfig::new(args.rho, dmax)?;
    let spec = scene.default_camera();
    let camera = Camera::new(&spec, width, height)?;
    let obj = std::fs::read(&args.scene)
        .with_context(|| format!("cannot read {}", args.scene.display()))?;
    let cache = args
        .cache
        .clone()
        .or_else(default_cache)
        .unwrap_or_else(|| args.out.join(".cache"));
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let scene_name = args
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let config = SweepConfig {
        samplers: args.samplers.clone(),
        series: args.series.clone(),
        runs: args.runs,
        first_seed: args.seed,
        width,
        height,
        map_count,
    };
    let mesh = scene.mesh.clone();
    let started = Instant::now();
    let (sweep, backend_name, threads, ref_film, ref_note) = pool.install(|| -> Result<_> {
        with_backend!(
            args.backend.kind(),
            mesh.clone(),
            &args.backend.config(),
            |b| {
                let key = ReferenceKey::default()
                    .with("version", env!("CARGO_PKG_VERSION"))
                    .with("numerics", obscurance::estimator::NUMERICS_REVISION)
                    .with("scene_fnv1a64", format!("{:016x}", fnv1a64(&obj)))
                    .with("eye", format!("{:?}", spec.eye.to_array()))
                    .with("look_at", format!("{:?}", spec.look_at.to_array()))
                    .with("up", format!("{:?}", spec.up.to_array()))
                    .with("fov", spec.fov)
                    .with("width", width)
                    .with("height", height)
                    .with("rho", estimator.rho)
                    .with("dmax", estimator.max_distance)
                    .with("sampler", ref_sampler)
                    .with("samples", args.reference_samples)
                    .with("seed", REFERENCE_SEED)
                    .with("backend", b.name());
                let (ref_film, note) = match reference::load(&cache, &key) {
                    Some(f) => (f, format!("cached in {}", key.path_in(&cache).display())),
                    None => {
                        eprintln!(
                            "rendering the reference ({ref_sampler} {}) ...",
                            args.reference_samples
                        );
                        let t = Instant::now();
                        let f = render_reference(
                            &b,
                            &mesh,
                            &camera,
                            estimator,
                            ref_sampler,
                            args.reference_samples,
                            REFERENCE_SEED,
                            (width, height),
                        )
                        .map_err(anyhow::Error::msg)?;
                        reference::store(&cache, &key, &f)?;
                        let secs = t.elapsed().as_secs_f64();
                        (
                            f,
                            format!(
                                "rendered in {secs:.1} s, cached in {}",
                                key.path_in(&cache).display()
                            ),
                        )
                    }
                };
                warm_up(&b, &mesh, &camera, estimator, &config)?;
                let total =
                    u64::from(args.runs) * (config.series.len() * config.samplers.len()) as u64;
                let bar = indicatif::ProgressBar::new(total);
                bar.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{elapsed_precise} [{bar:40}] {pos}/{len} images, eta {eta} {msg}",
                    )
                    .context("progress bar template")?
                    .progress_chars("=> "),
                );
                let sweep = run_sweep(&b, &mesh, &camera, estimator, &ref_film, &config, |r| {
                    bar.set_message(format!("{} {} run {}", r.sampler, r.samples, r.run));
                    bar.inc(1);
                })
                .map_err(anyhow::Error::msg)?;
                bar.finish_and_clear();
                Ok((
                    sweep,
                    b.name(),
                    rayon::current_num_threads(),
                    ref_film,
                    note,
                ))
            }
        )
    })?;
    let sweep_secs = started.elapsed().as_secs_f64();
    let ctx = RunContext {
        scene: scene_name.clone(),
        backend: backend_name.to_owned(),
        threads,
    };
    let out = |name: &str| args.out.join(name);
    report::write_runs(&out("runs.csv"), &ctx, &sweep.rows)?;
    let (_, rows) = report::read_runs(&out("runs.csv"))?;
    let summary = report::summarise(&rows);
    report::write_summary(&out("summary.csv"), &scene_name, &summary)?;
    let title = format!(
        "{scene_name}: MSE against time, {width}x{height}, {} runs",
        args.runs
    );
    chart::mse_vs_time(
        &out("mse_vs_time.svg"),
        &out("mse_vs_time.png"),
        &title,
        &summary,
    )?;
    let mask: Vec<bool> = ref_film.a.iter().map(|&a| a > 0.0).collect();
    let mse_maps: Vec<Vec<f64>> = sweep.map_stats.iter().map(|s| s.mse_map()).collect();
    let var_maps: Vec<Vec<f64>> = sweep.map_stats.iter().map(|s| s.variance_map()).collect();
    // One scale for every sampler's map, so the maps compare: the 99th percentile over all.
    let scale = |maps: &[Vec<f64>]| {
        maps.iter()
            .map(|m| chart::quantile(m, &mask, 0.99))
            .fold(0.0f64, f64::max)
    };
    let (mse_max, var_max) = (scale(&mse_maps), scale(&var_maps));
    let mut structure = Vec::new();
    for (k, s) in args.samplers.iter().enumerate() {
        chart::heat_map(
            &out(&format!("mse_map_{s}.png")),
            &mse_maps[k],
            &mask,
            (width, height),
            mse_max,
        )?;
        chart::heat_map(
            &out(&format!("variance_map_{s}.png")),
            &var_maps[k],
            &mask,
            (width, height),
            var_max,
        )?;
        let err: Vec<f64> = sweep.map_images[k]
            .y
            .iter()
            .zip(&ref_film.y)
            .map(|(y, r)| f64::from(*y) - f64::from(*r))
            .collect();
        structure.push(StructureRow {
            sampler: s.name(),
            error_lag1: lag1_autocorrelation(&err, &mask, width as usize),
            mse_spread: spread(&mse_maps[k], &mask),
        });
    }
    let films: Vec<(String, &Film)> = args
        .samplers
        .iter()
        .zip(&sweep.map_images)
        .map(|(s, f)| (s.name(), f))
        .chain([("reference".to_owned(), &ref_film)])
        .collect();
    chart::crops(&out("crops.png"), &films, crop, 3)?;
    let meta = ReportMeta {
        title: scene_name.clone(),
        command: command_line(args),
        setup: format!(
            "{width} × {height} pixels, ρ = {}, backend {backend_name}, {threads} threads; reference: {REFERENCE_SAMPLER} {} ({ref_note}). Wall time of the whole command: {sweep_secs:.1} s.",
            args.rho, args.reference_samples
        ),
        map_count: args.series[map_count].to_string(),
        scales: (mse_max, var_max),
        crop,
    };
    let md = report_md(&meta, &summary, &structure);
    obscurance::output::write_atomically(&out("report.md"), |w| {
        std::io::Write::write_all(w, md.as_bytes())
            .map_err(|e| obscurance::Error::io(out("report.md"), e))
    })?;
    eprintln!(
        "wrote {}: {} images in {sweep_secs:.1} s (reference {ref_note})",
        args.out.display(),
        sweep.rows.len()
    );
    Ok(())
}

/// One untimed render, so the first timed image does not pay for page faults and thread
/// start-up.
fn warm_up<B: RayBackend>(
    b: &B,
    mesh: &obscurance::scene::TriangleMesh,
    camera: &Camera,
    estimator: EstimatorConfig,
    config: &SweepConfig,
) -> Result<()> {
    let sc = config.samplers[0]
        .config(config.series[0], 0)
        .map_err(anyhow::Error::msg)?;
    with_sampler!(sc, |s| render(
        b,
        mesh,
        &s,
        estimator,
        camera,
        config.width,
        config.height
    ));
    Ok(())
}

fn command_line(args: &StudyArgs) -> String {
    let list = |v: Vec<String>| v.join(",");
    format!(
        "obscurance study {} --out {} --samplers {} --series {} --runs {} --seed {} --width {} --height {} --reference-samples {} --rho {}{}",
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
    )
}
