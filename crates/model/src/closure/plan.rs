//! The data of a model's loop closure, built once with the model: the groups of loops whose
//! angles move, each with its independent and dependent angles and its compiled residuals.

use crate::expr::Tape;
use crate::parts::JointId;

/// The loops that move together, with their independent and dependent angles.
#[derive(Debug, Clone)]
pub struct LoopGroup {
    /// The name of the model's `loops` entry for this group, if any.
    pub name: Option<String>,
    /// The loop-closing joints (chords) of the group.
    pub chords: Vec<JointId>,
    /// Every joint on the group's loops (chords included), in model order.
    pub joints: Vec<JointId>,
    /// The state variables of the group's joint angles, in declaration order.
    pub variables: Vec<usize>,
    /// The angles that are given.
    pub independent: Vec<usize>,
    /// The angles that follow from the closure.
    pub dependent: Vec<usize>,
    /// True when the framework chose the independent angles (no `loops` entry names them).
    pub chosen: bool,
    /// Number of closure equations.
    pub equations: usize,
    /// Outputs: the residuals, then for each variable of `variables` its column of the
    /// Jacobian.
    pub(crate) tape: Tape,
}

/// The loop closure of a model: built once with the model.
#[derive(Debug, Clone, Default)]
pub struct ClosurePlan {
    /// The groups of loops whose angles move, in the order of their first chord.
    pub groups: Vec<LoopGroup>,
}

impl ClosurePlan {
    /// True when no loop moves.
    pub fn is_empty(&self) -> bool {
        self.groups.is_empty()
    }

    /// The dependent state variables of every group.
    pub fn dependent(&self) -> impl Iterator<Item = usize> + '_ {
        self.groups.iter().flat_map(|g| g.dependent.iter().copied())
    }

    /// The independent state variables of every group.
    pub fn independent(&self) -> impl Iterator<Item = usize> + '_ {
        self.groups
            .iter()
            .flat_map(|g| g.independent.iter().copied())
    }
}
