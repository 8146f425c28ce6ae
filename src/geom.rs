//! Rays, orthonormal frames and the one rule for spawning rays off a surface.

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

/// Rays as structure of arrays, every one starting at `t = 0`: what the estimator fills and
/// backends trace in batches (Embree's packets are structures of arrays, so each packet lane
/// set is a plain copy).
#[derive(Clone, Debug, Default)]
pub struct RayStream {
    /// Origins, per axis.
    pub ox: Vec<f32>,
    /// See `ox`.
    pub oy: Vec<f32>,
    /// See `ox`.
    pub oz: Vec<f32>,
    /// Unit directions, per axis.
    pub dx: Vec<f32>,
    /// See `dx`.
    pub dy: Vec<f32>,
    /// See `dx`.
    pub dz: Vec<f32>,
    /// Farthest accepted hit distances.
    pub t_max: Vec<f32>,
}

impl RayStream {
    /// Rays held.
    pub fn len(&self) -> usize {
        self.t_max.len()
    }

    /// Whether no ray is held.
    pub fn is_empty(&self) -> bool {
        self.t_max.is_empty()
    }

    /// Removes every ray, keeping the capacity.
    pub fn clear(&mut self) {
        for v in self.columns_mut() {
            v.clear();
        }
    }

    /// Appends `ray`, whose `t_min` must be 0.
    pub fn push(&mut self, ray: &Ray) {
        debug_assert_eq!(ray.t_min, 0.0, "stream rays start at t = 0");
        let values = [
            ray.origin.x,
            ray.origin.y,
            ray.origin.z,
            ray.dir.x,
            ray.dir.y,
            ray.dir.z,
            ray.t_max,
        ];
        for (v, x) in self.columns_mut().into_iter().zip(values) {
            v.push(x);
        }
    }

    /// Makes the stream hold `n` rays, keeping the values of the first ones; new rays are all
    /// zero until written.
    pub fn resize(&mut self, n: usize) {
        for v in self.columns_mut() {
            v.resize(n, 0.0);
        }
    }

    /// The rays `order[0]`, `order[1]`, … of `from`, replacing this stream's contents.
    pub fn gather(&mut self, from: RaySlice<'_>, order: &[u32]) {
        let src = from.columns();
        for (dst, src) in self.columns_mut().into_iter().zip(src) {
            dst.clear();
            dst.extend(order.iter().map(|&i| src[i as usize]));
        }
    }

    /// A view of all the rays.
    pub fn as_slice(&self) -> RaySlice<'_> {
        RaySlice {
            ox: &self.ox,
            oy: &self.oy,
            oz: &self.oz,
            dx: &self.dx,
            dy: &self.dy,
            dz: &self.dz,
            t_max: &self.t_max,
        }
    }

    fn columns_mut(&mut self) -> [&mut Vec<f32>; 7] {
        [
            &mut self.ox,
            &mut self.oy,
            &mut self.oz,
            &mut self.dx,
            &mut self.dy,
            &mut self.dz,
            &mut self.t_max,
        ]
    }
}

impl FromIterator<Ray> for RayStream {
    fn from_iter<I: IntoIterator<Item = Ray>>(iter: I) -> Self {
        let mut s = RayStream::default();
        for r in iter {
            s.push(&r);
        }
        s
    }
}

/// A borrowed run of a [`RayStream`]'s rays (all columns the same length).
#[derive(Clone, Copy, Debug)]
pub struct RaySlice<'a> {
    /// Origins, per axis.
    pub ox: &'a [f32],
    /// See `ox`.
    pub oy: &'a [f32],
    /// See `ox`.
    pub oz: &'a [f32],
    /// Unit directions, per axis.
    pub dx: &'a [f32],
    /// See `dx`.
    pub dy: &'a [f32],
    /// See `dx`.
    pub dz: &'a [f32],
    /// Farthest accepted hit distances.
    pub t_max: &'a [f32],
}

impl<'a> RaySlice<'a> {
    /// Rays in the run.
    pub fn len(&self) -> usize {
        self.t_max.len()
    }

    /// Whether the run is empty.
    pub fn is_empty(&self) -> bool {
        self.t_max.is_empty()
    }

    /// Ray `i`.
    #[inline]
    pub fn ray(&self, i: usize) -> Ray {
        Ray::new(
            Vec3::new(self.ox[i], self.oy[i], self.oz[i]),
            Vec3::new(self.dx[i], self.dy[i], self.dz[i]),
            self.t_max[i],
        )
    }

    /// Rays `range`.
    #[inline]
    pub fn sub(&self, range: std::ops::Range<usize>) -> RaySlice<'a> {
        RaySlice {
            ox: &self.ox[range.clone()],
            oy: &self.oy[range.clone()],
            oz: &self.oz[range.clone()],
            dx: &self.dx[range.clone()],
            dy: &self.dy[range.clone()],
            dz: &self.dz[range.clone()],
            t_max: &self.t_max[range],
        }
    }

    /// Consecutive runs of `n` rays (the last may be shorter).
    pub fn chunks(self, n: usize) -> impl Iterator<Item = RaySlice<'a>> {
        assert!(n > 0, "chunk size must be positive");
        (0..self.len())
            .step_by(n)
            .map(move |s| self.sub(s..(s + n).min(self.len())))
    }

    /// The rays, one by one.
    pub fn iter(self) -> impl ExactSizeIterator<Item = Ray> + 'a {
        (0..self.len()).map(move |i| self.ray(i))
    }

    fn columns(&self) -> [&'a [f32]; 7] {
        [
            self.ox, self.oy, self.oz, self.dx, self.dy, self.dz, self.t_max,
        ]
    }
}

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

/// Relative size of the spawn offset: 2^-16 ≈ 1.5e-5 of the coordinate magnitude, about 128 f32
/// ulps, well above the rounding error of a point on a triangle and of Embree's and obvhs's
/// intersection tests, and far below any feature a scene models (at unit scale a wall 1e-3 away
/// is 65 offsets away).
pub const SPAWN_OFFSET_REL: f32 = 1.0 / 65536.0;

/// The one ray-offset rule, shared by every backend and driver: the origin of a ray leaving the
/// surface point `p` with unit normal `n` (the side the ray leaves on) is `p` moved along `n` by
/// [`SPAWN_OFFSET_REL`] times the magnitude of `p`'s coordinates. `scene_floor` is the smallest
/// magnitude to use (a small fraction of the scene's coordinate magnitude), so that points near
/// the origin are still offset by more than the rounding error of the triangles around them.
/// Because the offset is relative, scaling a scene by any power of two moves every origin by
/// exactly the same fraction.
pub fn spawn_origin(p: Vec3, n: Vec3, scene_floor: f32) -> Vec3 {
    let magnitude = p.abs().max_element().max(scene_floor);
    p + n * (SPAWN_OFFSET_REL * magnitude)
}

/// Axis-aligned bounds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Bounds {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Bounds {
    /// Empty bounds (min = +∞, max = -∞).
    pub const EMPTY: Bounds = Bounds {
        min: Vec3::INFINITY,
        max: Vec3::NEG_INFINITY,
    };

    /// These bounds grown to contain `p`.
    pub fn union_point(self, p: Vec3) -> Bounds {
        Bounds {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// Length of the diagonal.
    pub fn diagonal(&self) -> f32 {
        (self.max - self.min).length()
    }

    /// The centre.
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }

    /// Largest absolute coordinate of any corner.
    pub fn magnitude(&self) -> f32 {
        self.min.abs().max(self.max.abs()).max_element()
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

    #[test]
    fn spawn_offset_scales_with_coordinates() {
        let n = Vec3::Z;
        let near = spawn_origin(Vec3::new(1.0, 0.0, 0.0), n, 0.0);
        let far = spawn_origin(Vec3::new(1024.0, 0.0, 0.0), n, 0.0);
        assert_eq!(far.z, near.z * 1024.0);
        let floored = spawn_origin(Vec3::ZERO, n, 2.0);
        assert_eq!(floored.z, 2.0 * SPAWN_OFFSET_REL);
    }
}
