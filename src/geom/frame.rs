//! Orthonormal frames around a normal.

use glam::Vec3;

/// An orthonormal frame whose `z` axis is a given unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub x: Vec3,
    /// Second tangent.
    pub y: Vec3,
    /// The normal.
    pub z: Vec3,
}

impl Frame {
    /// The frame around the unit normal `n` (Duff et al. 2017, branchless and continuous away
    /// from `n.z = 0`).
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let x = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let y = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Frame { x, y, z: n }
    }

    /// A local direction (z up) in world space.
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.x * v.x + self.y * v.y + self.z * v.z
    }

    /// A world direction in local coordinates.
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.x), v.dot(self.y), v.dot(self.z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_for_many_normals() {
        for k in 0..1000 {
            let t = k as f32 * 0.7;
            let n = Vec3::new(
                t.sin() * (t * 0.3).cos(),
                (t * 1.3).cos(),
                (t * 0.37).sin() - 0.5,
            )
            .normalize();
            let f = Frame::from_normal(n);
            for (a, b) in [(f.x, f.y), (f.x, f.z), (f.y, f.z)] {
                assert!(a.dot(b).abs() < 1e-5, "not orthogonal for {n}");
            }
            for v in [f.x, f.y, f.z] {
                assert!((v.length() - 1.0).abs() < 1e-5);
            }
            assert!(f.x.cross(f.y).dot(f.z) > 0.99, "left-handed for {n}");
            let v = Vec3::new(0.3, -0.4, 0.866);
            assert!((f.to_local(f.to_world(v)) - v).length() < 1e-5);
        }
    }
}
