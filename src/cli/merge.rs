//! `obscurance merge`: the shards of a bake joined into exactly the output one run writes.

use std::path::PathBuf;

use anyhow::{Result, anyhow};
use clap::Args;

use obscurance::Error;
use obscurance::files::FilePolicy;
use obscurance::jobs::bake::{MergePlan, run_merge};

use super::{flag_error, joined};

/// `merge` options.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard files of one bake, every part once, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The output: OUT.ply or OUT.glb for a per-vertex bake, OUT.exr or OUT.glb for a lightmap.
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
    /// Lightmaps baked with --bent-normals: the EXR to write the bent normals to (required
    /// for such shards).
    #[arg(long, value_name = "OUT.exr")]
    pub bent_normals: Option<PathBuf>,
    /// The lightmap's preview with the coverage as alpha (as `bake --png-alpha`).
    #[arg(long, conflicts_with_all = ["no_preview", "png16"])]
    pub png_alpha: bool,
    /// The lightmap's preview as a 16-bit grey PNG (as `bake --png16`).
    #[arg(long, conflicts_with = "no_preview")]
    pub png16: bool,
    /// Most memory the merge may need, e.g. 512M, 8G or plain bytes; a merge estimated to
    /// need more (from the shards' sizes, the map's size, the mesh) is refused before it
    /// allocates [default: 80% of the least of the machine's memory, the cgroup's memory
    /// limit and the address space ulimit -v leaves].
    #[arg(long, value_name = "SIZE", value_parser = super::parse_size)]
    pub max_memory: Option<u64>,
    /// Let the PNG previews and the unwrapped OBJ replace files obscurance did not write (by
    /// default they replace only its own).
    #[arg(long)]
    pub force: bool,
    /// No summary line.
    #[arg(long, short)]
    pub quiet: bool,
}

/// A merge error in the command line's words: where the shards name their mesh by different
/// paths, the hint to name it with `--mesh`.
fn merge_error(e: Error) -> anyhow::Error {
    match e {
        Error::ShardMeshPaths {
            path,
            first,
            theirs,
            ours,
        } => anyhow!(
            "{}: baked from {theirs}, but {} from {ours}, which is not the same file here; if both are the mesh, give it with --mesh",
            path.display(),
            first.display()
        ),
        e => flag_error(
            e,
            &[
                ("out", "--out"),
                ("csv", "--csv"),
                ("mesh", "--mesh"),
                ("bent_normals", "--bent-normals"),
                ("scene", "the mesh the shards record"),
            ],
        ),
    }
}

/// Runs `obscurance merge`.
pub fn run(args: &MergeArgs, files: &FilePolicy) -> Result<()> {
    let plan = MergePlan {
        parts: args.parts.clone(),
        out: args.out.clone(),
        csv: args.csv.clone(),
        mesh: args.mesh.clone(),
        preview: super::map_preview(args.no_preview, args.png_alpha, args.png16),
        bent_normals: args.bent_normals.clone(),
        max_memory: args.max_memory,
        files: files.clone(),
    };
    let r = run_merge(&plan).map_err(merge_error)?;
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
