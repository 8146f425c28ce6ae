//! Contacts: the surfaces a point lies on besides its own, and where its rays start so that they
//! see them.
//!
//! A point where one object rests on another (a block's bottom edge on the floor) lies on two
//! surfaces at once. Offsetting its rays along its own normal alone leaves their origin on the
//! other surface's plane, where a ray's hit at distance zero is decided by rounding: fast
//! traversal lets the rays into the floor through (the point reads open), robust traversal
//! stops every ray at the floor, upwards ones too (it reads black). The right value is the
//! limit approached from the free side, which for a wall's foot with nothing else near is
//! exactly 1/2.
//!
//! **The rule.** The candidates of a point `p` are the triangles within the spawn offset `ε`
//! ([`SpawnRule::offset`]) of `p`. Its own surface ([`OwnSurface`]) is never a contact. A
//! *contact* is a candidate whose plane makes at least [`CONTACT_MIN_ANGLE_DEG`] degrees with
//! the plane of the point's leave direction (nearly coplanar neighbours are the same surface
//! continuing). At a point with contacts, `ε` is at least the offset of a point with 1/16 of
//! the largest coordinate of its own and contact triangles
//! ([`CONTACT_OFFSET_VERTEX_FRACTION`]: their tests round relative to their coordinates, which
//! near the coordinate origin are much larger than the point's), and the candidates are those
//! within it. The origin from [`SpawnRule::origin`] is then moved, within the plane of the
//! leave direction (so its height over its own surface stays `ε`), until it lies at least `ε`
//! in front of every contact's plane where it was closer than `ε/2`. "In front" is the side the
//! contact's winding faces, unless every own triangle lies wholly behind the contact or in its
//! plane facing its way, at least one behind (a floor wound downwards under a block, with or
//! without a bottom face in the floor's plane; a double-sided floor's downward copy): then
//! behind. Everything else is traced as before, so the rays of a contact point start in free
//! space, `ε` away from every surface through `p`, and fast and robust traversal, Embree and
//! obvhs, agree.
//!
//! The index is a bounding-box tree over the triangles (`tree.rs`), queried with boxes of size
//! `2ε`. Contacts are applied in triangle order, so the result never depends on the tree.
mod tree;

use glam::{DVec3, Vec3};

use super::TriangleMesh;
use crate::geom::spawn::{OwnSurface, SPAWN_OFFSET_REL, SpawnRule};
use tree::Tree;

/// Least angle, in degrees, between a contact's plane and the plane of a point's leave
/// direction: surfaces closer to parallel continue the point's own.
pub const CONTACT_MIN_ANGLE_DEG: f64 = 30.0;

/// At a contact the spawn offset is at least [`SPAWN_OFFSET_REL`] times this fraction of the
/// largest coordinate magnitude of the point's own and contact triangles: 2^-20 of it, 16 f32
/// ulps at that magnitude. Both backends' triangle tests round relative to the triangles'
/// coordinates, not the point's, so near the coordinate origin, where the offset follows the
/// point's small coordinates (or the scene's floor), an origin ε from a big wall and floor
/// lies within their rounding. Only points closer to the origin than 1/16 of their triangles'
/// coordinates are affected.
pub const CONTACT_OFFSET_VERTEX_FRACTION: f32 = 1.0 / 16.0;

/// How much less aligned than the best candidate a triangle through a [`OwnSurface::Nearest`]
/// point may be and still count as its own (as a cosine): coplanar neighbours of the best.
const NEAREST_OWN_SLACK: f64 = 1e-3;
/// The contact index of a mesh ([`TriangleMesh::contacts`]): finds the triangles near a point
/// and moves ray origins off the surfaces a point is in contact with (see the module docs).
/// Its queries take the mesh it was built over.
#[derive(Clone, Debug)]
pub struct ContactIndex {
    tree: Tree,
}

impl ContactIndex {
    /// The index of `mesh`'s triangles.
    pub fn new(mesh: &TriangleMesh) -> ContactIndex {
        ContactIndex {
            tree: Tree::new(mesh),
        }
    }

    /// The most references the index of a mesh of `triangles` triangles holds (each a
    /// triangle or a piece of a big one, see the tree's docs): what its memory is bounded by.
    pub fn max_references(triangles: usize) -> usize {
        tree::max_references(triangles)
    }

    /// Bytes the index holds.
    pub fn memory_bytes(&self) -> usize {
        self.tree.memory_bytes()
    }

    /// Appends to `out` every triangle of `mesh` (the mesh the index was built over) within `r`
    /// of `p`, in no particular order; a big triangle may appear more than once.
    pub fn near(&self, mesh: &TriangleMesh, p: Vec3, r: f32, out: &mut Vec<u32>) {
        self.tree.near(mesh, p, r, out);
    }

    /// The origin of rays leaving `p` along the unit `leave_dir`, `own` being the point's own
    /// surface on `mesh` (the mesh the index was built over): [`SpawnRule::origin`], moved off
    /// the point's contacts (see the module docs). `scratch` is reused between calls.
    pub fn origin(
        &self,
        mesh: &TriangleMesh,
        spawn: SpawnRule,
        p: Vec3,
        leave_dir: Vec3,
        own: OwnSurface,
        scratch: &mut Vec<u32>,
    ) -> Vec3 {
        let leave = leave_dir.as_dvec3();
        let align = |t: u32| mesh.face_normal(t).as_dvec3().dot(leave).abs();
        // The triangles within `r` of `p`, once each, into `scratch`; and the best alignment
        // among them.
        let query = |r: f32, scratch: &mut Vec<u32>| {
            scratch.clear();
            self.near(mesh, p, r, scratch);
            scratch.sort_unstable();
            scratch.dedup();
            scratch.iter().map(|&t| align(t)).fold(0.0, f64::max)
        };
        let key = p + Vec3::ZERO;
        let is_own = |t: u32, best: f64| match own {
            OwnSurface::Triangle(o) => t == o,
            OwnSurface::Corners => mesh.triangle(t).iter().any(|&v| v + Vec3::ZERO == key),
            OwnSurface::Nearest => align(t) >= best - NEAREST_OWN_SLACK,
        };
        let max_cos = CONTACT_MIN_ANGLE_DEG.to_radians().cos();
        let is_contact = |t: u32, best: f64| !is_own(t, best) && align(t) <= max_cos;
        let mut eps = spawn.offset(p);
        let mut best = query(eps, scratch);
        if !scratch.iter().any(|&t| is_contact(t, best)) {
            return spawn.origin(p, leave_dir);
        }
        // The triangles' own coordinates bound the offset from below (see
        // `CONTACT_OFFSET_VERTEX_FRACTION`); where they raise it, the candidates are those
        // within the raised offset.
        let coords = scratch
            .iter()
            .filter(|&&t| is_own(t, best) || is_contact(t, best))
            .flat_map(|&t| mesh.triangle(t))
            .fold(0.0f32, |m, v| m.max(v.abs().max_element()));
        let raised = SPAWN_OFFSET_REL * (coords * CONTACT_OFFSET_VERTEX_FRACTION);
        let base = if raised > eps {
            eps = raised;
            best = query(eps, scratch);
            p + leave_dir * eps
        } else {
            spawn.origin(p, leave_dir)
        };
        let is_own = |t: u32| is_own(t, best);
        let is_contact = |t: u32| is_contact(t, best);
        let eps = f64::from(eps);
        let mut o = base.as_dvec3();
        // Two passes: a later contact's move may bring the origin back near an earlier one's
        // plane (a block pushed into a room's corner touches floor and wall).
        for _ in 0..2 {
            for &t in scratch.iter().filter(|&&t| is_contact(t)) {
                let a = mesh.vertex(mesh.indices()[t as usize][0]).as_dvec3();
                let mut g = mesh.face_normal(t).as_dvec3();
                let height = |v: DVec3| (v - a).dot(g);
                // Where an own triangle lies: wholly behind the contact (`Some(true)`), in its
                // plane facing its way (`Some(false)`), or elsewhere.
                let side = |s: u32| {
                    let [a, b, c] = mesh.triangle(s).map(Vec3::as_dvec3);
                    let h = [a, b, c].map(height);
                    if h.iter().all(|&h| h < eps) && height((a + b + c) / 3.0) < -eps {
                        Some(true)
                    } else if h.iter().all(|&h| h.abs() < eps)
                        && mesh.face_normal(s).as_dvec3().dot(g) > 0.0
                    {
                        Some(false)
                    } else {
                        None
                    }
                };
                let mut owns = scratch.iter().filter(|&&s| is_own(s));
                if owns.try_fold(false, |behind, &s| side(s).map(|b| behind | b)) == Some(true) {
                    g = -g;
                }
                let h = (o - a).dot(g);
                if h >= 0.5 * eps {
                    continue;
                }
                let u = (g - leave * g.dot(leave)).normalize();
                o += u * ((eps - h) / u.dot(g));
            }
        }
        o.as_vec3()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A floor quad (y = 0, facing up, 4 × 4 around the origin) and a wall quad (x = 0.5,
    /// facing +x, standing on the floor), sharing no vertices; the floor's winding reversed
    /// where asked.
    fn wall_on_floor(reversed_floor: bool) -> TriangleMesh {
        let v = vec![
            Vec3::new(-2.0, 0.0, -2.0),
            Vec3::new(-2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, 2.0),
            Vec3::new(2.0, 0.0, -2.0),
            Vec3::new(0.5, 0.0, -1.0),
            Vec3::new(0.5, 0.0, 1.0),
            Vec3::new(0.5, 1.0, 1.0),
            Vec3::new(0.5, 1.0, -1.0),
        ];
        let mut floor = vec![[0, 1, 2], [0, 2, 3]];
        if reversed_floor {
            floor = vec![[0, 2, 1], [0, 3, 2]];
        }
        let mut t = floor;
        t.extend([[4, 7, 6], [4, 6, 5]]);
        TriangleMesh::new(v, t, None)
    }

    #[test]
    fn a_wall_foot_leaves_from_above_the_floor_and_in_front_of_the_wall() {
        let spawn = SpawnRule::with_floor(1.0);
        let p = Vec3::new(0.5, 0.0, 0.25);
        let eps = spawn.offset(p);
        let mut scratch = Vec::new();
        for reversed in [false, true] {
            let mesh = wall_on_floor(reversed);
            let index = ContactIndex::new(&mesh);
            for own in [OwnSurface::Nearest, OwnSurface::Triangle(3)] {
                let o = index.origin(&mesh, spawn, p, Vec3::X, own, &mut scratch);
                // In front of the wall by the offset, as without contacts; above the floor by
                // it, whichever way the floor is wound (the wall lies wholly above it).
                assert_eq!(o.x, spawn.origin(p, Vec3::X).x, "{own:?}");
                assert!((o.y - eps).abs() < 1e-3 * eps, "{reversed} {own:?}: {o}");
                assert_eq!(o.z, p.z);
            }
        }
    }

    #[test]
    fn own_and_coplanar_surfaces_do_not_move_an_origin() {
        let spawn = SpawnRule::with_floor(1.0);
        let mesh = wall_on_floor(false);
        let index = ContactIndex::new(&mesh);
        let mut scratch = Vec::new();
        // On the floor at the foot of the wall, facing up: the origin lies on the wall's plane,
        // so it moves in front of the wall (+x), staying at the offset above the floor.
        let p = Vec3::new(0.5, 0.0, 0.25);
        let o = index.origin(&mesh, spawn, p, Vec3::Y, OwnSurface::Nearest, &mut scratch);
        assert!(
            (o.x - 0.5 - spawn.offset(p)).abs() < 1e-3 * spawn.offset(p),
            "{o}"
        );
        assert_eq!(o.y, spawn.origin(p, Vec3::Y).y);
        // On the floor's diagonal edge (two coplanar own triangles) and far from the wall:
        // nothing moves, to the bit.
        let q = Vec3::new(-1.0, 0.0, -1.0);
        for own in [OwnSurface::Nearest, OwnSurface::Triangle(0)] {
            let o = index.origin(&mesh, spawn, q, Vec3::Y, own, &mut scratch);
            assert_eq!(o, spawn.origin(q, Vec3::Y), "{own:?}");
        }
        // A point in the air: no candidates.
        let a = Vec3::new(0.0, 0.5, 0.0);
        let o = index.origin(&mesh, spawn, a, Vec3::Y, OwnSurface::Nearest, &mut scratch);
        assert_eq!(o, spawn.origin(a, Vec3::Y));
    }

    #[test]
    fn a_floor_wound_down_turns_to_the_side_a_block_on_it_leaves_free() {
        // The wall's bottom corner with a bottom face (facing down, in the floor's plane) at
        // it, as a block standing on the floor has: the wall lies wholly behind a downward
        // floor and the bottom face in its plane facing its way, so the floor's free side is
        // above it whichever way it is wound.
        let spawn = SpawnRule::with_floor(1.0);
        let p = Vec3::new(0.5, 0.0, -1.0);
        let eps = spawn.offset(p);
        let mut scratch = Vec::new();
        for reversed in [false, true] {
            let base = wall_on_floor(reversed);
            let mut v: Vec<Vec3> = (0..base.num_vertices() as u32)
                .map(|i| base.vertex(i))
                .collect();
            v.push(Vec3::new(-0.5, 0.0, -1.0));
            let mut t = base.indices().to_vec();
            t.push([4, 5, 8]);
            let mesh = TriangleMesh::new(v, t, None);
            assert_eq!(mesh.face_normal(4), Vec3::NEG_Y);
            let index = ContactIndex::new(&mesh);
            let o = index.origin(&mesh, spawn, p, Vec3::X, OwnSurface::Corners, &mut scratch);
            assert!((o.y - eps).abs() < 1e-3 * eps, "{reversed}: {o}");
        }
    }

    #[test]
    fn a_vertex_owns_every_triangle_at_its_position() {
        // The wall's bottom corner (0.5, 0, -1) as a per-vertex bake sees it: both wall
        // triangles are its own; the floor is a contact.
        let spawn = SpawnRule::with_floor(1.0);
        let mesh = wall_on_floor(false);
        let index = ContactIndex::new(&mesh);
        let p = Vec3::new(0.5, 0.0, -1.0);
        let mut scratch = Vec::new();
        let o = index.origin(&mesh, spawn, p, Vec3::X, OwnSurface::Corners, &mut scratch);
        assert!(
            (o.y - spawn.offset(p)).abs() < 1e-3 * spawn.offset(p),
            "{o}"
        );
        assert!(o.x > 0.5);
    }
}
