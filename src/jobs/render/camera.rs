//! The pinhole camera.

use glam::Vec3;

use crate::error::{Error, Result};
use crate::geom::Ray;
use crate::scene::CameraSpec;

/// A pinhole camera over a `width × height` image; pixel (0, 0) is the top-left one.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    width: u32,
    height: u32,
}

impl Camera {
    /// A camera from a spec; the eye must differ from the look-at point and `up` must not be
    /// parallel to the view direction ([`CameraSpec::basis`]).
    pub fn new(spec: &CameraSpec, width: u32, height: u32) -> Result<Self> {
        let (forward, right) = spec
            .basis()
            .map_err(|reason| Error::InvalidConfig(format!("camera: {reason}")))?;
        if !(spec.fov > 0.0 && spec.fov < 180.0) {
            return Err(Error::invalid_field(
                "fov",
                spec.fov,
                "must be in (0, 180) degrees",
            ));
        }
        let up = right.cross(forward);
        let tan_half = (0.5 * spec.fov).to_radians().tan();
        let aspect = width as f32 / height as f32;
        Ok(Camera {
            eye: spec.eye,
            forward,
            right: right * tan_half * aspect,
            up: up * tan_half,
            width,
            height,
        })
    }

    /// The primary ray through the centre of pixel (x, y).
    pub fn ray(&self, x: u32, y: u32) -> Ray {
        let sx = 2.0 * (x as f32 + 0.5) / self.width as f32 - 1.0;
        let sy = 1.0 - 2.0 * (y as f32 + 0.5) / self.height as f32;
        let dir = (self.forward + sx * self.right + sy * self.up).normalize();
        Ray::new(self.eye, dir, f32::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centre_ray_looks_at_the_target_and_corners_span_the_fov() {
        let spec = CameraSpec {
            eye: Vec3::new(0.0, 0.0, 5.0),
            look_at: Vec3::ZERO,
            up: Vec3::Y,
            fov: 90.0,
        };
        let cam = Camera::new(&spec, 2, 2).expect("camera");
        let r = cam.ray(0, 0);
        // Top-left pixel centre at half the half-extent: tan 45° · 0.5.
        assert!((r.dir.y / -r.dir.z - 0.5).abs() < 1e-6);
        assert!((r.dir.x / -r.dir.z + 0.5).abs() < 1e-6);
        let bad = CameraSpec {
            up: Vec3::Z,
            ..spec
        };
        assert!(Camera::new(&bad, 2, 2).is_err());
    }
}
