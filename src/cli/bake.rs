//! `obscurance bake`: per-vertex and lightmap bakes, whole or as shards, with progress on
//! stderr (a signal stops it cleanly: see `handle_signals`).

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::{Result, bail};
use clap::{Args, ValueEnum};

use obscurance::Error;
use obscurance::files::FilePolicy;
use obscurance::jobs::bake::bent::{BentNormals, BentSpace};
use obscurance::jobs::bake::lightmap::MapSize;
use obscurance::jobs::bake::shard::ShardSpec;
use obscurance::jobs::bake::vertex::NormalsKind;
use obscurance::jobs::bake::{
    BakePlan, BakeTarget, check_bent, check_paths, check_target, prepare_bake,
};

use super::adaptive::{ADAPTIVE_FLAGS, AdaptiveArgs, summary};
use super::bake_geometry::{GEOMETRY_FLAGS, GeometryArgs};
use super::{BackendArgs, SamplingArgs, advance, flag_error, joined, progress_bar};

/// `bake` options.
#[derive(Debug, Args)]
pub struct BakeArgs {
    /// The mesh (OBJ, glTF/GLB, PLY or STL; MESH.toml beside it supplies the default dmax).
    pub mesh: PathBuf,
    /// The texture-coordinate set a lightmap is baked over (glTF `TEXCOORD_N`; OBJ and PLY
    /// have only set 0).
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub uv_set: usize,
    /// Bake per vertex into this PLY or GLB, by the extension. PLY: binary, float
    /// `obscurance` (the value), 8-bit grey vertex colours holding it sRGB-encoded for display
    /// (Blender decodes them back to the value), UVs as `s t`. GLB: the mesh (a glTF input's
    /// whole asset) with COLOR_0 (linear float RGBA) and _OBSCURANCE.
    #[arg(
        long,
        value_name = "OUT.ply|OUT.glb",
        required_unless_present = "lightmap"
    )]
    pub per_vertex: Option<PathBuf>,
    /// With --per-vertex: the hemisphere axis of each vertex. mesh: the file's normals where
    /// it has them, else the smooth (welded, area-weighted) normal; smooth: always the smooth
    /// normal, for meshes exported with flat normals [default: mesh].
    #[arg(long, value_enum, value_name = "mesh|smooth")]
    pub normals: Option<NormalsArg>,
    /// With --per-vertex: also write the values as CSV.
    #[arg(long, value_name = "OUT.csv", requires = "per_vertex")]
    pub csv: Option<PathBuf>,
    /// Bake a SIZE×SIZE lightmap, or a WIDTH×HEIGHT one (`512x256`), over the mesh's
    /// texture coordinates.
    #[arg(
        long,
        value_name = "SIZE|WxH",
        conflicts_with = "per_vertex",
        requires = "out"
    )]
    pub lightmap: Option<MapSize>,
    /// With --lightmap: the EXR to write (channels Y, A; the preview goes to the same name
    /// with .png), or a GLB: the mesh with the map as a 16-bit PNG bound to every material's
    /// occlusionTexture over the --uv-set baked.
    #[arg(
        long,
        visible_alias = "output",
        value_name = "OUT.exr|OUT.glb",
        requires = "lightmap"
    )]
    pub out: Option<PathBuf>,
    /// With --lightmap: texels of padding dilated into the gutter around the UV charts
    /// [default: 4].
    #[arg(long)]
    pub padding: Option<u32>,
    /// With --lightmap: trace N×N points per texel and average them [default: 1].
    #[arg(long, value_name = "N")]
    pub supersample: Option<u32>,
    /// Skip triangles whose texture coordinates have zero area (an error otherwise).
    #[arg(long)]
    pub skip_degenerate_uvs: bool,
    /// With --lightmap: make a new UV atlas for the mesh (replacing any UVs it has) and bake
    /// over it; the unwrapped mesh is written with the map (in the GLB, or beside the EXR as
    /// OUT.obj) so the map can be used.
    #[arg(long)]
    pub unwrap: bool,
    /// Do not write the lightmap's PNG preview (a GLB has none).
    #[arg(long)]
    pub no_preview: bool,
    /// With --lightmap: also bake bent normals (the ρ-weighted mean unoccluded direction per
    /// texel, a unit vector; the normal where all is occluded) into this EXR: channels R, G, B
    /// the signed x, y, z in [-1, 1] (no 0.5 bias) in --bent-space, and A the coverage, padded
    /// as the lightmap. With --shard they are stored in the shard, and `obscurance merge
    /// --bent-normals` writes them.
    #[arg(long, value_name = "OUT.exr")]
    pub bent_normals: Option<PathBuf>,
    /// With --bent-normals: the space of the vectors: object (the mesh's coordinates); tangent
    /// is refused (bakes build no per-texel tangent frames).
    #[arg(
        long,
        value_name = "SPACE",
        requires = "bent_normals",
        default_value = "object"
    )]
    pub bent_space: BentSpace,
    /// With --lightmap: the PNG preview with the coverage as alpha (0 outside the charts, the
    /// padding included) instead of opaque.
    #[arg(long, conflicts_with_all = ["no_preview", "png16"])]
    pub png_alpha: bool,
    /// With --lightmap: the PNG preview as 16-bit grey (linear, as the 8-bit one and a GLB's
    /// occlusion texture) instead of 8-bit.
    #[arg(long, conflicts_with = "no_preview")]
    pub png16: bool,
    /// Bake only part K of N (0-based) into OUT.shard-K-of-N; `obscurance merge` joins them.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<ShardSpec>,
    /// Let the outputs derived from the named ones (the PNG previews, the unwrapped OBJ, the
    /// shard file) replace files obscurance did not write (by default they replace only its
    /// own).
    #[arg(long)]
    pub force: bool,
    /// No start line, no progress bar and no summary line.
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
    /// Transfer and occlusion options.
    #[command(flatten)]
    pub geometry: GeometryArgs,
}

/// `--normals` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum NormalsArg {
    /// The file's normals where it has them, else the smooth normal.
    Mesh,
    /// The welded, area-weighted normal, the file's normals ignored.
    Smooth,
}

/// The flags behind the bake plan's fields (`out` is `--per-vertex` for a per-vertex bake).
const FLAGS: [(&str, &str); 18] = [
    ("bent_normals", "--bent-normals"),
    ("bent_space", "--bent-space"),
    ("size", "--lightmap"),
    ("supersample", "--supersample"),
    ("out", "--out"),
    ("csv", "--csv"),
    ("mesh", "the mesh"),
    GEOMETRY_FLAGS[0],
    GEOMETRY_FLAGS[1],
    GEOMETRY_FLAGS[2],
    GEOMETRY_FLAGS[3],
    GEOMETRY_FLAGS[4],
    GEOMETRY_FLAGS[5],
    GEOMETRY_FLAGS[6],
    ADAPTIVE_FLAGS[0],
    ADAPTIVE_FLAGS[1],
    ADAPTIVE_FLAGS[2],
    ADAPTIVE_FLAGS[3],
];

/// A bake error in the command line's words.
fn bake_error(e: Error, per_vertex: bool) -> anyhow::Error {
    match e {
        Error::DegenerateUvs { path, count, first } => anyhow::anyhow!(
            "{}: {count} triangle(s) have degenerate texture coordinates (zero UV area), the first is triangle {first} of the loaded mesh; fix the UVs or pass --skip-degenerate-uvs",
            path.display()
        ),
        Error::InvalidField {
            field: "csv",
            ref reason,
            ..
        } if reason.starts_with("a shard") => {
            anyhow::anyhow!("--csv: a shard writes no CSV; give --csv to `obscurance merge`")
        }
        e if per_vertex => {
            let mut flags = FLAGS;
            flags[2] = ("out", "--per-vertex");
            flag_error(e, &flags)
        }
        e => flag_error(e, &FLAGS),
    }
}

/// Texels of padding around a lightmap's charts without `--padding`.
const DEFAULT_PADDING: u32 = 4;

/// Refuses, in one line naming the flag, an option of one kind of bake given to the other
/// (a lightmap option with --per-vertex, a per-vertex one with --lightmap) or a preview
/// option with a GLB: it would be ignored.
fn check_flag_kinds(args: &BakeArgs) -> Result<()> {
    args.geometry.check_flags()?;
    let first =
        |flags: &[(&'static str, bool)]| flags.iter().find(|(_, given)| *given).map(|f| f.0);
    if args.per_vertex.is_some() {
        let lightmap_only = [
            ("--out", args.out.is_some()),
            ("--padding", args.padding.is_some()),
            ("--supersample", args.supersample.is_some()),
            ("--skip-degenerate-uvs", args.skip_degenerate_uvs),
            ("--unwrap", args.unwrap),
            ("--no-preview", args.no_preview),
            ("--bent-normals", args.bent_normals.is_some()),
            ("--miss-map", args.geometry.miss_map.is_some()),
            ("--png-alpha", args.png_alpha),
            ("--png16", args.png16),
        ];
        if let Some(flag) = first(&lightmap_only) {
            bail!(
                "{flag} is a lightmap option (with --lightmap); a per-vertex bake does not use it"
            );
        }
        return Ok(());
    }
    if args.csv.is_some() {
        bail!("--csv is a per-vertex option (with --per-vertex); a lightmap bake writes no CSV");
    }
    if args.normals.is_some() {
        bail!(
            "--normals is a per-vertex option (with --per-vertex); a lightmap texel lies on one face and takes its interpolated shading normal"
        );
    }
    let glb = args
        .out
        .as_ref()
        .is_some_and(|o| o.extension().is_some_and(|e| e == "glb"));
    if let (true, Some(flag)) = (
        glb,
        first(&[("--png-alpha", args.png_alpha), ("--png16", args.png16)]),
    ) {
        bail!(
            "{flag} is a PNG preview option; a GLB has no preview (its occlusion texture is a 16-bit PNG)"
        );
    }
    Ok(())
}

/// Runs `obscurance bake`.
pub fn run(args: &BakeArgs, files: &FilePolicy) -> Result<()> {
    check_flag_kinds(args)?;
    let target = match (&args.per_vertex, args.lightmap, &args.out) {
        (Some(ply), _, _) => BakeTarget::Vertex {
            ply: ply.clone(),
            csv: args.csv.clone(),
            normals: match args.normals {
                Some(NormalsArg::Smooth) => NormalsKind::Smooth,
                Some(NormalsArg::Mesh) | None => NormalsKind::Mesh,
            },
        },
        (None, Some(size), Some(out)) => BakeTarget::Lightmap {
            out: out.clone(),
            size,
            padding: args.padding.unwrap_or(DEFAULT_PADDING),
            supersample: args.supersample.unwrap_or(1),
            skip_degenerate_uvs: args.skip_degenerate_uvs,
            preview: super::map_preview(args.no_preview, args.png_alpha, args.png16),
            unwrap: args.unwrap,
        },
        _ => bail!("--per-vertex or --lightmap with --out: no output"),
    };
    let per_vertex = args.per_vertex.is_some();
    // Bad outputs and options fail before the mesh is read.
    check_target(&target, args.shard).map_err(|e| bake_error(e, per_vertex))?;
    let bent_normals = args.bent_normals.as_ref().map(|out| BentNormals {
        out: out.clone(),
        space: args.bent_space,
    });
    check_bent(&target, bent_normals.as_ref()).map_err(|e| bake_error(e, per_vertex))?;
    let bent = bent_normals.as_ref().map(|b| b.out.as_path());
    let sampler = args.sampling.sampler()?;
    let adaptive = args.adaptive.config(sampler)?;
    args.adaptive
        .refuse_with("--bent-normals", args.bent_normals.is_some())?;
    args.adaptive
        .refuse_with("--from", !args.geometry.from.is_empty())?;
    check_paths(
        &args.mesh,
        &target,
        (args.shard, bent),
        adaptive.is_some(),
        files,
    )
    .map_err(|e| bake_error(e, per_vertex))?;
    let pool = args.backend.pool()?;
    // A GLB keeps a glTF asset whole: its images are read only then.
    let out = match &target {
        BakeTarget::Vertex { ply: out, .. } | BakeTarget::Lightmap { out, .. } => out,
    };
    let keeps = args.shard.is_none() && out.extension().is_some_and(|e| e == "glb");
    let options = super::load_options(&args.backend, files, args.uv_set, keeps);
    let scene = super::load_scene(&args.mesh, &options)?;
    let sampling = args.sampling.sampling(sampler, &scene)?;
    let extra = super::load_options(&args.backend, files, 0, false);
    let geometry = args.geometry.geometry(&scene.mesh, &extra)?;
    let plan = BakePlan {
        scene: &scene,
        target,
        shard: args.shard,
        sampling,
        tracing: args.backend.tracing(),
        bent_normals,
        geometry,
        adaptive,
        files: files.clone(),
    };
    let prepared = prepare_bake(plan).map_err(|e| bake_error(e, per_vertex))?;
    for w in prepared.warnings() {
        eprintln!("warning: {}: {w}", args.mesh.display());
    }
    if let (Some(u), false, Some(size)) = (prepared.unwrap_stats(), args.quiet, args.lightmap) {
        let texels = prepared.total() as f64 / size.texels() as f64;
        eprintln!(
            "unwrapped {}: {} charts, {:.1}% of the UV square, {:.1}% of the texels covered, L2 stretch {:.3}, largest texel-density ratio {:.2}, {:.3} s",
            args.mesh.display(),
            u.charts,
            100.0 * u.uv_area,
            100.0 * texels,
            u.stretch_l2,
            u.max_area_ratio,
            u.unwrap_secs
        );
    }
    let unit = if per_vertex { "vertices" } else { "texels" };
    let len = prepared.items() as u64;
    if !args.quiet {
        // The work starts now: the one line that says so also shows where the progress bar
        // does not (stderr not a terminal).
        let part = args
            .shard
            .map(|s| format!(" (shard {s})"))
            .unwrap_or_default();
        eprintln!("baking {len} {unit} of {}{part}", args.mesh.display());
    }
    let (bar, rays) = progress_bar(len, unit, args.quiet);
    // Signals end the process (see `handle_signals`), so the bake is never cancelled here.
    let progress = |n, traced| advance(&bar, &rays, n, traced);
    let result = pool.install(|| prepared.run(&progress, &AtomicBool::new(false)));
    let r = match result {
        Ok(r) => r,
        Err(e) => {
            bar.abandon();
            return Err(bake_error(e, per_vertex));
        }
    };
    bar.finish_and_clear();
    if r.missed > 0 {
        eprintln!(
            "warning: {}: {} of {} {unit}' projections missed the --from meshes (value 0, alpha 0)",
            args.mesh.display(),
            r.missed,
            r.items
        );
    }
    if !args.quiet {
        let prepared = if per_vertex { "normals" } else { "rasterise" };
        let written = joined(&r.written);
        let missed = match r.missed {
            0 => String::new(),
            n => format!(" ({n} missed)"),
        };
        eprintln!(
            "wrote {written}: {} {unit} of {}{missed}; {prepared} {:.3} s, build {:.3} s, bake {:.3} s, {:.1} Mrays/s",
            r.items,
            r.total,
            r.prepare_secs,
            r.backend.build_secs,
            r.bake_secs,
            r.rays / r.bake_secs.max(1e-9) / 1e6,
        );
        if let Some(s) = &r.adaptive {
            eprintln!("{}", summary(s, unit));
        }
    }
    Ok(())
}
