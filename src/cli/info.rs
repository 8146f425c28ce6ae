//! `obscurance info`: what a scene is and what the backend built over it.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use obscurance::backend::{BackendInfo, RayBackend};
use obscurance::files::FilePolicy;
use obscurance::jobs::{BackendJob, with_backend_job};

use super::BackendArgs;

/// `info` options.
#[derive(Debug, Args)]
pub struct InfoArgs {
    /// The scene (OBJ, glTF/GLB, PLY or STL).
    pub scene: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Backend options.
    #[command(flatten)]
    pub backend: BackendArgs,
}

/// What `info` prints.
#[derive(serde::Serialize)]
struct SceneInfo {
    scene: String,
    /// What the loader learnt: format, objects, primitives, normals, UV sets, ignored elements.
    asset: obscurance::scene::AssetInfo,
    triangles: usize,
    vertices: usize,
    skipped_degenerate: usize,
    vertex_normals: bool,
    bounds_min: [f32; 3],
    bounds_max: [f32; 3],
    diagonal: f32,
    default_dmax: f32,
    dmax_source: &'static str,
    mesh_bytes: usize,
    /// Bytes held by the mesh's contact index.
    contact_bytes: usize,
    backend: BackendInfo,
}

/// Builds the backend and nothing else.
struct Build;

impl BackendJob for Build {
    type Output = ();

    fn run<B: RayBackend>(self, _: &B) -> obscurance::Result<()> {
        Ok(())
    }
}

/// Loads the scene, builds the backend and prints what `info` reports.
pub fn run(args: &InfoArgs, files: &FilePolicy) -> Result<()> {
    let pool = args.backend.pool()?;
    let options = super::load_options(&args.backend, files, 0, false);
    let scene = super::load_scene(&args.scene, &options)?;
    let mesh = scene.mesh.clone();
    let tracing = args.backend.tracing();
    obscurance::jobs::memory::build_estimate(&mesh, tracing.kind)
        .check(tracing.config.max_memory)
        .map_err(|e| super::flag_error(e, &[]))?;
    let ((), backend) =
        pool.install(|| with_backend_job(tracing.kind, mesh.clone(), &tracing.config, Build))?;
    let b = mesh.bounds();
    let info = SceneInfo {
        scene: args.scene.display().to_string(),
        asset: scene.asset.clone(),
        triangles: mesh.num_triangles(),
        vertices: mesh.num_vertices(),
        skipped_degenerate: mesh.skipped_degenerate(),
        vertex_normals: mesh.has_vertex_normals(),
        bounds_min: b.min.to_array(),
        bounds_max: b.max.to_array(),
        diagonal: b.diagonal(),
        default_dmax: scene.default_max_distance(),
        dmax_source: if scene.defaults.dmax.is_some() {
            "sidecar"
        } else {
            "0.25 x bounding-box diagonal"
        },
        mesh_bytes: mesh.memory_bytes(),
        contact_bytes: mesh.contacts().memory_bytes(),
        backend,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&info)?);
        return Ok(());
    }
    let v = |a: [f32; 3]| format!("({}, {}, {})", a[0], a[1], a[2]);
    let a = &info.asset;
    println!("scene               {}", info.scene);
    println!("format              {}", a.format.name());
    println!("objects             {}", a.objects);
    println!("primitives          {}", a.primitives);
    println!("triangles           {}", info.triangles);
    println!("skipped degenerate  {}", info.skipped_degenerate);
    println!(
        "ignored             {} line segment(s), {} point(s)",
        a.lines_ignored, a.points_ignored
    );
    println!("vertices            {}", info.vertices);
    println!(
        "vertex normals      {}",
        if info.vertex_normals {
            "from the file"
        } else {
            "flat"
        }
    );
    println!(
        "uv sets             {}{}",
        a.uv_sets,
        match a.uv_set {
            Some(n) => format!(" (set {n} loaded)"),
            None => String::new(),
        }
    );
    println!(
        "bounds              {} .. {}",
        v(info.bounds_min),
        v(info.bounds_max)
    );
    println!("diagonal            {}", info.diagonal);
    println!(
        "default dmax        {} ({})",
        info.default_dmax, info.dmax_source
    );
    println!("backend             {}", info.backend.name);
    if let Some(version) = &info.backend.version {
        println!("version             {version}");
    }
    if let Some(isa) = &info.backend.isa {
        println!("isa                 {isa}");
    }
    if info.backend.robust {
        println!("robust mode         on (RTC_SCENE_FLAG_ROBUST)");
    }
    let mtris = (info.triangles as f64 / 1e6).max(1e-6);
    println!(
        "bvh build           {:.4} s ({:.3} s per million triangles)",
        info.backend.build_secs,
        info.backend.build_secs / mtris
    );
    if let Some(bytes) = info.backend.memory_bytes {
        let mib = bytes as f64 / (1 << 20) as f64;
        println!(
            "bvh memory          {mib:.1} MiB ({:.1} MiB per million triangles)",
            mib / mtris
        );
    }
    println!(
        "mesh memory         {:.1} MiB",
        info.mesh_bytes as f64 / (1 << 20) as f64
    );
    println!(
        "contact index       {:.1} MiB ({:.1} bytes per triangle)",
        info.contact_bytes as f64 / (1 << 20) as f64,
        info.contact_bytes as f64 / info.triangles.max(1) as f64
    );
    Ok(())
}
