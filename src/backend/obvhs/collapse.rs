//! The structure the obvhs backend traces: obvhs's binary BVH collapsed into an 8-wide BVH
//! whose nodes hold their children's boxes as structure-of-arrays, and whose leaves hold
//! triangles eight at a time as corner `a` and edges `b - a`, `c - a` (the data
//! [`crate::backend::triangle::intersect_edges`] takes), so that eight boxes or eight triangles
//! are tested with straight-line arithmetic over `[f32; 8]` lanes.

use glam::Vec3;
use obvhs::bvh2::Bvh2;

use super::isa::Isa;

/// Children per node.
pub(super) const W: usize = 8;
/// Triangles per leaf packet.
pub(super) const P: usize = 8;
/// Marks a child reference as a leaf: bits `COUNT_SHIFT..31` hold its packet count less one,
/// the bits below its first packet.
pub(super) const LEAF: u32 = 1 << 31;
/// Where a leaf reference's packet count starts.
pub(super) const COUNT_SHIFT: u32 = 27;
/// Most packets one leaf reference can name.
const MAX_PACKETS: usize = 1 << (31 - COUNT_SHIFT);
/// Mask of a leaf reference's first packet.
pub(super) const INDEX_MASK: u32 = (1 << COUNT_SHIFT) - 1;

/// Subtrees of at most this many triangles become one leaf: a packet tests eight triangles for
/// the cost of one box test (the measurements are under "obvhs leaf size" in
/// `benches/RESULTS.md`).
const MERGE: usize = 8;

/// An 8-wide node: the children's boxes, and what each child is. Unused slots have empty
/// boxes (`+∞` low, `-∞` high corner), which the slab test never hits.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
pub(super) struct Node {
    /// `bounds[0]` is the low corner and `bounds[1]` the high one, per axis, per child.
    pub(super) bounds: [[[f32; W]; 3]; 2],
    /// Inner node index or leaf reference (see [`LEAF`]).
    pub(super) child: [u32; W],
}

/// Eight triangles as (a, e1 = b - a, e2 = c - a) per axis per lane, and their mesh ids
/// (`u32::MAX` for padding lanes, whose zero edges never hit).
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(super) struct Packet {
    pub(super) a: [[f32; P]; 3],
    pub(super) e1: [[f32; P]; 3],
    pub(super) e2: [[f32; P]; 3],
    pub(super) prim: [u32; P],
}

/// The 8-wide BVH and its triangles.
#[derive(Clone, Debug, Default)]
pub(super) struct Bvh8 {
    pub(super) nodes: Vec<Node>,
    pub(super) packets: Vec<Packet>,
    /// The root reference (a node or a leaf), `None` for an empty mesh.
    pub(super) root: Option<u32>,
    /// Levels of nodes below the root (0 for a leaf root).
    pub(super) depth: usize,
    /// What the traversal runs with.
    pub isa: Isa,
    /// Where back sides are ignored: each packet's face normals per axis per lane (zero for
    /// padding lanes), beside [`Bvh8::packets`].
    pub(super) back_normals: Option<Vec<[[f32; P]; 3]>>,
}

impl Bvh8 {
    /// Collapses `bvh` (whose node boxes the caller has already padded) over triangle corners
    /// `triangle(mesh_id)`.
    pub(super) fn from_bvh2(bvh: &Bvh2, triangle: impl Fn(u32) -> [Vec3; 3]) -> Self {
        let mut out = Bvh8 {
            isa: Isa::detect(),
            ..Bvh8::default()
        };
        if !bvh.nodes.is_empty() {
            let mut sizes = vec![0; bvh.nodes.len()];
            subtree_sizes(bvh, 0, &mut sizes);
            let (root, depth) = out.add(bvh, &sizes, 0, &triangle);
            out.root = Some(root);
            out.depth = depth;
        }
        assert!(
            out.packets.len() <= INDEX_MASK as usize + 1,
            "too many triangle packets for a leaf reference"
        );
        out
    }

    /// Bytes held.
    pub(super) fn memory_bytes(&self) -> usize {
        let normals = self.back_normals.as_ref().map_or(0, Vec::len);
        self.nodes.len() * size_of::<Node>()
            + self.packets.len() * size_of::<Packet>()
            + normals * size_of::<[[f32; P]; 3]>()
    }

    /// Makes the traversal ignore hits on back sides, with `face_normal(mesh_id)` the normal
    /// each triangle's side is told by.
    pub(super) fn ignore_backfaces(&mut self, face_normal: impl Fn(u32) -> Vec3) {
        let normals = self
            .packets
            .iter()
            .map(|p| {
                let mut n = [[0.0; P]; 3];
                for (lane, &prim) in p.prim.iter().enumerate() {
                    if prim != u32::MAX {
                        let f = face_normal(prim);
                        for axis in 0..3 {
                            n[axis][lane] = f[axis];
                        }
                    }
                }
                n
            })
            .collect();
        self.back_normals = Some(normals);
    }

    /// Adds obvhs node `index` (and below) and returns its reference and the depth of the
    /// subtree in nodes.
    fn add(
        &mut self,
        bvh: &Bvh2,
        sizes: &[u32],
        index: usize,
        triangle: &impl Fn(u32) -> [Vec3; 3],
    ) -> (u32, usize) {
        let node = &bvh.nodes[index];
        if node.is_leaf() || sizes[index] as usize <= MERGE {
            let mut prims = Vec::new();
            subtree_prims(bvh, index, &mut prims);
            let aabb = *node.aabb();
            return self.add_leaf(&prims, [aabb.min.into(), aabb.max.into()], triangle);
        }
        // Open the largest child until there are eight (or only leaves are left).
        let mut kids = vec![node.first_index as usize, node.first_index as usize + 1];
        while kids.len() < W {
            let Some((k, _)) = kids
                .iter()
                .enumerate()
                .filter(|&(_, &c)| !bvh.nodes[c].is_leaf())
                .map(|(k, &c)| (k, bvh.nodes[c].aabb().half_area()))
                .max_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            let c = kids.swap_remove(k);
            let first = bvh.nodes[c].first_index as usize;
            kids.extend([first, first + 1]);
        }
        let slot = self.push_empty_node();
        let mut depth = 0;
        for (lane, &c) in kids.iter().enumerate() {
            let aabb = *bvh.nodes[c].aabb();
            let (child, d) = self.add(bvh, sizes, c, triangle);
            depth = depth.max(d + 1);
            self.set_child(slot, lane, [aabb.min.into(), aabb.max.into()], child);
        }
        (slot as u32, depth)
    }

    /// Adds a leaf over `prims`, whose (padded) box is `bounds`: one leaf reference, or where
    /// there are too many triangles for one, nodes of leaves that all have `bounds`.
    fn add_leaf(
        &mut self,
        prims: &[u32],
        bounds: [Vec3; 2],
        triangle: &impl Fn(u32) -> [Vec3; 3],
    ) -> (u32, usize) {
        if prims.len() > MAX_PACKETS * P {
            let slot = self.push_empty_node();
            let mut depth = 0;
            let per_child = prims.len().div_ceil(W);
            for (lane, chunk) in prims.chunks(per_child).enumerate() {
                let (child, d) = self.add_leaf(chunk, bounds, triangle);
                depth = depth.max(d + 1);
                self.set_child(slot, lane, bounds, child);
            }
            return (slot as u32, depth);
        }
        let first = self.packets.len() as u32;
        for chunk in prims.chunks(P) {
            let mut packet = Packet {
                a: [[0.0; P]; 3],
                e1: [[0.0; P]; 3],
                e2: [[0.0; P]; 3],
                prim: [u32::MAX; P],
            };
            for (lane, &prim) in chunk.iter().enumerate() {
                let [a, b, c] = triangle(prim);
                let (e1, e2) = (b - a, c - a);
                for axis in 0..3 {
                    packet.a[axis][lane] = a[axis];
                    packet.e1[axis][lane] = e1[axis];
                    packet.e2[axis][lane] = e2[axis];
                }
                packet.prim[lane] = prim;
            }
            self.packets.push(packet);
        }
        let count = self.packets.len() as u32 - first;
        (LEAF | ((count.max(1) - 1) << COUNT_SHIFT) | first, 0)
    }

    fn push_empty_node(&mut self) -> usize {
        self.nodes.push(Node {
            bounds: [[[f32::INFINITY; W]; 3], [[f32::NEG_INFINITY; W]; 3]],
            child: [0; W],
        });
        self.nodes.len() - 1
    }

    fn set_child(&mut self, slot: usize, lane: usize, bounds: [Vec3; 2], child: u32) {
        let n = &mut self.nodes[slot];
        for (side, corner) in n.bounds.iter_mut().zip(bounds) {
            for (axis, c) in side.iter_mut().zip(corner.to_array()) {
                axis[lane] = c;
            }
        }
        n.child[lane] = child;
    }
}

/// Fills `sizes[i]` with the number of triangles under obvhs node `i`, for `index` and below.
fn subtree_sizes(bvh: &Bvh2, index: usize, sizes: &mut [u32]) -> u32 {
    let node = &bvh.nodes[index];
    sizes[index] = if node.is_leaf() {
        node.prim_count
    } else {
        let first = node.first_index as usize;
        subtree_sizes(bvh, first, sizes) + subtree_sizes(bvh, first + 1, sizes)
    };
    sizes[index]
}

/// Appends the triangles under obvhs node `index` to `prims`.
fn subtree_prims(bvh: &Bvh2, index: usize, prims: &mut Vec<u32>) {
    let node = &bvh.nodes[index];
    if node.is_leaf() {
        let first = node.first_index as usize;
        prims.extend(&bvh.primitive_indices[first..first + node.prim_count as usize]);
    } else {
        subtree_prims(bvh, node.first_index as usize, prims);
        subtree_prims(bvh, node.first_index as usize + 1, prims);
    }
}
