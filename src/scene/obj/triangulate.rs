//! Polygon triangulation: a fan for convex polygons (the triangles OBJ readers have always
//! made of them), ear clipping in the polygon's best-fit plane (Newell's normal) for the rest,
//! so that concave polygons and polygons with a bridge edge (a ring cut open by a slit) keep
//! their holes open. Every polygon of n corners gives n − 2 triangles in its own winding;
//! those of zero area are skipped later by the mesh, as degenerate.

use glam::{DVec2, DVec3, Vec3};

/// Point-in-triangle tests one file may spend on ear clipping: about a second of work. A
/// polygon that would take more (tens of thousands of reflex corners) is refused rather than
/// left to run for minutes.
pub(in crate::scene) const EAR_TEST_BUDGET: u64 = 300_000_000;

/// The polygon needs more ear tests than the budget has left.
#[derive(Debug, PartialEq, Eq)]
pub(in crate::scene) struct TooComplex;

/// Appends the triangles of the polygon `points` to `out`, as corner-index triples: the fan
/// `(0, k, k + 1)` where the polygon is convex (or flat: no plane), else ear clipping.
pub(in crate::scene) fn triangulate(
    points: &[Vec3],
    budget: &mut u64,
    out: &mut Vec<[usize; 3]>,
) -> Result<(), TooComplex> {
    let n = points.len();
    if n < 3 {
        return Ok(());
    }
    let fan = |out: &mut Vec<[usize; 3]>| out.extend((1..n - 1).map(|k| [0, k, k + 1]));
    if n == 3 {
        fan(out);
        return Ok(());
    }
    let Some(q) = project(points) else {
        fan(out);
        return Ok(());
    };
    if is_convex(&q) {
        fan(out);
        return Ok(());
    }
    EarClipper::new(&q, budget).run(out)
}

/// The corners in 2D coordinates of the plane through the first corner perpendicular to
/// Newell's normal, oriented so the polygon winds counter-clockwise; None where the normal
/// vanishes (all corners on a line or a point) or is not finite.
fn project(points: &[Vec3]) -> Option<Vec<DVec2>> {
    let origin = points[0].as_dvec3();
    let rel: Vec<DVec3> = points.iter().map(|p| p.as_dvec3() - origin).collect();
    let mut normal = DVec3::ZERO;
    for (i, a) in rel.iter().enumerate() {
        let b = rel[(i + 1) % rel.len()];
        normal += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    let len = normal.length();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    let normal = normal / len;
    let helper = if normal.x.abs() < 0.6 {
        DVec3::X
    } else {
        DVec3::Y
    };
    let u = normal.cross(helper).normalize();
    let v = normal.cross(u);
    Some(rel.iter().map(|p| DVec2::new(p.dot(u), p.dot(v))).collect())
}

fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// Twice the signed area of the triangle (a, b, c), positive when counter-clockwise.
fn orient(a: DVec2, b: DVec2, c: DVec2) -> f64 {
    cross(b - a, c - b)
}

/// Whether the turn a → b → c is to the left by more than rounding.
fn turns_left(a: DVec2, b: DVec2, c: DVec2) -> bool {
    let (e1, e2) = (b - a, c - b);
    cross(e1, e2) > 1e-12 * e1.length() * e2.length()
}

/// Convex: no corner turns right beyond rounding, none turns back on itself, and the corners
/// go round once (a pentagram turns left at every corner but twice round).
fn is_convex(q: &[DVec2]) -> bool {
    let n = q.len();
    let mut turning = 0.0;
    for i in 0..n {
        let (a, b, c) = (q[(i + n - 1) % n], q[i], q[(i + 1) % n]);
        let (e1, e2) = (b - a, c - b);
        let (l1, l2) = (e1.length(), e2.length());
        if l1 == 0.0 || l2 == 0.0 {
            continue;
        }
        let (s, d) = (cross(e1, e2), e1.dot(e2));
        if s < -1e-9 * l1 * l2 || (s <= 1e-9 * l1 * l2 && d < 0.0) {
            return false;
        }
        if n > 4 {
            turning += s.atan2(d);
        }
    }
    n <= 4 || turning < 3.0 * std::f64::consts::PI
}

/// Ear clipping on a circular list of the corners still in the polygon.
struct EarClipper<'a> {
    q: &'a [DVec2],
    prev: Vec<usize>,
    next: Vec<usize>,
    /// Corners that are not strictly convex: the only ones that can lie in an ear.
    reflex: Vec<usize>,
    budget: &'a mut u64,
}

impl<'a> EarClipper<'a> {
    fn new(q: &'a [DVec2], budget: &'a mut u64) -> Self {
        let n = q.len();
        let prev: Vec<usize> = (0..n).map(|i| (i + n - 1) % n).collect();
        let next: Vec<usize> = (0..n).map(|i| (i + 1) % n).collect();
        let reflex = (0..n)
            .filter(|&i| !turns_left(q[prev[i]], q[i], q[next[i]]))
            .collect();
        EarClipper {
            q,
            prev,
            next,
            reflex,
            budget,
        }
    }

    fn run(mut self, out: &mut Vec<[usize; 3]>) -> Result<(), TooComplex> {
        let mut remaining = self.q.len();
        let mut i = 0;
        let mut misses = 0;
        while remaining > 3 {
            if self.is_ear(i)? {
                i = self.clip(i, out);
                remaining -= 1;
                misses = 0;
                continue;
            }
            i = self.next[i];
            misses += 1;
            if misses >= remaining {
                // No ear in a whole round (a self-touching or self-crossing polygon): clip a
                // corner of zero area, else the first convex one, so that the loop ends.
                let pick = self
                    .find(i, |s, a, b, c| orient(s.q[a], s.q[b], s.q[c]).abs() == 0.0)
                    .or_else(|| self.find(i, |s, a, b, c| turns_left(s.q[a], s.q[b], s.q[c])))
                    .unwrap_or(i);
                i = self.clip(pick, out);
                remaining -= 1;
                misses = 0;
            }
        }
        out.push([self.prev[i], i, self.next[i]]);
        Ok(())
    }

    /// The first corner from `start` round the polygon for which `test(prev, corner, next)`.
    fn find(
        &self,
        start: usize,
        test: impl Fn(&Self, usize, usize, usize) -> bool,
    ) -> Option<usize> {
        let mut i = start;
        loop {
            if test(self, self.prev[i], i, self.next[i]) {
                return Some(i);
            }
            i = self.next[i];
            if i == start {
                return None;
            }
        }
    }

    /// Emits the triangle at corner `b`, takes `b` out of the list and returns its
    /// predecessor (where the search goes on).
    fn clip(&mut self, b: usize, out: &mut Vec<[usize; 3]>) -> usize {
        let (a, c) = (self.prev[b], self.next[b]);
        out.push([a, b, c]);
        self.next[a] = c;
        self.prev[c] = a;
        let q = self.q;
        let (prev, next) = (&self.prev, &self.next);
        for x in [a, c] {
            if !turns_left(q[prev[x]], q[x], q[next[x]]) && !self.reflex.contains(&x) {
                self.reflex.push(x);
            }
        }
        self.reflex
            .retain(|&x| x != b && !turns_left(q[prev[x]], q[x], q[next[x]]));
        a
    }

    /// Whether the corner `b` is an ear: it turns left and no other corner lies in its
    /// triangle (on its edges included), and no corner at the same place as one of the
    /// triangle's has an edge going into it (the two sides of a bridge).
    fn is_ear(&mut self, b: usize) -> Result<bool, TooComplex> {
        let (a, c) = (self.prev[b], self.next[b]);
        let q = self.q;
        let (pa, pb, pc) = (q[a], q[b], q[c]);
        if !turns_left(pa, pb, pc) {
            return Ok(false);
        }
        let cost = self.reflex.len() as u64;
        *self.budget = self.budget.checked_sub(cost).ok_or(TooComplex)?;
        for &p in &self.reflex {
            if p == a || p == b || p == c {
                continue;
            }
            let pp = q[p];
            let corner = [(pa, pb, pc), (pb, pc, pa), (pc, pa, pb)]
                .into_iter()
                .find(|(x, _, _)| *x == pp);
            let blocked = match corner {
                // The triangle's angle at x goes from towards y to towards z (counter-
                // clockwise); an edge of p pointing strictly inside it enters the triangle.
                Some((x, y, z)) => [q[self.prev[p]], q[self.next[p]]].into_iter().any(|w| {
                    let d = w - x;
                    cross(y - x, d) > 0.0 && cross(d, z - x) > 0.0
                }),
                None => {
                    orient(pa, pb, pp) >= 0.0
                        && orient(pb, pc, pp) >= 0.0
                        && orient(pc, pa, pp) >= 0.0
                }
            };
            if blocked {
                return Ok(false);
            }
        }
        Ok(true)
    }
}

#[cfg(test)]
#[path = "triangulate_tests.rs"]
mod tests;
