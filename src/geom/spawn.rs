//! Where rays leave a surface: the one rule every job and backend shares, so that they agree
//! by construction.
//!
//! - **The offset**: an origin is the surface point moved along its leave direction by
//!   [`SPAWN_OFFSET_REL`] times the magnitude of its coordinates ([`SpawnRule::origin`]).
//! - **The floor**: that magnitude is at least a fixed fraction of the scene's
//!   ([`SpawnRule::for_bounds`]), so points near the coordinate origin are still offset past
//!   the rounding error of the triangles there. A scene's [`SpawnRule`] carries it.
//! - **The side**: which way the leave direction points. [`facing`] turns a face normal to
//!   the side a ray came from (render, points); [`leave_dir`] keeps a preferred direction
//!   where it lies on the front of a fallback one (vertex and lightmap bakes).
//! - **The contacts**: where a point lies on another surface besides its own ([`OwnSurface`]
//!   says which is its own), [`crate::scene::ContactIndex::origin`] moves the origin off it.

use glam::Vec3;

use super::Bounds;

/// Fraction of the scene's coordinate magnitude used as the offset floor.
pub const SPAWN_FLOOR_REL: f32 = 1.0 / 1024.0;

/// The least cosine that counts as "in front" for [`leave_dir`] when any positive cosine
/// should: the smallest positive `f32`, so `cos >= ANY_FRONT` is exactly `cos > 0`.
pub const ANY_FRONT: f32 = f32::from_bits(1);

/// The spawn rule of one scene: [`spawn_origin`] with the scene's offset floor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpawnRule {
    floor: f32,
}

impl SpawnRule {
    /// The rule of a scene with `bounds`: its floor is [`SPAWN_FLOOR_REL`] of the bounds'
    /// magnitude.
    pub fn for_bounds(bounds: Bounds) -> SpawnRule {
        SpawnRule::with_floor(bounds.magnitude() * SPAWN_FLOOR_REL)
    }

    /// A rule with the given offset floor (the smallest coordinate magnitude the offset is
    /// scaled by).
    pub fn with_floor(floor: f32) -> SpawnRule {
        SpawnRule { floor }
    }

    /// The offset floor.
    pub fn floor(self) -> f32 {
        self.floor
    }

    /// The size of the spawn offset at `p`: [`SPAWN_OFFSET_REL`] times the magnitude of `p`'s
    /// coordinates, at least this scene's floor.
    #[inline(always)]
    pub fn offset(self, p: Vec3) -> f32 {
        SPAWN_OFFSET_REL * p.abs().max_element().max(self.floor)
    }

    /// The origin of rays leaving the surface point `p` along the unit `leave_dir`:
    /// [`spawn_origin`] with this scene's floor.
    #[inline(always)]
    pub fn origin(self, p: Vec3, leave_dir: Vec3) -> Vec3 {
        spawn_origin(p, leave_dir, self.floor)
    }
}

/// Relative size of the spawn offset: 2^-16 ≈ 1.5e-5 of the coordinate magnitude, about 128 f32
/// ulps, well above the rounding error of a point on a triangle and of Embree's and obvhs's
/// intersection tests, and far below any feature a scene models (at unit scale a wall 1e-3 away
/// is 65 offsets away).
pub const SPAWN_OFFSET_REL: f32 = 1.0 / 65536.0;

/// The one ray-offset rule, shared by every backend and driver: the origin of a ray leaving the
/// surface point `p` with unit normal `n` (the side the ray leaves on) is `p` moved along `n` by
/// [`SPAWN_OFFSET_REL`] times the magnitude of `p`'s coordinates. `scene_floor` is the smallest
/// magnitude to use ([`SpawnRule::floor`]), so that points near
/// the origin are still offset by more than the rounding error of the triangles around them.
/// Because the offset is relative, scaling a scene by any power of two moves every origin by
/// exactly the same fraction.
pub fn spawn_origin(p: Vec3, n: Vec3, scene_floor: f32) -> Vec3 {
    let magnitude = p.abs().max_element().max(scene_floor);
    p + n * (SPAWN_OFFSET_REL * magnitude)
}

/// Which triangles are a point's own surface: they never count as its contacts
/// ([`crate::scene::ContactIndex`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum OwnSurface {
    /// One triangle: the one a render's camera ray hit, a lightmap texel's.
    Triangle(u32),
    /// Every triangle with a corner at the point's position: a per-vertex bake's vertex.
    Corners,
    /// The triangles through the point most nearly parallel to its leave direction's plane:
    /// a point given only by position and normal.
    #[default]
    Nearest,
}

/// `face_normal` turned to the side that `incoming` (a ray's direction) arrives from: the side
/// rays leave a surface seen along `incoming`.
pub fn facing(face_normal: Vec3, incoming: Vec3) -> Vec3 {
    if face_normal.dot(incoming) > 0.0 {
        -face_normal
    } else {
        face_normal
    }
}

/// The direction rays leave along: `preferred` where its cosine with `fallback` is at least
/// `min_cos`, else `fallback`.
pub fn leave_dir(preferred: Vec3, fallback: Vec3, min_cos: f32) -> Vec3 {
    if preferred.dot(fallback) >= min_cos {
        preferred
    } else {
        fallback
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spawn_offset_scales_with_coordinates() {
        let n = Vec3::Z;
        let near = spawn_origin(Vec3::new(1.0, 0.0, 0.0), n, 0.0);
        let far = spawn_origin(Vec3::new(1024.0, 0.0, 0.0), n, 0.0);
        assert_eq!(far.z, near.z * 1024.0);
        let floored = spawn_origin(Vec3::ZERO, n, 2.0);
        assert_eq!(floored.z, 2.0 * SPAWN_OFFSET_REL);
    }

    #[test]
    fn sides() {
        assert_eq!(facing(Vec3::Z, -Vec3::Z), Vec3::Z);
        assert_eq!(facing(Vec3::Z, Vec3::new(0.0, 0.6, 0.8)), -Vec3::Z);
        assert_eq!(leave_dir(Vec3::X, Vec3::Z, ANY_FRONT), Vec3::Z);
        let lean = Vec3::new(0.6, 0.0, 0.8);
        assert_eq!(leave_dir(lean, Vec3::Z, ANY_FRONT), lean);
        assert_eq!(leave_dir(lean, Vec3::Z, 0.9), Vec3::Z);
    }
}
