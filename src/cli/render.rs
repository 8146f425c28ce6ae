//! `obscurance render`: an obscurance image through the scene's camera.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use glam::Vec3;

use obscurance::files::FilePolicy;
use obscurance::jobs::render::{RenderPlan, check_paths, run_render};
use obscurance::scene::CameraSpec;

use super::adaptive::{ADAPTIVE_FLAGS, AdaptiveArgs, summary};
use super::{BackendArgs, SamplingArgs, check_size, flag_error, joined, parse_vec3};

/// Default image size without a sidecar or flags.
const DEFAULT_SIZE: (u32, u32) = (640, 480);

/// `render` options.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// The scene (OBJ, glTF/GLB, PLY or STL; SCENE.toml beside it supplies defaults).
    pub scene: PathBuf,
    /// Output EXR; the preview goes to the same name with .png.
    #[arg(long, visible_alias = "output")]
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
    /// Let the PNG previews replace files obscurance did not write (by default they replace
    /// only its own).
    #[arg(long)]
    pub force: bool,
    /// No summary line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Sampling options.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Adaptive sampling.
    #[command(flatten)]
    pub adaptive: AdaptiveArgs,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// Runs `obscurance render`.
pub fn run(args: &RenderArgs, files: &FilePolicy) -> Result<()> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("exr") {
        bail!(
            "--out {}: the output must be a .exr file",
            args.out.display()
        );
    }
    let sampler = args.sampling.sampler()?;
    let adaptive = args.adaptive.config(sampler)?;
    let pool = args.backend.pool()?;
    let previews = (!args.no_preview, adaptive.is_some());
    check_paths(&args.scene, &args.out, previews, files)
        .map_err(|e| flag_error(e, &[("out", "--out")]))?;
    let options = super::load_options(&args.backend, files, 0, false);
    let scene = super::load_scene(&args.scene, &options)?;
    let sampling = args.sampling.sampling(sampler, &scene)?;
    let image = scene.defaults.image;
    let width = check_size(
        "width",
        args.width.or(image.width).unwrap_or(DEFAULT_SIZE.0),
    )?;
    let height = check_size(
        "height",
        args.height.or(image.height).unwrap_or(DEFAULT_SIZE.1),
    )?;
    let default = scene.default_camera();
    let camera = CameraSpec {
        eye: args.eye.unwrap_or(default.eye),
        look_at: args.look_at.unwrap_or(default.look_at),
        up: args.up.unwrap_or(default.up),
        fov: args.fov.unwrap_or(default.fov),
    };
    let plan = RenderPlan {
        scene: &scene,
        camera,
        width,
        height,
        sampling,
        tracing: args.backend.tracing(),
        out: Some(args.out.clone()),
        preview: !args.no_preview,
        adaptive,
        files: files.clone(),
    };
    let r = pool.install(|| run_render(&plan)).map_err(|e| {
        let mut flags = vec![("fov", "--fov"), ("out", "--out")];
        flags.extend(ADAPTIVE_FLAGS);
        flag_error(e, &flags)
    })?;
    if args.quiet {
        return Ok(());
    }
    let (sampler, estimator) = (&sampling.sampler, &sampling.estimator);
    // With --adaptive the count is each round's grid for the grid samplers and unused by the
    // others, so the line names the target instead.
    let samples = match (adaptive, sampler.kind.needs_grid()) {
        (None, _) => sampler.count.to_string(),
        (Some(a), true) => format!("adaptive {} in {} grids", a.target, sampler.count),
        (Some(a), false) => format!("adaptive {}", a.target),
    };
    eprintln!(
        "wrote {}: {width}x{height}, {} {} (seed {}), rho {}, dmax {}, {}; build {:.3} s, trace {:.3} s, {:.1} Mrays/s",
        joined(&r.written),
        sampler.kind,
        samples,
        sampler.seed,
        estimator.rho,
        estimator.max_distance,
        r.backend.name,
        r.backend.build_secs,
        r.trace_secs,
        r.rays / r.trace_secs.max(1e-9) / 1e6,
    );
    if let Some(s) = &r.adaptive {
        eprintln!("{}", summary(s, "pixels"));
    }
    Ok(())
}
