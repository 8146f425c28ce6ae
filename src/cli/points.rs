//! `obscurance points`: obscurance at the rows of a CSV file.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use obscurance::files::FilePolicy;
use obscurance::jobs::points::{PointsPlan, check_paths, run_points};

use super::adaptive::{ADAPTIVE_FLAGS, AdaptiveArgs, summary};
use super::{BackendArgs, SamplingArgs, flag_error};

/// The flags behind the points plan's fields.
const FLAGS: [(&str, &str); 2] = [("input", "--input"), ("out", "--out")];

/// `points` options.
#[derive(Debug, Args)]
pub struct PointsArgs {
    /// The scene (OBJ, glTF/GLB, PLY or STL).
    pub scene: PathBuf,
    /// Input CSV with rows x,y,z,nx,ny,nz.
    #[arg(long)]
    pub input: PathBuf,
    /// Output CSV with columns x,y,z,nx,ny,nz,obscurance (and samples,half_width with
    /// --adaptive).
    #[arg(long, visible_alias = "output")]
    pub out: PathBuf,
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

/// Runs `obscurance points`.
pub fn run(args: &PointsArgs, files: &FilePolicy) -> Result<()> {
    let sampler = args.sampling.sampler()?;
    let adaptive = args.adaptive.config(sampler)?;
    let pool = args.backend.pool()?;
    check_paths(&args.scene, &args.input, &args.out, files).map_err(|e| flag_error(e, &FLAGS))?;
    let options = super::load_options(&args.backend, files, 0, false);
    let scene = super::load_scene(&args.scene, &options)?;
    let sampling = args.sampling.sampling(sampler, &scene)?;
    let plan = PointsPlan {
        scene: &scene,
        input: args.input.clone(),
        out: args.out.clone(),
        sampling,
        tracing: args.backend.tracing(),
        adaptive,
        files: files.clone(),
    };
    let r = pool
        .install(|| run_points(&plan))
        .map_err(|e| flag_error(e, &[&FLAGS[..], &ADAPTIVE_FLAGS[..]].concat()))?;
    if args.quiet {
        return Ok(());
    }
    let prov: Vec<String> = r
        .provenance
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    eprintln!(
        "wrote {} ({} points; {}); trace {:.3} s",
        args.out.display(),
        r.values.len(),
        prov.join(" "),
        r.trace_secs
    );
    if let Some(s) = &r.adaptive {
        eprintln!("{}", summary(s, "points"));
    }
    Ok(())
}
