//! Where a node splits: the cheapest SAH plane among binned candidates (large nodes) or
//! among all centroid orders (small nodes), and the in-place partition that applies it.

use glam::Vec3A;

use super::boxes::{Bounds, Prim};

/// Bins per axis for nodes of more than [`SWEEP_MAX`] primitives.
const BINS: usize = 32;
/// Nodes of at most this many primitives are split exactly: sorted by centroid on each axis,
/// every position in each order is a candidate.
const SWEEP_MAX: usize = 32;
/// From this depth on, large nodes split at their median on the widest centroid axis, so no
/// input makes the tree (or the recursion) deeper than about `MAX_SAH_DEPTH + 64`.
const MAX_SAH_DEPTH: usize = 96;

/// A split node: the right part starts at `mid`; `cost` is the SAH of the two parts (each
/// part's half area times its count); `kids` are each part's box and doubled-centroid box.
pub(super) struct Split {
    pub(super) mid: usize,
    pub(super) cost: f64,
    pub(super) kids: [(Bounds, Bounds); 2],
}

/// Splits `prims` (at least two; `ids` alike) in place, whose doubled centroids' box is
/// `centres`, at `depth`.
pub(super) fn split(prims: &mut [Prim], ids: &mut [u32], centres: Bounds, depth: usize) -> Split {
    debug_assert!(prims.len() >= 2, "a split needs two primitives");
    if prims.len() <= SWEEP_MAX {
        return sweep(prims, ids);
    }
    if depth < MAX_SAH_DEPTH
        && let Some(s) = binned(prims, ids, centres)
    {
        return s;
    }
    median(prims, ids, centres)
}

/// The box and doubled-centroid box of `prims`.
fn bounds_of(prims: &[Prim]) -> (Bounds, Bounds) {
    let (mut b, mut c) = (Bounds::EMPTY, Bounds::EMPTY);
    for p in prims {
        b.grow(p);
        c.grow_point(p.centre2());
    }
    (b, c)
}

/// `prims` split at `mid`, with the parts' boxes and SAH.
fn made(prims: &[Prim], mid: usize) -> Split {
    let kids = [bounds_of(&prims[..mid]), bounds_of(&prims[mid..])];
    let cost =
        kids[0].0.half_area() * mid as f64 + kids[1].0.half_area() * (prims.len() - mid) as f64;
    Split { mid, cost, kids }
}

/// The exact SAH split of a small node: on each axis, every cut of the centroid order.
fn sweep(prims: &mut [Prim], ids: &mut [u32]) -> Split {
    let n = prims.len();
    // The first candidate stands until a cheaper one comes (costs may be infinite or NaN
    // where boxes overflow).
    let mut best: Option<(f64, [u64; SWEEP_MAX], usize)> = None;
    for axis in 0..3 {
        // The order-preserving bits of each centroid coordinate, above the primitive's
        // position: sorting these integers sorts by centroid, ties by position.
        let mut order = [u64::MAX; SWEEP_MAX];
        for (i, (o, p)) in order.iter_mut().zip(prims.iter()).enumerate() {
            *o = (u64::from(ordered_bits(p.centre2()[axis])) << 8) | i as u64;
        }
        order[..n].sort_unstable();
        let prim = |k: usize| &prims[(order[k] & 0xff) as usize];
        let mut right = [0.0; SWEEP_MAX];
        let mut acc = Bounds::EMPTY;
        for k in (1..n).rev() {
            acc.grow(prim(k));
            right[k] = acc.half_area() * (n - k) as f64;
        }
        let mut acc = Bounds::EMPTY;
        for (k, right) in right.iter().enumerate().take(n).skip(1) {
            acc.grow(prim(k - 1));
            let cost = acc.half_area() * k as f64 + right;
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, order, k));
            }
        }
    }
    let (_, order, mid) = best.expect("a node of two or more has a cut");
    let mut p = [prims[0]; SWEEP_MAX];
    let mut i = [0; SWEEP_MAX];
    for (k, &o) in order[..n].iter().enumerate() {
        p[k] = prims[(o & 0xff) as usize];
        i[k] = ids[(o & 0xff) as usize];
    }
    prims.copy_from_slice(&p[..n]);
    ids.copy_from_slice(&i[..n]);
    made(prims, mid)
}

/// `x`'s bits, mapped so that unsigned order is `f32::total_cmp`'s order.
fn ordered_bits(x: f32) -> u32 {
    let b = x.to_bits();
    if b >> 31 == 1 { !b } else { b | 1 << 31 }
}

/// One bin: the box of its primitives and their count.
#[derive(Clone, Copy)]
struct Bin {
    bounds: Bounds,
    count: u32,
}

/// Which bin each axis puts a doubled centroid in: the nearest of `BINS` evenly spaced
/// points across `centres`.
struct Binner {
    origin: Vec3A,
    scale: Vec3A,
}

/// Added to a value in `[0, 2^22)`, rounds it to an integer held in the low mantissa bits.
const ROUND: f32 = 12_582_912.0;

impl Binner {
    /// Bins over `centres`; an axis too flat or too wide to slice gets scale 0 (one bin).
    fn new(centres: Bounds) -> Self {
        let extent = centres.hi - centres.lo;
        let scale = Vec3A::from_array(extent.to_array().map(|e| {
            let s = (BINS - 1) as f32 / e;
            if e > 0.0 && s.is_finite() { s } else { 0.0 }
        }));
        Binner {
            origin: centres.lo,
            scale,
        }
    }

    /// The bin on each axis (0 where the arithmetic gives NaN).
    fn bins(&self, p: &Prim) -> [usize; 3] {
        let x = ((p.centre2() - self.origin) * self.scale)
            .max(Vec3A::ZERO)
            .min(Vec3A::splat((BINS - 1) as f32))
            + Vec3A::splat(ROUND);
        x.to_array()
            .map(|r| (r.to_bits() - ROUND.to_bits()) as usize)
    }
}

/// The cheapest of the `BINS - 1` planes per axis, applied; `None` where no plane leaves
/// primitives on both sides.
fn binned(prims: &mut [Prim], ids: &mut [u32], centres: Bounds) -> Option<Split> {
    let binner = Binner::new(centres);
    let empty = Bin {
        bounds: Bounds::EMPTY,
        count: 0,
    };
    let mut bins = [[empty; BINS]; 3];
    for p in prims.iter() {
        for (axis, &b) in binner.bins(p).iter().enumerate() {
            let bin = &mut bins[axis][b];
            bin.bounds.grow(p);
            bin.count += 1;
        }
    }
    let mut best: Option<(f64, usize, usize)> = None;
    for (axis, bins) in bins.iter().enumerate() {
        // right[i]: bins i.. as one part.
        // right[i]: bins i.. as one part (the same as right[i + 1] after an empty bin i).
        let mut right = [f64::INFINITY; BINS];
        let (mut acc, mut n) = (Bounds::EMPTY, 0);
        for i in (1..BINS).rev() {
            if bins[i].count == 0 {
                right[i] = right.get(i + 1).copied().unwrap_or(f64::INFINITY);
                continue;
            }
            acc = acc.union(bins[i].bounds);
            n += bins[i].count;
            right[i] = acc.half_area() * f64::from(n);
        }
        // A plane only needs evaluating after a bin that holds something.
        let (mut acc, mut n) = (Bounds::EMPTY, 0);
        for (i, bin) in bins.iter().enumerate().take(BINS - 1) {
            if bin.count == 0 {
                continue;
            }
            acc = acc.union(bin.bounds);
            n += bin.count;
            let cost = acc.half_area() * f64::from(n) + right[i + 1];
            if cost.is_finite() && best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, i + 1));
            }
        }
    }
    let (cost, axis, bin) = best?;
    let (mid, kids) = partition(prims, ids, |p| binner.bins(p)[axis] < bin);
    (mid > 0 && mid < prims.len()).then_some(Split { mid, cost, kids })
}

/// Moves the primitives for which `left` holds to the front; returns how many there are, and
/// each side's box and doubled-centroid box.
fn partition(
    prims: &mut [Prim],
    ids: &mut [u32],
    left: impl Fn(&Prim) -> bool,
) -> (usize, [(Bounds, Bounds); 2]) {
    let mut kids = [(Bounds::EMPTY, Bounds::EMPTY); 2];
    let (mut i, mut j) = (0, prims.len());
    while i < j {
        let p = prims[i];
        let side = if left(&p) {
            i += 1;
            0
        } else {
            j -= 1;
            prims.swap(i, j);
            ids.swap(i, j);
            1
        };
        kids[side].0.grow(&p);
        kids[side].1.grow_point(p.centre2());
    }
    (i, kids)
}

/// `prims` split at half their count by centroid on the widest axis of `centres` (ties in any
/// order).
fn median(prims: &mut [Prim], ids: &mut [u32], centres: Bounds) -> Split {
    let axis = (centres.hi - centres.lo).max_position();
    let mid = prims.len() / 2;
    let mut order: Vec<u32> = (0..prims.len() as u32).collect();
    order.select_nth_unstable_by(mid, |&a, &b| {
        let (a, b) = (prims[a as usize], prims[b as usize]);
        a.centre2()[axis].total_cmp(&b.centre2()[axis])
    });
    let (p, i): (Vec<Prim>, Vec<u32>) = order
        .iter()
        .map(|&k| (prims[k as usize], ids[k as usize]))
        .unzip();
    prims.copy_from_slice(&p);
    ids.copy_from_slice(&i);
    made(prims, mid)
}
