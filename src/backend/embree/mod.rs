//! The Intel Embree 4 backend.
//!
//! [`EmbreeBackend::new`] creates a device (configured from [`BackendConfig`]), checks that the
//! loaded library is Embree 4 no older than the headers, shares the mesh's vertex and index
//! buffers with one triangle geometry and commits the scene, timing the build. Scalar queries
//! use `rtcOccluded1`/`rtcIntersect1`; streams are traced in the widest packets the device
//! supports natively (16 on AVX-512, else 8 or 4), with default (incoherent) query flags.
//!
//! The build options (medium quality, no `RTC_SCENE_FLAG_ROBUST`) are the defaults because of
//! the measurements under "Embree build quality" in `benches/RESULTS.md` (`cargo bench
//! --bench backend -- embree-build`).
//!
//! Unsafe code is confined to this folder (and `embree-sys`); every block says why it is sound.

mod device;
mod packet;
mod scene;

use std::sync::Arc;
use std::time::Instant;

use embree_sys as sys;

use self::device::Device;
use self::packet::PacketWidth;
pub(crate) use self::scene::BuildOptions;
use self::scene::{CommittedScene, Scene};
use crate::backend::api::{BackendConfig, BackendInfo, Hit, RayBackend};
use crate::error::Result;
use crate::geom::{Ray, RaySlice};
use crate::scene::TriangleMesh;

/// Sets flush-to-zero and denormals-are-zero in the calling thread's MXCSR, as Embree asks of
/// every thread that traces rays (a no-op off x86).
pub(crate) fn set_flush_denormals() {
    // SAFETY: the shim only sets two bits of the calling thread's MXCSR.
    unsafe { sys::embree_sys_set_flush_denormals() }
}

/// Ray casting with Intel Embree 4 over one triangle mesh.
///
/// ```
/// use std::sync::Arc;
///
/// use glam::Vec3;
/// use obscurance::backend::embree::EmbreeBackend;
/// use obscurance::backend::{BackendConfig, RayBackend};
/// use obscurance::geom::Ray;
/// use obscurance::scene::TriangleMesh;
///
/// let corners = vec![Vec3::new(0.0, 0.0, 1.0), Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)];
/// let mesh = Arc::new(TriangleMesh::new(corners, vec![[0, 1, 2]], None));
/// let backend = EmbreeBackend::new(mesh, &BackendConfig::default())?;
/// let ray = Ray::new(Vec3::new(0.25, 0.25, 0.0), Vec3::Z, f32::INFINITY);
/// let t = backend.nearest_hit(&ray).expect("a hit").t;
/// assert!((t - 1.0).abs() < 1e-6, "{t}"); // 1 to within Embree's rounding for the CPU's ISA
/// assert!(!backend.occluded(&Ray { t_max: 0.5, ..ray }));
/// # Ok::<(), obscurance::Error>(())
/// ```
pub struct EmbreeBackend {
    scene: CommittedScene,
    width: PacketWidth,
    info: BackendInfo,
}

impl EmbreeBackend {
    /// Builds the Embree scene over `mesh` with the default build options.
    pub fn new(mesh: Arc<TriangleMesh>, config: &BackendConfig) -> Result<Self> {
        let options = BuildOptions {
            robust: config.robust,
            ignore_backfaces: config.ignore_backfaces,
            ..BuildOptions::default()
        };
        Self::with_options(mesh, config, options)
    }

    /// Builds the Embree scene over `mesh` with explicit build options.
    pub(crate) fn with_options(
        mesh: Arc<TriangleMesh>,
        config: &BackendConfig,
        options: BuildOptions,
    ) -> Result<Self> {
        let device = Device::new(config)?;
        let width = PacketWidth::native(&device);
        let version = device.version();
        let bytes_before = device.bytes_held();
        let start = Instant::now();
        let scene = Scene::new(device, mesh, options)?.commit()?;
        let build_secs = start.elapsed().as_secs_f64();
        let bytes = scene.device().bytes_held() - bytes_before;
        let info = BackendInfo {
            name: "embree",
            version: Some(version),
            isa: Some(isa_description(width)),
            build_secs,
            memory_bytes: usize::try_from(bytes).ok(),
            robust: options.robust,
            ignore_backfaces: options.ignore_backfaces,
        };
        Ok(EmbreeBackend { scene, width, info })
    }
}

impl RayBackend for EmbreeBackend {
    fn name(&self) -> &'static str {
        "embree"
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.scene.occluded1(ray)
    }

    fn nearest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.scene.intersect1(ray)
    }

    fn occluded_stream(&self, rays: RaySlice<'_>, out: &mut [bool]) {
        packet::occluded_stream(&self.scene, self.width, rays, out);
    }

    fn nearest_distance_stream(&self, rays: RaySlice<'_>, out: &mut [f32]) {
        packet::nearest_distance_stream(&self.scene, self.width, rays, out);
    }

    fn nearest_hit_stream(&self, rays: RaySlice<'_>, out: &mut [Option<Hit>]) {
        packet::nearest_hit_stream(&self.scene, self.width, rays, out);
    }

    fn info(&self) -> BackendInfo {
        self.info.clone()
    }
}

/// What `info` says about the instruction set. Embree reports no ISA string, only which packet
/// widths it traces natively; the CPU's features tell AVX from AVX2 and SSE2 from SSE4.2.
fn isa_description(width: PacketWidth) -> String {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    let (avx2, sse42) = (
        std::is_x86_feature_detected!("avx2"),
        std::is_x86_feature_detected!("sse4.2"),
    );
    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    let (avx2, sse42) = (false, false);
    match width {
        PacketWidth::W16 => "AVX-512 (native 16-wide packets)",
        PacketWidth::W8 if avx2 => "AVX2 (native 8-wide packets)",
        PacketWidth::W8 => "AVX (native 8-wide packets)",
        PacketWidth::W4 if sse42 => "SSE4.2 (native 4-wide packets)",
        PacketWidth::W4 => "SSE (native 4-wide packets)",
        PacketWidth::Scalar => "scalar (no native packets)",
    }
    .to_owned()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::geom::RayStream;
    use crate::internals::testing::{random_soup, stream_rays};

    fn soup(n: usize, seed: u64) -> Arc<TriangleMesh> {
        Arc::new(random_soup(n, seed, 1.0))
    }

    /// Triangle 0: (0,0,1), (1,0,1), (0,1,1). Triangle 1: the square [-2,2]² at z = 2, halved.
    fn two_layers() -> Arc<TriangleMesh> {
        let p = vec![
            Vec3::new(0.0, 0.0, 1.0),
            Vec3::new(1.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 1.0),
            Vec3::new(-2.0, -2.0, 2.0),
            Vec3::new(2.0, -2.0, 2.0),
            Vec3::new(2.0, 2.0, 2.0),
            Vec3::new(-2.0, 2.0, 2.0),
        ];
        Arc::new(TriangleMesh::new(
            p,
            vec![[0, 1, 2], [3, 4, 5], [3, 5, 6]],
            None,
        ))
    }

    fn backend(mesh: Arc<TriangleMesh>) -> EmbreeBackend {
        EmbreeBackend::new(
            mesh,
            &BackendConfig {
                threads: Some(2),
                ..BackendConfig::default()
            },
        )
        .expect("embree backend")
    }

    fn up(x: f32, y: f32, t_min: f32, t_max: f32) -> Ray {
        Ray {
            origin: Vec3::new(x, y, 0.0),
            dir: Vec3::Z,
            t_min,
            t_max,
        }
    }

    /// Whether Embree's distance `t` is `want` to within 2 units in the last place: its
    /// kernels for each ISA round differently (a ray 1 below a triangle gives 1.0 on the
    /// AVX-512 path and 0.99999994 on the AVX2 one).
    pub(super) fn ulps_near(t: f32, want: f32) -> bool {
        (t - want).abs() <= 2.0 * f32::EPSILON * want
    }

    #[test]
    fn backend_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<EmbreeBackend>();
    }

    #[test]
    fn ray_up_hits_the_triangle_with_embree_barycentrics() {
        let b = backend(two_layers());
        let hit = b
            .nearest_hit(&up(0.2, 0.3, 0.0, f32::INFINITY))
            .expect("hit");
        assert!(ulps_near(hit.t, 1.0), "t = {}", hit.t);
        assert_eq!(hit.prim_id, 0);
        // Embree's u weights corner 1 and v corner 2, as Hit's b1 and b2 do.
        assert!((hit.b1 - 0.2).abs() < 1e-6, "b1 = {}", hit.b1);
        assert!((hit.b2 - 0.3).abs() < 1e-6, "b2 = {}", hit.b2);
        assert!(b.occluded(&up(0.2, 0.3, 0.0, f32::INFINITY)));
        let far = b
            .nearest_hit(&up(1.5, -1.5, 0.0, f32::INFINITY))
            .expect("upper layer");
        assert!(ulps_near(far.t, 2.0), "t = {}", far.t);
        assert_eq!(far.prim_id, 1);
    }

    #[test]
    fn misses_are_none_and_infinite() {
        let b = backend(two_layers());
        let down = Ray {
            dir: -Vec3::Z,
            ..up(0.2, 0.3, 0.0, f32::INFINITY)
        };
        assert_eq!(b.nearest_hit(&down), None);
        assert!(!b.occluded(&down));
        let mut d = [0.0; 1];
        let stream: RayStream = [down].into_iter().collect();
        b.nearest_distance_stream(stream.as_slice(), &mut d);
        assert_eq!(d[0], f32::INFINITY);
    }

    #[test]
    fn t_max_short_of_the_hit_misses() {
        let b = backend(two_layers());
        let short = up(0.2, 0.3, 0.0, 0.5);
        assert_eq!(b.nearest_hit(&short), None);
        assert!(!b.occluded(&short));
        let (mut d, mut o) = ([0.0; 1], [true; 1]);
        let stream: RayStream = [short].into_iter().collect();
        b.nearest_distance_stream(stream.as_slice(), &mut d);
        b.occluded_stream(stream.as_slice(), &mut o);
        assert_eq!((d[0], o[0]), (f32::INFINITY, false));
    }

    #[test]
    fn t_min_skips_nearer_hits() {
        let b = backend(two_layers());
        let past_first = up(0.2, 0.3, 1.5, f32::INFINITY);
        let hit = b.nearest_hit(&past_first).expect("hit");
        assert!(ulps_near(hit.t, 2.0), "t = {}", hit.t);
        assert_eq!(hit.prim_id, 2);
        let between = up(0.2, 0.3, 1.5, 1.9);
        assert!(!b.occluded(&between));
        assert_eq!(b.nearest_hit(&between), None);
    }

    /// The stream loops at every packet width against the scalar queries, bit for bit, on
    /// rays starting at `t = 0` as stream rays do, with a partial last packet.
    #[test]
    fn streams_equal_scalar_results_exactly_at_every_width() {
        let b = backend(soup(200, 7));
        let rays = stream_rays(37, 11, 1.0);
        let stream: RayStream = rays.iter().copied().collect();
        let scalar_occ: Vec<bool> = rays.iter().map(|r| b.occluded(r)).collect();
        let scalar_hits: Vec<Option<Hit>> = rays.iter().map(|r| b.nearest_hit(r)).collect();
        let scalar_d: Vec<f32> = rays.iter().map(|r| b.nearest_distance(r)).collect();
        assert!(scalar_occ.iter().any(|&o| o) && scalar_occ.iter().any(|&o| !o));
        let (mut occ, mut d) = (vec![false; rays.len()], vec![0.0; rays.len()]);
        let mut hits = vec![None; rays.len()];
        for width in [
            PacketWidth::W16,
            PacketWidth::W8,
            PacketWidth::W4,
            PacketWidth::Scalar,
        ] {
            packet::occluded_stream(&b.scene, width, stream.as_slice(), &mut occ);
            packet::nearest_distance_stream(&b.scene, width, stream.as_slice(), &mut d);
            packet::nearest_hit_stream(&b.scene, width, stream.as_slice(), &mut hits);
            assert_eq!(occ, scalar_occ, "stream occlusion at {width:?}");
            assert_eq!(d, scalar_d, "stream distances at {width:?}");
            assert_eq!(hits, scalar_hits, "stream hits at {width:?}");
        }
        for (dist, occluded) in d.iter().zip(&occ) {
            assert_eq!(dist.is_finite(), *occluded);
        }
    }

    #[test]
    fn concurrent_tracing_matches_serial() {
        use rayon::prelude::*;
        let b = backend(soup(500, 5));
        let stream: RayStream = stream_rays(4096, 13, 1.0).into_iter().collect();
        let rays = stream.as_slice();
        let mut want = vec![0.0; rays.len()];
        b.nearest_distance_stream(rays, &mut want);
        let mut got = vec![0.0; rays.len()];
        // A pool whose workers flush denormals, as `backend::worker_pool` builds it.
        rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .start_handler(|_| set_flush_denormals())
            .build()
            .expect("pool")
            .install(|| {
                got.par_chunks_mut(1000).enumerate().for_each(|(k, got)| {
                    let start = 1000 * k;
                    b.nearest_distance_stream(rays.sub(start..start + got.len()), got);
                })
            });
        assert_eq!(got, want);
    }

    #[test]
    fn info_reports_version_and_memory() {
        let b = backend(soup(100, 3));
        let info = b.info();
        assert_eq!(info.name, "embree");
        assert_eq!(b.name(), "embree");
        assert!(
            info.version.as_deref().is_some_and(|v| v.starts_with("4.")),
            "{info:?}"
        );
        assert!(info.memory_bytes.is_some_and(|m| m > 0), "{info:?}");
    }
}
