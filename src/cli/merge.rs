//! `obscurance merge`: the shards of a bake joined into exactly the output one run writes.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use obscurance::jobs::bake::{MergePlan, run_merge};

use super::{flag_error, joined};

/// `merge` options.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard files of one bake, every part once, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The output: OUT.ply for a per-vertex bake, OUT.exr for a lightmap.
    #[arg(long, visible_alias = "output")]
    pub out: PathBuf,
    /// Per-vertex bakes: also write the values as CSV.
    #[arg(long, value_name = "OUT.csv")]
    pub csv: Option<PathBuf>,
    /// The mesh, where it is not at the path recorded in the shards (its bytes must match).
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Do not write the lightmap's PNG preview.
    #[arg(long)]
    pub no_preview: bool,
    /// No summary line.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `obscurance merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let plan = MergePlan {
        parts: args.parts.clone(),
        out: args.out.clone(),
        csv: args.csv.clone(),
        mesh: args.mesh.clone(),
        preview: !args.no_preview,
    };
    let flags = [
        ("out", "--out"),
        ("csv", "--csv"),
        ("mesh", "--mesh"),
        ("scene", "the mesh the shards record"),
    ];
    let r = run_merge(&plan).map_err(|e| flag_error(e, &flags))?;
    if !args.quiet {
        eprintln!(
            "wrote {}: {} shards, {} items",
            joined(&r.written),
            r.shards,
            r.items
        );
    }
    Ok(())
}
