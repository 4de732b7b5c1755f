//! The root part, the spanning tree of the part graph and the check that joint angles move
//! parts.

use super::{At, Validator};
use crate::dofs::Dof;
use crate::error::{InvalidKind, ModelError};
use crate::model::{Body, Joint, JointId, Part, PartId, SpanningTree};
use crate::schema::Space;
use std::collections::VecDeque;

/// The tree edges chosen among the internal joints.
struct TreeEdges {
    /// For each joint, true when it is a tree edge.
    in_tree: Vec<bool>,
    /// For each part, its tree edges as (joint index, other part).
    adjacency: Vec<Vec<(usize, PartId)>>,
}

impl Validator<'_> {
    /// The root part: the first part unless `root` names another.
    pub(super) fn root(&self) -> Result<PartId, ModelError> {
        let Some(name) = &self.spec.root else {
            return Ok(PartId(0));
        };
        match self.body(name, At::Key("root"))? {
            Body::Part(p) => Ok(p),
            Body::Ground => Err(self.invalid(
                InvalidKind::Structure,
                At::Key("root"),
                "the root cannot be the ground",
                "name the main body",
            )),
        }
    }

    /// Spanning tree over internal joints (Kruskal, then breadth-first from the root), with the
    /// checks that every part hangs from the root and that joint angles can move parts.
    pub(super) fn spanning_tree(
        &self,
        parts: &[Part],
        joints: &[Joint],
        root: PartId,
    ) -> Result<SpanningTree, ModelError> {
        self.check_connected(parts, joints)?;
        let edges = self.tree_edges(parts.len(), joints);
        let tree = self.breadth_first(parts, &edges, root)?;
        let chords: Vec<JointId> = joints
            .iter()
            .enumerate()
            .filter(|(i, j)| !edges.in_tree[*i] && !j.is_ground())
            .map(|(i, _)| JointId(i))
            .collect();
        let tree = SpanningTree { chords, ..tree };
        self.check_coordinates(joints, &tree)?;
        Ok(tree)
    }

    /// Every part must have a joint.
    fn check_connected(&self, parts: &[Part], joints: &[Joint]) -> Result<(), ModelError> {
        let mut touched = vec![false; parts.len()];
        for j in joints {
            if let Some(p) = j.parent.part() {
                touched[p.0] = true;
            }
            if let Some(c) = j.child.part() {
                touched[c.0] = true;
            }
        }
        if let Some(p) = touched.iter().position(|t| !t) {
            let name = &parts[p].name;
            return Err(self.invalid(
                InvalidKind::Structure,
                At::item("parts", name),
                format!("part `{name}` is connected to nothing"),
                "add a joint from it to another part, or remove it",
            ));
        }
        Ok(())
    }

    /// Kruskal over the internal joints of `n` parts: joints with a coordinate first (they must
    /// move parts, so they must be tree edges), then the most constrained joints, so that the
    /// loop-closing joints (chords) carry as few reaction unknowns as possible.
    fn tree_edges(&self, n: usize, joints: &[Joint]) -> TreeEdges {
        let space = self.spec.space;
        let constrained = |j: &Joint| match space {
            Space::Spatial => 6 - j.dofs.count(),
            Space::Planar => 3 - j.dofs.free().filter(|d| Dof::PLANAR.contains(d)).count(),
        };
        let mut order: Vec<usize> = (0..joints.len())
            .filter(|&i| !joints[i].is_ground())
            .collect();
        order.sort_by_key(|&i| {
            (
                joints[i].coordinates.is_empty(),
                std::cmp::Reverse(constrained(&joints[i])),
                i,
            )
        });
        let mut sets = petgraph::unionfind::UnionFind::<usize>::new(n);
        let mut in_tree = vec![false; joints.len()];
        let mut adjacency: Vec<Vec<(usize, PartId)>> = vec![Vec::new(); n];
        for i in order {
            let (Some(a), Some(b)) = (joints[i].parent.part(), joints[i].child.part()) else {
                continue;
            };
            if sets.union(a.0, b.0) {
                in_tree[i] = true;
                adjacency[a.0].push((i, b));
                adjacency[b.0].push((i, a));
            }
        }
        TreeEdges { in_tree, adjacency }
    }

    /// The tree from the root, breadth first over `edges` (without its chords); every part
    /// must be reached.
    fn breadth_first(
        &self,
        parts: &[Part],
        edges: &TreeEdges,
        root: PartId,
    ) -> Result<SpanningTree, ModelError> {
        let n = parts.len();
        let mut parent_joint = vec![None; n];
        let mut parent = vec![None; n];
        let mut seen = vec![false; n];
        let mut order = vec![root];
        seen[root.0] = true;
        let mut queue: VecDeque<PartId> = VecDeque::from([root]);
        while let Some(p) = queue.pop_front() {
            for &(j, other) in &edges.adjacency[p.0] {
                if !seen[other.0] {
                    seen[other.0] = true;
                    parent_joint[other.0] = Some(JointId(j));
                    parent[other.0] = Some(p);
                    order.push(other);
                    queue.push_back(other);
                }
            }
        }
        if let Some(p) = seen.iter().position(|s| !s) {
            let name = &parts[p].name;
            return Err(self.invalid(
                InvalidKind::Structure,
                At::item("parts", name),
                format!("part `{name}` is not connected to the root part `{}` through joints", parts[root.0].name),
                "every part must hang from the body through joints; contacts alone do not hold a part",
            ));
        }
        Ok(SpanningTree {
            order,
            parent_joint,
            parent,
            chords: Vec::new(),
        })
    }

    /// Joint angles must move parts: none on a joint to the ground. (Angles on loops are
    /// closed by the loop closure, `loops.rs`.)
    fn check_coordinates(&self, joints: &[Joint], _tree: &SpanningTree) -> Result<(), ModelError> {
        for j in joints {
            if !j.coordinates.is_empty() && j.is_ground() {
                let name = &j.name;
                return Err(self.invalid(
                    InvalidKind::Structure,
                    At::item_key("joints", name, "angle"),
                    format!(
                        "joint `{name}` connects to the ground, so its angle cannot move parts"
                    ),
                    "the ground does not move: describe the pose with the root's attitude",
                ));
            }
        }
        Ok(())
    }
}
