//! The `trace` and `presets` groups: single-thread trace rates of the obvhs backend (AVX2 and
//! portable kernels) and of Embree on the same rays, and how obvhs's build presets trade build
//! time for trace rate.

use std::hint::black_box;
use std::sync::Arc;

use obscurance::backend::obvhs::ObvhsBackend;
use obscurance::backend::{BackendConfig, RayBackend};
use obscurance::geom::RayStream;
use obscurance::internals::backend::{
    BvhBuildParams, OBVHS_REINSERTION_RATIO, obvhs_portable, obvhs_with_params, obvhs_with_sah,
};
use obscurance::scene::TriangleMesh;

use crate::scenes::{ao_rays, bumpy_sphere, bundled, city};
use crate::{Size, best_of, mrays};

/// The bundled scenes a group traces at `size`.
fn bundled_scenes(size: Size) -> Vec<(&'static str, TriangleMesh)> {
    let names: &[&str] = match size {
        Size::Quick => &["box.obj"],
        Size::Full => &["box.obj", "kitchen.obj"],
    };
    names
        .iter()
        .filter_map(|&name| bundled(name).map(|mesh| (name, mesh)))
        .collect()
}

/// Nearest-hit and occlusion rates of a stream query, best of `runs`.
fn stream_rates(b: &impl RayBackend, rays: &RayStream, runs: usize) -> [f64; 2] {
    let n = rays.len();
    let (mut d, mut o) = (vec![0.0; n], vec![false; n]);
    let near = best_of(runs, || b.nearest_distance_stream(rays.as_slice(), &mut d));
    let occ = best_of(runs, || b.occluded_stream(rays.as_slice(), &mut o));
    black_box((&d, &o));
    [mrays(n, near), mrays(n, occ)]
}

/// Nearest-hit and occlusion rates of scalar queries, one ray at a time, best of `runs`.
fn scalar_rates(b: &impl RayBackend, rays: &RayStream, runs: usize) -> [f64; 2] {
    let n = rays.len();
    let near = best_of(runs, || {
        black_box(
            rays.as_slice()
                .iter()
                .map(|r| b.nearest_distance(&r))
                .sum::<f32>(),
        );
    });
    let occ = best_of(runs, || {
        black_box(rays.as_slice().iter().filter(|r| b.occluded(r)).count());
    });
    [mrays(n, near), mrays(n, occ)]
}

/// The `trace` group: AO rays out to a quarter of the scene's diagonal, one thread.
pub fn trace(size: Size) {
    let (points, runs) = match size {
        Size::Quick => (2_000, 3),
        Size::Full => (20_000, 5),
    };
    for (name, mesh) in bundled_scenes(size) {
        let mesh = Arc::new(mesh);
        let rays = ao_rays(&mesh, points, 0.25 * mesh.bounds().diagonal());
        let config = BackendConfig::default();
        let obvhs = ObvhsBackend::new(mesh.clone(), &config).expect("obvhs");
        let portable = obvhs_portable(&obvhs);
        let n = rays.len();
        let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
        obvhs.nearest_distance_stream(rays.as_slice(), &mut a);
        portable.nearest_distance_stream(rays.as_slice(), &mut b);
        assert!(a.iter().zip(&b).all(|(a, b)| a.to_bits() == b.to_bits()));
        let info = obvhs.info();
        println!(
            "trace {name}: {} triangles, {n} rays, obvhs BVH {:.1} MB",
            mesh.num_triangles(),
            info.memory_bytes.unwrap_or(0) as f64 / 1e6
        );
        let isa = info.isa.unwrap_or_default();
        #[cfg_attr(not(feature = "embree"), allow(unused_mut))]
        let mut rows = vec![
            (
                format!("obvhs {isa} stream"),
                stream_rates(&obvhs, &rays, runs),
            ),
            (
                "obvhs portable stream".to_owned(),
                stream_rates(&portable, &rays, runs),
            ),
            (
                format!("obvhs {isa} scalar"),
                scalar_rates(&obvhs, &rays, runs),
            ),
        ];
        #[cfg(feature = "embree")]
        {
            let embree = obscurance::backend::embree::EmbreeBackend::new(mesh.clone(), &config)
                .expect("embree");
            rows.push((
                "embree scalar".to_owned(),
                scalar_rates(&embree, &rays, runs),
            ));
            rows.push((
                "embree packets".to_owned(),
                stream_rates(&embree, &rays, runs),
            ));
        }
        for (what, [near, occ]) in rows {
            println!("  {what:24} nearest {near:6.2} Mrays/s, occluded {occ:6.2} Mrays/s");
        }
    }
}

/// How one row of the `presets` group builds.
#[derive(Clone, Copy)]
enum Build {
    /// The SAH builder and a reinsertion share.
    Sah(f32),
    /// obvhs's own builder, its parameters and extra reinsertion passes.
    Obvhs(BvhBuildParams, u32),
}

/// The `presets` group: build time and single-ray nearest-hit rate of the SAH builder at a
/// few reinsertion shares and of obvhs's own presets, on the bundled scenes and (full size) on
/// the generated 500k-triangle meshes.
pub fn presets(size: Size) {
    let very_slow = BvhBuildParams::very_slow_build();
    let builds = [
        ("sah, no reinsertion", Build::Sah(0.0)),
        ("sah", Build::Sah(OBVHS_REINSERTION_RATIO)),
        ("sah, reinsertion 1.0", Build::Sah(1.0)),
        (
            "obvhs fastest",
            Build::Obvhs(BvhBuildParams::fastest_build(), 0),
        ),
        ("obvhs fast", Build::Obvhs(BvhBuildParams::fast_build(), 0)),
        (
            "obvhs medium",
            Build::Obvhs(BvhBuildParams::medium_build(), 0),
        ),
        ("obvhs slow", Build::Obvhs(BvhBuildParams::slow_build(), 0)),
        ("obvhs very_slow", Build::Obvhs(very_slow, 0)),
        ("obvhs very_slow + 1 pass", Build::Obvhs(very_slow, 1)),
    ];
    let mut scenes = bundled_scenes(size);
    if size == Size::Full {
        scenes.push(("bumpy sphere", bumpy_sphere(724, 362)));
        scenes.push(("city", city(210)));
    }
    let (points, runs) = match size {
        Size::Quick => (500, 2),
        Size::Full => (5_000, 3),
    };
    let config = BackendConfig::default();
    for (name, mesh) in scenes {
        let rays = ao_rays(&mesh, points, 0.25 * mesh.bounds().diagonal());
        println!(
            "presets {name}: {} triangles, {} rays",
            mesh.num_triangles(),
            rays.len()
        );
        for (what, build) in builds {
            let b = match build {
                Build::Sah(ratio) => obvhs_with_sah(&mesh, &config, ratio),
                Build::Obvhs(params, passes) => obvhs_with_params(&mesh, &config, params, passes),
            }
            .expect("obvhs");
            let [near, _] = scalar_rates(&b, &rays, runs);
            let default = if what == "sah" { " (default)" } else { "" };
            println!(
                "  {what:24} build {:.3} s, nearest {near:6.2} Mrays/s{default}",
                b.info().build_secs
            );
        }
    }
}
