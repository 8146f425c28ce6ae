//! The Embree scene over a shared [`TriangleMesh`], in two states: [`Scene`] while it is
//! being built and [`CommittedScene`], the only state rays may be traced against and the only
//! `Sync` type of the backend.

use std::ptr::NonNull;
use std::sync::Arc;

use embree_sys as sys;

use super::device::Device;
use crate::backend::api::Hit;
use crate::error::{Error, Result};
use crate::geom::Ray;
use crate::scene::TriangleMesh;

/// How the acceleration structure is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct BuildOptions {
    /// Embree's build quality.
    pub(crate) quality: sys::RTCBuildQuality,
    /// Whether to set `RTC_SCENE_FLAG_ROBUST` (no arithmetic shortcuts in traversal).
    pub(crate) robust: bool,
    /// Whether hits on back sides are rejected by a filter function (see
    /// [`crate::backend::api::BackendConfig::ignore_backfaces`]).
    pub(crate) ignore_backfaces: bool,
}

impl Default for BuildOptions {
    /// Medium quality (Embree's default), not robust: high quality builds about 4× slower for
    /// at most 10% more trace rate, and the robust flag costs a quarter to a third of it (see
    /// "Embree build quality" in `benches/RESULTS.md`).
    fn default() -> Self {
        BuildOptions {
            quality: sys::RTCBuildQuality::RTC_BUILD_QUALITY_MEDIUM,
            robust: false,
            ignore_backfaces: false,
        }
    }
}

/// The scene handle and what it depends on, in drop order: the scene is released (in `Drop`)
/// before the device and the mesh whose buffers Embree shares.
struct Handle {
    raw: NonNull<sys::RTCSceneTy>,
    device: Device,
    mesh: Arc<TriangleMesh>,
}

impl Drop for Handle {
    fn drop(&mut self) {
        // SAFETY: `self.raw` is live and this is its single release; the device it was created
        // on is still alive (fields drop after this body).
        unsafe { sys::rtcReleaseScene(self.raw.as_ptr()) };
    }
}

/// A scene with the mesh attached, not yet committed: nothing can be traced against it.
pub(crate) struct Scene(Handle);

impl Scene {
    /// Creates a scene on `device` holding `mesh` as one triangle geometry whose vertex and
    /// index buffers are the mesh's own (shared, not copied).
    pub(crate) fn new(
        device: Device,
        mesh: Arc<TriangleMesh>,
        options: BuildOptions,
    ) -> Result<Self> {
        let num_triangles = mesh.num_triangles();
        let num_vertices = mesh.num_vertices();
        if num_triangles == 0 {
            return Err(Error::InvalidConfig("the mesh has no triangles".to_owned()));
        }
        if u32::try_from(num_vertices).is_err() || u32::try_from(num_triangles).is_err() {
            return Err(Error::InvalidConfig(format!(
                "the mesh is too large for 32-bit indices ({num_vertices} vertices, \
                 {num_triangles} triangles)"
            )));
        }
        // SAFETY: `device` is live.
        let raw = unsafe { sys::rtcNewScene(device.raw()) };
        let Some(raw) = NonNull::new(raw) else {
            device.check("creating the scene")?;
            return Err(Error::Embree {
                code: sys::RTCError::RTC_ERROR_UNKNOWN.0,
                message: "creating the scene: rtcNewScene returned null".to_owned(),
            });
        };
        let handle = Handle { raw, device, mesh };
        let mut flags = sys::RTCSceneFlags::RTC_SCENE_FLAG_NONE;
        if options.robust {
            flags |= sys::RTCSceneFlags::RTC_SCENE_FLAG_ROBUST;
        }
        // SAFETY: `raw` is a live scene that is not being committed or traced.
        unsafe {
            sys::rtcSetSceneFlags(raw.as_ptr(), flags);
            sys::rtcSetSceneBuildQuality(raw.as_ptr(), options.quality);
        }
        if options.ignore_backfaces
            && !handle
                .device
                .supports(sys::RTCDeviceProperty::RTC_DEVICE_PROPERTY_FILTER_FUNCTION_SUPPORTED)
        {
            return Err(Error::InvalidConfig(
                "this Embree library was built without filter functions, which ignoring backfaces needs; use the obvhs backend".to_owned(),
            ));
        }
        attach_triangles(&handle, options)?;
        Ok(Scene(handle))
    }

    /// Builds the acceleration structure (on Embree's own threads) and checks for errors.
    pub(crate) fn commit(self) -> Result<CommittedScene> {
        // SAFETY: the scene is live, fully set up, and nothing else refers to it.
        unsafe { sys::rtcCommitScene(self.0.raw.as_ptr()) };
        self.0.device.check("committing the scene")?;
        Ok(CommittedScene(self.0))
    }
}

/// Attaches the mesh as one triangle geometry with shared buffers, then releases our reference
/// to the geometry (the scene keeps its own).
fn attach_triangles(handle: &Handle, options: BuildOptions) -> Result<()> {
    let quality = options.quality;
    let mesh = &handle.mesh;
    let positions = mesh.positions_padded();
    let indices = mesh.indices();
    debug_assert_eq!(positions.len(), 3 * mesh.num_vertices() + 1);
    // SAFETY: the device is live.
    let geometry = unsafe {
        sys::rtcNewGeometry(
            handle.device.raw(),
            sys::RTCGeometryType::RTC_GEOMETRY_TYPE_TRIANGLE,
        )
    };
    if geometry.is_null() {
        handle.device.check("creating the triangle geometry")?;
        return Err(Error::Embree {
            code: sys::RTCError::RTC_ERROR_UNKNOWN.0,
            message: "creating the triangle geometry: rtcNewGeometry returned null".to_owned(),
        });
    }
    // SAFETY: `geometry` and the scene are live. The shared buffers are the mesh's, which the
    // `Handle` keeps alive (through its `Arc`) until after the scene is released, and which are
    // never mutated (the mesh is immutable behind the `Arc`). The vertex buffer holds
    // `num_vertices` float3 items at stride 12 plus the one padding float Embree requires for
    // its 16-byte loads of the last vertex; the index buffer holds `num_triangles` uint3 items
    // at stride 12 (`[u32; 3]`). Both are 4-byte aligned, as Embree requires.
    unsafe {
        sys::rtcSetSharedGeometryBuffer(
            geometry,
            sys::RTCBufferType::RTC_BUFFER_TYPE_VERTEX,
            0,
            sys::RTCFormat::RTC_FORMAT_FLOAT3,
            positions.as_ptr().cast(),
            0,
            12,
            mesh.num_vertices(),
        );
        sys::rtcSetSharedGeometryBuffer(
            geometry,
            sys::RTCBufferType::RTC_BUFFER_TYPE_INDEX,
            0,
            sys::RTCFormat::RTC_FORMAT_UINT3,
            indices.as_ptr().cast(),
            0,
            12,
            mesh.num_triangles(),
        );
        sys::rtcSetGeometryBuildQuality(geometry, quality);
        if options.ignore_backfaces {
            // The filter reads the mesh's face normals, which the `Handle` keeps alive and
            // unchanged for as long as the scene.
            let normals = mesh.face_normals().as_ptr().cast_mut().cast();
            sys::rtcSetGeometryUserData(geometry, normals);
            sys::rtcSetGeometryIntersectFilterFunction(geometry, Some(reject_back_sides));
            sys::rtcSetGeometryOccludedFilterFunction(geometry, Some(reject_back_sides));
        }
        sys::rtcCommitGeometry(geometry);
        sys::rtcAttachGeometry(handle.raw.as_ptr(), geometry);
        sys::rtcReleaseGeometry(geometry);
    }
    handle.device.check("setting up the triangle geometry")
}

/// The intersection and occlusion filter where back sides are ignored: rejects (valid lane
/// set to 0) every hit whose ray meets its triangle from behind, by
/// [`crate::backend::triangle::is_back_side`] on the triangle's face normal (the geometry's user data)
/// and the ray's direction, as every backend decides it. Embree calls it for single rays and
/// packets alike, with `N` lanes.
///
/// # Safety
/// Only Embree calls it, with arguments for a geometry whose user data points to its mesh's
/// face normals.
unsafe extern "C" fn reject_back_sides(args: *const sys::RTCFilterFunctionNArguments) {
    // SAFETY: Embree passes live arguments for this call. `valid` has `N` lanes; `ray` and
    // `hit` are `N`-wide structure-of-arrays packets (RTCRayN: org_x, org_y, org_z, tnear,
    // dir_x, dir_y, dir_z, …, each `N` floats; RTCHitN: Ng_x, Ng_y, Ng_z, u, v, primID, …,
    // each `N` 4-byte values), so the reads below stay inside them; `primID` indexes the
    // geometry's triangles, whose face normals the user data holds (`Vec3` is three f32s).
    unsafe {
        let args = &*args;
        let n = args.N as usize;
        let ray = args.ray.cast::<f32>();
        let hit = args.hit.cast::<u32>();
        let normals = args.geometryUserPtr.cast::<glam::Vec3>();
        for lane in 0..n {
            let valid = args.valid.add(lane);
            if *valid == 0 {
                continue;
            }
            let dir = glam::Vec3::new(
                *ray.add(4 * n + lane),
                *ray.add(5 * n + lane),
                *ray.add(6 * n + lane),
            );
            let prim = *hit.add(5 * n + lane) as usize;
            if crate::backend::triangle::is_back_side(*normals.add(prim), dir) {
                *valid = 0;
            }
        }
    }
}

/// A committed scene: rays may be traced against it, from any number of threads at once.
pub(crate) struct CommittedScene(Handle);

// SAFETY: Embree's API documentation (rtcCommitScene, "Thread safety") allows a committed
// scene to be traversed concurrently by any number of threads with rtcIntersect*/rtcOccluded*
// as long as it is not modified or committed again; `CommittedScene` offers no way to modify
// it. The device and mesh it holds are only read while tracing, and the shared buffers are
// immutable.
unsafe impl Sync for CommittedScene {}
// SAFETY: Embree objects are not tied to the thread that created them; the device's callback
// state is a Mutex and an atomic, and the scene is released exactly once, from whichever thread
// drops the last owner.
unsafe impl Send for CommittedScene {}

impl CommittedScene {
    /// The raw handle, for the packet calls.
    pub(crate) fn raw(&self) -> sys::RTCScene {
        self.0.raw.as_ptr()
    }

    /// The device the scene was built on.
    pub(crate) fn device(&self) -> &Device {
        &self.0.device
    }

    /// Whether anything is hit in `[ray.t_min, ray.t_max]` (`rtcOccluded1`).
    pub(crate) fn occluded1(&self, ray: &Ray) -> bool {
        let mut r = embree_ray(ray);
        // SAFETY: the scene is committed and immutable; `r` is a valid, writable RTCRay; null
        // arguments select Embree's defaults (incoherent rays, all features).
        unsafe { sys::rtcOccluded1(self.raw(), &mut r, std::ptr::null_mut()) };
        r.tfar == f32::NEG_INFINITY
    }

    /// The nearest hit in `[ray.t_min, ray.t_max]` (`rtcIntersect1`).
    pub(crate) fn intersect1(&self, ray: &Ray) -> Option<Hit> {
        let mut rh = sys::RTCRayHit {
            ray: embree_ray(ray),
            hit: sys::RTCHit {
                geomID: sys::RTC_INVALID_GEOMETRY_ID,
                primID: sys::RTC_INVALID_GEOMETRY_ID,
                instID: [sys::RTC_INVALID_GEOMETRY_ID; sys::RTC_MAX_INSTANCE_LEVEL_COUNT as usize],
                ..Default::default()
            },
        };
        // SAFETY: as in `occluded1`, with a valid, writable RTCRayHit.
        unsafe { sys::rtcIntersect1(self.raw(), &mut rh, std::ptr::null_mut()) };
        (rh.hit.geomID != sys::RTC_INVALID_GEOMETRY_ID).then_some(Hit {
            t: rh.ray.tfar,
            prim_id: rh.hit.primID,
            b1: rh.hit.u,
            b2: rh.hit.v,
        })
    }
}

/// Our ray as Embree's: all mask bits set, time 0, no flags.
fn embree_ray(ray: &Ray) -> sys::RTCRay {
    sys::RTCRay {
        org_x: ray.origin.x,
        org_y: ray.origin.y,
        org_z: ray.origin.z,
        tnear: ray.t_min,
        dir_x: ray.dir.x,
        dir_y: ray.dir.y,
        dir_z: ray.dir.z,
        time: 0.0,
        tfar: ray.t_max,
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}
