//! The boxes the SAH builder partitions: a primitive's ([`Prim`]) and a node's, grown
//! primitive by primitive ([`Bounds`]).

use glam::Vec3A;
use obvhs::aabb::Aabb;

/// A primitive's box, as the builder partitions it (its id travels in a parallel array).
#[derive(Clone, Copy, Debug)]
pub(in crate::backend::obvhs) struct Prim {
    pub(super) lo: Vec3A,
    pub(super) hi: Vec3A,
}

impl Prim {
    /// The box of a triangle with corners `v`.
    pub(in crate::backend::obvhs) fn triangle(v: [Vec3A; 3]) -> Self {
        Prim {
            lo: v[0].min(v[1]).min(v[2]),
            hi: v[0].max(v[1]).max(v[2]),
        }
    }

    /// Twice the centroid (the builder sorts and bins `lo + hi`, which needs no scaling).
    pub(super) fn centre2(&self) -> Vec3A {
        self.lo + self.hi
    }
}

/// A box grown primitive by primitive, empty to start.
#[derive(Clone, Copy, Debug)]
pub(super) struct Bounds {
    pub(super) lo: Vec3A,
    pub(super) hi: Vec3A,
}

impl Bounds {
    pub(super) const EMPTY: Bounds = Bounds {
        lo: Vec3A::splat(f32::INFINITY),
        hi: Vec3A::splat(f32::NEG_INFINITY),
    };

    pub(super) fn grow(&mut self, p: &Prim) {
        self.lo = self.lo.min(p.lo);
        self.hi = self.hi.max(p.hi);
    }

    pub(super) fn grow_point(&mut self, v: Vec3A) {
        self.lo = self.lo.min(v);
        self.hi = self.hi.max(v);
    }

    pub(super) fn union(self, other: Bounds) -> Bounds {
        Bounds {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// Half the surface area (0 for an empty box; infinite where a box beyond about 1e19
    /// overflows, which the split search treats as no better than any other).
    pub(super) fn half_area(&self) -> f64 {
        let d = (self.hi - self.lo).max(Vec3A::ZERO);
        f64::from(d.x * d.y + d.y * d.z + d.z * d.x)
    }

    pub(super) fn aabb(&self) -> Aabb {
        Aabb::new(self.lo, self.hi)
    }
}
