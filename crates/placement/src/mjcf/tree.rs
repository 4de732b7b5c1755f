//! The spanning tree of the MuJoCo model, chosen so that every loop closes through a joint an
//! equality constraint can express.

use super::MjcfError;
use quasistatic_model::{Dof, JointDofs, Model, PartId};

/// How a joint can close a loop in MuJoCo: lower is better; `None` cannot.
pub(super) fn chord_rank(dofs: JointDofs) -> Option<u8> {
    if dofs == JointDofs::SPHERICAL {
        Some(0)
    } else if dofs.count() == 1 && dofs.free().all(Dof::is_rotation) {
        Some(1)
    } else if dofs == JointDofs::FIXED {
        Some(2)
    } else {
        None
    }
}

/// The MuJoCo spanning tree: per part its parent part and joint, the children in order, and
/// the loop-closing joints. Joints a loop cannot close through, and those with a motor or a
/// spring (MuJoCo needs their freedoms), join the tree first (Kruskal).
pub(super) struct Tree {
    pub parent: Vec<Option<(PartId, usize)>>,
    pub children: Vec<Vec<PartId>>,
    pub chords: Vec<usize>,
}

pub(super) fn tree(model: &Model) -> Result<Tree, MjcfError> {
    let n = model.parts().len();
    let mut internal = Vec::new();
    for (j, joint) in model.joints().iter().enumerate() {
        if joint.contact.is_some() {
            continue;
        }
        let (Some(a), Some(b)) = (joint.parent.part(), joint.child.part()) else {
            return Err(MjcfError::GroundJoint(joint.name.clone()));
        };
        let needed = joint.motor.is_some() || joint.spring.is_some();
        let rank = match chord_rank(joint.dofs) {
            None => 0,
            Some(_) if needed => 1,
            Some(k) => 4 - k,
        };
        internal.push((rank, j, a, b));
    }
    internal.sort_by_key(|&(rank, j, _, _)| (rank, j));
    let mut set: Vec<usize> = (0..n).collect();
    fn find(set: &mut [usize], mut i: usize) -> usize {
        while set[i] != i {
            set[i] = set[set[i]];
            i = set[i];
        }
        i
    }
    let mut adjacent: Vec<Vec<(PartId, usize)>> = vec![Vec::new(); n];
    let mut chords = Vec::new();
    for &(_, j, a, b) in &internal {
        let (ra, rb) = (find(&mut set, a.0), find(&mut set, b.0));
        if ra == rb {
            if chord_rank(model.joints()[j].dofs).is_none() {
                return Err(MjcfError::Loop {
                    joint: model.joints()[j].name.clone(),
                    dofs: dof_names(model.joints()[j].dofs),
                });
            }
            chords.push(j);
        } else {
            set[ra] = rb;
            adjacent[a.0].push((b, j));
            adjacent[b.0].push((a, j));
        }
    }
    chords.sort();
    let mut parent = vec![None; n];
    let mut children = vec![Vec::new(); n];
    let mut order = vec![model.root()];
    let mut seen = vec![false; n];
    seen[model.root().0] = true;
    let mut k = 0;
    while k < order.len() {
        let p = order[k];
        let mut next: Vec<(PartId, usize)> = adjacent[p.0].clone();
        next.sort_by_key(|&(c, _)| c.0);
        for (c, j) in next {
            if !seen[c.0] {
                seen[c.0] = true;
                parent[c.0] = Some((p, j));
                children[p.0].push(c);
                order.push(c);
            }
        }
        k += 1;
    }
    Ok(Tree {
        parent,
        children,
        chords,
    })
}

fn dof_names(dofs: JointDofs) -> String {
    let names: Vec<&str> = dofs.free().map(Dof::name).collect();
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}
