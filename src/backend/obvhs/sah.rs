//! A top-down SAH builder of obvhs's binary [`Bvh2`] over primitive boxes. Each node splits
//! its primitives by centroid where the surface area heuristic is lowest: among `BINS - 1`
//! planes per axis for large nodes, exactly (sorted on each axis) for small ones. A node of
//! at most [`MAX_LEAF`] primitives (one packet of the 8-wide BVH) stays a leaf unless its
//! split, with [`TRAVERSAL_COST`] primitive tests for the extra node, is cheaper. Larger nodes
//! always split. The subtrees above [`TASK_MIN`] primitives are built in parallel with
//! `rayon::join`.
//!
//! The layout is obvhs's: node 0 is the root, an inner node's children are the pair
//! `first_index` (odd) and `first_index + 1`, a leaf names `prim_count` entries of
//! `primitive_indices` from `first_index`, and every primitive is in exactly one leaf. The
//! nodes are stored level by level, largest first, which is where obvhs's reinsertion looks
//! for its candidates.

mod boxes;
mod split;

use obvhs::aabb::Aabb;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::{Bvh2, DEFAULT_MAX_STACK_DEPTH};

use self::boxes::Bounds;
pub(super) use self::boxes::Prim;
use self::split::{Split, split};

/// Nodes of at most this many primitives may be leaves (one packet of the 8-wide BVH).
pub(super) const MAX_LEAF: usize = 8;
/// The cost of visiting a node, in primitive tests, against which a small node's split is
/// weighed.
const TRAVERSAL_COST: f64 = 3.0;
/// Subtrees of more primitives than this are split into two parallel tasks.
const TASK_MIN: usize = 16 * 1024;

/// A node's primitives, where they start in the final order, their box and the box of their
/// doubled centroids.
struct Part<'a> {
    prims: &'a mut [Prim],
    ids: &'a mut [u32],
    offset: usize,
    bounds: Bounds,
    centres: Bounds,
}

impl<'a> Part<'a> {
    /// The two parts `split` leaves.
    fn children(self, s: Split) -> [Part<'a>; 2] {
        let (lp, rp) = self.prims.split_at_mut(s.mid);
        let (li, ri) = self.ids.split_at_mut(s.mid);
        let [(lb, lc), (rb, rc)] = s.kids;
        [
            Part {
                prims: lp,
                ids: li,
                offset: self.offset,
                bounds: lb,
                centres: lc,
            },
            Part {
                prims: rp,
                ids: ri,
                offset: self.offset + s.mid,
                bounds: rb,
                centres: rc,
            },
        ]
    }

    /// The leaf over these primitives.
    fn leaf(&self) -> Bvh2Node {
        Bvh2Node::new(
            self.bounds.aabb(),
            self.prims.len() as u32,
            self.offset as u32,
        )
    }
}

/// Builds the tree over `prims`, whose ids (the values `primitive_indices` will hold) are `ids`,
/// on the current rayon pool.
pub(super) fn build(mut prims: Vec<Prim>, mut ids: Vec<u32>) -> Bvh2 {
    assert_eq!(prims.len(), ids.len(), "one id per primitive");
    if prims.is_empty() {
        return Bvh2::default();
    }
    let (mut bounds, mut centres) = (Bounds::EMPTY, Bounds::EMPTY);
    for p in &prims {
        bounds.grow(p);
        centres.grow_point(p.centre2());
    }
    let root = Part {
        prims: &mut prims,
        ids: &mut ids,
        offset: 0,
        bounds,
        centres,
    };
    let (nodes, depth) = subtree(root, 0).flatten();
    Bvh2 {
        nodes,
        primitive_indices: ids,
        max_depth: depth.max(DEFAULT_MAX_STACK_DEPTH),
        ..Bvh2::default()
    }
}

/// The part of the tree above the parallel tasks, and the tasks' own trees.
enum Top {
    /// A split: the node's box and its two children.
    Inner(Aabb, Box<[Top; 2]>),
    /// A subtree built by one task in its own node array (its root at 0, its pairs from 1).
    Task(Vec<Bvh2Node>),
}

/// A node waiting to be written level by level.
#[derive(Clone, Copy)]
enum Source<'a> {
    /// A node of the top part (a task's root where it is a task).
    Top(&'a Top),
    /// Node `i` of a task's array.
    Task(&'a [Bvh2Node], usize),
}

impl Top {
    /// The whole tree in one node array, level by level, and its depth.
    fn flatten(&self) -> (Vec<Bvh2Node>, usize) {
        // Node i of the output comes from queue[i]: each node's children are queued, as a
        // pair, where the queue ends when it is written, so pairs start at odd indices.
        let mut queue = vec![(Source::Top(self), 0)];
        let mut out = Vec::new();
        let mut next = 0;
        while let Some(&(source, depth)) = queue.get(next) {
            let first = queue.len() as u32;
            let (node, kids) = match source {
                Source::Top(Top::Inner(aabb, kids)) => (
                    Bvh2Node::new(*aabb, 0, first),
                    Some([Source::Top(&kids[0]), Source::Top(&kids[1])]),
                ),
                Source::Top(Top::Task(nodes)) => task_node(nodes, 0, first),
                Source::Task(nodes, i) => task_node(nodes, i, first),
            };
            out.push(node);
            if let Some(kids) = kids {
                queue.extend(kids.map(|k| (k, depth + 1)));
            }
            next += 1;
        }
        let depth = queue.last().map_or(0, |&(_, d)| d);
        (out, depth)
    }
}

/// Node `i` of a task's array, its children renumbered to start at `first`, and its children.
fn task_node(nodes: &[Bvh2Node], i: usize, first: u32) -> (Bvh2Node, Option<[Source<'_>; 2]>) {
    let n = nodes[i];
    if n.is_leaf() {
        return (n, None);
    }
    let f = n.first_index as usize;
    (
        Bvh2Node::new(*n.aabb(), 0, first),
        Some([Source::Task(nodes, f), Source::Task(nodes, f + 1)]),
    )
}

/// The tree over `part`, at `depth`.
fn subtree(part: Part<'_>, depth: usize) -> Top {
    if part.prims.len() <= TASK_MIN {
        let mut nodes = vec![Bvh2Node::default()];
        serial(part, depth, 0, &mut nodes);
        return Top::Task(nodes);
    }
    let s = split(part.prims, part.ids, part.centres, depth);
    let aabb = part.bounds.aabb();
    let [left, right] = part.children(s);
    let (left, right) = rayon::join(|| subtree(left, depth + 1), || subtree(right, depth + 1));
    Top::Inner(aabb, Box::new([left, right]))
}

/// Builds the tree over `part` into `nodes`, its root at `nodes[slot]`, on one thread.
fn serial(part: Part<'_>, depth: usize, slot: usize, nodes: &mut Vec<Bvh2Node>) {
    let n = part.prims.len();
    if n <= 1 {
        nodes[slot] = part.leaf();
        return;
    }
    let area = part.bounds.half_area();
    let s = split(part.prims, part.ids, part.centres, depth);
    if n <= MAX_LEAF && n as f64 * area <= TRAVERSAL_COST * area + s.cost {
        nodes[slot] = part.leaf();
        return;
    }
    let pair = nodes.len();
    nodes.extend([Bvh2Node::default(); 2]);
    nodes[slot] = Bvh2Node::new(part.bounds.aabb(), 0, pair as u32);
    let [left, right] = part.children(s);
    serial(left, depth + 1, pair, nodes);
    serial(right, depth + 1, pair + 1, nodes);
}

#[cfg(test)]
mod tests;
