//! Batches of rays traced as Embree packets: `rtcOccluded{4,8,16}` and
//! `rtcIntersect{4,8,16}` over structure-of-arrays packets, with a -1/0 valid mask per lane and
//! the last, partial packet masked.

use std::ptr;

use embree_sys as sys;

use super::device::Device;
use super::scene::CommittedScene;
use crate::backend::api::Hit;
use crate::geom::RaySlice;

/// The packet width Embree traces natively on this machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PacketWidth {
    /// 16 rays (AVX-512).
    W16,
    /// 8 rays (AVX, AVX2).
    W8,
    /// 4 rays (SSE).
    W4,
    /// No native packets: rays are traced one at a time.
    Scalar,
}

impl PacketWidth {
    /// The widest packet the device traces natively.
    pub(crate) fn native(device: &Device) -> Self {
        use sys::RTCDeviceProperty as P;
        if device.supports(P::RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED) {
            PacketWidth::W16
        } else if device.supports(P::RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED) {
            PacketWidth::W8
        } else if device.supports(P::RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED) {
            PacketWidth::W4
        } else {
            PacketWidth::Scalar
        }
    }
}

/// A packet's valid mask: -1 for an active lane, 0 for an inactive one. Embree reads it with
/// aligned vector loads, so it is aligned like the widest packet.
#[repr(C, align(64))]
struct Valid<const N: usize>([i32; N]);

impl<const N: usize> Valid<N> {
    /// The mask with the first `active` lanes on.
    fn first(active: usize) -> Self {
        Valid(std::array::from_fn(
            |lane| if lane < active { -1 } else { 0 },
        ))
    }
}

/// Copies the first `$len` rays of the stream slice `$rays` into a packet's ray part of width
/// `$n` (the columns are plain copies; full packets copy whole arrays), and sets the fields
/// every ray shares.
macro_rules! load_stream {
    ($packet:expr, $rays:expr, $n:literal) => {{
        let rays: RaySlice<'_> = $rays;
        let len = rays.len();
        if len == $n {
            let full = |c: &[f32]| -> [f32; $n] { c.try_into().expect("a full packet") };
            $packet.org_x = full(rays.ox);
            $packet.org_y = full(rays.oy);
            $packet.org_z = full(rays.oz);
            $packet.dir_x = full(rays.dx);
            $packet.dir_y = full(rays.dy);
            $packet.dir_z = full(rays.dz);
            $packet.tfar = full(rays.t_max);
        } else {
            for lane in 0..len {
                $packet.org_x[lane] = rays.ox[lane];
                $packet.org_y[lane] = rays.oy[lane];
                $packet.org_z[lane] = rays.oz[lane];
                $packet.dir_x[lane] = rays.dx[lane];
                $packet.dir_y[lane] = rays.dy[lane];
                $packet.dir_z[lane] = rays.dz[lane];
                $packet.tfar[lane] = rays.t_max[lane];
            }
        }
        $packet.tnear = [0.0; $n];
        $packet.time = [0.0; $n];
        $packet.mask = [u32::MAX; $n];
        $packet.flags = [0; $n];
    }};
}

/// Defines the occlusion and nearest-distance loops for one packet width.
macro_rules! packet_loops {
    ($n:literal, $occluded_stream:ident, $nearest_stream:ident, $Ray:ident, $RayHit:ident,
     $rtc_occluded:ident, $rtc_intersect:ident) => {
        fn $occluded_stream(scene: &CommittedScene, rays: RaySlice<'_>, out: &mut [bool]) {
            let mut packet = sys::$Ray::default();
            packet.id = std::array::from_fn(|lane| lane as u32);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                let valid = Valid::<$n>::first(rays.len());
                load_stream!(packet, rays, $n);
                // SAFETY: the scene is committed and immutable; `valid` and `packet` are
                // aligned as Embree's packet calls require (64 bytes covers every width), and
                // inactive lanes are masked off; null arguments select Embree's defaults.
                unsafe {
                    sys::$rtc_occluded(valid.0.as_ptr(), scene.raw(), &mut packet, ptr::null_mut())
                };
                for (lane, o) in out.iter_mut().enumerate() {
                    *o = packet.tfar[lane] == f32::NEG_INFINITY;
                }
            }
        }

        fn $nearest_stream(scene: &CommittedScene, rays: RaySlice<'_>, out: &mut [f32]) {
            let mut packet = sys::$RayHit::default();
            packet.ray.id = std::array::from_fn(|lane| lane as u32);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                let valid = Valid::<$n>::first(rays.len());
                load_stream!(packet.ray, rays, $n);
                packet.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                for level in &mut packet.hit.instID {
                    *level = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                }
                // SAFETY: as for the occlusion packet, with a ray-hit packet whose hit part is
                // initialised as Embree requires (geomID and instID invalid).
                unsafe {
                    sys::$rtc_intersect(valid.0.as_ptr(), scene.raw(), &mut packet, ptr::null_mut())
                };
                let t: [f32; $n] = std::array::from_fn(|lane| {
                    if packet.hit.geomID[lane] == sys::RTC_INVALID_GEOMETRY_ID {
                        f32::INFINITY
                    } else {
                        packet.ray.tfar[lane]
                    }
                });
                if let Ok(out) = <&mut [f32; $n]>::try_from(&mut *out) {
                    *out = t;
                } else {
                    for (o, t) in out.iter_mut().zip(t) {
                        *o = t;
                    }
                }
            }
        }
    };
}

packet_loops!(
    16,
    occluded_stream_16,
    nearest_stream_16,
    RTCRay16,
    RTCRayHit16,
    rtcOccluded16,
    rtcIntersect16
);
packet_loops!(
    8,
    occluded_stream_8,
    nearest_stream_8,
    RTCRay8,
    RTCRayHit8,
    rtcOccluded8,
    rtcIntersect8
);
packet_loops!(
    4,
    occluded_stream_4,
    nearest_stream_4,
    RTCRay4,
    RTCRayHit4,
    rtcOccluded4,
    rtcIntersect4
);

/// Defines the nearest-hit loop (distance, triangle and barycentrics) for one packet width.
macro_rules! hit_loop {
    ($n:literal, $name:ident, $RayHit:ident, $rtc_intersect:ident) => {
        fn $name(scene: &CommittedScene, rays: RaySlice<'_>, out: &mut [Option<Hit>]) {
            let mut packet = sys::$RayHit::default();
            packet.ray.id = std::array::from_fn(|lane| lane as u32);
            for (rays, out) in rays.chunks($n).zip(out.chunks_mut($n)) {
                let valid = Valid::<$n>::first(rays.len());
                load_stream!(packet.ray, rays, $n);
                packet.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                for level in &mut packet.hit.instID {
                    *level = [sys::RTC_INVALID_GEOMETRY_ID; $n];
                }
                // SAFETY: as in `packet_loops`' nearest-distance loop.
                unsafe {
                    sys::$rtc_intersect(valid.0.as_ptr(), scene.raw(), &mut packet, ptr::null_mut())
                };
                for (lane, o) in out.iter_mut().enumerate() {
                    *o = (packet.hit.geomID[lane] != sys::RTC_INVALID_GEOMETRY_ID).then(|| Hit {
                        t: packet.ray.tfar[lane],
                        prim_id: packet.hit.primID[lane],
                        b1: packet.hit.u[lane],
                        b2: packet.hit.v[lane],
                    });
                }
            }
        }
    };
}

hit_loop!(16, hits_16, RTCRayHit16, rtcIntersect16);
hit_loop!(8, hits_8, RTCRayHit8, rtcIntersect8);
hit_loop!(4, hits_4, RTCRayHit4, rtcIntersect4);

/// The nearest hit of each ray of the stream `rays`, written to `out`, in packets of `width`.
pub(crate) fn nearest_hit_stream(
    scene: &CommittedScene,
    width: PacketWidth,
    rays: RaySlice<'_>,
    out: &mut [Option<Hit>],
) {
    assert_eq!(rays.len(), out.len(), "one output per ray");
    match width {
        PacketWidth::W16 => hits_16(scene, rays, out),
        PacketWidth::W8 => hits_8(scene, rays, out),
        PacketWidth::W4 => hits_4(scene, rays, out),
        PacketWidth::Scalar => {
            for (ray, o) in rays.iter().zip(out) {
                *o = scene.intersect1(&ray);
            }
        }
    }
}

/// Occlusion of each ray of the stream `rays`, written to `out`, in packets of `width`.
pub(crate) fn occluded_stream(
    scene: &CommittedScene,
    width: PacketWidth,
    rays: RaySlice<'_>,
    out: &mut [bool],
) {
    assert_eq!(rays.len(), out.len(), "one output per ray");
    match width {
        PacketWidth::W16 => occluded_stream_16(scene, rays, out),
        PacketWidth::W8 => occluded_stream_8(scene, rays, out),
        PacketWidth::W4 => occluded_stream_4(scene, rays, out),
        PacketWidth::Scalar => {
            for (ray, o) in rays.iter().zip(out) {
                *o = scene.occluded1(&ray);
            }
        }
    }
}

/// Nearest-hit distance of each ray of the stream `rays` (`f32::INFINITY` on a miss), written
/// to `out`, in packets of `width`.
pub(crate) fn nearest_distance_stream(
    scene: &CommittedScene,
    width: PacketWidth,
    rays: RaySlice<'_>,
    out: &mut [f32],
) {
    assert_eq!(rays.len(), out.len(), "one output per ray");
    match width {
        PacketWidth::W16 => nearest_stream_16(scene, rays, out),
        PacketWidth::W8 => nearest_stream_8(scene, rays, out),
        PacketWidth::W4 => nearest_stream_4(scene, rays, out),
        PacketWidth::Scalar => {
            for (ray, o) in rays.iter().zip(out) {
                *o = scene.intersect1(&ray).map_or(f32::INFINITY, |h| h.t);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use glam::Vec3;

    use super::*;
    use crate::backend::api::BackendConfig;
    use crate::backend::embree::EmbreeBackend;
    use crate::geom::{Ray, RayStream};
    use crate::scene::TriangleMesh;

    /// A packet followed by guard words, to catch a library whose ray-hit layout is larger than
    /// the headers' (say, built with a larger RTC_MAX_INSTANCE_LEVEL_COUNT).
    #[repr(C, align(64))]
    struct Guarded {
        packet: sys::RTCRayHit16,
        guard: [u32; 256],
    }

    #[test]
    fn library_writes_nothing_past_the_headers_packet_layout() {
        let p = vec![
            Vec3::new(-1.0, -1.0, 1.0),
            Vec3::new(3.0, -1.0, 1.0),
            Vec3::new(-1.0, 3.0, 1.0),
        ];
        let mesh = Arc::new(TriangleMesh::new(p, vec![[0, 1, 2]], None));
        let backend = EmbreeBackend::new(mesh, &BackendConfig::default()).expect("backend");
        let rays: RayStream = (0..16)
            .map(|i| Ray::new(Vec3::new(i as f32 / 32.0, 0.1, 0.0), Vec3::Z, f32::INFINITY))
            .collect();
        let mut g = Guarded {
            packet: sys::RTCRayHit16::default(),
            guard: [0xDEAD_BEEF; 256],
        };
        load_stream!(g.packet.ray, rays.as_slice(), 16);
        g.packet.hit.geomID = [sys::RTC_INVALID_GEOMETRY_ID; 16];
        let valid = Valid::<16>::first(16);
        // SAFETY: a committed scene, an aligned valid mask and an aligned, initialised packet.
        unsafe {
            sys::rtcIntersect16(
                valid.0.as_ptr(),
                backend.scene.raw(),
                &mut g.packet,
                ptr::null_mut(),
            )
        };
        assert!(
            g.packet.hit.geomID.iter().all(|&id| id == 0),
            "every lane hits"
        );
        let tfar = g.packet.ray.tfar;
        assert!(
            tfar.iter().all(|&t| super::super::tests::ulps_near(t, 1.0)),
            "{tfar:?}"
        );
        assert!(
            g.guard.iter().all(|&w| w == 0xDEAD_BEEF),
            "Embree wrote past RTCRayHit16"
        );
    }
}
