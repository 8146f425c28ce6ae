//! The scene graph: which nodes are drawn and their world transforms. The hierarchy is
//! checked first (a node with two parents, a node that is its own ancestor) and walked with
//! an explicit stack and a visited set, so no file can make it hang or overflow the stack.

use std::path::Path;

use glam::DMat4;
use gltf::Document;

use super::refuse;
use crate::error::Result;

/// A node to draw, with its world transform.
pub(super) struct Placed {
    pub node: usize,
    pub world: DMat4,
}

/// The nodes of the default scene (else scene 0; with no scene, every root node), parents
/// before children, each with its world transform.
pub(super) fn placed_nodes(path: &Path, doc: &Document) -> Result<Vec<Placed>> {
    let n = doc.nodes().len();
    let mut parent: Vec<Option<usize>> = vec![None; n];
    for node in doc.nodes() {
        for child in node.children() {
            let (p, c) = (node.index(), child.index());
            if p == c {
                return Err(loop_error(path, c));
            }
            if let Some(first) = parent[c] {
                return Err(refuse(
                    path,
                    format!("nodes[{c}] has two parents (nodes[{first}] and nodes[{p}])"),
                ));
            }
            parent[c] = Some(p);
        }
    }
    if let Some(node) = first_in_cycle(&parent) {
        return Err(loop_error(path, node));
    }
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<usize> = match &scene {
        Some(scene) => {
            let roots: Vec<usize> = scene.nodes().map(|n| n.index()).collect();
            for (i, &r) in roots.iter().enumerate() {
                if let Some(p) = parent[r] {
                    return Err(refuse(
                        path,
                        format!(
                            "scenes[{}].nodes[{i}]: nodes[{r}] is a child of nodes[{p}], not a root node",
                            scene.index()
                        ),
                    ));
                }
            }
            roots
        }
        None => (0..n).filter(|&i| parent[i].is_none()).collect(),
    };
    let nodes: Vec<gltf::Node> = doc.nodes().collect();
    let mut visited = vec![false; n];
    let mut placed = Vec::new();
    let mut stack: Vec<(usize, DMat4)> =
        roots.iter().rev().map(|&r| (r, DMat4::IDENTITY)).collect();
    while let Some((i, parent_world)) = stack.pop() {
        if std::mem::replace(&mut visited[i], true) {
            let scene = scene.as_ref().map_or(0, |s| s.index());
            return Err(refuse(
                path,
                format!("scenes[{scene}] lists nodes[{i}] twice"),
            ));
        }
        let node = &nodes[i];
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent_world * local;
        if !world.is_finite() {
            return Err(refuse(
                path,
                format!("nodes[{i}]: the world transform is not finite"),
            ));
        }
        placed.push(Placed { node: i, world });
        let children: Vec<usize> = node.children().map(|c| c.index()).collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    Ok(placed)
}

fn loop_error(path: &Path, node: usize) -> crate::error::Error {
    refuse(
        path,
        format!("node loop: nodes[{node}] is its own ancestor"),
    )
}

/// A node on a cycle of `parent` links (each node has at most one parent), if any: the
/// smallest index of the first cycle found. Linear: each node is coloured once.
fn first_in_cycle(parent: &[Option<usize>]) -> Option<usize> {
    // 0 unseen, 1 on the current chain, 2 known to reach a root.
    let mut state = vec![0u8; parent.len()];
    for start in 0..parent.len() {
        let mut chain = Vec::new();
        let mut at = Some(start);
        while let Some(i) = at {
            match state[i] {
                2 => break,
                1 => {
                    let from = chain.iter().position(|&c| c == i).unwrap_or(0);
                    return chain[from..].iter().copied().min();
                }
                _ => {
                    state[i] = 1;
                    chain.push(i);
                    at = parent[i];
                }
            }
        }
        for c in chain {
            state[c] = 2;
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::first_in_cycle;

    #[test]
    fn cycles_are_found_in_linear_time_and_named_by_their_least_node() {
        assert_eq!(first_in_cycle(&[None, Some(0), Some(1)]), None);
        assert_eq!(first_in_cycle(&[None, Some(3), Some(1), Some(2)]), Some(1));
        assert_eq!(first_in_cycle(&[Some(0)]), Some(0));
        // A long chain into a cycle: the chain's nodes are not named.
        let mut parent: Vec<Option<usize>> = (0..100_000).map(|i| Some(i + 1)).collect();
        parent[99_999] = Some(99_990);
        assert_eq!(first_in_cycle(&parent), Some(99_990));
    }
}
