//! Geometry: rays ([`Ray`], [`RayStream`]), orthonormal frames, bounds, and [`spawn`], the one
//! rule for where rays leave a surface.

mod bounds;
mod frame;
pub mod morton;
pub mod spawn;
mod stream;

pub use bounds::Bounds;
pub use frame::Frame;
pub use spawn::{SPAWN_OFFSET_REL, spawn_origin};
pub use stream::{RaySlice, RayStream};

use glam::Vec3;

/// A ray segment: points `origin + t * dir` for `t` in `[t_min, t_max]`. `dir` is unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
    /// Nearest accepted hit distance.
    pub t_min: f32,
    /// Farthest accepted hit distance.
    pub t_max: f32,
}

impl Ray {
    /// A ray from `origin` along the unit `dir`, accepting hits in `[0, t_max]`.
    pub fn new(origin: Vec3, dir: Vec3, t_max: f32) -> Self {
        Ray {
            origin,
            dir,
            t_min: 0.0,
            t_max,
        }
    }

    /// The point at distance `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}
