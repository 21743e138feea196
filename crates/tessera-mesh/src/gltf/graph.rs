//! glTF import, the node graph checked before it is walked: the spec requires the nodes to
//! form disjoint strict trees (each node has at most one parent, no cycles) and a scene's
//! `nodes` to be roots. A file that breaks this would make a walk visit a node more than once
//! (2ⁿ paths for a chain of shared children) or forever; it is refused, naming the node.

use std::path::Path;

use crate::error::{Error, Result};

/// What the spec says, appended to every graph error.
const SPEC: &str = "glTF requires the node hierarchy to be disjoint strict trees (every node has at most one parent, and no node is its own ancestor)";

/// Each node's parent, after checking that the graph is a forest and that every scene lists
/// roots, each once.
pub(crate) fn check(path: &Path, doc: &gltf::Document) -> Result<Vec<Option<usize>>> {
    let err = |msg: String| Error::Gltf {
        path: path.to_path_buf(),
        msg: format!("{msg}; {SPEC}"),
    };
    let mut parent: Vec<Option<usize>> = vec![None; doc.nodes().len()];
    for node in doc.nodes() {
        for child in node.children() {
            let c = child.index();
            if c == node.index() {
                return Err(err(format!("node {c} lists itself as its child")));
            }
            if let Some(p) = parent[c] {
                return Err(err(match p == node.index() {
                    true => format!("node {p} lists node {c} twice among its children"),
                    false => format!("node {c} is a child of both node {p} and node {}", node.index()),
                }));
            }
            parent[c] = Some(node.index());
        }
    }
    check_acyclic(&parent).map_err(|n| err(format!("node {n} is its own ancestor (a cycle of children)")))?;
    for scene in doc.scenes() {
        let mut seen = vec![false; parent.len()];
        for root in scene.nodes() {
            let r = root.index();
            if let Some(p) = parent[r] {
                return Err(err(format!(
                    "scene {} lists node {r} as a root, but it is a child of node {p}",
                    scene.index()
                )));
            }
            if std::mem::replace(&mut seen[r], true) {
                return Err(err(format!("scene {} lists node {r} twice", scene.index())));
            }
        }
    }
    Ok(parent)
}

/// `Err(node)` for a node on a cycle of parent links. Every node is coloured once: a chain
/// is followed up to a node already known to end at a root, so the check is linear.
fn check_acyclic(parent: &[Option<usize>]) -> std::result::Result<(), usize> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Unseen,
        OnPath,
        Done,
    }
    let mut state = vec![State::Unseen; parent.len()];
    let mut path = Vec::new();
    for start in 0..parent.len() {
        let mut n = Some(start);
        while let Some(i) = n {
            match state[i] {
                State::Done => break,
                State::OnPath => return Err(i),
                State::Unseen => {
                    state[i] = State::OnPath;
                    path.push(i);
                    n = parent[i];
                }
            }
        }
        for i in path.drain(..) {
            state[i] = State::Done;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::check_acyclic;

    #[test]
    fn chains_and_forests_are_acyclic() {
        assert_eq!(check_acyclic(&[None, Some(0), Some(1), Some(1), None]), Ok(()));
        let chain: Vec<Option<usize>> = (0..200_000usize).map(|i| i.checked_sub(1)).collect();
        assert_eq!(check_acyclic(&chain), Ok(()));
    }

    #[test]
    fn a_cycle_names_a_node_on_it() {
        assert_eq!(check_acyclic(&[Some(1), Some(0)]), Err(0));
        assert_eq!(check_acyclic(&[None, Some(2), Some(3), Some(1)]), Err(1));
    }
}
