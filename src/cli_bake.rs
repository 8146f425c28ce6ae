//! The `bake` subcommand: per-vertex and lightmap bakes, whole or as shards, with progress on
//! stderr and a clean stop on Ctrl-C. `merge` is in `cli_merge.rs`.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressState, ProgressStyle};

use obscurance::backend::RayBackend;
use obscurance::bake::lightmap::{lightmap_film, lightmap_work, rasterise};
use obscurance::bake::shard::Shard;
use obscurance::bake::vertex::{scatter, vertex_normals, vertex_work};
use obscurance::bake::{WorkList, bake_items, hash_file, shard_range};
use obscurance::output::{self, PendingFile, Provenance};
use obscurance::scene::{Scene, TriangleMesh};
use obscurance::{with_backend, with_sampler};

use crate::cli::{BackendArgs, SamplingArgs, provenance};

/// Set by the Ctrl-C handler; the bake stops at its next chunk and writes nothing.
static CANCEL: AtomicBool = AtomicBool::new(false);

/// Most sub-texel points per axis.
const MAX_SUPERSAMPLE: u32 = 16;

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
    #[arg(long, value_name = "OUT.exr", requires = "lightmap")]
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
    #[arg(long, value_name = "K/N", value_parser = parse_shard)]
    pub shard: Option<(u32, u32)>,
    /// No progress bar and no summary line.
    #[arg(long, short)]
    pub quiet: bool,
    /// Sampling options.
    #[command(flatten)]
    pub sampling: SamplingArgs,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

fn parse_shard(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("`{s}` is not K/N with 0 <= K < N (e.g. 0/4)");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n) = (
        k.trim().parse::<u32>().map_err(|_| bad())?,
        n.trim().parse::<u32>().map_err(|_| bad())?,
    );
    if k >= n {
        return Err(bad());
    }
    Ok((k, n))
}

pub(crate) fn check_extension(flag: &str, path: &Path, ext: &str) -> Result<()> {
    if path.extension().and_then(|e| e.to_str()) != Some(ext) {
        bail!(
            "{flag} {}: the output must be a .{ext} file",
            path.display()
        );
    }
    Ok(())
}

/// The shard file a bake part writes: `OUT.shard-K-of-N`.
fn shard_path(out: &Path, k: u32, n: u32) -> PathBuf {
    let mut name = out.as_os_str().to_owned();
    name.push(format!(".shard-{k}-of-{n}"));
    PathBuf::from(name)
}

fn push(prov: &mut Provenance, key: &str, value: impl ToString) {
    prov.push((key.to_owned(), value.to_string()));
}

/// Fails if Ctrl-C was pressed, so that nothing pending gets committed.
fn check_cancel() -> Result<()> {
    if CANCEL.load(Ordering::Relaxed) {
        bail!(obscurance::bake::Interrupted);
    }
    Ok(())
}

/// Runs `obscurance bake`.
pub fn run_bake(args: &BakeArgs) -> Result<()> {
    if let Some(p) = &args.per_vertex {
        check_extension("--per-vertex", p, "ply")?;
    }
    if let Some(p) = &args.out {
        check_extension("--out", p, "exr")?;
    }
    if args.shard.is_some() && args.csv.is_some() {
        bail!("--csv: a shard writes no CSV; give --csv to `obscurance merge`");
    }
    if args.supersample == 0 || args.supersample > MAX_SUPERSAMPLE {
        bail!(
            "--supersample {}: must be between 1 and {MAX_SUPERSAMPLE}",
            args.supersample
        );
    }
    // A second handler cannot be set in one process; a failure only loses the clean stop.
    let _ = ctrlc::set_handler(|| CANCEL.store(true, Ordering::Relaxed));
    let sampler = args.sampling.sampler()?;
    let pool = args.backend.pool()?;
    let scene = Scene::load(&args.mesh)?;
    let estimator = args.sampling.estimator(&scene)?;
    let mesh_hash = hash_file(&args.mesh)?;
    let mesh = scene.mesh.clone();
    let prepare = Instant::now();
    let (work, normals) = match args.lightmap {
        Some(size) => {
            let cov = rasterise(&mesh, &args.mesh, size, args.skip_degenerate_uvs)?;
            let warn = |n: usize, what: &str| {
                if n > 0 {
                    eprintln!("warning: {}: {n} {what}", args.mesh.display());
                }
            };
            warn(
                cov.overlapping_texels,
                "texels lie inside more than one UV triangle (overlapping UVs); each takes the lowest-numbered triangle",
            );
            warn(
                cov.outside_triangles,
                "triangles reach outside the unit UV square; their parts outside are not baked",
            );
            warn(
                cov.skipped_degenerate_uvs,
                "triangles with degenerate texture coordinates skipped",
            );
            (lightmap_work(&mesh, &cov, args.supersample), None)
        }
        None => {
            let normals = vertex_normals(&mesh);
            if normals.unused > 0 {
                eprintln!(
                    "warning: {}: {} vertices used by no triangle are not baked (value 0)",
                    args.mesh.display(),
                    normals.unused
                );
            }
            (vertex_work(&mesh, &normals), Some(normals))
        }
    };
    let total = work.len();
    let prepare_secs = prepare.elapsed().as_secs_f64();
    let range = args
        .shard
        .map_or(0..total, |(k, n)| shard_range(k, n, total));
    let part = work.into_part(range);
    let rays_per_item = (part.points_per_item as u64 * u64::from(sampler.count.total())) as f64;
    let bar = progress_bar(&part, rays_per_item, args.quiet, args.lightmap.is_some());
    let start = Instant::now();
    let (values, info) = pool.install(|| -> Result<_> {
        with_backend!(
            args.backend.kind(),
            mesh.clone(),
            &args.backend.config(),
            |b| {
                let values = with_sampler!(sampler, |s| bake_items(
                    &b,
                    &mesh,
                    &s,
                    estimator,
                    &part,
                    &|n| bar.inc(n as u64),
                    &CANCEL
                ));
                Ok((values, b.info()))
            }
        )
    })?;
    let values = match values {
        Ok(v) => v,
        Err(e) => {
            bar.abandon();
            return Err(e.into());
        }
    };
    bar.finish_and_clear();
    let bake_secs = start.elapsed().as_secs_f64() - info.build_secs;
    let mut prov = provenance(&args.mesh, &sampler, &estimator, &info);
    match args.lightmap {
        Some(size) => {
            push(&mut prov, "bake", "lightmap");
            push(&mut prov, "size", size);
            push(&mut prov, "padding", args.padding);
            push(&mut prov, "supersample", args.supersample);
            push(&mut prov, "skip_degenerate_uvs", args.skip_degenerate_uvs);
        }
        None => push(&mut prov, "bake", "vertex"),
    }
    let out = args
        .per_vertex
        .as_ref()
        .or(args.out.as_ref())
        .context("no output")?;
    let written = if let Some((k, n)) = args.shard {
        let mut params = vec![("mesh_hash".to_owned(), format!("{mesh_hash:016x}"))];
        params.extend(prov);
        let path = shard_path(out, k, n);
        let shard = Shard {
            shard: k,
            shards: n,
            items: total as u64,
            params,
            indices: part.indices.clone(),
            values,
        };
        commit_all(vec![shard.write(&path)?])?;
        path.display().to_string()
    } else if let Some(normals) = normals {
        let all = scatter(mesh.num_vertices(), &part.indices, &values);
        write_vertex(out, args.csv.as_deref(), &mesh, &normals.n, &all, &prov)?
    } else {
        let lm = (args.lightmap.unwrap_or(1), args.padding);
        write_lightmap(out, args.no_preview, lm, &part.indices, &values, &prov)?
    };
    if !args.quiet {
        let rays = part.len() as f64 * rays_per_item;
        let (unit, prepared) = match args.lightmap {
            Some(_) => ("texels", "rasterise"),
            None => ("vertices", "normals"),
        };
        eprintln!(
            "wrote {written}: {} {unit} of {total}; {prepared} {prepare_secs:.3} s, build {:.3} s, bake {bake_secs:.3} s, {:.1} Mrays/s",
            part.len(),
            info.build_secs,
            rays / bake_secs.max(1e-9) / 1e6,
        );
    }
    Ok(())
}

fn progress_bar(work: &WorkList, rays_per_item: f64, quiet: bool, texels: bool) -> ProgressBar {
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(Some(work.len() as u64), target);
    let unit = if texels { "texels" } else { "vertices" };
    let template =
        format!("{{wide_bar}} {{human_pos}}/{{human_len}} {unit}, {{rays}}, ETA {{eta}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style.with_key(
            "rays",
            move |s: &ProgressState, w: &mut dyn std::fmt::Write| {
                let _ = write!(w, "{:.1} Mrays/s", s.per_sec() * rays_per_item / 1e6);
            },
        ));
    }
    bar
}

/// Commits every pending file, unless Ctrl-C was pressed (then all are removed).
fn commit_all(files: Vec<PendingFile>) -> Result<()> {
    check_cancel()?;
    for f in files {
        f.commit()?;
    }
    Ok(())
}

pub(crate) fn write_vertex(
    out: &Path,
    csv: Option<&Path>,
    mesh: &TriangleMesh,
    normals: &[glam::Vec3],
    values: &[f32],
    prov: &Provenance,
) -> Result<String> {
    let mut files = vec![output::write_ply(out, mesh, normals, values, prov)?];
    if let Some(csv) = csv {
        files.push(output::write_vertex_csv(csv, mesh, normals, values)?);
    }
    commit_all(files)?;
    Ok(match csv {
        Some(csv) => format!("{} and {}", out.display(), csv.display()),
        None => out.display().to_string(),
    })
}

pub(crate) fn write_lightmap(
    out: &Path,
    no_preview: bool,
    (size, padding): (u32, u32),
    texels: &[u32],
    values: &[f32],
    prov: &Provenance,
) -> Result<String> {
    let film = lightmap_film(size, texels, values, padding);
    let mut files = vec![output::write_exr(out, &film, prov)?];
    let png = out.with_extension("png");
    if !no_preview {
        files.push(output::write_png_preview(&png, &film, prov)?);
    }
    commit_all(files)?;
    Ok(if no_preview {
        out.display().to_string()
    } else {
        format!("{} and {}", out.display(), png.display())
    })
}
