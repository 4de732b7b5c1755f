//! A reduction plan as plain data, for a compiled rover (`quasistatic compile`): everything
//! [`ReductionPlan::reduce_in`] runs per state (the tape and the index maps), in a form that
//! another implementation of the same numeric reduction (the onboard allocator) can run.

use super::{ReductionPlan, RowSpec};
use quasistatic_model::expr::TapeExport;

/// One part's place in the subtree accumulation (see [`PlanExport::parts`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PartExport {
    /// The part's index (the centre of mass it reads).
    pub part: usize,
    /// The columns its subtree accumulates, sorted (slot `s` holds column `columns[s]`).
    pub columns: Vec<usize>,
    /// Its own entries: (output index of the first of six coefficients, slot).
    pub own: Vec<(usize, usize)>,
    /// Output index of its six constants.
    pub constant: usize,
    /// Its children: (position, for each child slot the slot it lands in, if any).
    pub children: Vec<(usize, Vec<Option<usize>>)>,
    /// The tree joint to its parent (none for the root).
    pub joint: Option<usize>,
    /// Slots of that joint's own reaction columns.
    pub skip: Vec<usize>,
    /// The other slots, in order.
    pub kept: Vec<usize>,
}

/// A reduced row before the loops' elimination (see [`PlanExport::rows`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowExport {
    /// Free axis `dof` (0-5: Tx, Ty, Tz, Rx, Ry, Rz) of the tree joint above position `pos`.
    Joint {
        /// Part position.
        pos: usize,
        /// Joint index.
        joint: usize,
        /// Degree of freedom index.
        dof: usize,
    },
    /// Component `k` of the global balance of position `pos` (the root).
    Global {
        /// Part position.
        pos: usize,
        /// Component (0-5: Fx, Fy, Fz, Mx, My, Mz).
        k: usize,
    },
}

/// Rows sharing chord unknowns (see [`PlanExport::groups`]).
#[derive(Debug, Clone, PartialEq)]
pub struct GroupExport {
    /// The rows (indices into [`PlanExport::rows`]).
    pub rows: Vec<usize>,
    /// The chord columns, sorted.
    pub chords: Vec<usize>,
    /// The columns of interest its rows touch, sorted.
    pub ucols: Vec<usize>,
}

/// A [`ReductionPlan`] as plain data: the tape whose outputs are the coefficients (block by
/// block), the centres of mass (3 a part from `com_out`), the joint frames (origin and three
/// axes, 12 a joint from `joint_out`) and the geometric conditions (from `cond_out`, each at
/// least [`quasistatic_model::kinematics::DEGENERACY_LIMIT`]); the parts in breadth-first
/// order with their accumulation maps; the rows, the loop groups and the plain rows. The
/// numeric reduction is `numeric.rs` run over these.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanExport {
    /// The compiled coefficients.
    pub tape: TapeExport,
    /// Number of state variables (the tape's inputs).
    pub n_state: usize,
    /// Number of rolling-resistance inputs after the state variables (their values are 0 for
    /// a model without rolling resistance).
    pub n_rolling: usize,
    /// Number of unknowns of interest (columns of `M`).
    pub interest: usize,
    /// Number of unknowns.
    pub total: usize,
    /// Output index of the first centre of mass.
    pub com_out: usize,
    /// Output index of the first joint frame.
    pub joint_out: usize,
    /// Output index of the first geometric condition.
    pub cond_out: usize,
    /// The parts, by position (breadth-first).
    pub parts: Vec<PartExport>,
    /// Start of each position's slots in the accumulator (`parts + 1` entries).
    pub acc_offset: Vec<usize>,
    /// The rows before the loops' elimination.
    pub rows: Vec<RowExport>,
    /// The loop groups.
    pub groups: Vec<GroupExport>,
    /// The rows that meet no chord.
    pub plain_rows: Vec<usize>,
    /// The balance components the model's space keeps.
    pub active: Vec<usize>,
    /// Torque limit of each motor column, in column order.
    pub motor_limits: Vec<f64>,
}

impl ReductionPlan {
    /// The plan as plain data (see [`PlanExport`]).
    pub fn export(&self) -> PlanExport {
        PlanExport {
            tape: self.tape.export(),
            n_state: self.n_state,
            n_rolling: self.n_rolling,
            interest: self.interest,
            total: self.total,
            com_out: self.com_out,
            joint_out: self.joint_out,
            cond_out: self.cond_out,
            parts: self
                .parts
                .iter()
                .map(|p| PartExport {
                    part: p.part,
                    columns: p.columns.clone(),
                    own: p.own.clone(),
                    constant: p.constant,
                    children: p.children.clone(),
                    joint: p.joint,
                    skip: p.skip.clone(),
                    kept: p.kept.clone(),
                })
                .collect(),
            acc_offset: self.acc_offset.clone(),
            rows: self
                .rows
                .iter()
                .map(|r| match *r {
                    RowSpec::Joint { pos, joint, dof } => RowExport::Joint {
                        pos,
                        joint,
                        dof: dof.index(),
                    },
                    RowSpec::Global { pos, k } => RowExport::Global { pos, k },
                })
                .collect(),
            groups: self
                .groups
                .iter()
                .map(|g| GroupExport {
                    rows: g.rows.clone(),
                    chords: g.chords.clone(),
                    ucols: g.ucols.clone(),
                })
                .collect(),
            plain_rows: self.plain_rows.clone(),
            active: self.active.to_vec(),
            motor_limits: self.motor_limits.clone(),
        }
    }
}
