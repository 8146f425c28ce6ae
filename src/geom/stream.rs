//! Rays as structure of arrays, and borrowed runs of them.

use glam::Vec3;

use super::Ray;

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
    #[inline(always)]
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
