//! `obscurance bake`: per-vertex and lightmap bakes, whole or as shards, with progress on
//! stderr and a clean stop on Ctrl-C.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Result, bail};
use clap::Args;

use obscurance::Error;
use obscurance::jobs::bake::shard::ShardSpec;
use obscurance::jobs::bake::{BakePlan, BakeTarget, check_target, prepare_bake};

use super::{BackendArgs, SamplingArgs, flag_error, joined, progress_bar};

/// Set by the Ctrl-C handler; the bake stops at its next chunk and writes nothing.
static CANCEL: AtomicBool = AtomicBool::new(false);

/// `bake` options.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// The mesh (an OBJ; MESH.toml beside it supplies the default dmax).
    pub mesh: PathBuf,
    /// Bake per vertex into this PLY (binary; float `obscurance`, grey vertex colours).
    #[arg(long, value_name = "OUT.ply", required_unless_present = "lightmap")]
    pub per_vertex: Option<PathBuf>,
    /// With --per-vertex: also write the values as CSV.
    #[arg(long, value_name = "OUT.csv", requires = "per_vertex")]
    pub csv: Option<PathBuf>,
    /// Bake a SIZE×SIZE lightmap over the mesh's texture coordinates.
    #[arg(
        long,
        value_name = "SIZE",
        conflicts_with = "per_vertex",
        requires = "out"
    )]
    pub lightmap: Option<u32>,
    /// With --lightmap: the EXR to write (channels Y, A); the preview goes to the same name
    /// with .png.
    #[arg(
        long,
        visible_alias = "output",
        value_name = "OUT.exr",
        requires = "lightmap"
    )]
    pub out: Option<PathBuf>,
    /// Texels of padding dilated into the gutter around the UV charts.
    #[arg(long, default_value_t = 4)]
    pub padding: u32,
    /// Trace N×N points per texel and average them.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub supersample: u32,
    /// Skip triangles whose texture coordinates have zero area (an error otherwise).
    #[arg(long)]
    pub skip_degenerate_uvs: bool,
    /// Do not write the lightmap's PNG preview.
    #[arg(long)]
    pub no_preview: bool,
    /// Bake only part K of N (0-based) into OUT.shard-K-of-N; `obscurance merge` joins them.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<ShardSpec>,
    /// No start line, no progress bar and no summary line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Sampling options.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// The flags behind the bake plan's fields.
const FLAGS: [(&str, &str); 3] = [
    ("size", "--lightmap"),
    ("supersample", "--supersample"),
    ("out", "--out"),
];

/// A bake error in the command line's words.
fn bake_error(e: Error, per_vertex: bool) -> anyhow::Error {
    match e {
        Error::DegenerateUvs { path, count, first } => anyhow::anyhow!(
            "{}: {count} triangle(s) have degenerate texture coordinates (zero UV area), the first is triangle {first} of the loaded mesh; fix the UVs or pass --skip-degenerate-uvs",
            path.display()
        ),
        Error::InvalidField { field: "csv", .. } => {
            anyhow::anyhow!("--csv: a shard writes no CSV; give --csv to `obscurance merge`")
        }
        Error::InvalidField { field: "out", .. } if per_vertex => {
            flag_error(e, &[("out", "--per-vertex")])
        }
        e => flag_error(e, &FLAGS),
    }
}

/// Runs `obscurance bake`.
pub fn run(args: &BakeArgs) -> Result<()> {
    let target = match (&args.per_vertex, args.lightmap, &args.out) {
        (Some(ply), _, _) => BakeTarget::Vertex {
            ply: ply.clone(),
            csv: args.csv.clone(),
        },
        (None, Some(size), Some(out)) => BakeTarget::Lightmap {
            out: out.clone(),
            size,
            padding: args.padding,
            supersample: args.supersample,
            skip_degenerate_uvs: args.skip_degenerate_uvs,
            preview: !args.no_preview,
        },
        _ => bail!("--per-vertex or --lightmap with --out: no output"),
    };
    let per_vertex = args.per_vertex.is_some();
    // Bad outputs and options fail before the mesh is read.
    check_target(&target, args.shard).map_err(|e| bake_error(e, per_vertex))?;
    // A second handler cannot be set in one process; a failure only loses the clean stop.
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::Relaxed));
    let sampler = args.sampling.sampler()?;
    let pool = args.backend.pool()?;
    let scene = super::load_scene(&args.mesh, &args.backend)?;
    let sampling = args.sampling.sampling(sampler, &scene)?;
    let plan = BakePlan {
        scene: &scene,
        target,
        shard: args.shard,
        sampling,
        tracing: args.backend.tracing(),
    };
    let prepared = prepare_bake(plan).map_err(|e| bake_error(e, per_vertex))?;
    for w in prepared.warnings() {
        eprintln!("warning: {}: {w}", args.mesh.display());
    }
    let unit = if per_vertex { "vertices" } else { "texels" };
    let len = prepared.items() as u64;
    if !args.quiet {
        // The work starts now (Ctrl-C is handled from here on): the one line that says so
        // also shows where the progress bar does not (stderr not a terminal).
        let part = args
            .shard
            .map(|s| format!(" (shard {s})"))
            .unwrap_or_default();
        eprintln!("baking {len} {unit} of {}{part}", args.mesh.display());
    }
    let bar = progress_bar(len, unit, prepared.rays_per_item(), args.quiet);
    let result = pool.install(|| prepared.run(&|n| bar.inc(n), &CANCEL));
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            bar.abandon();
            return Err(bake_error(e, per_vertex));
        }
    };
    bar.finish_and_clear();
    if !args.quiet {
        let prepared = if per_vertex { "normals" } else { "rasterise" };
        let written = joined(&r.written);
        eprintln!(
            "wrote {written}: {} {unit} of {}; {prepared} {:.3} s, build {:.3} s, bake {:.3} s, {:.1} Mrays/s",
            r.items,
            r.total,
            r.prepare_secs,
            r.backend.build_secs,
            r.bake_secs,
            r.rays / r.bake_secs.max(1e-9) / 1e6,
        );
    }
    Ok(())
}
