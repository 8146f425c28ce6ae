//! The `embree-build` group: build time, memory and single-thread trace rates for each Embree
//! build quality, with and without `RTC_SCENE_FLAG_ROBUST`, and how far their distances differ
//! from the default build's.

use crate::Size;

#[cfg(not(feature = "embree"))]
pub fn build_quality(_size: Size) {
    println!("embree-build: skipped (built without the embree feature)");
}

#[cfg(feature = "embree")]
pub fn build_quality(size: Size) {
    use std::sync::Arc;

    use obscurance::backend::embree::EmbreeBackend;
    use obscurance::backend::{BackendConfig, RayBackend};
    use obscurance::internals::backend::{EmbreeQuality as Q, embree_with_build};

    use crate::scenes::{ao_rays, bumpy_sphere, city};
    use crate::{best_of, mrays};

    let (meshes, points, runs) = match size {
        Size::Quick => ([bumpy_sphere(100, 50), city(30)], 1_000, 2),
        Size::Full => ([bumpy_sphere(724, 362), city(210)], 16_384, 5),
    };
    let variants = [
        ("low", Q::Low, false),
        ("medium", Q::Medium, false),
        ("high", Q::High, false),
        ("medium", Q::Medium, true),
        ("high", Q::High, true),
    ];
    for mesh in meshes {
        let mesh = Arc::new(mesh);
        let rays = ao_rays(&mesh, points, 0.1 * mesh.bounds().diagonal());
        let n = rays.len();
        let config = BackendConfig::default();
        let reference = EmbreeBackend::new(mesh.clone(), &config).expect("embree");
        let mut want = vec![0.0; n];
        reference.nearest_distance_stream(rays.as_slice(), &mut want);
        let info = reference.info();
        println!(
            "embree-build: {} triangles, {n} rays; Embree {}, {}",
            mesh.num_triangles(),
            info.version.unwrap_or_default(),
            info.isa.unwrap_or_default()
        );
        for (name, quality, robust) in variants {
            let mut builds = Vec::new();
            let mut built = None;
            for _ in 0..runs {
                let b = embree_with_build(mesh.clone(), &config, quality, robust).expect("embree");
                builds.push(b.info().build_secs);
                built = Some(b);
            }
            builds.sort_by(f64::total_cmp);
            let b = built.expect("built");
            let (mut got, mut occ) = (vec![0.0; n], vec![false; n]);
            let near = best_of(runs, || {
                b.nearest_distance_stream(rays.as_slice(), &mut got)
            });
            let occluded = best_of(runs, || b.occluded_stream(rays.as_slice(), &mut occ));
            let differ = got.iter().zip(&want).filter(|(a, b)| a != b).count();
            let flipped = got
                .iter()
                .zip(&want)
                .filter(|(a, b)| a.is_finite() != b.is_finite())
                .count();
            println!(
                "  {name:6} robust={robust:5}: build {:.3} s (median), {:.1} MiB, packets: \
                 nearest {:.2}, occluded {:.2} Mrays/s; vs default: {differ} distances \
                 differ, {flipped} hit/miss",
                builds[builds.len() / 2],
                b.info().memory_bytes.unwrap_or(0) as f64 / f64::from(1 << 20),
                mrays(n, near),
                mrays(n, occluded),
            );
        }
    }
}
