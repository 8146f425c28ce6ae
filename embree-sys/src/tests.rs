use std::ptr;

use super::*;

#[test]
fn shim_initialises_intersect_arguments_as_the_header_does() {
    let mut args = RTCIntersectArguments {
        flags: RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT,
        feature_mask: RTCFeatureFlags::RTC_FEATURE_FLAG_NONE,
        context: ptr::dangling_mut(),
        filter: None,
        intersect: None,
    };
    // SAFETY: `args` is a valid, writable RTCIntersectArguments.
    unsafe { embree_sys_init_intersect_arguments(&mut args) };
    assert_eq!(args.flags, RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT);
    assert_eq!(args.feature_mask, RTCFeatureFlags::RTC_FEATURE_FLAG_ALL);
    assert!(args.context.is_null());
    assert!(args.filter.is_none() && args.intersect.is_none());
}

#[test]
fn shim_initialises_occluded_arguments_as_the_header_does() {
    let mut args = RTCOccludedArguments {
        flags: RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_COHERENT,
        feature_mask: RTCFeatureFlags::RTC_FEATURE_FLAG_NONE,
        context: ptr::dangling_mut(),
        filter: None,
        occluded: None,
    };
    // SAFETY: `args` is a valid, writable RTCOccludedArguments.
    unsafe { embree_sys_init_occluded_arguments(&mut args) };
    assert_eq!(args.flags, RTCRayQueryFlags::RTC_RAY_QUERY_FLAG_INCOHERENT);
    assert_eq!(args.feature_mask, RTCFeatureFlags::RTC_FEATURE_FLAG_ALL);
    assert!(args.context.is_null());
    assert!(args.filter.is_none() && args.occluded.is_none());
}

#[test]
fn shim_initialises_ray_query_context() {
    let mut context = RTCRayQueryContext::default();
    // SAFETY: `context` is a valid, writable RTCRayQueryContext.
    unsafe { embree_sys_init_ray_query_context(&mut context) };
    assert!(
        context
            .instID
            .iter()
            .all(|&id| id == RTC_INVALID_GEOMETRY_ID)
    );
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
#[test]
fn flush_denormals_is_per_thread() {
    std::thread::spawn(|| {
        // SAFETY: the shim functions only read and write the calling thread's MXCSR.
        unsafe {
            assert_eq!(embree_sys_flush_denormals_enabled(), 0);
            embree_sys_set_flush_denormals();
            assert_eq!(embree_sys_flush_denormals_enabled(), 1);
        }
        let tiny = std::hint::black_box(f32::MIN_POSITIVE);
        assert_eq!(std::hint::black_box(tiny * 0.5), 0.0);
    })
    .join()
    .expect("the FTZ thread panicked");
}

#[test]
fn library_links_and_reports_version_4() {
    // SAFETY: a null config string is allowed; the device is released below.
    let device = unsafe { rtcNewDevice(ptr::null()) };
    assert!(!device.is_null());
    // SAFETY: `device` is a live device.
    let version =
        unsafe { rtcGetDeviceProperty(device, RTCDeviceProperty::RTC_DEVICE_PROPERTY_VERSION) };
    // SAFETY: `device` is live and released once.
    unsafe { rtcReleaseDevice(device) };
    assert_eq!(
        version / 10000,
        4,
        "loaded Embree reports version {version}"
    );
    assert!(HEADER_VERSION.starts_with("4."));
}
