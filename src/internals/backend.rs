//! Backend build variants the benches time against the defaults.

#[cfg(feature = "embree")]
use std::sync::Arc;

#[cfg(any(feature = "embree", feature = "obvhs"))]
use crate::backend::BackendConfig;
#[cfg(feature = "embree")]
use crate::backend::embree::EmbreeBackend;
#[cfg(feature = "obvhs")]
use crate::backend::obvhs::ObvhsBackend;
#[cfg(any(feature = "embree", feature = "obvhs"))]
use crate::scene::TriangleMesh;

/// obvhs's build parameters.
#[cfg(feature = "obvhs")]
pub use obvhs::BvhBuildParams;

/// The share of the nodes the obvhs backend's default build reinserts after its SAH build.
#[cfg(feature = "obvhs")]
pub const OBVHS_REINSERTION_RATIO: f32 = crate::backend::obvhs::REINSERTION_RATIO;

/// The obvhs backend over `mesh` built with its SAH builder and obvhs's reinsertion over a
/// `reinsertion` share of the nodes.
#[cfg(feature = "obvhs")]
pub fn obvhs_with_sah(
    mesh: &TriangleMesh,
    config: &BackendConfig,
    reinsertion: f32,
) -> crate::Result<ObvhsBackend> {
    ObvhsBackend::with_sah(mesh, config, reinsertion)
}

/// The obvhs backend over `mesh` built with obvhs's own builder and `params`, and
/// `extra_passes` reinsertion passes over every node after it.
#[cfg(feature = "obvhs")]
pub fn obvhs_with_params(
    mesh: &TriangleMesh,
    config: &BackendConfig,
    params: BvhBuildParams,
    extra_passes: u32,
) -> crate::Result<ObvhsBackend> {
    ObvhsBackend::with_params(mesh, config, params, extra_passes)
}

/// `backend` traced with the portable kernels whatever the CPU has.
#[cfg(feature = "obvhs")]
pub fn obvhs_portable(backend: &ObvhsBackend) -> ObvhsBackend {
    backend.with_portable_kernels()
}

/// Embree's build quality.
#[cfg(feature = "embree")]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EmbreeQuality {
    /// `RTC_BUILD_QUALITY_LOW`.
    Low,
    /// `RTC_BUILD_QUALITY_MEDIUM` (the default).
    Medium,
    /// `RTC_BUILD_QUALITY_HIGH`.
    High,
}

/// The Embree backend over `mesh` built with `quality`, and with `RTC_SCENE_FLAG_ROBUST`
/// where `robust`.
#[cfg(feature = "embree")]
pub fn embree_with_build(
    mesh: Arc<TriangleMesh>,
    config: &BackendConfig,
    quality: EmbreeQuality,
    robust: bool,
) -> crate::Result<EmbreeBackend> {
    use embree_sys::RTCBuildQuality as Q;
    let quality = match quality {
        EmbreeQuality::Low => Q::RTC_BUILD_QUALITY_LOW,
        EmbreeQuality::Medium => Q::RTC_BUILD_QUALITY_MEDIUM,
        EmbreeQuality::High => Q::RTC_BUILD_QUALITY_HIGH,
    };
    let options = crate::backend::embree::BuildOptions {
        quality,
        robust,
        ignore_backfaces: config.ignore_backfaces,
    };
    EmbreeBackend::with_options(mesh, config, options)
}
