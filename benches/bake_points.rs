//! The surface points a bake traces, as a `points` CSV (`x,y,z,nx,ny,nz`, each float printed
//! so that it reads back to the same bits): the input `benches/bake_rate.sh` gives the
//! `points` job to compare its trace rate with the bake's on the same points.
//!
//! ```sh
//! cargo bench --bench bake_points -- MESH OUT.csv vertex
//! cargo bench --bench bake_points -- MESH OUT.csv lightmap SIZE [--unwrap]
//! ```
//!
//! The points are the bake's own work list ([`PreparedBake`]), prepared with the bake's
//! defaults (padding 4, no supersampling, the mesh's normals): positions and hemisphere axes.
//! The `points` job leaves every point along its axis, where a lightmap texel's rays leave
//! along its corners' interpolated welded normals; the axes are the same.

use std::io::Write;
use std::path::PathBuf;

use obscurance::estimator::{EstimatorConfig, Rho};
use obscurance::jobs::bake::lightmap::MapSize;
use obscurance::jobs::bake::vertex::NormalsKind;
use obscurance::jobs::bake::{BakeGeometry, BakePlan, BakeTarget, prepare_bake};
use obscurance::jobs::{Sampling, Tracing};
use obscurance::sampling::{CpMode, SampleCount, SamplerConfig, SamplerKind};
use obscurance::scene::Scene;

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let usage = "usage: bake_points MESH OUT.csv vertex | lightmap SIZE [--unwrap]";
    let (Some(mesh), Some(out), Some(mode)) = (args.first(), args.get(1), args.get(2)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let scratch = std::env::temp_dir().join(format!("bake_points_{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("a scratch folder");
    let target = match mode.as_str() {
        "vertex" => BakeTarget::Vertex {
            ply: scratch.join("v.ply"),
            csv: None,
            normals: NormalsKind::Mesh,
        },
        "lightmap" => {
            let size: MapSize = args
                .get(3)
                .and_then(|s| s.parse().ok())
                .unwrap_or_else(|| panic!("{usage}"));
            BakeTarget::Lightmap {
                out: scratch.join("l.exr"),
                size,
                padding: 4,
                supersample: 1,
                skip_degenerate_uvs: false,
                preview: None,
                unwrap: args.iter().any(|a| a == "--unwrap"),
            }
        }
        _ => panic!("{usage}"),
    };
    let scene = Scene::load(&PathBuf::from(mesh)).expect("the mesh loads");
    let sampler = SamplerConfig {
        kind: SamplerKind::Halton,
        count: SampleCount::grid(4, 4),
        seed: 0,
        cp: CpMode::Point,
    };
    let estimator = EstimatorConfig::new(Rho::Sqrt, scene.default_max_distance()).expect("dmax");
    let plan = BakePlan {
        scene: &scene,
        target,
        shard: None,
        sampling: Sampling { sampler, estimator },
        tracing: Tracing::default(),
        bent_normals: None,
        geometry: BakeGeometry::default(),
        adaptive: None,
        files: Default::default(),
    };
    let prepared = prepare_bake(plan).expect("the bake prepares");
    let work = prepared.work();
    let mut w = std::io::BufWriter::new(std::fs::File::create(out).expect("the output opens"));
    writeln!(w, "x,y,z,nx,ny,nz").expect("written");
    for pt in &work.points {
        let (p, n) = (pt.p, pt.n);
        writeln!(w, "{},{},{},{},{},{}", p.x, p.y, p.z, n.x, n.y, n.z).expect("written");
    }
    w.flush().expect("written");
    let _ = std::fs::remove_dir_all(&scratch);
    eprintln!(
        "{}: {} points of {} items",
        out,
        work.points.len(),
        work.len()
    );
}
