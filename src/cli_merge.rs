//! The `merge` subcommand: the shards of a bake joined into exactly the output one run writes.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;

use obscurance::bake::hash_file;
use obscurance::bake::lightmap;
use obscurance::bake::shard::{Shard, merge};
use obscurance::bake::vertex::{scatter, vertex_normals};
use obscurance::output::Provenance;

use crate::cli_bake::{check_extension, write_lightmap, write_vertex};

/// `merge` options.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard files of one bake, every part once, in any order.
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// The output: OUT.ply for a per-vertex bake, OUT.exr for a lightmap.
    #[arg(long)]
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
}

/// Runs `obscurance merge`.
pub fn run_merge(args: &MergeArgs) -> Result<()> {
    let parts = args
        .parts
        .iter()
        .map(|p| Ok((p.clone(), Shard::read(p)?)))
        .collect::<Result<Vec<_>>>()?;
    let merged = merge(parts)?;
    let param = |key: &str| {
        merged
            .param(key)
            .with_context(|| format!("{}: the shards lack `{key}`", args.parts[0].display()))
    };
    let prov: Provenance = merged
        .params
        .iter()
        .filter(|(k, _)| k != "mesh_hash")
        .cloned()
        .collect();
    let hash = param("mesh_hash")?;
    let scene = PathBuf::from(param("scene")?);
    let mesh_path = args.mesh.clone().unwrap_or(scene);
    let check_mesh = || -> Result<()> {
        let actual = format!("{:016x}", hash_file(&mesh_path)?);
        if actual != hash {
            bail!(
                "{}: not the mesh the shards were baked from (hash {actual}, shards {hash})",
                mesh_path.display()
            );
        }
        Ok(())
    };
    let written = match param("bake")? {
        "vertex" => {
            check_extension("--out", &args.out, "ply")?;
            check_mesh()?;
            let mesh = obscurance::scene::load_obj(&mesh_path)?;
            if merged
                .indices
                .last()
                .is_some_and(|&i| i as usize >= mesh.num_vertices())
            {
                bail!(
                    "{}: the shards index past its vertices",
                    mesh_path.display()
                );
            }
            let normals = vertex_normals(&mesh);
            let all = scatter(mesh.num_vertices(), &merged.indices, &merged.values);
            write_vertex(
                &args.out,
                args.csv.as_deref(),
                &mesh,
                &normals.n,
                &all,
                &prov,
            )?
        }
        "lightmap" => {
            check_extension("--out", &args.out, "exr")?;
            if args.csv.is_some() {
                bail!("--csv: only per-vertex bakes have a CSV");
            }
            if args.mesh.is_some() {
                check_mesh()?;
            }
            let number = |key: &str| -> Result<u32> {
                param(key)?
                    .parse()
                    .with_context(|| format!("{}: bad `{key}`", args.parts[0].display()))
            };
            let size = number("size")?.min(lightmap::MAX_LIGHTMAP_SIZE);
            if merged
                .indices
                .last()
                .is_some_and(|&i| u64::from(i) >= u64::from(size).pow(2))
            {
                bail!("{}: texel index past the map", args.parts[0].display());
            }
            let lm = (size, number("padding")?);
            write_lightmap(
                &args.out,
                args.no_preview,
                lm,
                &merged.indices,
                &merged.values,
                &prov,
            )?
        }
        other => bail!("{}: unknown bake kind `{other}`", args.parts[0].display()),
    };
    eprintln!(
        "wrote {written}: {} shards, {} items",
        args.parts.len(),
        merged.items
    );
    Ok(())
}
